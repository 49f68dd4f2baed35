#!/usr/bin/env python3
"""Issue 11's finding, asked of the samplers: on scene10, pt's whole-image MSE is
dominated by the antialiasing noise of the directly seen fixtures' edges. Equal
spp (64) for independent and sobol, 160 x 120, 5 bounces, seeds 1-3, runs
interleaved; reference: pt with sobol, 1024 spp, seed 999. The CLI's
--reference gives the whole-image and away-from-luminaires RMSE and the mask's
size; the luminaire pixels' MSE follows: n mse = n_away mse_away + n_lum mse_lum.
Writes results/samplers/scene10_luminaire_pixels.md.
Usage: experiments/samplers_scene10.py [build/testbed] [out dir]
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def render(testbed, sampler, spp, seed, out, ref=None):
    cmd = [testbed, "--scene", "scene10.geom", "-i", "pt", "--width", "160", "--height", "120", "--spp", str(spp),
           "--seed", str(seed), "--sampler", sampler, "-q", "-o", out]
    if ref:
        cmd += ["--reference", ref]
    subprocess.run(cmd, check=True, capture_output=True)
    return json.load(open(out[:-4] + ".json"))


def main():
    testbed = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build", "testbed")
    outdir = sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "results", "samplers")
    tmp = tempfile.mkdtemp(prefix="samplers_scene10_")
    ref = os.path.join(tmp, "ref.exr")
    jr = render(testbed, "sobol", 1024, 999, ref)
    rows = {"independent": [], "sobol": []}
    for seed in (1, 2, 3):
        for sampler in (("independent", "sobol") if seed % 2 else ("sobol", "independent")):
            j = render(testbed, sampler, 64, seed, os.path.join(tmp, f"{sampler}_{seed}.exr"), ref)
            r = j["reference"]
            n = j["width"] * j["height"]
            ni = r["indirect_pixels"]
            mse, away = r["rmse"] ** 2, r["rmse_indirect"] ** 2
            lum = (n * mse - ni * away) / (n - ni)
            rows[sampler].append({"seed": seed, "time_s": j["wall_time_s"], "mse": mse, "mse_away": away,
                                  "mse_lum": lum, "lum_pixels": n - ni})
    med = {s: {k: statistics.median(r[k] for r in rs) for k in ("time_s", "mse", "mse_away", "mse_lum")}
           for s, rs in rows.items()}
    lines = ["# scene10: pt, independent vs sobol on the luminaire pixels", "",
             f"160 x 120, 64 spp, seeds 1-3 (interleaved), medians; reference pt/sobol 1024 spp seed 999 "
             f"({jr['wall_time_s']:.1f} s; not corrected for its own variance). "
             f"{rows['sobol'][0]['lum_pixels']} luminaire pixels (seen directly or next to one). "
             "Written by experiments/samplers_scene10.py.", "",
             "| sampler | time | MSE | MSE away | MSE luminaire pixels |", "|---|---|---|---|---|"]
    for s in ("independent", "sobol"):
        m = med[s]
        lines.append(f"| {s} | {m['time_s']:.2f} s | {m['mse']:.3g} | {m['mse_away']:.3g} | {m['mse_lum']:.3g} |")
    i, s = med["independent"], med["sobol"]
    lines += ["", f"MSE ratio independent / sobol: whole {i['mse'] / s['mse']:.2f}, away {i['mse_away'] / s['mse_away']:.2f}, "
              f"luminaire pixels {i['mse_lum'] / s['mse_lum']:.2f}; efficiency ratio (1 / (MSE time)) whole "
              f"{i['mse'] * i['time_s'] / (s['mse'] * s['time_s']):.2f}, luminaire pixels "
              f"{i['mse_lum'] * i['time_s'] / (s['mse_lum'] * s['time_s']):.2f}."]
    with open(os.path.join(outdir, "scene10_luminaire_pixels.json"), "w") as f:
        json.dump(rows, f, indent=1)
    with open(os.path.join(outdir, "scene10_luminaire_pixels.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
