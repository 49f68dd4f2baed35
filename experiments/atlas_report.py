"""The "atlas" view of experiments/report.py (the one report tool): the
atlas's findings, from an experiment folder of experiments/configs/atlas.toml
(or atlas_640.toml), whose [report] table names this view: per scene and pixel class, which method
wins, by how much and whether the difference is significant, and the time
each takes to relMSE 1e-2 and 1e-3; one overview figure (scenes x methods,
coloured by efficiency relative to the best).

Efficiency is 1 / (error x time) at the ladder's largest budget, for relMSE
(the ranking) and for MSE (beside it): relMSE weighs every pixel by its own
brightness, MSE lets the brightest pixels (a fixture's edge) decide. Ratios
to the best carry their 95% percentile-bootstrap interval over the repeats;
`*` marks an interval that excludes 1 (the best is significantly better).
Time to a target has its bootstrap interval too (plot_experiment.py's rule).
bias^2 is the harness's, with its jackknife interval; "~0": not
distinguishable from 0. The references' precision is precision.csv's: rows
whose reference variance exceeds 0.1 x the smallest MSE it ranks are marked.

Classes (experiments/pixel_classes.h): luminaire (interior), luminaire_edge,
beside, specular (seen in a mirror or through glass), caustic, rest; a class
of fewer than 32 pixels is left out of the per-class rankings (too few pixels
to estimate either figure). "hard" in the overview = luminaire,
luminaire_edge, specular and caustic pooled.

The Markov chains (pssmlt, mmlt) are set against the histogram bound: the
efficiency over their base method (pt, bdpt) that a chain whose image is its
states' histogram could reach at its measured mutation rate, even drawing
independent samples of its target (histogram_floor), and their measured
correlation time tau against it.

The Parts table says, per label, which shared parts its runs used (light
choice, light paths, sampler, MIS, media: each run's sidecar "parts", from
integrators/registry.h's declarations), so that a ranking can be read
against what each method had.

With report.py's DIR/report.md it writes DIR/plots/overview.png,
DIR/index.html (the page to look at, atlas_page.py; where DIR/images/ is) and
DIR/runs.csv.gz (runs.csv compressed, the copy that is committed; read when
runs.csv is absent).
Usage: experiments/report.py results/atlas
"""
import collections
import csv
import json
import math
import os
import statistics

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import atlas_page  # noqa: E402
import plot_experiment as pe  # noqa: E402
import tbreport as tb  # noqa: E402

MIN_PIXELS = 32
HARD = tb.HARD
CLASS_ORDER = ["luminaire", "luminaire_edge", "beside", "specular", "caustic", "rest"]


def error(r, key, cls):
    """relMSE (key "rel_mse") or MSE ("mse") of one row over the image (cls None), a class, or the hard pool."""
    return tb.pool_error(r, key, None if cls is None else HARD if cls == "hard" else [cls])


def effs(rows, label, key, cls):
    return tb.efficiencies([r for r in rows if r["label"] == label], lambda r: error(r, key, cls))


def ranking(last, labels, key, cls):
    """[(label, median efficiency, its ratio to the best's, (lo, hi) of the ratio)] best first:
    the ratio and interval are tbreport.efficiency_ratio's."""
    med = {l: statistics.median(e) for l in labels if (e := effs(last, l, key, cls))}
    order = sorted(med, key=lambda l: -med[l])
    if not order:
        return []
    best = order[0]
    out = []
    for l in order:
        of = lambda x: [r for r in last if r["label"] == x]  # noqa: E731
        ratio, lo, hi = (1.0, 1.0, 1.0) if l == best else tb.efficiency_ratio(of(l), of(best), lambda r: error(r, key, cls))
        out.append((l, med[l], ratio, lo, hi))
    return out


def ratio_cell(ratio, lo, hi):
    if ratio == 1 and lo == 1 and hi == 1:
        return "1 (best)"
    if lo != lo:
        return tb.fmt(ratio)
    return f"{tb.fmt(ratio)} [{tb.fmt(lo)}, {tb.fmt(hi)}]{'*' if hi < 1 else ''}"


def read_precision(d):
    p = os.path.join(d, "precision.csv")
    if not os.path.exists(p):
        return {}
    with open(p, newline="") as f:
        return {(r["scene"], r["pixels"]): r for r in csv.DictReader(f)}


