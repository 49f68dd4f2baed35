#!/usr/bin/python3
"""Photon mapping's bias and its cost in time (issue 6) -> results/photon/:
pm at three photon counts and ppm at three pass counts against a long bdpt
reference, on scene4 and scene7, small images; the runs of one scene are
interleaved in a random order (seeded) so that background load hits all alike.
Writes summary.md (RMSE over the whole image and over the pixels not seeing a
luminaire, wall time) and keeps each run's JSON sidecar.
Usage: experiments/photon_bias.py [--quick] [--out DIR]
"""
import argparse
import json
import os
import random
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="tiny sizes: a smoke test, not a measurement")
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "photon"))
    a = ap.parse_args()
    build = os.environ.get("TESTBED_BUILD", os.path.join(ROOT, "build"))
    exe = os.path.join(build, "testbed")
    os.makedirs(a.out, exist_ok=True)
    w, h, ref_spp = (32, 24, 64) if a.quick else (96, 72, 1024)
    runs = [("pm", 16, [f"photons={n}"], f"pm photons={n}") for n in ((1000, 4000) if a.quick else (5000, 20000, 80000))]
    runs += [("ppm", s, ["photons_per_pass=20000"], f"ppm {s} passes") for s in ((4, 16) if a.quick else (16, 64, 256))]
    runs += [("bdpt", 16, [], "bdpt 16 spp"), ("pt", 16, [], "pt 16 spp")]
    lines = [f"Photon mapping against a bdpt reference ({ref_spp} spp, seed 1000), {w}x{h}, max bounces 5, "
             "2 threads, runs of a scene in a random interleaved order. Regenerate: experiments/photon_bias.py", "",
             "| scene | run | wall s | RMSE | RMSE, indirect |", "|---|---|---|---|---|"]
    tmp = tempfile.mkdtemp()
    for scene in ("scene4", "scene7"):
        ref = os.path.join(a.out, f"{scene}_ref_bdpt.exr")
        subprocess.run([exe, "--integrator", "bdpt", "--scene", scene + ".geom", "--width", str(w), "--height", str(h),
                        "--spp", str(ref_spp), "--seed", "1000", "--quiet", "--out", ref], check=True, stdout=subprocess.DEVNULL)
        order = list(range(len(runs)))
        random.Random(6).shuffle(order)
        res = {}
        for i in order:
            integ, spp, params, label = runs[i]
            out = os.path.join(tmp, f"{scene}_{i}.exr")
            cmd = [exe, "--integrator", integ, "--scene", scene + ".geom", "--width", str(w), "--height", str(h),
                   "--spp", str(spp), "--seed", "5", "--quiet", "--reference", ref, "--out", out]
            for p in params:
                cmd += ["--param", p]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            j = json.load(open(out[:-4] + ".json"))
            res[i] = j
            os.replace(out[:-4] + ".json", os.path.join(a.out, f"{scene}_{label.replace(' ', '_').replace('=', '')}.json"))
        for i, (integ, spp, params, label) in enumerate(runs):
            j = res[i]
            lines.append(f"| {scene} | {label} | {j['wall_time_s']:.2f} | {j['reference']['rmse']:.4f} | "
                         f"{j['reference']['rmse_indirect']:.5f} |")
    with open(os.path.join(a.out, "summary.md.tmp"), "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(os.path.join(a.out, "summary.md.tmp"), os.path.join(a.out, "summary.md"))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
