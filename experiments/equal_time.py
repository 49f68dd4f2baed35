#!/usr/bin/python3
"""Quick equal-time comparison of pt, bdpt and lt on scene4 and scene7.

For each scene: a long bdpt reference (independent seed), then each integrator
for the same wall time with several seeds; RMSE against the reference. Writes
results/equal_time/equal_time.csv and summary.md. The reference's own noise
adds var_ref to every MSE (it is rendered with ~20x the samples of the
equal-time runs, so it inflates RMSE by a few percent at most).

Usage: experiments/equal_time.py [--seconds 5] [--ref-seconds 120] [--seeds 3]
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(tb, args):
    subprocess.run([tb, "-q", *args], check=True, stdout=subprocess.DEVNULL)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--ref-seconds", type=float, default=120.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--width", type=int, default=160)
    ap.add_argument("--height", type=int, default=120)
    ap.add_argument("--scenes", nargs="+", default=["scene4.geom", "scene7.geom"])
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "equal_time"))
    ap.add_argument("--build", default=os.environ.get("TESTBED_BUILD", os.path.join(ROOT, "build")))
    ap.add_argument("--plot-only", action="store_true", help="redraw equal_time.png from the CSV, render nothing")
    a = ap.parse_args()
    if a.plot_only:
        plot(os.path.join(a.out, "equal_time.csv"), os.path.join(a.out, "equal_time.png"))
        return
    tb = os.path.join(a.build, "testbed")
    os.makedirs(a.out, exist_ok=True)
    size = ["--width", str(a.width), "--height", str(a.height)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for scene in a.scenes:
            stem = scene.split(".")[0]
            ref = os.path.join(a.out, f"{stem}_reference.exr")
            run(tb, ["--integrator", "bdpt", "--scene", scene, "--time", str(a.ref_seconds), "--seed", "1000", *size, "--out", ref])
            ref_spp = json.load(open(ref[:-4] + ".json"))["spp"]
            print(f"{scene}: reference bdpt {ref_spp} spp in {a.ref_seconds} s", file=sys.stderr)
            for integ in ["pt", "bdpt", "lt"]:
                for seed in range(1, a.seeds + 1):
                    out = os.path.join(tmp, f"{stem}_{integ}_{seed}.exr")
                    run(tb, ["--integrator", integ, "--scene", scene, "--time", str(a.seconds), "--seed", str(seed),
                             *size, "--reference", ref, "--out", out])
                    j = json.load(open(out[:-4] + ".json"))
                    rows.append({"scene": stem, "integrator": integ, "seed": seed, "seconds": round(j["wall_time_s"], 3),
                                 "spp": j["spp"], "rmse": j["reference"]["rmse"], "rel_rmse": j["reference"]["rel_rmse"],
                                 "rmse_indirect": j["reference"]["rmse_indirect"],
                                 "reference_spp": ref_spp})
                    print(f"  {integ} seed {seed}: {j['spp']} spp, rmse {j['reference']['rmse']:.5g}", file=sys.stderr)
    csv_path = os.path.join(a.out, "equal_time.csv")
    with open(csv_path + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    os.replace(csv_path + ".tmp", csv_path)
    lines = [f"Equal time: {a.seconds:g} s per run, {a.width}x{a.height}, median of {a.seeds} seeds; "
             f"reference bdpt {a.ref_seconds:g} s (seed 1000). Regenerate: experiments/equal_time.py", "",
             "RMSE counts every pixel; RMSE, indirect leaves out the pixels that see a luminaire directly "
             "(their antialiased edge dominates the total).", "",
             "| scene | integrator | spp reached | RMSE | relative RMSE | RMSE / best | RMSE, indirect | indirect / best |",
             "|---|---|---|---|---|---|---|---|"]
    for scene in sorted({r["scene"] for r in rows}):
        med = {}
        for integ in ["pt", "bdpt", "lt"]:
            rs = [r for r in rows if r["scene"] == scene and r["integrator"] == integ]
            med[integ] = (statistics.median(r["spp"] for r in rs), statistics.median(r["rmse"] for r in rs),
                          statistics.median(r["rel_rmse"] for r in rs), statistics.median(r["rmse_indirect"] for r in rs))
        best = min(v[1] for v in med.values())
        besti = min(v[3] for v in med.values())
        for integ, (spp, rmse, rel, ind) in med.items():
            lines.append(f"| {scene} | {integ} | {spp:g} | {rmse:.4g} | {rel:.4g} | {rmse / best:.2f} | {ind:.4g} | {ind / besti:.2f} |")
    md = os.path.join(a.out, "summary.md")
    with open(md + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(md + ".tmp", md)
    print("\n".join(lines))
    plot(csv_path, os.path.join(a.out, "equal_time.png"))


def plot(csv_path, png_path):
    """Bar chart of median RMSE, whole image and indirect, log scale."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not available: no plot", file=sys.stderr)
        return
    rows = list(csv.DictReader(open(csv_path)))
    scenes = sorted({r["scene"] for r in rows})
    integs = ["pt", "bdpt", "lt"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, key, title in [(axes[0], "rmse", "RMSE, whole image"), (axes[1], "rmse_indirect", "RMSE, away from the luminaire")]:
        for k, integ in enumerate(integs):
            vals = [statistics.median(float(r[key]) for r in rows if r["scene"] == sc and r["integrator"] == integ)
                    for sc in scenes]
            ax.bar([x + (k - 1) * 0.27 for x in range(len(scenes))], vals, width=0.27, label=integ)
        ax.set_yscale("log")
        ax.set_xticks(range(len(scenes)), scenes)
        ax.set_title(title)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend()
    secs = rows[0]["seconds"]
    fig.suptitle(f"Equal time (~{float(secs):.0f} s per run), median of seeds; lower is better")
    fig.tight_layout()
    fig.savefig(png_path + ".tmp.png", dpi=100)
    os.replace(png_path + ".tmp.png", png_path)


if __name__ == "__main__":
    main()
