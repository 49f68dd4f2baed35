#!/usr/bin/python3
"""Photon mapping's bias and its cost in time, from an experiment folder of
experiments/configs/photon_bias.toml: pm at each photon count at the ladder's
first budget, ppm at every budget (its passes), bdpt and pt at the first;
medians over repeats of the time, the RMSE over the whole image and over the
pixels that see no luminaire nor touch one (class rest), and bias^2 / MSE.
Writes DIR/report.md.

Usage: experiments/photon_bias_report.py [DIR]
"""
import math
import os
import sys

import tbreport as tb


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else os.path.join(tb.ROOT, "results", "photon_bias")
    rows = tb.read_runs(d)
    cfg = tb.read_config(d)
    budgets = sorted({r["budget"] for r in rows})
    ref = cfg["reference"]
    lines = [f"Photon mapping against a {ref['integrator']} reference ({ref['spp']} spp, seed {ref['seed']}), "
             f"{cfg['width']}x{cfg['height']}, max bounces {cfg['max_bounces']}, {cfg['repeats']} repeats (medians), "
             "labels interleaved by the harness. 'indirect': the pixels that see no luminaire nor touch one. "
             "Written by experiments/photon_bias_report.py from runs.csv.", ""]
    body = []
    for sc in tb.ordered(r["scene"] for r in rows):
        for label in tb.ordered(r["label"] for r in rows if r["scene"] == sc):
            lr = [r for r in rows if r["scene"] == sc and r["label"] == label]
            for b in (budgets if lr[0]["integrator"] == "ppm" else budgets[:1]):
                br = [r for r in lr if r["budget"] == b]
                mse = tb.median(r["mse"] for r in br)
                body.append([sc, label, f"{b:g}",
                             f"{tb.median(r['time_s'] for r in br):.2f}", f"{math.sqrt(mse):.4f}",
                             f"{math.sqrt(tb.median(r['mse_indirect'] for r in br)):.5f}", tb.fmt(br[0]["bias2"] / mse)])
    lines += tb.md_table(["scene", "run", "passes (spp)", "wall s", "RMSE", "RMSE, indirect", "bias^2 / MSE"], body)
    tb.write_report(os.path.join(d, "report.md"), lines)


if __name__ == "__main__":
    main()
