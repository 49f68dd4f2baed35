#!/usr/bin/python3
"""Equal-time relMSE of vcm's merge choices against a long bdpt reference.

Usage: measure.py BUILD OUTDIR [SECONDS] [SEEDS]
References: OUTDIR/ref_SCENE.exr (bdpt, 96 x 72, 5 bounces, seed 99, 240 s, 1 thread).
Each run: 96 x 72, 5 bounces, --time SECONDS, 1 thread; relMSE = mean (x - ref)^2 / (ref^2 + 0.01)
(the harness's), efficiency = 1 / (relMSE x wall time). Writes OUTDIR/merge_choice.csv.
"""
import json, os, subprocess, sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "experiments"))
import tbreport  # noqa: E402

build, out = sys.argv[1], sys.argv[2]
seconds = sys.argv[3] if len(sys.argv) > 3 else "4"
seeds = [int(s) for s in (sys.argv[4] if len(sys.argv) > 4 else "1,2,3").split(",")]
configs = [("bdpt", "bdpt", []), ("vc", "vcm", ["mode=vc"]), ("vcm-always", "vcm", ["merge_choice=always"]),
           ("vcm-moments", "vcm", ["merge_choice=moments"]), ("ppm", "ppm", [])]
rows = []
for scene in ["scene1", "scene4", "scene5"]:
    ref, w, h = tbreport.read_exr(os.path.join(out, f"ref_{scene}.exr"))
    for name, integ, params in configs:
        if name == "ppm" and scene != "scene5":
            continue
        for seed in seeds:
            exr = os.path.join(out, f"run_{scene}_{name}_{seed}.exr")
            cmd = [os.path.join(build, "testbed"), "-q", "-s", scene + ".geom", "-i", integ, "--width", "96", "--height", "72",
                   "--time", seconds, "--spp", "1000000", "--threads", "1", "--seed", str(seed), "-o", exr]
            for p in params:
                cmd += ["-p", p]
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            x, _, _ = tbreport.read_exr(exr)
            rel = sum((a - b) ** 2 / (b * b + 0.01) for a, b in zip(x, ref)) / len(x)
            side = json.load(open(exr[:-4] + ".json"))
            st = side.get("integrator_stats", {})
            rows.append(dict(scene=scene, config=name, seed=seed, rel_mse=rel, seconds=side["wall_time_s"], spp=side["spp"],
                             blocks_merging=st.get("merge_choice_blocks_merging", ""), blocks=st.get("merge_choice_blocks", "")))
            print(rows[-1], flush=True)
with open(os.path.join(out, "merge_choice.csv"), "w") as f:
    keys = list(rows[0].keys())
    f.write(",".join(keys) + "\n")
    for r in rows:
        f.write(",".join(str(r[k]) for k in keys) + "\n")
