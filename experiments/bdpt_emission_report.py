#!/usr/bin/python3
"""The directly-seen-emission tables from experiments/configs/bdpt_emission.toml.

Reads DIR/runs.csv (testbed --experiment) and writes DIR/report.md and
DIR/report.csv: per scene and label, at the largest time budget, the medians
over repeats of spp, RMSE and efficiency 1 / (MSE * time) over the whole image,
away from the luminaires (pixel class rest: no luminaire seen in the pixel
nor a neighbour) and on the luminaire pixels (the other classes, pooled from
runs.csv's per-class columns). Then the targets: the default's efficiency
against the best bdpt choice on each scene, the directly seen ceiling of
scene1 and scene2 against emission=camera, and bdpt against pt at equal time
compared with their per-sample cost ratio.

Usage: experiments/bdpt_emission_report.py [DIR] [--default LABEL]
"""
import argparse
import math
import os
from collections import defaultdict

import tbreport as tb

ROOT = tb.ROOT
LUM = ["luminaire", "luminaire_edge", "beside"]  # every class but rest
BDPT_CHOICES = ["bdpt_veach_power", "bdpt_veach_balance", "bdpt_camera_power", "bdpt_footprint_power",
                "bdpt_footprint_balance", "bdpt_footprint_power_vmis", "bdpt_footprint_balance_vmis"]