# The Markov chains and the method each runs on (their paths, its strategies).
CHAINS = [("pssmlt", "pt"), ("mmlt", "bdpt")]


def histogram_floor(ref, chain, mask):
    """F such that a histogram of M = mpp x pixels independent draws from a chain's
    target has E[relMSE over mask] = F / mpp: what a chain whose image is its
    states' histogram would reach with independent states (tau = relMSE mpp / F = 1;
    only negatively correlated states go below it, and the measured tau of both chains is
    above 1.1 on every scene and class of the atlas).
    ref: the reference per pixel; chain: the part the chain renders (its target's
    image, whose mean is b). A pixel's count is Binomial(M, p_j), p_j = chain_j /
    sum chain, and its estimate b pixels count_j / M has variance
    b chain_j (1 - p_j) / mpp; relMSE divides by ref_j^2 + 0.01 (the harness's)."""
    ref, chain, mask = np.asarray(ref, float), np.asarray(chain, float), np.asarray(mask, bool)
    p = chain / chain.sum()
    return float(np.mean((chain.mean() * chain * (1 - p) / (ref * ref + 0.01))[mask]))


def mutations_per_pixel(row, pixels):
    """A chain's mutations per pixel from its runs.csv row: spp counts passes, and a
    pass moves each chain max(1, round(mutations pixels / chains)) steps (metropolis.cpp)."""
    p = dict(kv.split("=", 1) for kv in row["params"].split())
    chains = int(p["chains"])
    steps = max(1, int(math.floor(float(p["mutations"]) * pixels / chains + 0.5)))
    return row["spp"] * steps * chains / pixels


def chain_bound_lines(d, last, pixels):
    """Per scene and class, each chain's relMSE efficiency over its base method's
    against the histogram bound at the chain's own mutation rate (tau = 1), and tau."""
    table = []
    for s in tb.ordered(r["scene"] for r in last):
        sl = [r for r in last if r["scene"] == s]
        ref_path = os.path.normpath(os.path.join(d, sl[0]["reference"]))
        classes_path = os.path.join(d, "references", s + ".classes.exr")
        if not (os.path.exists(ref_path) and os.path.exists(classes_path)):
            continue
        ref = np.array(tb.read_exr(ref_path)[0])
        cls = np.array(tb.read_classes(d, s)[0])
        # The chains render the emission seen directly apart (metropolis.h): their part is the
        # rest. Taken as 0 on a luminaire's pixels, it lowers F and b, so the bound stays an upper one.
        seen = np.isin(cls, [tb.CLASSES.index("luminaire"), tb.CLASSES.index("luminaire_edge")])
        chain_part = np.where(seen, 0.0, ref)
        if not chain_part.sum() > 0:
            continue
        for chain, base in CHAINS:
            cr = [r for r in sl if r["label"] == chain]
            br = [r for r in sl if r["label"] == base]
            if not cr or not br:
                continue
            for c in [None, "specular", "caustic"]:
                if c is not None and sl[0].get("pixels_" + c, 0) < MIN_PIXELS:
                    continue
                mask = np.ones(len(cls), bool) if c is None else cls == tb.CLASSES.index(c)
                F = histogram_floor(ref, chain_part, mask)
                err = lambda r: error(r, "rel_mse", c)  # noqa: E731
                measured = tb.efficiency_ratio(cr, br, err)
                bound = [1.0 / (F / mutations_per_pixel(r, pixels) * r["time_s"]) for r in cr if r["time_s"] > 0]
                tau = statistics.median(err(r) * mutations_per_pixel(r, pixels) / F for r in cr)
                cost = statistics.median(r["time_s"] / mutations_per_pixel(r, pixels) for r in cr) / statistics.median(
                    r["time_s"] / r["spp"] for r in br)
                table.append([s, c or "image", f"{chain} / {base}", tb.ratio_cell(*measured),
                              tb.fmt(statistics.median(bound) / statistics.median(tb.efficiencies(br, err))),
                              tb.fmt(tau), tb.fmt(cost)])
    if not table:
        return []
    return ["## The Markov chains against the histogram bound", "",
            "A chain's image is its states' histogram, so even exact independent draws from its target leave a pixel "
            "the count noise of a binomial: E[relMSE] = F / (mutations per pixel) (atlas_report.histogram_floor, from "
            "the reference and the class mask; the emission seen directly, which the chains render apart, left out). "
            "\"bound\": the relMSE efficiency a chain would have over its base method with that error at its own "
            "measured mutations per second; \"measured\": its efficiency ratio at the largest budget (95% interval); "
            "tau = relMSE x mutations per pixel / F, the chain's cost of correlation (1: independent draws); "
            "\"mutation cost\": seconds per mutation per pixel over the base method's per sample per pixel.", ""] + \
        tb.md_table(["scene", "class", "chain / base", "measured", "bound", "tau", "mutation cost"], table) + [""]


