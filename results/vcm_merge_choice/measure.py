#!/usr/bin/python3
"""relMSE of vcm's merge choices against a long bdpt reference, at equal spp, with
efficiency = 1 / (relMSE x CPU seconds) of the run (user + system time of the
child, 1 thread: steadier than wall time on a shared machine).

Usage: measure.py BUILD OUTDIR [SPP | tSECONDS] [SEEDS]   (tSECONDS: equal wall time, --time SECONDS)
References: OUTDIR/ref_SCENE.exr (bdpt, 96 x 72, 5 bounces, seed 99, 240 s, 1 thread).
Each run: 96 x 72, 5 bounces, SPP samples, 1 thread; relMSE = mean (x - ref)^2 / (ref^2 + 0.01)
(the harness's). Writes OUTDIR/merge_choice.csv and per-16x16-block relMSE in OUTDIR/blocks.json.
"""
import json, os, resource, subprocess, sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "experiments"))
import tbreport  # noqa: E402

build, out = sys.argv[1], sys.argv[2]
spp = sys.argv[3] if len(sys.argv) > 3 else "48"
seeds = [int(s) for s in (sys.argv[4] if len(sys.argv) > 4 else "1,2").split(",")]
configs = [("bdpt", "bdpt", []), ("vc", "vcm", ["mode=vc"]), ("vcm-always", "vcm", ["merge_choice=always"]),
           ("vcm-moments", "vcm", ["merge_choice=moments"]), ("ppm", "ppm", [])]
rows, blocks = [], {}
for scene in ["scene1", "scene4", "scene5"]:
    ref, w, h = tbreport.read_exr(os.path.join(out, f"ref_{scene}.exr"))
    for name, integ, params in configs:
        if name == "ppm" and scene != "scene5":
            continue
        for seed in seeds:
            exr = os.path.join(out, f"run_{scene}_{name}_{seed}.exr")
            cmd = [os.path.join(build, "testbed"), "-q", "-s", scene + ".geom", "-i", integ, "--width", "96", "--height", "72",
                   *(["--time", spp[1:], "--spp", "1000000"] if spp.startswith("t") else ["--spp", spp]), "--threads", "1", "--seed", str(seed), "-o", exr]
            for p in params:
                cmd += ["-p", p]
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
            x, _, _ = tbreport.read_exr(exr)
            err = [(a - b) ** 2 / (b * b + 0.01) for a, b in zip(x, ref)]
            bx = (w + 15) // 16
            blk = [0.0] * (bx * ((h + 15) // 16))
            for i, e in enumerate(err):
                blk[(i // w // 16) * bx + (i % w) // 16] += e / len(err)
            blocks[f"{scene} {name} {seed}"] = blk
            side = json.load(open(exr[:-4] + ".json"))
            st, tx = side.get("integrator_stats", {}), side.get("integrator_stats", {})
            rows.append(dict(scene=scene, config=name, seed=seed, rel_mse=sum(err) / len(err), seconds=cpu,
                             wall=side["wall_time_s"], spp=side["spp"], blocks_merging=st.get("merge_choice_blocks_merging", ""),
                             map=tx.get("merge_choice_map", "")))
            print(rows[-1], flush=True)
with open(os.path.join(out, "merge_choice" + ("_time" if spp.startswith("t") else "") + ".csv"), "w") as f:
    keys = list(rows[0].keys())
    f.write(",".join(keys) + "\n")
    for r in rows:
        f.write(",".join(str(r[k]) for k in keys) + "\n")
json.dump(blocks, open(os.path.join(out, "blocks.json"), "w"))
