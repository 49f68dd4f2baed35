#!/usr/bin/python3
"""pt against bdpt on scene4 at equal time, from Python: the testbed module
renders into numpy arrays, matplotlib plots each method's error map at the
largest budget and relMSE against wall time.

    PYTHONPATH=build/python /usr/bin/python3 experiments/examples/compare.py [--quick] [--out FILE.png]

relMSE = mean over pixels of (x - ref)^2 / (ref^2 + 0.01) (the 0.01 keeps
black pixels from dominating). The reference is one long bdpt render with
another seed; its own noise is part of every error (small next to the
budgets' but not nothing at the largest one). About 40 s on 2 cores
(--quick: a few seconds, for the test suite).
"""
import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(os.environ.get("TESTBED_BUILD", os.path.join(ROOT, "build")), "python"))
import testbed  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

EPS = 0.01


def rel_mse(img, ref):
    d = img.astype(np.float64) - ref
    return float(np.mean(d * d / (ref * ref + EPS)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small image and budgets (a few seconds)")
    ap.add_argument("--out", default="results/python/compare.png", help="the plot (a .json of the numbers is written beside it)")
    ap.add_argument("--scene", default="scene4")
    a = ap.parse_args()
    if a.quick:
        width, height, budgets, ref_time = 48, 36, [0.05, 0.1, 0.2], 1.0
    else:
        width, height, budgets, ref_time = 128, 96, [0.25, 0.5, 1, 2, 4], 24.0

    scene = testbed.load_scene(a.scene)
    size = dict(width=width, height=height)
    ref = testbed.render(scene, integrator="bdpt", time=ref_time, seed=1_000_000, **size)
    r = ref.image.astype(np.float64)
    print(f"reference: bdpt {ref.stats['spp']} spp in {ref.stats['wall_time_s']:.1f} s, {width}x{height}")

    curves, last = {}, {}
    for integ in ("pt", "bdpt"):
        curves[integ] = []
        for i, t in enumerate(budgets):
            res = testbed.render(scene, integrator=integ, time=t, seed=1 + i, **size)
            e = rel_mse(res.image, r)
            curves[integ].append({"budget_s": t, "time_s": res.stats["wall_time_s"], "spp": res.stats["spp"], "rel_mse": e})
            print(f"{integ:5s} {t:5.2f} s: {res.stats['spp']:5d} spp, relMSE {e:.4g}")
            last[integ] = res.image

    fig, ax = plt.subplots(1, 4, figsize=(16, 3.6))
    ax[0].imshow(np.clip(r / np.percentile(r, 99), 0, 1) ** (1 / 2.2), cmap="gray")
    ax[0].set_title(f"reference (bdpt, {ref.stats['spp']} spp)")
    maps = {k: np.abs(v - r) / (r + np.sqrt(EPS)) for k, v in last.items()}
    top = max(np.percentile(m, 99) for m in maps.values())
    for k, (integ, m) in enumerate(maps.items()):
        im = ax[1 + k].imshow(m, cmap="inferno", vmin=0, vmax=top)
        ax[1 + k].set_title(f"{integ}: |x - ref| / (ref + 0.1), {budgets[-1]} s")
        fig.colorbar(im, ax=ax[1 + k], fraction=0.04)
    for k in range(3):
        ax[k].set_axis_off()
    for integ, c in curves.items():
        ax[3].loglog([p["time_s"] for p in c], [p["rel_mse"] for p in c], "o-", label=integ)
    ax[3].set_xlabel("wall time (s)")
    ax[3].set_ylabel("relMSE")
    ax[3].set_title(f"{a.scene}, {width}x{height}")
    ax[3].legend()
    ax[3].grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    fig.savefig(a.out, dpi=90)
    with open(os.path.splitext(a.out)[0] + ".json", "w") as f:
        json.dump({"scene": scene.path, "width": width, "height": height, "reference_spp": ref.stats["spp"],
                   "curves": curves}, f, indent=2)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