PARTS = [("light_choice", "light choice"), ("light_paths", "light paths"), ("sampler", "sampler"), ("mis", "MIS"),
         ("media", "media")]


def parts_lines(d, rows, labels):
    """The "Parts" section: per label, each part's value in its runs' sidecars (one run per
    scene read), with the scenes' count where the value differs between scenes."""
    one = {}
    for r in rows:
        one.setdefault((r["label"], r["scene"]), r)
    used = collections.defaultdict(dict)  # label -> scene -> parts
    unread = 0
    for (label, scene), r in one.items():
        try:
            with open(tb.sidecar_path(os.path.join(d, r["image"]))) as f:
                parts = json.load(f).get("parts")
        except OSError:
            parts = None
        if parts is None:
            unread += 1
        else:
            used[label][scene] = parts
    lines = ["## Parts", ""]
    if not used:
        return lines + [f"No run's sidecar with its parts is in {os.path.basename(os.path.abspath(d))} (images/ not kept, "
                        "or written before sidecars recorded parts).", ""]
    lines += ["The shared parts each label's runs used (their sidecars' \"parts\"; integrators/registry.h declares "
              "them, `testbed --list` shows the choices): `-` where a part does not apply; \"(ran X)\" where the "
              "integrator used another than asked (one-luminaire scenes get `power`); \"(N scenes)\" where the "
              "value differs between scenes." + (f" {unread} (label, scene) pairs without a sidecar are left out." if unread else ""),
              ""]
    table = []
    for label in labels:
        if label not in used:
            continue
        scenes = used[label]
        integrator = next(r["integrator"] for r in rows if r["label"] == label)
        cells = []
        for key, _ in PARTS:
            count = collections.Counter(p.get(key, "?") for p in scenes.values())
            cells.append(next(iter(count)) if len(count) == 1 else
                         "; ".join(f"{v} ({n} scene{'s' if n > 1 else ''})" for v, n in sorted(count.items())))
        table.append([label, integrator] + cells)
    return lines + tb.md_table(["label", "integrator"] + [name for _, name in PARTS], table) + [""]


def overview(scenes, labels, last, path):
    """Scenes x methods, log10 of efficiency / the scene's best, for three measures."""
    panels = [("rel_mse", None, "relMSE, whole image"), ("mse", None, "MSE, whole image"), ("rel_mse", "hard", "relMSE, hard pixels")]
    fig, axes = plt.subplots(1, 3, figsize=(3 * (0.5 * len(labels) + 0.6) + 2.5, 0.36 * len(scenes) + 2.4), squeeze=False, sharey=True)
    for ax, (key, cls, title) in zip(axes[0], panels):
        m = np.full((len(scenes), len(labels)), np.nan)
        for i, s in enumerate(scenes):
            srows = [r for r in last if r["scene"] == s]
            med = {l: statistics.median(e) for l in labels if (e := effs(srows, l, key, cls))}
            if not med:
                continue
            best = max(med.values())
            for j, l in enumerate(labels):
                if l in med:
                    m[i, j] = math.log10(med[l] / best)
        im = ax.imshow(np.maximum(m, -3), cmap="viridis", vmin=-3, vmax=0, aspect="auto")
        for i in range(len(scenes)):
            for j in range(len(labels)):
                if m[i, j] == m[i, j]:
                    v = 10 ** m[i, j]
                    ax.text(j, i, "1" if v == 1 else f"{v:.2g}", ha="center", va="center", fontsize=7,
                            color="black" if m[i, j] > -1.5 else "white")
        ax.set_xticks(range(len(labels)), labels, rotation=45, ha="right", fontsize=8)
        ax.set_yticks(range(len(scenes)), scenes, fontsize=8)
        ax.set_title(title, fontsize=10)
    fig.subplots_adjust(left=0.07, right=0.9, bottom=0.2, top=0.86, wspace=0.05)
    fig.colorbar(im, cax=fig.add_axes([0.92, 0.2, 0.012, 0.66]), label="log10 efficiency / best (clipped at -3)")
    fig.suptitle("efficiency 1 / (error x time) at the largest budget, relative to each scene's best (1 = best; blank: not run)", fontsize=10)
    pe.save(fig, path)


