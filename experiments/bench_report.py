#!/usr/bin/python3
"""Runs testbed_bench (medians of 5 repetitions) and writes results/bench/:
bench.json (Google Benchmark's own output) and summary.md, with the ratios the
README quotes: PT rays/s over raw Embree rays/s per scene, and what forcing the
specular code onto an all-diffuse scene costs.
Usage: experiments/bench_report.py [--quick] [--out DIR]   (--quick: one short
repetition, a smoke test, not a measurement)
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "bench"))
    a = ap.parse_args()
    build = os.environ.get("TESTBED_BUILD", os.path.join(ROOT, "build"))
    out = a.out
    os.makedirs(out, exist_ok=True)
    raw = os.path.join(out, "bench.json")
    reps = ["--benchmark_repetitions=2", "--benchmark_min_time=0.01"] if a.quick else ["--benchmark_repetitions=5"]
    subprocess.run([os.path.join(build, "testbed_bench"), *reps,
                    "--benchmark_report_aggregates_only=true",
                    "--benchmark_enable_random_interleaving=true", "--benchmark_format=json",
                    "--benchmark_out=" + raw + ".tmp", "--benchmark_out_format=json"],
                   check=True, stdout=subprocess.DEVNULL)
    os.replace(raw + ".tmp", raw)
    data = json.load(open(raw))
    med = {b["run_name"].split("/min_time")[0]: b for b in data["benchmarks"] if b.get("aggregate_name") == "median"}

    def c(name, key):
        return med[name][key]

    lines = [f"testbed_bench, one thread, medians of {'2 quick' if a.quick else '5'} randomly interleaved repetitions ({data['context']['date']}, "
             f"{data['context']['num_cpus']} CPUs). Regenerate: experiments/bench_report.py", "",
             "| scene | raw Embree closest-hit rays/s | PT rays/s (closest + shadow) | PT / Embree | PT samples/s |",
             "|---|---|---|---|---|"]
    for s in ["scene3", "scene7", "scene10"]:
        e, p = c(f"Embree/{s}", "rays_per_s"), c(f"PT/{s}", "rays_per_s")
        lines.append(f"| {s} | {e / 1e6:.2f} M | {p / 1e6:.2f} M | {p / e:.2f} | {c(f'PT/{s}', 'samples_per_s') / 1e3:.0f} k |")
    lines += ["", "| integrator | scene | samples/s | rays/s |", "|---|---|---|---|"]
    for i in ["BDPT", "LT"]:
        for s in ["scene4", "scene7"]:
            lines.append(f"| {i.lower()} | {s} | {c(f'{i}/{s}', 'samples_per_s') / 1e3:.0f} k | {c(f'{i}/{s}', 'rays_per_s') / 1e6:.2f} M |")
    lines += ["", "What skipping the specular code saves on all-diffuse scene3 (same image, bit for bit):", "",
              "| integrator | samples/s, analysed | samples/s, specular forced on | speed-up |", "|---|---|---|---|"]
    for i in ["PT", "BDPT"]:
        a, f = c(f"{i}/scene3", "samples_per_s"), c(f"{i}/scene3_ForcedSpecular", "samples_per_s")
        lines.append(f"| {i.lower()} | {a / 1e3:.0f} k | {f / 1e3:.0f} k | {a / f:.3f} |")
    md = os.path.join(out, "summary.md")
    with open(md + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(md + ".tmp", md)
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
