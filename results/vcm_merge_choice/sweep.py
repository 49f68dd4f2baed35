#!/usr/bin/python3
"""Seed scenes 0-10 without references: each config rendered with seeds 1 and 2
(96 x 72, 5 bounces, SPP samples, 1 thread); the relative variance of one
render is estimated from the pair, mean (a - b)^2 / 2 / (((a + b) / 2)^2 + 0.01)
(relMSE without the bias), and efficiency = 1 / (that x CPU seconds).
Usage: sweep.py BUILD OUTDIR [SPP]"""
import os, resource, subprocess, sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "experiments"))
import tbreport  # noqa: E402

build, out = sys.argv[1], sys.argv[2]
spp = sys.argv[3] if len(sys.argv) > 3 else "48"
configs = [("bdpt", "bdpt", []), ("vcm-always", "vcm", ["merge_choice=always"]), ("vcm-moments", "vcm", ["merge_choice=moments"])]
print("scene," + ",".join(c[0] for c in configs) + ",moments_map")
for i in range(11):
    scene, eff, mp = f"scene{i}", [], ""
    for name, integ, params in configs:
        imgs, cpu = [], 0.0
        for seed in (1, 2):
            exr = os.path.join(out, f"sweep_{scene}_{name}_{seed}.exr")
            cmd = [os.path.join(build, "testbed"), "-q", "-s", scene + ".geom", "-i", integ, "--width", "96", "--height", "72",
                   "--spp", spp, "--threads", "1", "--seed", str(seed), "-o", exr] + sum((["-p", p] for p in params), [])
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu += (r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime) / 2
            imgs.append(tbreport.read_exr(exr)[0])
            if name == "vcm-moments" and seed == 1:
                import json
                mp = json.load(open(exr[:-4] + ".json"))["integrator_stats"].get("merge_choice_map", "")
        a, b = imgs
        rv = sum((x - y) ** 2 / 2 / (((x + y) / 2) ** 2 + 0.01) for x, y in zip(a, b)) / len(a)
        eff.append(1 / (rv * cpu))
    print(scene + "," + ",".join("%.4g" % e for e in eff) + "," + mp, flush=True)