def atlas(d, rows, cfg, spec):
    """The report's lines; the overview and the gzip copy are written here."""
    if os.path.exists(os.path.join(d, "runs.csv")):
        tb.write_gzip_copy(os.path.join(d, "runs.csv"))  # what is committed (runs.csv is 5x larger)
    budgets = sorted({r["budget"] for r in rows})
    unit = rows[0]["budget_unit"]
    last = tb.at_budget(rows)
    scenes = tb.ordered(r["scene"] for r in rows)
    labels = tb.ordered(r["label"] for r in rows)
    precision = read_precision(d)
    repeats = len({r["repeat"] for r in rows})
    os.makedirs(os.path.join(d, "plots"), exist_ok=True)
    overview(scenes, labels, last, os.path.join(d, "plots", "overview.png"))
    lines = [f"# {os.path.basename(os.path.abspath(d))}: findings", "",
             f"{cfg['width']} x {cfg['height']} pixels, max bounces {cfg.get('max_bounces', 5)}, {repeats} repeats, budgets "
             f"{budgets[0]:g} to {budgets[-1]:g} {unit} ({len(budgets)} rungs). Efficiency = 1 / (error x time) at "
             f"{budgets[-1]:g} {unit}; \"x best\": the median efficiency over the best label's, with its 95% bootstrap "
             "interval over the repeats, `*` where the interval excludes 1. Time to a relMSE: on the median curve, with "
             "its bootstrap interval; \"<=\": already at the first budget. bias^2 / MSE with its jackknife interval, "
             "`~0` where it holds 0. Written by experiments/report.py (its atlas view) from runs.csv and precision.csv.", "",
             "![overview](plots/overview.png)", ""]
    # At a glance: one line per scene.
    glance = []
    for s in scenes:
        srows = [r for r in rows if r["scene"] == s]
        sl = [r for r in last if r["scene"] == s]
        sls = tb.ordered(r["label"] for r in sl)
        rk, rm = ranking(sl, sls, "rel_mse", None), ranking(sl, sls, "mse", None)
        best = rk[0][0]
        margin = f"{tb.fmt(1 / rk[1][2])}x{'*' if rk[1][4] < 1 else ''} over {rk[1][0]}" if len(rk) > 1 else ""
        hard = []
        for cls in HARD:
            if sl[0].get("pixels_" + cls, 0) >= MIN_PIXELS:
                hard.append(f"{cls}: {ranking(sl, sls, 'rel_mse', cls)[0][0]}")
        lr = [r for r in srows if r["label"] == best]
        glance.append([s, f"{best} ({margin})", rm[0][0], tb.time_to_cell(lr, 1e-2), tb.time_to_cell(lr, 1e-3), "; ".join(hard) or "-"])
    lines += ["## At a glance", "",
              "Per scene: the best label by relMSE efficiency over the whole image (its margin over the runner-up; `*`: "
              "significant), the best by MSE efficiency, the best label's time to relMSE 1e-2 and 1e-3 (95% bootstrap "
              "interval), and the best by relMSE in each hard class of >= 32 pixels.", ""]
    lines += tb.md_table(["scene", "best (relMSE)", "best (MSE)", "time to 1e-2", "time to 1e-3", "hard classes (relMSE)"], glance)
    lines.append("")
    lines += parts_lines(d, last, labels)
    # The winners, one line per scene and class.
    win = []
    for s in scenes:
        srows = [r for r in rows if r["scene"] == s]
        sl = [r for r in last if r["scene"] == s]
        for cls in [None] + CLASS_ORDER:
            if cls is not None and sl[0].get("pixels_" + cls, 0) < MIN_PIXELS:
                continue
            rk = ranking(sl, tb.ordered(r["label"] for r in sl), "rel_mse", cls)
            rm = ranking(sl, tb.ordered(r["label"] for r in sl), "mse", cls)
            if not rk:
                continue
            second = rk[1] if len(rk) > 1 else None
            margin = "" if not second else f"{tb.fmt(1 / second[2])}x over {second[0]}" + (
                " (significant)" if second[4] < 1 else " (not significant)")
            px = sum(sl[0].get("pixels_" + c, 0) for c in tb.CLASSES) if cls is None else sl[0]["pixels_" + cls]
            p = precision.get((s, cls or "image"))
            prec = "" if not p else ("yes" if p["precise"] == "1" else "n/a" if p["precise"] == "n/a" else f"no ({float(p['ratio']):.2g})")
            win.append([s, cls or "image", f"{px:.0f}", rk[0][0], margin, rm[0][0], prec])
    lines += ["## Who wins where", "",
              "Per scene and pixel class (of >= 32 pixels), the best label by relMSE efficiency and its margin over the "
              "runner-up, the best by MSE efficiency, and whether the reference is precise enough there (its variance "
              "<= 0.1 x the smallest MSE it ranks; otherwise the ratio).", ""]
    lines += tb.md_table(["scene", "class", "pixels", "best (relMSE)", "margin", "best (MSE)", "reference precise"], win)
    lines.append("")
    lines += chain_bound_lines(d, last, cfg["width"] * cfg["height"])
    for s in scenes:
        srows = [r for r in rows if r["scene"] == s]
        sl = [r for r in last if r["scene"] == s]
        sls = tb.ordered(r["label"] for r in sl)
        rk = {l: (ratio, lo, hi) for l, _, ratio, lo, hi in ranking(sl, sls, "rel_mse", None)}
        rm = {l: (ratio, lo, hi) for l, _, ratio, lo, hi in ranking(sl, sls, "mse", None)}
        lines += [f"## {s}", "", f"![curves](plots/{s}_curves.png)", ""]
        first = [r for r in srows if r["budget"] == budgets[0]]
        best_first = min(statistics.median(r["rel_mse"] for r in first if r["label"] == l) for l in sls)
        best_last = min(statistics.median(r["rel_mse"] for r in sl if r["label"] == l) for l in sls)
        lines += [f"Ladder: at {budgets[0]:g} {unit} the best median relMSE is {tb.fmt(best_first)} "
                  f"({'above' if best_first > 0.1 else 'not above'} 1e-1); at {budgets[-1]:g} {unit} {tb.fmt(best_last)} "
                  f"({'below' if best_last < 1e-3 else 'not below'} 1e-3).", ""]
        table = []
        for l in sorted(sls, key=lambda l: -rk.get(l, (0,))[0]):
            lr = [r for r in srows if r["label"] == l]
            ll = [r for r in sl if r["label"] == l]
            mse = statistics.median(r["mse"] for r in ll)
            table.append([l, f"{statistics.median(r['spp'] for r in ll):.0f}", tb.fmt(statistics.median(r["rel_mse"] for r in ll)),
                          ratio_cell(*rk[l]) if l in rk else "n/a", tb.fmt(mse), ratio_cell(*rm[l]) if l in rm else "n/a",
                          tb.time_to_cell(lr, 1e-2), tb.time_to_cell(lr, 1e-3), tb.bias2_cell(ll, mse)])
        lines += tb.md_table(["label", "spp", "relMSE", "x best (relMSE)", "MSE", "x best (MSE)", "time to 1e-2", "time to 1e-3",
                              "bias^2 / MSE"], table)
        cls_rows = []
        for cls in CLASS_ORDER:
            if sl[0].get("pixels_" + cls, 0) < MIN_PIXELS:
                continue
            rkc = ranking(sl, sls, "rel_mse", cls)
            rmc = {l: ratio for l, _, ratio, _, _ in ranking(sl, sls, "mse", cls)}
            cls_rows.append([f"{cls} ({sl[0]['pixels_' + cls]:.0f} px)",
                             ", ".join(f"{l} {ratio_cell(ratio, lo, hi)}" for l, _, ratio, lo, hi in rkc[:4]),
                             ", ".join(f"{l} {tb.fmt(v)}" for l, v in sorted(rmc.items(), key=lambda x: -x[1])[:3])])
        if cls_rows:
            lines += ["", "Per class, the top four by relMSE efficiency (x best, interval) and the top three by MSE efficiency:", ""]
            lines += tb.md_table(["class", "by relMSE", "by MSE"], cls_rows)
        lines.append("")
    print(f"wrote {d}/plots/overview.png")
    atlas_page.write(d, rows)  # index.html: the images, error maps and curves to look at
    return lines