def paired_table(d, default):
    """Equal spp, same seeds: the MSE ratio of two labels per repeat (same paths,
    other weights), median over repeats, at the largest spp budget."""
    rows = tb.at_budget(tb.read_runs(d))
    top = rows[0]["budget"]
    pairs = [("bdpt_footprint_power", "bdpt_veach_power", "footprint / veach (power)"),
             ("bdpt_footprint_balance", "bdpt_veach_balance", "footprint / veach (balance)"),
             ("bdpt_footprint_balance", "bdpt_footprint_power", "balance / power (footprint)"),
             ("bdpt_veach_balance", "bdpt_veach_power", "balance / power (veach)"),
             ("bdpt_footprint_balance_vmis", "bdpt_footprint_balance", "vmis / plain (footprint, balance)"),
             ("bdpt_footprint_power_vmis", "bdpt_footprint_power", "vmis / plain (footprint, power)")]
    present = {r["label"] for r in rows}
    pairs = [p for p in pairs if p[0] in present and p[1] in present]
    scenes = tb.ordered(r["scene"] for r in rows)
    out = [f"\n## Paired, equal spp ({os.path.relpath(d, ROOT)}: {top:g} spp, same seeds, so the two labels of a "
           "pair trace the same paths)\n",
           "MSE ratio A / B, median over repeats of the per-repeat ratio (< 1: A better); whole image / away from "
           "the luminaires / luminaire pixels.\n",
           "| scene | " + " | ".join(p[2] for p in pairs) + f" | {default} / best bdpt choice (whole) |",
           "|---|" + "---|" * (len(pairs) + 1)]
    for s in scenes:
        cells = []
        for A, B, _ in pairs:
            ra = {r["repeat"]: r for r in rows if r["scene"] == s and r["label"] == A}
            rb = {r["repeat"]: r for r in rows if r["scene"] == s and r["label"] == B}
            def lum(r):
                return tb.class_mse(r, LUM)
            ks = sorted(set(ra) & set(rb))
            w = tb.median(ra[k]["mse"] / rb[k]["mse"] for k in ks)
            i = tb.median(ra[k]["mse_indirect"] / rb[k]["mse_indirect"] for k in ks)
            l = tb.median(lum(ra[k]) / lum(rb[k]) for k in ks if lum(rb[k]) > 0)
            cells.append(f"{w:.3f} / {i:.3f} / {l:.3f}")
        labs = [l for l in BDPT_CHOICES if l in present]
        by = {l: {r["repeat"]: r["mse"] for r in rows if r["scene"] == s and r["label"] == l} for l in labs}
        ks = sorted(set.intersection(*(set(v) for v in by.values())))
        best = tb.median(by[default][k] / min(by[l][k] for l in labs) for k in ks)
        out.append(f"| {s} | " + " | ".join(cells) + f" | {best:.3f} |")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", nargs="?", default=os.path.join(ROOT, "results", "bdpt_emission"))
    ap.add_argument("--default", default="bdpt_footprint_balance_vmis", help="the label of bdpt's default")
    ap.add_argument("--paired", default=os.path.join(ROOT, "results", "bdpt_emission_paired"),
                    help="folder of experiments/configs/bdpt_emission_paired.toml (equal spp, same seeds)")
    a = ap.parse_args()
    rows = tb.at_budget(tb.read_runs(a.dir))
    budget = rows[0]["budget"]
    cfg = tb.read_config(a.dir)
    W, H = cfg["width"], cfg["height"]
    N = W * H
    scenes, labels = tb.ordered(r["scene"] for r in rows), tb.ordered(r["label"] for r in rows)

    med = defaultdict(dict)  # med[scene][label] = {...}
    for s in scenes:
        for l in labels:
            rs = [r for r in rows if r["scene"] == s and r["label"] == l]
            if not rs:
                continue
            def m(f):
                return tb.median(f(r) for r in rs)
            t = lambda r: r["time_s"]  # noqa: E731
            mse = lambda r: r["mse"]  # noqa: E731
            mind = lambda r: r["mse_indirect"]  # noqa: E731
            nl = int(sum(rs[0]["pixels_" + c] for c in LUM))
            mlum = lambda r: tb.class_mse(r, LUM)  # noqa: E731
            med[s][l] = {
                "repeats": len(rs), "spp": m(lambda r: r["spp"]), "time_s": m(t),
                "rmse": math.sqrt(m(mse)), "rmse_indirect": math.sqrt(m(mind)),
                "rmse_lum": math.sqrt(m(mlum)) if nl > 0 else math.nan,
                "eff": m(lambda r: 1 / (mse(r) * t(r))), "eff_indirect": m(lambda r: 1 / (mind(r) * t(r))),
                "eff_lum": m(lambda r: 1 / (mlum(r) * t(r)) if mlum(r) > 0 else math.inf) if nl > 0 else math.nan,
                "sec_per_sample": m(lambda r: t(r) / float(r["spp"])),
                "luminaire_pixels": nl,
            }

    out = []
    out.append("# bdpt: directly seen emission, by measurement\n")
    out.append(f"From `{os.path.relpath(a.dir, ROOT)}/runs.csv` "
               f"(`build/testbed --experiment experiments/configs/bdpt_emission.toml`), summarised by "
               f"`experiments/bdpt_emission_report.py`. {W}x{H}, {cfg['max_bounces']} levels, "
               f"{cfg['repeats']} repeats per label (seeds {cfg['seed'] + 1}-{cfg['seed'] + cfg['repeats']}, the same for "
               f"every label), labels interleaved by the harness, all at the {budget:g} s budget (equal time); "
               f"medians over repeats. Reference: {cfg['reference']['integrator']} "
               f"{cfg['reference'].get('params', {})}, {cfg['reference'].get('seconds', '')} s, independent seed "
               f"(its own noise adds to every MSE alike). Efficiency = 1 / (MSE x time); 'eff / best' divides by "
               f"the best bdpt choice on that scene. 'lum.' = the pixels that see a luminaire or touch one "
               f"(the pixel classes other than rest), 'away' = class rest. The snapshot images (images/) and the .npy error maps are "
               f"not committed (300 MB); the config regenerates them.\n")
    for s in scenes:
        out.append(f"\n## {s} ({med[s][labels[0]]['luminaire_pixels']} luminaire pixels of {N})\n")
        out.append("| label | spp | RMSE | eff / best | RMSE away | eff away / best | RMSE lum. | eff lum. / best |")
        out.append("|---|---|---|---|---|---|---|---|")
        best = {k: max(med[s][l][k] for l in BDPT_CHOICES if l in med[s]) for k in ["eff", "eff_indirect", "eff_lum"]}
        for l in labels:
            d = med[s][l]
            def rel(k):
                return f"{d[k] / best[k]:.3g}" if best[k] and math.isfinite(best[k]) and math.isfinite(d[k]) else "-"
            out.append(f"| {l} | {d['spp']:.0f} | {d['rmse']:.4g} | {rel('eff')} | {d['rmse_indirect']:.4g} | "
                       f"{rel('eff_indirect')} | {d['rmse_lum']:.4g} | {rel('eff_lum')} |")

    out.append("\n## Targets\n")
    out.append(f"Default: `{a.default}`.\n")
    out.append("| scene | default eff / best bdpt choice (whole) | best choice | away | lum. | "
               "pt eff / default eff | per-sample cost default / pt | bdpt loses by more than the cost ratio? |")
    out.append("|---|---|---|---|---|---|---|---|")
    for s in scenes:
        d = med[s][a.default]
        bestl = max((l for l in BDPT_CHOICES if l in med[s]), key=lambda l: med[s][l]["eff"])
        r = d["eff"] / med[s][bestl]["eff"]
        ri = d["eff_indirect"] / max(med[s][l]["eff_indirect"] for l in BDPT_CHOICES if l in med[s])
        lums = [med[s][l]["eff_lum"] for l in BDPT_CHOICES if l in med[s] and math.isfinite(med[s][l]["eff_lum"])]
        rl = d["eff_lum"] / max(lums) if lums and math.isfinite(d["eff_lum"]) else math.nan
        p = med[s]["pt"]
        lose = p["eff"] / d["eff"]
        cost = d["sec_per_sample"] / p["sec_per_sample"]
        out.append(f"| {s} | {r:.3f} | {bestl} | {ri:.3f} | {rl:.3g} | {lose:.3g} | {cost:.3g} | "
                   f"{'yes' if lose > cost else 'no'} |")
    for s in ["scene1", "scene2"]:
        if s in med and "bdpt_camera_power" in med[s]:
            d, c = med[s][a.default], med[s]["bdpt_camera_power"]
            out.append(f"\n{s}, luminaire pixels: RMSE {d['rmse_lum']:.4g} (default) vs {c['rmse_lum']:.4g} "
                       f"(camera alone); efficiency there {d['eff_lum'] / c['eff_lum']:.3g}x camera's; "
                       f"veach power: RMSE {med[s]['bdpt_veach_power']['rmse_lum']:.4g}.")
    if a.paired and os.path.exists(os.path.join(a.paired, "runs.csv")):
        out += paired_table(a.paired, a.default)
    tb.write_report(os.path.join(a.dir, "report.md"), out)
    keys = ["scene", "label"] + list(next(iter(med[scenes[0]].values())).keys())
    lines = [",".join(keys)] + [",".join(str(v) for v in [s, l, *d.values()]) for s in scenes for l, d in med[s].items()]
    tb.write_text(os.path.join(a.dir, "report.csv"), "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
