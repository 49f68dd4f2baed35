#!/usr/bin/env python3
"""Issue 9's table from a samplers study (experiments/configs/samplers.toml).

Reads OUT/runs.csv and the per-label variance images over the repeats
(images/SCENE/LABEL/var_BUDGET.exr, read here by a small EXR reader) and writes
OUT/samplers_report.md: per scene, integrator and sampler, at the largest
budget, the variance (= MSE: the three integrators are unbiased) over the
whole image, away from the luminaires and on the hard pixels, the efficiency
1 / (variance time) and its ratio to the same integrator with `independent`,
the MSE against the reference, and samples/s. The hard-pixel mask is rebuilt
like the harness's (a luminaire seen in the pixel or a neighbour) from a
max-bounces-0 render; its size is checked against the harness's count
(`testbed --reference` prints it).
Usage: experiments/samplers_report.py results/samplers [build/testbed]
"""
import csv
import re
import statistics
import struct
import subprocess
import sys
import zlib
from collections import defaultdict
from pathlib import Path


def read_exr_y(path):
    """The 'Y' channel of a scanline FLOAT EXR (NONE or ZIP compression) as a list, row-major."""
    b = open(path, "rb").read()
    assert struct.unpack_from("<I", b, 0)[0] == 20000630, "not an EXR"
    p = 8
    attrs = {}
    while b[p] != 0:
        e = b.index(b"\0", p); name = b[p:e].decode(); p = e + 1
        e = b.index(b"\0", p); typ = b[p:e].decode(); p = e + 1
        size = struct.unpack_from("<i", b, p)[0]; p += 4
        attrs[name] = (typ, b[p:p + size]); p += size
    p += 1
    xmin, ymin, xmax, ymax = struct.unpack("<iiii", attrs["dataWindow"][1])
    comp = attrs["compression"][1][0]
    assert comp in (0, 3), f"compression {comp}"
    chl = attrs["channels"][1]
    chans, q = [], 0
    while chl[q] != 0:
        e = chl.index(b"\0", q); nm = chl[q:e].decode(); q = e + 1
        ptype = struct.unpack_from("<i", chl, q)[0]; q += 16
        assert ptype == 2, "FLOAT channels only"
        chans.append(nm)
    w, h = xmax - xmin + 1, ymax - ymin + 1
    lines = 16 if comp == 3 else 1
    nchunks = (h + lines - 1) // lines
    offsets = struct.unpack_from(f"<{nchunks}Q", b, p)
    yi = chans.index("Y")
    out = [0.0] * (w * h)
    for off in offsets:
        y0, size = struct.unpack_from("<ii", b, off)
        data = b[off + 8: off + 8 + size]
        n = min(lines, ymax + 1 - y0)
        raw_size = n * w * 4 * len(chans)
        if comp == 3 and size < raw_size:
            t = bytearray(zlib.decompress(data))
            for i in range(1, len(t)):
                t[i] = (t[i - 1] + t[i] - 128) & 0xff
            half = (len(t) + 1) // 2
            r = bytearray(len(t))
            r[0::2] = t[:half]
            r[1::2] = t[half:]
            data = bytes(r)
        for l in range(n):
            row = struct.unpack_from(f"<{w}f", data, (l * len(chans) + yi) * w * 4)
            y = y0 - ymin + l
            out[y * w:(y + 1) * w] = row
    return out, w, h


def hard_mask(testbed, out, scene, w, h):
    """1 where the harness's mask is 0: a luminaire seen directly (max bounces 0, 64 stratified
    samples per pixel) in the pixel or a neighbour."""
    tmp = out / "references" / f".{scene}_direct.exr"
    subprocess.run([testbed, "--scene", f"{scene}.geom", "--width", str(w), "--height", str(h), "--max-bounces", "0",
                    "--spp", "64", "--sampler", "stratified", "-i", "pt", "-q", "-o", str(tmp)],
                   capture_output=True, text=True, check=True)
    y, _, _ = read_exr_y(str(tmp))
    for suffix in (".exr", ".png", ".json"):
        tmp.with_suffix(suffix).unlink(missing_ok=True)
    mask = [0] * (w * h)
    for j in range(h):
        for i in range(w):
            if y[j * w + i] > 0:
                for dj in (-1, 0, 1):
                    for di in (-1, 0, 1):
                        if 0 <= i + di < w and 0 <= j + dj < h:
                            mask[(j + dj) * w + i + di] = 1
    return mask


