#!/usr/bin/python3
"""The many-lights table from an experiment folder of experiments/configs/many_lights.toml.

Per scene and label, at one time budget (default: each budget of the ladder
that is 4 s or more, one table each), the medians over repeats of spp, time
and MSE over the whole image and per pixel class (runs.csv's columns: 'lum.'
= the luminaire and luminaire_edge classes, the pixels some primary ray of
which sees a luminaire; 'not lum.' = the others), and the gains: efficiency
1 / (MSE x time) over the same integrator's all-`power` label (pt_power,
bdpt_power_power, lt_power) with the same seed, median of the per-repeat gains
(range in brackets). Then the share of the squared error per class.
Writes DIR/table.md.

Usage: experiments/many_lights_report.py [DIR] [--budget SECONDS]
"""
import argparse
import os

import tbreport as tb

BASE = {"pt": "pt_power", "bdpt": "bdpt_power_power", "lt": "lt_power"}
LUM, NOT_LUM = ["luminaire", "luminaire_edge"], ["beside", "rest", "specular", "caustic"]


def gain(rows, base, key):
    """Median (and range) over repeats of the efficiency gain over the same seed's baseline row."""
    by_seed = {b["seed"]: b for b in base}
    g = []
    for r in rows:
        b = by_seed.get(r["seed"])
        a = key(r) * r["time_s"]
        if b is not None:
            g.append(key(b) * b["time_s"] / a if a > 0 else float("nan"))
    if not g:
        return "-"
    return f"{tb.median(g):.2f}x ({min(g):.2f}-{max(g):.2f})" if len(g) > 1 else f"{g[0]:.2f}x"


def table(rows, budget, cfg):
    rows = [r for r in rows if r["budget"] == budget]
    ref = cfg["reference"]
    out = [f"## {budget:g} s per run", "",
           f"Equal time {budget:g} s per run on {cfg.get('threads', 0) or 'all'} thread(s), {cfg['width']}x{cfg['height']}, "
           f"{cfg['max_bounces']} bounces, {cfg['repeats']} repeats, sampler {cfg.get('sampler', 'sobol')}; spp, time and MSE "
           f"are medians over the repeats, gains the median of the per-repeat gains (range in brackets); references: "
           f"{ref['integrator']} {ref.get('params', {})}, {ref.get('spp', ref.get('seconds'))} {'spp' if 'spp' in ref else 's'}, "
           f"seed {ref.get('seed')}. Efficiency = 1 / (MSE x time); gain = efficiency over the same integrator's `power` "
           "label on the same scene. 'lum.': the pixels some primary ray of which sees a luminaire (classes luminaire "
           "and luminaire_edge); 'not lum.': the others.", ""]
    body = []
    for sc in tb.ordered(r["scene"] for r in rows):
        srows = [r for r in rows if r["scene"] == sc]
        for label in tb.ordered(r["label"] for r in srows):
            lr = [r for r in srows if r["label"] == label]
            base = [r for r in srows if r["label"] == BASE.get(lr[0]["integrator"])]
            mse = lambda r: r["mse"]  # noqa: E731
            lum = lambda r: tb.class_mse(r, LUM)  # noqa: E731
            nlum = lambda r: tb.class_mse(r, NOT_LUM)  # noqa: E731
            body.append([sc, label, f"{tb.median(r['spp'] for r in lr):g}", f"{tb.median(r['time_s'] for r in lr):.2f}",
                         tb.fmt(tb.median(map(mse, lr))), tb.fmt(tb.median(map(nlum, lr))), tb.fmt(tb.median(map(lum, lr))),
                         gain(lr, base, mse), gain(lr, base, nlum), gain(lr, base, lum)])
    out += tb.md_table(["scene", "label", "spp", "s", "MSE", "MSE not lum.", "MSE lum.", "gain (whole)", "gain (not lum.)",
                        "gain (lum.)"], body)
    shares = []
    for sc in tb.ordered(r["scene"] for r in rows):
        r0 = next(r for r in rows if r["scene"] == sc)
        for label in tb.ordered(r["label"] for r in rows if r["scene"] == sc):
            lr = [r for r in rows if r["scene"] == sc and r["label"] == label]
            shares.append([sc, label] + [f"{tb.median(tb.class_share(r, c) for r in lr):.3f}" for c in reversed(tb.CLASSES)])
    head = ["scene", "label"] + [f"{c}" for c in reversed(tb.CLASSES)]
    out += ["", "Share of the image's squared error per pixel class (median over repeats; pixel counts per scene in "
            "runs.csv's pixels_* columns):", "", *tb.md_table(head, shares), ""]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", nargs="?", default=os.path.join(tb.ROOT, "results", "many_lights"))
    ap.add_argument("--budget", type=float, help="one budget (seconds) instead of every one from 4 s up")
    a = ap.parse_args()
    rows = tb.read_runs(a.dir)
    cfg = tb.read_config(a.dir)
    budgets = sorted({r["budget"] for r in rows})
    pick = [a.budget] if a.budget else [b for b in budgets if b >= 4] or budgets[-1:]
    lines = ["# Many lights: light selection and emission distribution at equal time", "",
             f"From `{os.path.basename(os.path.abspath(a.dir))}/runs.csv` (`build/testbed --experiment "
             "experiments/configs/many_lights.toml`), written by `experiments/many_lights_report.py`.", ""]
    for b in pick:
        lines += table(rows, b, cfg)
    tb.write_report(os.path.join(a.dir, "table.md"), lines)


if __name__ == "__main__":
    main()
