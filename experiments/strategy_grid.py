#!/usr/bin/python3
"""The strategy images of a bdpt or vcm run with strategies=true as one
picture, Veach's figure 10.3 with merges: row n holds the paths of n
vertices, first the connections (s, t) for s = 0 .. n-1 (NAME.s{s}_t{t}_w.exr,
weighted), then vcm's merges (NAME.m{s}_t{t}_w.exr: light vertex s-1 merged
with camera vertex t-1, s + t - 1 = n). Each tile is labelled with its layer
and the share of the image's total it carries. 256-colour PNG.

Usage: experiments/strategy_grid.py NAME.exr --out GRID.png [--white W] [--gamma G]
"""
import argparse
import os

import numpy as np
from PIL import Image, ImageDraw

import tbreport as tb


def layer(base, name):
    path = f"{base}.{name}.exr"
    if not os.path.exists(path):
        return None
    a, w, h = tb.read_exr(path)
    return np.array(a, dtype=np.float64).reshape(h, w)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("image")
    ap.add_argument("--out", required=True)
    ap.add_argument("--white", type=float, default=1.0)
    ap.add_argument("--gamma", type=float, default=2.2)
    a = ap.parse_args()
    base = a.image[:-4] if a.image.endswith(".exr") else a.image
    img, w, h = tb.read_exr(base + ".exr")
    total = float(np.sum(img))
    rows = []
    for n in range(2, 13):
        tiles = [(f"s{s}_t{n - s}_w", layer(base, f"s{s}_t{n - s}_w")) for s in range(n)]
        tiles += [(f"m{n - t + 1}_t{t}_w", layer(base, f"m{n - t + 1}_t{t}_w")) for t in range(2, n)]
        tiles = [(k, v) for k, v in tiles if v is not None]
        if tiles:
            rows.append(tiles)
    if not rows:
        raise SystemExit(f"{base}: no strategy layers (render with -p strategies=true)")
    cols = max(len(r) for r in rows)
    pad = 14
    canvas = Image.new("RGB", (cols * w, len(rows) * (h + pad)), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    for i, tiles in enumerate(rows):
        for j, (name, v) in enumerate(tiles):
            t = np.clip(np.nan_to_num(v) / a.white, 0, 1) ** (1 / a.gamma)
            canvas.paste(Image.fromarray((t * 255).astype(np.uint8)).convert("RGB"), (j * w, i * (h + pad) + pad))
            share = 100 * float(np.sum(v)) / total if total > 0 else 0
            draw.text((j * w + 2, i * (h + pad)), f"{name[:-2]} {share:.1f}%", fill=(0, 0, 0))
    tmp = a.out + ".tmp.png"
    canvas.save(tmp)
    os.replace(tmp, a.out)
    tb.quantize_png(a.out)
    print(f"wrote {a.out} ({len(rows)} path lengths)")


if __name__ == "__main__":
    main()
