#!/usr/bin/python3
"""Per-sample cost of the light choices (issue 11 follow-up): every (binary, scene, integrator,
light choice) renders 160x120 on one thread at --spp and at --spp-low samples per pixel, repeated
--reps times, all runs in one random order (seeded) so that the shared machine's load hits all
alike. The process's CPU time (user + system, from wait4: time waiting for a core on the loaded
machine does not count) at the two spp, differenced, gives the cost per sample without the fixed
costs (scene load, BVH, image-emission estimate). Prints medians.
Usage: cost.py NEW_TESTBED [OLD_TESTBED] [--spp 16] [--spp-low 4] [--reps 3]
"""
import argparse, json, os, random, resource, statistics, subprocess, tempfile

ap = argparse.ArgumentParser()
ap.add_argument("new")
ap.add_argument("old", nargs="?")
ap.add_argument("--spp", type=int, default=16)
ap.add_argument("--spp-low", type=int, default=4)
ap.add_argument("--reps", type=int, default=3)
ap.add_argument("--scenes", default="scene8,scene9,scene10")
a = ap.parse_args()
configs = [("pt", ["light_sampler=power"]), ("pt", ["light_sampler=tree"]),
           ("bdpt", ["light_sampler=power", "light_paths=power"]), ("bdpt", ["light_sampler=tree", "light_paths=power"]),
           ("bdpt", ["light_sampler=power", "light_paths=image"]), ("bdpt", ["light_sampler=tree", "light_paths=image"])]
bins = {"new": a.new}
if a.old:
    bins["old"] = a.old
jobs = [(b, sc, i, p) for b in bins for sc in a.scenes.split(",") for (i, p) in configs
        if b == "new" or "light_sampler=tree" in p]
jobs = [j + (spp,) for j in jobs for spp in (a.spp_low, a.spp)] * a.reps
random.Random(3).shuffle(jobs)
tmp = tempfile.mkdtemp(prefix="cost_")
times = {}
for b, sc, integ, params, spp in jobs:
    out = os.path.join(tmp, "run.exr")
    cmd = [bins[b], "-i", integ, "-s", sc + ".geom", "--width", "160", "--height", "120", "--spp", str(spp),
           "--threads", "1", "--quiet", "-o", out]
    for p in params:
        cmd += ["--param", p]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL)
    _, status, ru = os.wait4(proc.pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0, cmd
    times.setdefault((sc, integ, " / ".join(p.split("=")[1] for p in params), b, spp), []).append(ru.ru_utime + ru.ru_stime)
print(f"CPU time at {a.spp} and {a.spp_low} spp, 160x120, one thread, {a.reps} repetitions each, medians; "
      f"{len(jobs)} runs in one random order")
print()
print(f"| scene | integrator | light_sampler / light_paths | binary | CPU s at {a.spp_low} spp | at {a.spp} spp | us per sample |")
print("|---|---|---|---|---|---|---|")
for k in sorted({k[:4] for k in times}):
    lo, hi = statistics.median(times[k + (a.spp_low,)]), statistics.median(times[k + (a.spp,)])
    print(f"| {k[0]} | {k[1]} | {k[2]} | {k[3]} | {lo:.3f} | {hi:.3f} | {(hi - lo) / ((a.spp - a.spp_low) * 160 * 120) * 1e6:.2f} |")
