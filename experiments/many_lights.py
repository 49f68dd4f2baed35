#!/usr/bin/python3
"""Many lights: efficiency of every light sampler and emission distribution at equal time.

For each scene, a long reference (pt with the light tree, its own seed), then
every (scene, integrator, light choice) run --repeats times (seeds 1, 2, ...)
for --time seconds on one thread, in one random order (seeded) so that
background load on the shared machine hits all of them alike. Gains are taken
per repeat against the same seed's baseline; the table gives their median
(and range). Efficiency = 1 / (MSE * seconds), for the whole
image and separately for the pixels that see a luminaire (directly seen
emission: the hard pixels, whose noise comes from where in the pixel the
camera ray lands) and those that do not (the CLI's indirect mask).

Usage: experiments/many_lights.py [--time 4] [--repeats 3] [--ref-time 60] [--out results/many_lights]
       [--scenes scene8,...] [--integrators pt,bdpt,lt] [--sampler independent|stratified|sobol]
Writes OUT/runs.json (every run's sidecar facts) and OUT/table.md.
"""
import argparse
import json
import os
import random
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

MULTI = ["scene8", "scene9", "scene10"]
ONE = ["scene3", "scene7"]
CONFIGS_MULTI = [
    ("pt", ["light_sampler=power"]),
    ("pt", ["light_sampler=uniform"]),
    ("pt", ["light_sampler=tree"]),
    ("pt", ["light_sampler=spatial"]),
    ("bdpt", ["light_sampler=power", "light_paths=power"]),
    ("bdpt", ["light_sampler=uniform", "light_paths=power"]),
    ("bdpt", ["light_sampler=tree", "light_paths=power"]),
    ("bdpt", ["light_sampler=spatial", "light_paths=power"]),
    ("bdpt", ["light_sampler=power", "light_paths=image"]),
    ("bdpt", ["light_sampler=tree", "light_paths=image"]),
    ("bdpt", ["light_sampler=spatial", "light_paths=image"]),
    ("lt", ["light_paths=power"]),
    ("lt", ["light_paths=image"]),
]
CONFIGS_ONE = [
    ("pt", ["light_sampler=power"]),
    ("pt", ["light_sampler=tree"]),
    ("bdpt", ["light_sampler=power", "light_paths=power"]),
    ("bdpt", ["light_sampler=tree", "light_paths=power"]),
]


