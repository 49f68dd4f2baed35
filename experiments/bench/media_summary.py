#!/usr/bin/env python3
"""Summarises results/media/bench.json (testbed_bench, media benchmarks, 5
randomly interleaved repetitions) as the medians of each counter, in markdown.
Usage: experiments/bench/media_summary.py results/media/bench.json > results/media/summary.md"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import tbreport as tb  # noqa: E402


def main(path):
    data = json.load(open(path))
    runs = {}
    for b in data["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        runs.setdefault(b["run_name"], []).append(b)
    med = {name: {k: tb.median(r[k] for r in rs) for k in rs[0] if isinstance(rs[0][k], (int, float))}
           for name, rs in runs.items()}
    ctx = data["context"]
    print("testbed_bench media benchmarks, one thread, medians of %d randomly interleaved repetitions (%s, %d CPUs, "
          "load average %s). Rates are per CPU second.\n" % (
              max(len(r) for r in runs.values()), ctx["date"], ctx["num_cpus"],
              ", ".join("%.1f" % x for x in ctx.get("load_avg", []))))

    def g(name, key):
        return med.get(name, {}).get(key, float("nan"))
    print("\n".join(tb.md_table(["integrator", "scene", "samples/s (64x48, one pass per iteration)"],
                                [[integ.lower(), sc, "%.1f k" % (g("%s/%s" % (integ, sc), "samples_per_s") / 1e3)]
                                 for integ in ("PT", "VPM") for sc in ("cloud", "cloud64")])))
    rows = []
    for sc in ("cloud", "cloud64"):
        a = g("Medium/Transmittance_Grid/" + sc, "queries_per_s")
        b = g("Medium/Transmittance_Global/" + sc, "queries_per_s")
        rows.append([sc, "%.0f k" % (a / 1e3), "%.0f k" % (b / 1e3), "%.2f" % (a / b), "%.4f" % g("Medium/Transmittance_Grid/" + sc, "mean_T")])
    print()
    print("\n".join(tb.md_table(["scene", "ratio-tracking queries/s, majorant grid", "one global majorant", "grid / global", "mean T"], rows)))
    print("\nVolume photon map (cloud.geom, 100000 photons emitted): %d photons stored; build %.2f M photons/s; "
          "k = 50 queries %.0f k/s." % (g("VPM/VolumeMapBuild", "photons"), g("VPM/VolumeMapBuild", "photons_per_s") / 1e6,
                                         g("VPM/VolumeMapKnn", "queries_per_s") / 1e3))
    a = g("PT/scene3_MediaBaseline", "samples_per_s")
    b = g("PT/scene3_ForcedMedia", "samples_per_s")
    print("\nWhat media support costs a scene without media (pt, scene3): %.0f k samples/s as compiled for it, "
          "%.0f k with the media path forced on (same image): ratio %.3f." % (a / 1e3, b / 1e3, b / a))


if __name__ == "__main__":
    main(sys.argv[1])
