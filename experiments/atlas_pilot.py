#!/usr/bin/python3
"""The atlas's pilot: how fast each method runs on each scene at the atlas's
image size, which is what its budget ladder and its references' spp are
chosen from. For every (scene, label) of the config it renders one second
(--time 1, the config's seed and sampler) and reads the passes reached; then,
per scene, the passes each reference estimator gets in the largest budget and
the spp a reference needs to be FACTOR x more precise than that (variance
falls as 1/spp for these unbiased estimators; FACTOR 20 leaves room for a
method up to 2x better than both in some pixel class before the precision
rule's 10x is missed). It also lists each label's first-pass time against the
ladder's first rung (a rung below a pass is the same snapshot as the next).

Writes OUT/pilot.md (default results/atlas/pilot.md).
Usage: experiments/atlas_pilot.py [--config experiments/configs/atlas.toml] [--out results/atlas] [--seconds 1]
"""
import argparse
import math
import os
import tempfile
import tomllib

import tbreport as tb

FACTOR = 20


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--config", default=os.path.join(here, "configs", "atlas.toml"))
    ap.add_argument("--out", default=os.path.join(os.path.dirname(here), "results", "atlas"))
    ap.add_argument("--seconds", type=float, default=1.0)
    a = ap.parse_args()
    with open(a.config, "rb") as f:
        cfg = tomllib.load(f)
    w, h, bounces = cfg["width"], cfg["height"], cfg.get("max_bounces", 5)
    budget = cfg["budget"]["seconds"]
    ref = cfg["reference"]
    estimators = [ref["integrator"]] + [x["integrator"] for x in ref.get("with", [])]
    rate = {}  # (scene, label) -> (seconds per pass, first pass seconds)
    with tempfile.TemporaryDirectory() as tmp:
        for scene in cfg["scenes"]:
            for lab in cfg["integrators"]:
                if "scenes" in lab and scene not in lab["scenes"]:
                    continue
                params = [f"{k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in lab.get("params", {}).items()]
                out = os.path.join(tmp, "p.exr")
                side = tb.render(out, scene, lab["integrator"], params, time=str(a.seconds), width=str(w), height=str(h),
                                 max_bounces=str(bounces), seed=str(cfg.get("seed", 1)))
                spp, t = side["spp"], side["wall_time_s"]
                rate[scene, lab["label"]] = (t / spp,)
    lines = ["# atlas pilot", "",
             f"`experiments/atlas_pilot.py`: one {a.seconds:g}-s render per (scene, label) at {w} x {h}, {bounces} bounces; "
             f"seconds per pass = wall time / passes. The references' spp: {FACTOR} x the passes of each reference "
             f"estimator in the largest budget ({budget[-1]:g} s), the most over the scenes it serves.", ""]
    labels = tb.ordered(l["label"] for l in cfg["integrators"])
    head = ["scene"] + [f"{l} (ms/pass)" for l in labels]
    rows = []
    for scene in cfg["scenes"]:
        rows.append([scene] + [f"{rate[scene, l][0] * 1e3:.3g}" if (scene, l) in rate else "" for l in labels])
    lines += tb.md_table(head, rows)
    lines += ["", f"Passes in {budget[-1]:g} s and the spp {FACTOR}x of them:", ""]
    need = {}
    rows = []
    for scene in cfg["scenes"]:
        for e in estimators:
            if (scene, e) not in rate:
                continue
            passes = budget[-1] / rate[scene, e][0]
            need[e] = max(need.get(e, 0), FACTOR * passes)
            rows.append([scene, e, f"{passes:.0f}", f"{FACTOR * passes:.0f}"])
    lines += tb.md_table(["scene", "estimator", f"passes in {budget[-1]:g} s", f"{FACTOR}x"], rows)
    lines += ["", "Recommended: " + ", ".join(f"{e} spp >= {math.ceil(v / 8) * 8:.0f}" for e, v in need.items()) + ".", "",
              f"Labels whose mean pass takes longer than the first rung ({budget[0]:g} s): "
              + (", ".join(sorted({f"{l} ({rate[s, l][0]:.3g} s)" for (s, l) in rate if rate[s, l][0] > budget[0]})) or "none") + "."]
    os.makedirs(a.out, exist_ok=True)
    tb.write_report(os.path.join(a.out, "pilot.md"), lines)


if __name__ == "__main__":
    main()
