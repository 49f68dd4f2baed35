#!/usr/bin/python3
"""Where pt's error on scenes 8-10 sits, and what the light tree can still buy (issue 11 follow-up).

Reads the EXRs that experiments/many_lights.py left in its temporary folder (one interleaved run),
splits each image's squared error into pixel classes with luminaire_pixels (see its source), and
turns MSE into per-sample variance v = MSE x spp (independent of the machine's load). Then, with
c = per-sample cost of tree / power (from cost.py's medians), the whole-image efficiency gain of
tree over power is v_power / (v_tree c) and, if the edge pixels' noise (the same for every light
sampler) were removed or divided by k (stratified samplers, issue 9), what it would become.
Usage: edge_report.py RUN_DIR LUMINAIRE_PIXELS_BINARY COST_RATIO_scene8,scene9,scene10
"""
import json, os, subprocess, sys

run_dir, tool, costs = sys.argv[1], sys.argv[2], [float(c) for c in sys.argv[3].split(",")]
print("| scene | light_sampler | spp | MSE whole | MSE edge px | share of SE: edge / inside / beside / not lum. | v = MSE x spp | v edge | v rest |")
print("|---|---|---|---|---|---|---|---|---|")
summary = []
for sc, c in zip(["scene8", "scene9", "scene10"], costs):
    v = {}
    for ls in ("power", "tree"):
        exr = os.path.join(run_dir, f"{sc}_pt_{ls}.exr")
        spp = json.load(open(exr[:-4] + ".json"))["spp"]
        out = subprocess.run([tool, sc + ".geom", os.path.join(run_dir, sc + "_ref.exr"), exr], check=True,
                             capture_output=True, text=True).stdout.split("\n")
        cls = {}
        for line in out:
            f = line.split()
            if len(f) >= 6:
                cls[f[1]] = {"pixels": int(f[3]), "mse": float(f[5]), "share": float(f[7]) if len(f) > 7 else 1.0}
        whole = cls["whole"]["mse"]
        vw = whole * spp
        ve = vw * cls["edge"]["share"]
        v[ls] = (vw, ve, vw - ve)
        print(f"| {sc} | {ls} | {spp} | {whole:.3g} | {cls['edge']['mse']:.3g} ({cls['edge']['pixels']} px) | "
              f"{cls['edge']['share']:.3f} / {cls['inside']['share']:.3f} / {cls['beside']['share']:.3f} / "
              f"{cls['not_lum']['share']:.3f} | {vw:.4g} | {ve:.4g} | {vw - ve:.4g} |")
    summary.append((sc, c, v))
print()
print("Whole-image efficiency gain of tree over power, from per-sample variance and per-sample cost c (tree / power):")
print()
print("| scene | c | at cost c | at equal cost | edge noise / 4 | edge noise / 16 | without edge noise | edge reduction needed for 10x |")
print("|---|---|---|---|---|---|---|---|")
for sc, c, v in summary:
    (pw, pe, pr), (tw, te, tr) = v["power"], v["tree"]
    g = lambda k: (pe / k + pr) / ((te / k + tr) * c)
    # smallest k with g(k) >= 10: (pe/k + pr) >= 10 c (te/k + tr)  ->  k >= (10 c te - pe) / (pr - 10 c tr)
    den = pr - 10 * c * tr
    need = "unreachable" if den <= 0 else f"{max(1.0, (10 * c * te - pe) / den):.0f}x"
    print(f"| {sc} | {c:.2f} | {g(1):.2f}x | {pw / tw:.2f}x | {g(4):.2f}x | {g(16):.2f}x | {pr / (tr * c):.2f}x | {need} |")