def run(testbed, scene, integrator, params, out, seconds, threads, seed, reference=None, width=160, height=120,
        sampler="sobol"):
    cmd = [testbed, "--sampler", sampler, "--integrator", integrator, "--scene", scene + ".geom", "--width", str(width), "--height",
           str(height), "--time", str(seconds), "--spp", "1000000", "--threads", str(threads), "--seed", str(seed),
           "--quiet", "--out", out]
    for p in params:
        cmd += ["--param", p]
    if reference:
        cmd += ["--reference", reference]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(out[:-4] + ".json") as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--testbed", default=os.path.join(ROOT, "build", "testbed"))
    ap.add_argument("--time", type=float, default=4)
    ap.add_argument("--repeats", type=int, default=3, help="runs per configuration, seeds 1..N; gains are medians")
    ap.add_argument("--ref-time", type=float, default=60)
    ap.add_argument("--ref-threads", type=int, default=2)
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "many_lights"))
    ap.add_argument("--scenes", default=",".join(MULTI + ONE))
    ap.add_argument("--integrators", default="pt,bdpt,lt", help="which integrators' configurations to run")
    ap.add_argument("--sampler", default="sobol", help="--sampler of every run and reference (default: the testbed default)")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error(f"--repeats: expected an integer >= 1, got {args.repeats}")
    scenes = args.scenes.split(",")
    os.makedirs(args.out, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="many_lights_")
    refs = {}
    facts = {"time_s": args.time, "repeats": args.repeats, "ref_time_s": args.ref_time, "sampler": args.sampler, "runs": [], "references": {}}
    for sc in scenes:
        refs[sc] = os.path.join(tmp, sc + "_ref.exr")
        j = run(args.testbed, sc, "pt", ["light_sampler=tree"], refs[sc], args.ref_time, args.ref_threads, 999,
                sampler=args.sampler)
        facts["references"][sc] = {"spp": j["spp"], "wall_time_s": j["wall_time_s"], "git_revision": j["git_revision"]}
        print(f"reference {sc}: {j['spp']} spp in {j['wall_time_s']:.1f} s", flush=True)
    keep = args.integrators.split(",")
    jobs = [(sc, i, p, seed) for seed in range(1, args.repeats + 1) for sc in scenes
            for (i, p) in (CONFIGS_MULTI if sc in MULTI else CONFIGS_ONE) if i in keep]
    random.Random(11).shuffle(jobs)  # interleaved: background load hits every method alike
    for k, (sc, integ, params, seed) in enumerate(jobs):
        name = f"{sc}_{integ}_" + "_".join(p.split("=")[1] for p in params)
        out = os.path.join(tmp, f"{name}_s{seed}.exr")
        j = run(args.testbed, sc, integ, params, out, args.time, 1, seed, refs[sc], sampler=args.sampler)
        r = j["reference"]
        n = j["width"] * j["height"]
        ni = r["indirect_pixels"]
        mse, msei = r["rmse"] ** 2, r["rmse_indirect"] ** 2
        msel = (mse * n - msei * ni) / (n - ni) if n > ni else 0.0
        t = j["wall_time_s"]
        row = {"scene": sc, "integrator": integ, "params": params, "seed": seed, "spp": j["spp"], "seconds": t,
               "mse": mse, "mse_indirect": msei, "mse_luminaire_pixels": msel, "luminaire_pixels": n - ni,
               "efficiency": 1 / (mse * t), "efficiency_indirect": 1 / (msei * t),
               "integrator_stats": j.get("integrator_stats", {}), "order": k, "git_revision": j["git_revision"]}
        facts["runs"].append(row)
        print(f"[{k + 1}/{len(jobs)}] {name} seed {seed}: {j['spp']} spp, {t:.2f} s, rmse {r['rmse']:.4g}, "
              f"indirect {r['rmse_indirect']:.4g}", flush=True)
        if sc == "scene10" and integ == "pt" and seed == 1:  # previews for the README
            subprocess.run(["cp", out[:-4] + ".png", os.path.join(args.out, name + ".png")], check=True)
    for sc in scenes:
        if sc == "scene10":
            subprocess.run(["cp", refs[sc][:-4] + ".png", os.path.join(args.out, "scene10_reference.png")], check=True)
    with open(os.path.join(args.out, "runs.json.tmp"), "w") as f:
        json.dump(facts, f, indent=1)
    os.replace(os.path.join(args.out, "runs.json.tmp"), os.path.join(args.out, "runs.json"))

    lines = [f"Equal time {args.time:g} s per run on one thread, 160x120, 5 bounces, seeds 1-{args.repeats}, "
             f"sampler {args.sampler}; spp, time and MSE are medians over the seeds, gains the median of the "
             "per-seed gains (range in brackets); "
             f"references: pt tree, "
             f"{args.ref_time:g} s on {args.ref_threads} threads, seed 999. Efficiency = 1 / (MSE x time); gain = "
             "efficiency over the same integrator's `power` (bdpt: `power`+`power`, lt: `power`) on the same scene. "
             "'not lum.': the pixels that do not see a luminaire; 'lum.': those that do.", "",
             "| scene | integrator | light_sampler / light_paths | spp | s | MSE | MSE not lum. | MSE lum. | gain (whole) | gain (not lum.) | gain (lum.) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    def median(v):
        v = sorted(v)
        return v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])
    for sc in scenes:
        order = CONFIGS_MULTI if sc in MULTI else CONFIGS_ONE
        for integ, params in order:
            rows = [r for r in facts["runs"] if r["scene"] == sc and r["integrator"] == integ and r["params"] == params]
            if not rows:
                continue
            base_params = next(p for i, p in order if i == integ and all(q.endswith("=power") for q in p))
            def gains(key_mse):
                g = []
                for r in rows:
                    b = next(b for b in facts["runs"] if b["scene"] == sc and b["integrator"] == integ and
                             b["params"] == base_params and b["seed"] == r["seed"])
                    a = r[key_mse] * r["seconds"]
                    g.append(b[key_mse] * b["seconds"] / a if a > 0 else float("nan"))
                return f"{median(g):.2f}x ({min(g):.2f}-{max(g):.2f})" if len(g) > 1 else f"{g[0]:.2f}x"
            label = " / ".join(p.split("=")[1] for p in params)
            m = {k: median([r[k] for r in rows]) for k in ("spp", "seconds", "mse", "mse_indirect", "mse_luminaire_pixels")}
            lines.append(f"| {sc} | {integ} | {label} | {m['spp']:g} | {m['seconds']:.2f} | {m['mse']:.3g} | "
                         f"{m['mse_indirect']:.3g} | {m['mse_luminaire_pixels']:.3g} | {gains('mse')} | "
                         f"{gains('mse_indirect')} | {gains('mse_luminaire_pixels')} |")
    with open(os.path.join(args.out, "table.md.tmp"), "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(os.path.join(args.out, "table.md.tmp"), os.path.join(args.out, "table.md"))
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
