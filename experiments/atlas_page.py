#!/usr/bin/python3
"""The atlas you can look at: DIR/index.html, a static page (file:// or any
static server; no build step, no network) that shows, per scene and budget,
the reference and every method's image of one repeat, tonemapped with an
exposure control; two images compared by a slider or flipped by a key; each
method's per-pixel relative squared error (I - R)^2 / (R^2 + 0.01) (the
harness's relMSE guard, harness_metrics.cpp) in false colour with its scale;
zoom and pan locked across the images; the pixel classes (pixel_classes.h)
as overlays; per-class relMSE from runs.csv; the error-against-time curves
(plot_experiment.py's data) with the budget marked. Written by the atlas
view of experiments/report.py, or alone:

    experiments/atlas_page.py DIR [--max-mb 5] [--rungs auto|all]

Encoding (the page's data must stay under --max-mb for the full atlas, 14
scenes x ~9 labels x 11 rungs of 96 x 72; results/README.md's policy):
- Each method's image is stored as one byte a pixel, its signed relative
  difference d = (I - R) / sqrt(R^2 + 0.01) on a log scale: 0 for
  |d| < 10^LMIN, else 1..LEVELS (d > 0) or 128 + 1..LEVELS (d < 0) for
  log10 |d| in LEVELS equal steps over [LMIN, LMAX] (clamped at LMAX). The
  page decodes d at a step's centre, so the error d^2 is exact to a factor
  10^(+-STEP) (1.22 with 80 steps over 7 decades) and the image
  I = R + d sqrt(R^2 + 0.01) to 10^(STEP/2) - 1 (10%) of |I - R|: one
  byte gives both the picture and its error map, and a pixel that equals
  the reference stays equal. Per (scene, label) the rungs are stacked in
  one greyscale lossless WebP (15% smaller than an optimised PNG here;
  `--format png` to compare). Measured at 96 x 72 (scenes 4, 5 and
  cloud_small, 1/256 to 1/2 s): 5.6 kB a method image, base64 included, so
  the full atlas's 1188 are 6.6 MB, and every other rung (6 of 11) with the
  references and the manifest is 3.9 MB.
- The reference as half floats (two bytes) and the class mask (one) in an
  RGB lossless image per scene.
- Images are data: URIs inside .js files loaded by <script src>: a canvas
  drawn from a file:// image is tainted (no getImageData), from a data: URI
  it is not. Base64 costs a third more; the budget counts it.
- If every rung does not fit, every other rung (the first and the last
  kept), then every fourth, ...; the page says which it shows. Over the
  limit still: a SystemExit naming the sizes.

Hand-written canvas and SVG, no library: the images need per-pixel decoding,
tonemapping and a locked nearest-neighbour zoom, which no Debian-packaged
image viewer does, and the one chart (a log-log plot of about ten curves)
is some 80 lines of SVG; libjs-d3 (3.5, 150 kB) would bring a dependency for
its axes alone.
"""
import argparse
import base64
import io
import json
import math
import os
import shutil
import statistics
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import tbreport as tb  # noqa: E402

LMIN, LMAX, LEVELS = -3.0, 4.0, 80
STEP = (LMAX - LMIN) / LEVELS  # decades of |d| per code step
GUARD = 0.01  # relMSE's small-R guard: (I - R)^2 / (R^2 + GUARD)
PAGE_FILES = ["atlas_page.html", "atlas_page.js", "atlas_page.css"]  # experiments/page/ -> DIR
HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "page")


def encode_d(img, ref):
    """The one-byte code of each pixel's signed relative difference (the module header)."""
    d = (img.astype(np.float64) - ref) / np.sqrt(ref.astype(np.float64) ** 2 + GUARD)
    a = np.abs(d)
    m = np.zeros(d.shape, dtype=np.int64)
    nz = a >= 10 ** LMIN
    m[nz] = np.clip(np.floor((np.log10(a[nz]) - LMIN) / STEP).astype(np.int64) + 1, 1, LEVELS)
    return np.where(d < 0, m + 128, m).astype(np.uint8)


def decode_d(code):
    """What the page does (atlas_page.js decodeD): d at the centre of its step."""
    c = code.astype(np.int64)
    m = np.where(c >= 128, c - 128, c)
    v = np.where(m > 0, 10.0 ** (LMIN + (m - 0.5) * STEP), 0.0)
    return np.where(c >= 128, -v, v)