def away_count(testbed, out, scene, w, h, bounces):
    ref = out / "references" / f"{scene}.exr"
    tmp = out / "references" / f".{scene}_count.exr"
    r = subprocess.run([testbed, "--scene", f"{scene}.geom", "--width", str(w), "--height", str(h), "--max-bounces",
                        str(bounces), "--spp", "1", "-i", "pt", "-q", "--reference", str(ref), "-o", str(tmp)],
                       capture_output=True, text=True, check=True)
    for suffix in (".exr", ".png", ".json"):
        tmp.with_suffix(suffix).unlink(missing_ok=True)
    m = re.search(r"over the (\d+) pixels not seeing a luminaire", r.stdout)
    return int(m.group(1))


def mean_over(v, mask, want):
    sel = [x for x, m in zip(v, mask) if m == want]
    return sum(sel) / len(sel) if sel else float("nan")


def main():
    out = Path(sys.argv[1])
    testbed = sys.argv[2] if len(sys.argv) > 2 else str(Path(__file__).resolve().parent.parent / "build" / "testbed")
    rows = list(csv.DictReader(open(out / "runs.csv")))
    cfg = open(out / "experiment.toml").read()
    w = int(re.search(r"^width = (\d+)", cfg, re.M).group(1))
    h = int(re.search(r"^height = (\d+)", cfg, re.M).group(1))
    bounces = int(re.search(r"^max_bounces = (\d+)", cfg, re.M).group(1))
    top = max(float(r["budget"]) for r in rows)
    by = defaultdict(list)
    for r in rows:
        if float(r["budget"]) == top:
            integ, sampler = r["label"].rsplit("_", 1)
            by[(r["scene"], integ, sampler)].append(r)
    scenes = sorted({k[0] for k in by})
    repeats = len(next(iter(by.values())))
    n = w * h
    lines = ["# samplers: efficiency per integrator, scene and sampler\n",
             f"{w} x {h}, {int(top)} spp, {repeats} repeats (independent seeds, so independent scrambles), one run of "
             "`experiments/configs/samplers.toml`. pt, bdpt and lt are unbiased, so a run's MSE is its variance: "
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
        hard = hard_mask(testbed, out, s, w, h)
        n_hard = sum(hard)
        n_away_cli = away_count(testbed, out, s, w, h, bounces)
        lines.append(f"\n## {s} ({n_hard} hard pixels of {n}; the harness's mask leaves {n - n_away_cli})\n")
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
                var, _, _ = read_exr_y(str(out / "images" / s / f"{integ}_{sampler}" / f"var_{int(top)}spp.exr"))
                v = (sum(var) / n, mean_over(var, hard, 0), mean_over(var, hard, 1))
                mse = statistics.median(float(r["mse"]) for r in rs)
                eff = [1 / (x * t) for x in v] + [1 / (mse * t)]
                if sampler == "independent":
                    base = eff
                g = [e / b for e, b in zip(eff, base)]
                gains[(s, integ, sampler)] = g
                lines.append(f"| {integ} | {sampler} | {t:.3g} s | {sps:.3g} | {v[0]:.3g} | {v[1]:.3g} | {v[2]:.3g} | "
                             f"{g[0]:.3g} | {g[1]:.3g} | {g[2]:.3g} | {mse:.3g} | {g[3]:.3g} |")
    lines.append("\n## Gains of sobol over independent (efficiency ratios from the variance; whole / away / hard)\n")
    lines.append("| integrator | " + " | ".join(scenes) + " |")
    lines.append("|---|" + "---|" * len(scenes))
    for integ in ("pt", "bdpt", "lt"):
        cells = []
        for s in scenes:
            g = gains[(s, integ, "sobol")]
            cells.append(f"{g[0]:.2f} / {g[1]:.2f} / {g[2]:.2f}")
        lines.append(f"| {integ} | " + " | ".join(cells) + " |")
    lines.append("\n## samples/s per sampler, as a ratio to independent on the same scene (per scene; median of the three)\n")
    lines.append("| integrator | stratified | sobol |")
    lines.append("|---|---|---|")
    for integ in ("pt", "bdpt", "lt"):
        cells = []
        for sampler in ("stratified", "sobol"):
            r = [speed[(integ, sampler)][k] / speed[(integ, "independent")][k] for k in range(len(scenes))]
            cells.append(" / ".join(f"{x:.3f}" for x in r) + f" (median {statistics.median(r):.3f})")
        lines.append(f"| {integ} | " + " | ".join(cells) + " |")
    (out / "samplers_report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
