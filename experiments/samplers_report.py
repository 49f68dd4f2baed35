#!/usr/bin/env python3
"""The samplers table from a samplers study (experiments/configs/samplers.toml,
or experiments/configs/samplers_scene10.toml: pt alone, on scene10).

Reads OUT/runs.csv, the per-label variance images over the repeats
(images/SCENE/LABEL/var_BUDGET.exr) and the harness's pixel classes
(references/SCENE.classes.exr), and writes OUT/samplers_report.md: per scene,
integrator and sampler, at the largest budget, the variance (= MSE: the three
integrators are unbiased) over the whole image, away from the luminaires
(class rest: no luminaire seen in the pixel nor a neighbour) and on the hard
pixels (the other classes), the efficiency 1 / (variance time) and its ratio
to the same integrator with `independent`, the MSE against the reference and
samples/s; then the MSE against the reference per pixel class (runs.csv).
Usage: experiments/samplers_report.py results/samplers
"""
import statistics
import sys
from collections import defaultdict
from pathlib import Path

import tbreport as tb

REST = tb.CLASSES.index("rest")
HARD = {i for i, c in enumerate(tb.CLASSES) if c != "rest"}


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = Path(sys.argv[1])
    rows = tb.read_runs(out)
    cfg = tb.read_config(out)
    w, h = cfg["width"], cfg["height"]
    top = max(r["budget"] for r in rows)
    by = defaultdict(list)
    for r in rows:
        if r["budget"] == top:
            integ, sampler = r["label"].rsplit("_", 1)
            by[(r["scene"], integ, sampler)].append(r)
    scenes = sorted({k[0] for k in by})
    repeats = len(next(iter(by.values())))
    n = w * h
    lines = ["# samplers: efficiency per integrator, scene and sampler\n",
             f"{w} x {h}, {int(top)} spp, {repeats} repeats (independent seeds, so independent scrambles), one run of "
             f"`experiments/configs/{cfg['name']}.toml`. pt, bdpt and lt are unbiased, so a run's MSE is its variance: "
             "`var` is the per-pixel variance over the repeats (the harness's var_BUDGET.exr, no reference in it), "
             "averaged over the whole image, away from the luminaires (the harness's mask) and over the hard pixels "
             "(the rest: a luminaire seen directly in the pixel or a neighbour). Efficiency = 1 / (var x time), time "
             "the median over repeats; gain = efficiency / that of the same integrator with `independent`. "
             "`MSE vs ref` (median over repeats, against the pt/sobol 4096-spp reference) is shown too: where it is far "
             "above `var` (bdpt and lt on scenes 4 and 7) the reference's own error on the 0.1 m fixture's edge pixels "
             "dominates it. Written by experiments/samplers_report.py.\n"]
    speed = defaultdict(list)
    gains = {}
    for s in scenes:
        classes, _, _ = tb.read_classes(str(out), s)
        n_hard = sum(c in HARD for c in classes)
        lines.append(f"\n## {s} ({n_hard} hard pixels of {n})\n")
        lines.append("| integrator | sampler | time | samples/s | var | var away | var hard | gain | gain away | gain hard | MSE vs ref | MSE-vs-ref gain |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for integ in ("pt", "bdpt", "lt"):
            base = None
            for sampler in ("independent", "stratified", "sobol"):
                rs = by.get((s, integ, sampler))
                if not rs:
                    continue
                t = statistics.median(float(r["time_s"]) for r in rs)
                sps = statistics.median(n * float(r["spp"]) / float(r["time_s"]) for r in rs)
                speed[(integ, sampler)].append(sps)
                var, _, _ = tb.read_exr(str(out / "images" / s / f"{integ}_{sampler}" / f"var_{int(top)}spp.exr"))
                v = (sum(var) / n, tb.mean_over(var, classes, {REST}), tb.mean_over(var, classes, HARD))
                mse = statistics.median(float(r["mse"]) for r in rs)
                eff = [1 / (x * t) for x in v] + [1 / (mse * t)]
                if sampler == "independent" or base is None:
                    base = eff
                g = [e / b for e, b in zip(eff, base)]
                gains[(s, integ, sampler)] = g
                lines.append(f"| {integ} | {sampler} | {t:.3g} s | {sps:.3g} | {v[0]:.3g} | {v[1]:.3g} | {v[2]:.3g} | "
                             f"{g[0]:.3g} | {g[1]:.3g} | {g[2]:.3g} | {mse:.3g} | {g[3]:.3g} |")
    lines.append("\n## Gains of sobol over independent (efficiency ratios from the variance; whole / away / hard)\n")
    lines.append("| integrator | " + " | ".join(scenes) + " |")
    lines.append("|---|" + "---|" * len(scenes))
    for integ in ("pt", "bdpt", "lt"):
        if not all((s, integ, "sobol") in gains for s in scenes):
            continue
        cells = []
        for s in scenes:
            g = gains[(s, integ, "sobol")]
            cells.append(f"{g[0]:.2f} / {g[1]:.2f} / {g[2]:.2f}")
        lines.append(f"| {integ} | " + " | ".join(cells) + " |")
    lines.append("\n## samples/s per sampler, as a ratio to independent on the same scene (per scene; median of the three)\n")
    lines.append("| integrator | stratified | sobol |")
    lines.append("|---|---|---|")
    for integ in ("pt", "bdpt", "lt"):
        if not all(len(speed[(integ, k)]) == len(scenes) for k in ("independent", "stratified", "sobol")):
            continue
        cells = []
        for sampler in ("stratified", "sobol"):
            r = [speed[(integ, sampler)][k] / speed[(integ, "independent")][k] for k in range(len(scenes))]
            cells.append(" / ".join(f"{x:.3f}" for x in r) + f" (median {statistics.median(r):.3f})")
        lines.append(f"| {integ} | " + " | ".join(cells) + " |")
    lines.append("\n## MSE against the reference per pixel class (runs.csv; medians over repeats)\n")
    names = list(reversed(tb.CLASSES))
    body = []
    for (s, integ, sampler), rs in sorted(by.items()):
        body.append([s, integ, sampler, tb.fmt(tb.median(r["mse"] for r in rs))]
                    + [tb.fmt(tb.median(r["mse_" + c] for r in rs)) for c in names])
    lines += tb.md_table(["scene", "integrator", "sampler", "MSE"] + [f"MSE {c}" for c in names], body)
    tb.write_report(str(out / "samplers_report.md"), lines)


if __name__ == "__main__":
    main()