def image_bytes(arr, mode, fmt):
    from PIL import Image
    buf = io.BytesIO()
    im = Image.fromarray(arr, mode)
    if fmt == "webp":
        im.save(buf, "WEBP", lossless=True, quality=100, method=4, exact=True)  # method 6: 1% smaller, 100x slower
    else:
        im.save(buf, "PNG", optimize=True)
    b = buf.getvalue()
    back = np.asarray(Image.open(io.BytesIO(b)).convert(mode))
    if not np.array_equal(back, arr):
        raise SystemExit(f"atlas_page: the {fmt} encoder did not round-trip exactly (mode {mode})")
    return b


def data_uri(b, fmt):
    return f"data:image/{fmt};base64," + base64.b64encode(b).decode()


def read_image(d, rel, what):
    path = os.path.normpath(os.path.join(d, rel))
    if not os.path.exists(path):
        raise SystemExit(f"atlas_page: {what} {path} is missing (runs.csv names it; the page needs the run's images)")
    v, w, h = tb.read_exr(path)
    return np.asarray(v, dtype=np.float32).reshape(h, w)


def sig(v, n=4):
    return None if v is None or not math.isfinite(v) else float(f"{v:.{n}g}")


def thin(n, step):
    """Every step-th rung of n, the first and the last always kept."""
    return sorted(set(range(0, n, step)) | {n - 1})


def build(d, rows, fmt):
    """Everything but the choice of rungs: per scene its reference/class image, per (scene,
    label) the code image of every rung, the curves and per-class figures (the manifest)."""
    budgets = sorted({r["budget"] for r in rows})
    unit = rows[0]["budget_unit"]
    repeat = min(r["repeat"] for r in rows)
    scenes = tb.ordered(r["scene"] for r in rows)
    cls_names = tb.CLASSES
    seeds = sorted({int(r["seed"]) for r in rows if r["repeat"] == repeat})
    man = {"title": os.path.basename(os.path.abspath(d)), "unit": unit, "budgets": budgets, "repeat": int(repeat), "seeds": seeds,
           "repeats": len({r["repeat"] for r in rows}), "classes": cls_names, "guard": GUARD,
           "code": {"lmin": LMIN, "lmax": LMAX, "levels": LEVELS, "step": STEP}, "format": fmt, "scenes": []}
    blobs = {}  # scene -> {"ref": bytes, "labels": {label: [rung code arrays]}}
    for s in scenes:
        sr = [r for r in rows if r["scene"] == s]
        labels = tb.ordered(r["label"] for r in sr)
        refs = {r["reference"] for r in sr}
        if len(refs) != 1:
            raise SystemExit(f"atlas_page: scene {s} has {len(refs)} references in runs.csv (expected one)")
        ref_path = refs.pop()
        ref = read_image(d, ref_path, "reference")
        h, w = ref.shape
        mask, mw, mh = tb.read_classes(d, s)
        if (mw, mh) != (w, h):
            raise SystemExit(f"atlas_page: {s}: the class mask is {mw} x {mh}, the reference {w} x {h}")
        half = ref.astype("<f2").view(np.uint8).reshape(h, w, 2)
        rgb = np.dstack([half[:, :, 0], half[:, :, 1], np.asarray(mask, dtype=np.uint8).reshape(h, w)])
        blobs[s] = {"ref": image_bytes(np.ascontiguousarray(rgb), "RGB", fmt), "labels": {}}
        entry = {"name": s, "width": w, "height": h, "labels": labels, "reference": os.path.normpath(ref_path),
                 "pixels": {c: int(sr[0].get("pixels_" + c, 0)) for c in cls_names}, "curves": {}, "table": {}}
        for l in labels:
            lr = [r for r in sr if r["label"] == l]
            codes = []
            for b in budgets:
                one = [r for r in lr if r["budget"] == b and r["repeat"] == repeat]
                if len(one) != 1:
                    raise SystemExit(f"atlas_page: {s} {l} budget {b:g}: {len(one)} rows of repeat {repeat:g} (expected one)")
                codes.append(encode_d(read_image(d, one[0]["image"], "image"), ref))
            blobs[s]["labels"][l] = codes
            # The curve: plot_experiment.py's (median time and relMSE over the repeats, their
            # min and max), each point with its rung's index.
            entry["curves"][l] = []
            for i, b in enumerate(budgets):
                pts = tb.curve([r for r in lr if r["budget"] == b], "rel_mse")
                if pts:
                    entry["curves"][l].append([i] + [sig(v) for v in pts[0][:4]])
            tab = {}
            for i, b in enumerate(budgets):
                at = [r for r in lr if r["budget"] == b]
                mine = next(r for r in at if r["repeat"] == repeat)
                tab[i] = {k or "image": [sig(statistics.median(r["rel_mse" + ("_" + k if k else "")] for r in at)),
                                         sig(mine["rel_mse" + ("_" + k if k else "")])]
                          for k in [None] + cls_names if k is None or entry["pixels"][k] > 0}
            entry["table"][l] = tab
        man["scenes"].append(entry)
    return man, blobs


