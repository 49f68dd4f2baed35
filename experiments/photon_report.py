#!/usr/bin/python3
"""Photon mapping at equal time, from an experiment folder of
experiments/configs/photon_equal_time.toml or photon_media.toml: per scene and
label at the ladder's largest budget, medians over repeats of the passes, the
wall time, and MSE and relMSE over the whole image and its hard pixels, with
each efficiency 1 / (MSE t) relative to pt's (the first label).

Hard pixels: the harness's classes (luminaire and luminaire_edge together:
the directly seen luminaires; rest: pixels that neither see one nor touch
one), and, where the scene has mirror or glass spheres, two regions from the
geometry of the pixel centres' primary rays: `through` (the first hit is such
a sphere: what is seen through the glass or in the mirror) and `caustic` (the
first hit is the floor y = 0 within one sphere radius of the point below a
glass sphere's centre: where its caustic falls). Writes DIR/report.md.

Usage: experiments/photon_report.py [DIR]
"""
import math
import os
import sys

import numpy as np

import tbreport as tb

CAMERA = {"lookfrom": (2.6, 2.04, -2.8), "lookat": (0.0, 0.8, 0.0), "vup": (0.0, 1.0, 0.0), "vfov": 73.0}


def spheres(path):
    """(centre, radius, kind) of the scene file's `s` lines; kind 't' (glass) or 's' (mirror), others skipped."""
    out = []
    with open(path) as f:
        for line in f:
            w = line.split()
            if len(w) >= 6 and w[0] == "s" and w[5] in ("t", "s"):
                out.append(((float(w[1]), float(w[2]), float(w[3])), float(w[4]), w[5]))
    return out


def regions(scene_path, w, h, cam):
    """The `through` and `caustic` masks (flat row-major bool arrays) by the camera model of core/scene/camera.cpp."""
    sph = spheres(scene_path)
    if not sph:
        return {}
    eye = np.array(cam["lookfrom"], float)
    f = np.array(cam["lookat"], float) - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, np.array(cam["vup"], float))
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    dd = 0.5 * h / math.tan(0.5 * math.radians(cam["vfov"]))
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    d = f * dd + r * (xs[..., None] - 0.5 * w) + u * (0.5 * h - ys[..., None])
    d = (d / np.linalg.norm(d, axis=-1, keepdims=True)).reshape(-1, 3)
    ts = np.full(len(d), np.inf)
    for c, rad, _ in sph:
        oc = eye - np.array(c)
        b = d @ oc
        disc = b * b - (oc @ oc - rad * rad)
        t = -b - np.sqrt(np.maximum(disc, 0))
        ts = np.minimum(ts, np.where((disc > 0) & (t > 0), t, np.inf))
    down = d[:, 1] < 0
    tf = np.full(len(d), np.inf)
    tf[down] = -eye[1] / d[down, 1]
    p = eye + d * np.where(down, tf, 0)[:, None]
    under = np.zeros(len(d), bool)
    for c, rad, kind in sph:
        if kind == "t":
            under |= (p[:, 0] - c[0]) ** 2 + (p[:, 2] - c[2]) ** 2 < rad * rad
    return {"through": np.isfinite(ts), "caustic": down & (tf < ts) & under}


def region_mse(img, ref, mask):
    if not mask.any():
        return math.nan, math.nan
    e2 = (np.asarray(img)[mask] - ref[mask]) ** 2
    return float(e2.mean()), float((e2 / (ref[mask] ** 2 + 0.01)).mean())  # the harness's relMSE (harness.cpp)


def main():
    d = sys.argv[1] if len(sys.argv) > 1 else os.path.join(tb.ROOT, "results", "photon_equal_time")
    rows = tb.at_budget(tb.read_runs(d))
    cfg = tb.read_config(d)
    cam = dict(CAMERA, **{k: tuple(v) if isinstance(v, list) else v for k, v in cfg.get("camera", {}).items()})
    ref = cfg["reference"]
    budget = f"{rows[0]['budget']:g} {'s' if rows[0]['budget_unit'] == 's' else 'spp'}"
    lines = [f"Equal time ({budget} per run), {cfg['width']}x{cfg['height']}, max bounces {cfg['max_bounces']}, "
             f"{cfg['repeats']} repeats (medians), against a {ref['integrator']} reference "
             f"({ref.get('spp', ref.get('seconds'))} {'spp' if 'spp' in ref else 's'}, seed {ref['seed']}). "
             "Each cell: MSE, and in brackets the efficiency 1 / (MSE t) relative to the first label's; "
             "relMSE the same way. Written by experiments/photon_report.py from runs.csv.", ""]
    for sc in tb.ordered(r["scene"] for r in rows):
        sr = [r for r in rows if r["scene"] == sc]
        labels = tb.ordered(r["label"] for r in sr)
        scene_path = os.path.join(tb.ROOT, "scenes", sc + ".geom")
        reg = {}
        refimg = None
        if os.path.exists(scene_path):
            refimg, w, h = tb.read_exr(os.path.join(d, sr[0]["reference"]))
            refimg = np.asarray(refimg)
            reg = regions(scene_path, w, h, cam)
        cols = [("image", lambda r: (r["mse"], r["rel_mse"])),
                ("luminaires", lambda r: (tb.class_mse(r, ["luminaire", "luminaire_edge"]),
                                          tb.class_mse(r, ["luminaire", "luminaire_edge"], "rel_mse"))),
                ("rest", lambda r: (r["mse_rest"], r["rel_mse_rest"]))]
        for name in reg:
            cols.append((name, lambda r, m=reg[name]: region_mse(tb.read_exr(os.path.join(d, r["image"]))[0], refimg, m)))
        stats = {}
        for label in labels:
            lr = [r for r in sr if r["label"] == label]
            errs = [[f(r) for r in lr] for _, f in cols]
            stats[label] = (tb.median(r["spp"] for r in lr), tb.median(r["time_s"] for r in lr),
                            [(tb.median(e[0] for e in es), tb.median(e[1] for e in es)) for es in errs])
        base = stats[labels[0]]
        header = ["label", "passes", "s"] + [f"{n} MSE" for n, _ in cols] + [f"{n} relMSE" for n, _ in cols]
        body = []
        for label in labels:
            spp, t, errs = stats[label]
            cells = []
            for which in (0, 1):
                for (e, b) in zip(errs, base[2]):
                    eff = (b[which] * base[1]) / (e[which] * t) if e[which] > 0 and t > 0 else math.nan
                    cells.append(f"{tb.fmt(e[which])} ({tb.fmt(eff, '.2f')}x)")
            body.append([label, f"{spp:.0f}", f"{t:.1f}"] + cells[:len(cols)] + cells[len(cols):])
        pix = {n: int(m.sum()) for n, m in reg.items()}
        lines += [f"### {sc}", ""]
        lines += tb.md_table(header, body)
        lines += ["", f"Pixels: luminaires {sr[0]['pixels_luminaire'] + sr[0]['pixels_luminaire_edge']:.0f}, "
                      f"rest {sr[0]['pixels_rest']:.0f}" + "".join(f", {n} {k}" for n, k in pix.items())
                  + f"; the reference's own variance (its MSE floor): {tb.fmt(sr[0]['ref_variance'])} over the image, "
                    f"{tb.fmt(sr[0]['ref_variance_indirect'])} over the pixels that see no luminaire.", ""]
    tb.write_report(os.path.join(d, "report.md"), lines)


if __name__ == "__main__":
    main()
