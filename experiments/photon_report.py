#!/usr/bin/python3
"""Photon mapping and vcm at equal time, from an experiment folder of
experiments/configs/photon_equal_time.toml, photon_media.toml or
vcm_equal_time.toml: per scene and
label at the ladder's largest budget, medians over repeats of the passes, the
wall time, and MSE and relMSE over the whole image and its hard pixels, with
each efficiency 1 / (MSE t) relative to pt's (the first label).

Hard pixels: the harness's classes (experiments/pixel_classes.h): luminaire
and luminaire_edge together (the directly seen luminaires), specular (what is
seen in a mirror or through glass), caustic (diffuse points whose direct
light arrives through them) and rest (the others that neither see a luminaire
nor lie beside one); a class with no pixels in a scene is left out. Writes
DIR/report.md.

Usage: experiments/photon_report.py [DIR]
"""
import math
import os
import sys

import tbreport as tb


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else os.path.join(tb.ROOT, "results", "photon_equal_time")
    rows = tb.at_budget(tb.read_runs(d))
    cfg = tb.read_config(d)
    ref = cfg["reference"]
    budget = f"{rows[0]['budget']:g} {'s' if rows[0]['budget_unit'] == 's' else 'spp'}"
    lines = [f"Equal time ({budget} per run), {cfg['width']}x{cfg['height']}, max bounces {cfg['max_bounces']}, "
             f"{cfg['repeats']} repeats (medians), against a {ref['integrator']} reference "
             f"({ref.get('spp', ref.get('seconds'))} {'spp' if 'spp' in ref else 's'}, seed {ref['seed']})"
             + "".join(f"; for {', '.join(s.split('.')[0] for s in o['scenes'])} a {o['integrator']} reference "
                       f"({o.get('spp', o.get('seconds'))} {'spp' if 'spp' in o else 's'}, seed {o.get('seed', 1000000)})"
                       for o in ref.get("override", [])) + ". "
             "Each cell: MSE, and in brackets the efficiency 1 / (MSE t) relative to the first label's; "
             "relMSE the same way. Written by experiments/photon_report.py from runs.csv.", ""]
    versus = []  # vcm against the better of bdpt and ppm, per scene and column (when all three ran)
    for sc in tb.ordered(r["scene"] for r in rows):
        sr = [r for r in rows if r["scene"] == sc]
        labels = tb.ordered(r["label"] for r in sr)
        cols = [("image", ["rest", "beside", "luminaire_edge", "luminaire", "specular", "caustic"]),
                ("luminaires", ["luminaire", "luminaire_edge"]), ("specular", ["specular"]), ("caustic", ["caustic"]),
                ("rest", ["rest"])]
        cols = [(n, [c for c in cl if sr[0].get("pixels_" + c, 0) > 0]) for n, cl in cols]
        cols = [(n, cl, lambda r, cl=cl: (tb.class_mse(r, cl), tb.class_mse(r, cl, "rel_mse"))) for n, cl in cols if cl]
        stats = {}
        for label in labels:
            lr = [r for r in sr if r["label"] == label]
            errs = [[f(r) for r in lr] for _, _, f in cols]
            stats[label] = (tb.median(r["spp"] for r in lr), tb.median(r["time_s"] for r in lr),
                            [(tb.median(e[0] for e in es), tb.median(e[1] for e in es)) for es in errs])
        base = stats[labels[0]]
        header = ["label", "passes", "s"] + [f"{n} MSE" for n, _, _ in cols] + [f"{n} relMSE" for n, _, _ in cols]
        body = []
        for label in labels:
            spp, t, errs = stats[label]
            cells = []
            for which in (0, 1):
                for (e, b) in zip(errs, base[2]):
                    eff = (b[which] * base[1]) / (e[which] * t) if e[which] > 0 and t > 0 else math.nan
                    cells.append(f"{tb.fmt(e[which])} ({tb.fmt(eff, '.2f')}x)")
            body.append([label, f"{spp:.0f}", f"{t:.1f}"] + cells[:len(cols)] + cells[len(cols):])
        if all(k in stats for k in ("vcm", "bdpt", "ppm")):
            def efficiency(label, i, which):
                e, t = stats[label][2][i][which], stats[label][1]
                return 1 / (e * t) if e > 0 and t > 0 else math.nan
            for i, (n, _, _) in enumerate(cols):
                versus.append((sc, n, [efficiency("vcm", i, w) / max(efficiency("bdpt", i, w), efficiency("ppm", i, w))
                                       for w in (0, 1)],
                               ["bdpt" if efficiency("bdpt", i, w) >= efficiency("ppm", i, w) else "ppm" for w in (0, 1)]))
        pix = ", ".join(f"{n} {sum(sr[0]['pixels_' + c] for c in cl):.0f}" for n, cl, _ in cols)
        lines += [f"### {sc}", ""]
        lines += tb.md_table(header, body)
        lines += ["", f"Pixels: {pix}; the reference's own variance (its MSE floor): {tb.fmt(sr[0]['ref_variance'])} over "
                      f"the image, {tb.fmt(sr[0]['ref_variance_indirect'])} over the pixels that see no luminaire "
                      "nor lie beside one.", ""]
    if versus:
        lines += ["### vcm against the better of bdpt and ppm", "",
                  "Efficiency 1 / (MSE t) of vcm over the better of bdpt's and ppm's (named), by MSE and by relMSE.", ""]
        lines += tb.md_table(["scene", "pixels", "by MSE", "by relMSE"],
                             [[sc.split(".")[0], n, f"{v[0]:.2f}x ({b[0]})", f"{v[1]:.2f}x ({b[1]})"] for sc, n, v, b in versus])
        lines += [""]
    tb.write_report(os.path.join(d, "report.md"), lines)


if __name__ == "__main__":
    main()
