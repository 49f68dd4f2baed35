#!/usr/bin/python3
"""The module's overhead against the CLI: the same render through
testbed.render and through `build/testbed` (a subprocess), wall time, median
of N runs; writes the table into results/python/README.md (between its
markers) and prints it.

    /usr/bin/python3 experiments/python/overhead.py [--runs 5] [--readme results/python/README.md]

CLI: the whole process (start, scene, render, EXR + PNG + JSON). Module, by
name: render() from a scene name with out= (the same files). Module, Scene:
render() of a Scene loaded once, no files (what a notebook loop does).
"""
import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.environ.get("TESTBED_BUILD", os.path.join(ROOT, "build"))
sys.path.insert(0, os.path.join(BUILD, "python"))
import testbed  # noqa: E402

CASES = [  # scene, integrator, spp, width, height
    ("scene4", "pt", 1, 8, 8),
    ("scene4", "pt", 1, 64, 48),
    ("scene4", "pt", 64, 640, 480),
    ("scene7", "bdpt", 4, 320, 240),
]
BEGIN, END = "<!-- overhead table: begin -->", "<!-- overhead table: end -->"


def median_time(f, runs):
    ts = []
    for _ in range(runs):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--readme", default=os.path.join(ROOT, "results", "python", "README.md"))
    a = ap.parse_args()
    load = os.getloadavg()[0]
    tmp = tempfile.mkdtemp()
    out = os.path.join(tmp, "x.exr")
    rows = ["| render | CLI (s) | module, by name, same files (s) | module, loaded Scene (s) | module / CLI |",
            "|---|---:|---:|---:|---:|"]
    for scene, integ, spp, w, h in CASES:
        args = dict(integrator=integ, spp=spp, width=w, height=h)
        cmd = [os.path.join(BUILD, "testbed"), "-q", "--scene", scene, "--integrator", integ, "--spp", str(spp),
               "--width", str(w), "--height", str(h), "--out", out]
        loaded = testbed.load_scene(scene)
        testbed.render(loaded, **args)  # warm: page cache, first-touch of the module
        t_cli = median_time(lambda: subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL), a.runs)
        t_name = median_time(lambda: testbed.render(scene, out=out, **args), a.runs)
        t_scene = median_time(lambda: testbed.render(loaded, **args), a.runs)
        rows.append(f"| {scene} {integ} {w}x{h} {spp} spp | {t_cli:.3f} | {t_name:.3f} | {t_scene:.3f} | {t_name / t_cli:.2f} |")
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.machine())
    table = ("\n".join(rows) + f"\n\nMedian of {a.runs}, one run, {os.cpu_count()} cores ({cpu}), all threads; "
             f"load average {load:.1f} at the start (above 0: other work shared the cores).\n")
    print(table)
    if a.readme:
        text = open(a.readme).read()
        i, j = text.index(BEGIN) + len(BEGIN), text.index(END)
        with open(a.readme + ".tmp", "w") as f:
            f.write(text[:i] + "\n" + table + text[j:])
        os.replace(a.readme + ".tmp", a.readme)


if __name__ == "__main__":
    main()
