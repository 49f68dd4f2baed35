#!/usr/bin/python3
"""Runs testbed_bench (medians of 5 randomly interleaved repetitions) and writes
results/bench/: bench.json (Google Benchmark's own JSON, plus a "machine"
object: CPU model, cores, compiler, the Embree ISA in use) and README.md, the
study's tables: PT rays/s over raw Embree rays/s per scene, bdpt and lt
throughput, and what forcing the specular code onto an all-diffuse scene costs.

Usage: experiments/bench_report.py [--quick] [--out DIR] [--from-json FILE]
  --quick       one short repetition: a smoke test, not a measurement
  --from-json   render nothing: the tables from an existing bench.json
"""
import argparse
import json
import os
import re
import subprocess
import sys

import tbreport as tb

ROOT = tb.ROOT
QUADS = {"scene3": "7 quads", "scene7": "277 quads", "scene10": "27880 quads"}  # scenes/README.md


def embree_isa():
    """The ISA Embree runs: the best target both supported by the CPU and compiled in (its verbose report)."""
    code = ("import ctypes; l = ctypes.CDLL('libembree3.so.3'); l.rtcNewDevice.restype = ctypes.c_void_p; "
            "l.rtcNewDevice(b'verbose=1')")
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    sup = re.search(r"Targets\s*:\s*(.*)\(supported\)", out)
    comp = re.search(r"^\s*(.*)\(compile time enabled\)", out, re.M)
    ver = re.search(r"Embree Ray Tracing Kernels (\S+)", out)
    if not sup or not comp:
        return "unknown"
    both = [t for t in comp.group(1).split() if t in sup.group(1).split()]
    return f"{both[-1] if both else 'unknown'} (Embree {ver.group(1) if ver else '?'}; compiled in: {' '.join(comp.group(1).split())})"


def machine(build):
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    compiler = "unknown"
    try:
        cache = open(os.path.join(build, "CMakeCache.txt")).read()
        cxx = re.search(r"^CMAKE_CXX_COMPILER:\w+=(.*)$", cache, re.M).group(1)
        flags = re.search(r"^CMAKE_BUILD_TYPE:\w+=(.*)$", cache, re.M)
        ver = subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout.splitlines()[0]
        compiler = f"{ver} ({flags.group(1) if flags else '?'})"
    except (OSError, AttributeError, IndexError):
        pass
    return {"cpu_model": cpu, "cores": os.cpu_count(), "compiler": compiler, "embree_isa": embree_isa()}


def tables(data, quick):
    med = {b["run_name"].split("/min_time")[0]: b for b in data["benchmarks"] if b.get("aggregate_name") == "median"}

    def c(name, key):
        return med[name][key]

    m = data.get("machine", {})
    head = (f"testbed_bench, one thread, medians of {'2 quick' if quick else '5'} randomly interleaved repetitions "
            f"({data['context']['date']}; {m.get('cpu_model', '?')}, {m.get('cores', data['context']['num_cpus'])} cores; "
            f"{m.get('compiler', '?')}; Embree ISA {m.get('embree_isa', '?')}). Regenerate: experiments/bench_report.py")
    embree = ["| scene | raw Embree closest-hit rays/s | PT rays/s (closest + shadow) | PT / Embree |", "|---|---|---|---|"]
    for s in ["scene3", "scene7", "scene10"]:
        e, p = c(f"Embree/{s}", "rays_per_s"), c(f"PT/{s}", "rays_per_s")
        embree.append(f"| {s} ({QUADS[s]}) | {e / 1e6:.2f} M | {p / 1e6:.2f} M | {p / e:.2f} |")
    integ = ["| integrator | scene | samples/s | rays/s |", "|---|---|---|---|"]
    for i in ["BDPT", "LT"]:
        for s in ["scene4", "scene7"]:
            integ.append(f"| {i.lower()} | {s} | {c(f'{i}/{s}', 'samples_per_s') / 1e3:.0f} k | {c(f'{i}/{s}', 'rays_per_s') / 1e6:.2f} M |")
    spec = ["| integrator | samples/s, analysed | samples/s, specular forced on | speed-up |", "|---|---|---|---|"]
    for i in ["PT", "BDPT"]:
        a, f = c(f"{i}/scene3", "samples_per_s"), c(f"{i}/scene3_ForcedSpecular", "samples_per_s")
        spec.append(f"| {i.lower()} | {a / 1e3:.0f} k | {f / 1e3:.0f} k | {a / f:.3f} |")
    return head, {"embree": embree, "integrators": integ, "specular": spec}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join(ROOT, "results", "bench"))
    ap.add_argument("--from-json")
    a = ap.parse_args()
    build = tb.build_dir()
    os.makedirs(a.out, exist_ok=True)
    raw = os.path.join(a.out, "bench.json")
    if a.from_json:
        data = json.load(open(a.from_json))
        quick = data.get("machine", {}).get("quick", False)
    else:
        reps = ["--benchmark_repetitions=2", "--benchmark_min_time=0.01"] if a.quick else ["--benchmark_repetitions=5"]
        subprocess.run([tb.executable("testbed_bench"), *reps,
                        "--benchmark_report_aggregates_only=true",
                        "--benchmark_enable_random_interleaving=true", "--benchmark_format=json",
                        "--benchmark_out=" + raw + ".tmp", "--benchmark_out_format=json"],
                       check=True, stdout=subprocess.DEVNULL)
        data = json.load(open(raw + ".tmp"))
        data["machine"] = {**machine(build), "quick": a.quick}
        tb.write_text(raw, json.dumps(data, indent=2))
        quick = a.quick
    head, blocks = tables(data, quick)
    lines = ["# Throughput", "", head, "", "Rays per second, PT against raw Embree:", "", *blocks["embree"], "",
             "BDPT and LT:", "", *blocks["integrators"], "",
             "What skipping the specular code saves on all-diffuse scene3 (same image, bit for bit):", "", *blocks["specular"]]
    tb.write_report(os.path.join(a.out, "README.md"), lines)


if __name__ == "__main__":
    sys.exit(main())