def assemble(man, blobs, shown):
    """The manifest and the per-scene data files for the rungs SHOWN (indices into budgets)."""
    fmt = man["format"]
    man = dict(man, shown=shown, scenes=[dict(e) for e in man["scenes"]])
    files = {}
    for e in man["scenes"]:
        e["table"] = {l: {i: t[i] for i in shown} for l, t in e["table"].items()}  # the rungs shown only
        s = e["name"]
        data = {"ref": data_uri(blobs[s]["ref"], fmt), "labels": {}}
        for l, codes in blobs[s]["labels"].items():
            data["labels"][l] = data_uri(image_bytes(np.ascontiguousarray(np.vstack([codes[i] for i in shown])), "L", fmt), fmt)
        e["data"] = f"page/{s}.js"
        files[e["data"]] = f"ATLAS_DATA[{json.dumps(s)}] = {json.dumps(data)};\n"
    files["page/atlas.js"] = "// The atlas page's manifest, curves and per-class relMSE (experiments/atlas_page.py).\n" \
                             f"var ATLAS = {json.dumps(man, separators=(',', ':'))};\nvar ATLAS_DATA = {{}};\n"
    for f in PAGE_FILES:
        with open(os.path.join(HERE, f)) as fh:
            files["index.html" if f == "atlas_page.html" else "page/" + f] = fh.read()
    return files


def write(d, rows, max_mb=5.0, rungs="auto", fmt="webp"):
    """DIR/index.html and DIR/page/; returns (total bytes, shown rung indices, bytes per code image)."""
    if not os.path.isdir(os.path.join(d, "images")):
        print(f"atlas_page: {d}/images/ is absent (the runs' images are not committed): index.html not written")
        return None
    man, blobs = build(d, rows, fmt)
    n = len(man["budgets"])
    limit = max_mb * 1e6
    step = 1
    while True:
        shown = thin(n, step)
        files = assemble(man, blobs, shown)
        total = sum(len(v.encode()) for v in files.values())
        if total <= limit or rungs == "all" or len(shown) <= 2:
            break
        step *= 2
    if total > limit:
        raise SystemExit(f"atlas_page: the page and its data are {total / 1e6:.2f} MB with {len(shown)} of {n} rungs "
                         f"shown, over the {max_mb:g} MB limit (results/README.md): show fewer rungs or fewer labels")
    out = os.path.join(d, "page")
    if os.path.isdir(out):
        shutil.rmtree(out)
    os.makedirs(out)
    for k, v in files.items():
        tb.write_text(os.path.join(d, k), v)
    codes = sum(len(e["labels"]) for e in man["scenes"]) * len(shown)
    refs = sum(len(data_uri(b["ref"], fmt)) for b in blobs.values())
    data = sum(len(v.encode()) for k, v in files.items() if k.startswith("page/") and k[5:-3] in blobs) - refs
    print(f"wrote {d}/index.html and {d}/page/: {total / 1e6:.3f} MB, rungs shown {len(shown)} of {n}; "
          f"{codes} method images at {data / codes:.0f} bytes each, {len(blobs)} references at {refs / len(blobs):.0f}, "
          f"manifest {len(files['page/atlas.js'])} bytes")
    return total, shown, data / codes


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir")
    ap.add_argument("--max-mb", type=float, default=5.0, help="the limit on the page and its data (default 5)")
    ap.add_argument("--rungs", choices=["auto", "all"], default="auto",
                    help="auto: every rung if it fits, else every other, ...; all: every rung or fail")
    ap.add_argument("--format", choices=["webp", "png"], default="webp", help="the lossless image format (default webp)")
    a = ap.parse_args()
    if write(a.dir, tb.read_runs(a.dir), a.max_mb, a.rungs, a.format) is None:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
