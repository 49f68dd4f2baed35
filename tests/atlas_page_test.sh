#!/bin/bash
# The atlas page (experiments/atlas_page.py) end to end: the atlas's --quick
# variant, report.py's atlas view writing index.html, then the page opened in
# headless Chromium from file://. From the DOM it leaves (its self-check, its
# pixel readout, its table): every scene and label of runs.csv listed, every
# image it references loaded, one pixel's values for every label equal to those
# computed here from the EXRs within the encoding's stated precision, and the
# per-class table equal to runs.csv's medians. A screenshot is written to
# OUT_DIR/atlas_page.png. Rungs are left out to keep the size limit, and past
# it the generator fails loudly.
# Usage: atlas_page_test.sh SOURCE_DIR PATH/TO/testbed OUT_DIR [RENDERED]
# (RENDERED: a folder the atlas's --quick command wrote, copied instead of rendering again.)
set -u
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"
src=$(realpath "$1") TB=$(realpath "$2") out=$(realpath "$3") rendered=${4:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
py=/usr/bin/python3
# table_check DOM BUDGET: the page's per-class table (scene5 at BUDGET) holds, for every label and
# class of runs.csv, the median relMSE over the repeats (the manifest keeps 4 digits).
table_check() {
  $py - "$src" "$work/atlas" "$1" "$2" <<'EOF'
import math, os, re, statistics, sys
sys.path.insert(0, os.path.join(sys.argv[1], "experiments"))
import tbreport as tb
rows = [r for r in tb.read_runs(sys.argv[2]) if r["scene"] == "scene5" and r["budget"] == float(sys.argv[4])]
cells = {(m[1], m[2]): (float(m[3]), float(m[4])) for m in re.finditer(
    r'data-label="([^"]+)" data-class="([^"]+)" data-budget="([^"]+)" data-median="([^"]+)"', open(sys.argv[3]).read())}
bad = n = 0
for l in tb.ordered(r["label"] for r in rows):
    for c in ["image"] + [c for c in tb.CLASSES if rows[0]["pixels_" + c] > 0]:
        want = statistics.median(r["rel_mse" if c == "image" else "rel_mse_" + c] for r in rows if r["label"] == l)
        got = cells.get((l, c))
        n += 1
        if not got or got[0] != float(sys.argv[4]) or not math.isclose(got[1], want, rel_tol=5e-4):
            print(f"FAIL: table {l} {c} at {sys.argv[4]}: page {got}, runs.csv {want}"); bad += 1
print(f"table at {sys.argv[4]}: {n - bad} of {n} cells equal runs.csv's medians")
sys.exit(1 if bad else 0)
EOF
}
atlas_quick "$work/atlas" "$src" "$TB" "$rendered"
$py "$src/experiments/report.py" "$work/atlas" > "$work/report.log" 2>&1
check test $? -eq 0
check grep -q "wrote $work/atlas/index.html" "$work/report.log"
check test -s "$work/atlas/page/atlas.js"

# What the page must show, from runs.csv and the EXRs (tbreport's reader): the scenes and labels,
# and at one pixel of scene5 (the median-error pixel of pt at the last budget, repeat 1) each label's
# value I and relative squared error (I - R)^2 / (R^2 + 0.01).
$py - "$src" "$work/atlas" > "$work/expected.txt" <<'EOF'
import os, sys
import numpy as np
sys.path.insert(0, os.path.join(sys.argv[1], "experiments"))
import tbreport as tb
d = sys.argv[2]
rows = tb.read_runs(d)
scenes = tb.ordered(r["scene"] for r in rows)
print("scenes: " + " ".join(scenes))
for s in scenes:
    print(f"labels {s}: " + " ".join(tb.ordered(r["label"] for r in rows if r["scene"] == s)))
last, rep = max(r["budget"] for r in rows), min(r["repeat"] for r in rows)
sel = {r["label"]: r for r in rows if r["scene"] == "scene5" and r["budget"] == last and r["repeat"] == rep}
exr = lambda rel: (lambda v, w, h: np.asarray(v, dtype=np.float64).reshape(h, w))(*tb.read_exr(os.path.normpath(os.path.join(d, rel))))
R = exr(sel["pt"]["reference"])
e = (exr(sel["pt"]["image"]) - R) ** 2 / (R ** 2 + 0.01)
i = int(np.argsort(e.ravel())[e.size // 2])
y, x = divmod(i, R.shape[1])
mask = tb.read_classes(d, "scene5")[0]
print(f"pixel {x} {y} {last:g} {tb.CLASSES[mask[i]]}")
print(f"label reference {R[y, x]!r} nan")
for l, r in sel.items():
    I = exr(r["image"])[y, x]
    print(f"label {l} {I!r} {(I - R[y, x]) ** 2 / (R[y, x] ** 2 + 0.01)!r}")
EOF
check test $? -eq 0
read -r _ px py_ budget cls < <(grep '^pixel' "$work/expected.txt")
url="file://$work/atlas/index.html#scene=scene5&budget=$budget&px=$px,$py_"
# Its own profile folder, not ~/.config/chromium: runs side by side share nothing.
chrome=(chromium --headless --no-sandbox --disable-gpu --virtual-time-budget=10000 --user-data-dir="$work/chromium-profile")
"${chrome[@]}" --dump-dom "$url" > "$work/dom.html" 2> "$work/chromium.log"
check test -s "$work/dom.html"
check grep -q '^status ok' "$work/dom.html"
check grep -q '^images loaded 23 of 23 (failed 0)' "$work/dom.html"  # 2 references, 11 + 10 labels
while read -r line; do
  check grep -qF "$line" "$work/dom.html"
done < <(grep -E '^(scenes|labels) ' "$work/expected.txt" | sed 's/^labels .*/& (decoded: /')
check grep -qF "($px, $py_), class $cls," "$work/dom.html"
check table_check "$work/dom.html" "$budget"

# The readout's values against the EXRs': the error exact to a factor 10^(+-step) (the code's step of
# log10 |d| is half that in log10 d^2, and the page decodes a step's centre); the value to
# (10^(step/2) - 1) |d| sqrt(R_h^2 + 0.01), R_h the reference in half precision, as the page holds it.
$py - "$work/expected.txt" "$work/dom.html" "$work/atlas/page/atlas.js" <<'EOF'
import json, math, re, sys
import numpy as np
exp = {}
for line in open(sys.argv[1]):
    f = line.split()
    if f[0] == "label":
        exp[f[1]] = (float(f[2]), float(f[3]))
dom = open(sys.argv[2]).read()
code = json.loads(re.search(r"var ATLAS = (\{.*\});", open(sys.argv[3]).read()).group(1))["code"]
step, lmin = code["step"], code["lmin"]
shown = {m.group(1): (float(m.group(2)), m.group(3)) for m in
         re.finditer(r'<tr data-label="([^"]+)" data-x="\d+" data-y="\d+" data-i="([^"]*)" data-e="([^"]*)">', dom)}
bad = 0
R = exp["reference"][0]
Rh = float(np.float16(R))
g = math.sqrt(Rh * Rh + 0.01)
for l, (I, e) in exp.items():
    if l not in shown:
        print(f"FAIL: the readout has no row for {l}"); bad += 1; continue
    pi, pe = shown[l]
    if l == "reference":
        ok = abs(pi - Rh) <= 1e-7 * max(1.0, abs(Rh))
        print(f"{l}: page {pi!r}, EXR {R!r} (half {Rh!r}) {'ok' if ok else 'FAIL'}"); bad += not ok; continue
    pe = float(pe)
    d = (I - R) / math.sqrt(R * R + 0.01)
    if e < 10 ** (2 * lmin):
        ok_e = pe == 0
    else:
        ok_e = pe > 0 and abs(math.log10(pe) - math.log10(e)) <= step * (1 + 1e-9)
    ok_i = abs(pi - (Rh + d * g)) <= (10 ** (step / 2) - 1) * abs(d) * g * (1 + 1e-6) + 1e-7
    print(f"{l}: e page {pe:.6g}, EXR {e:.6g}; I page {pi:.6g}, EXR {I:.6g} {'ok' if ok_e and ok_i else 'FAIL'}")
    bad += (not ok_e) + (not ok_i)
sys.exit(1 if bad else 0)
EOF
check test $? -eq 0

"${chrome[@]}" --window-size=1300,1700 --screenshot="$out/atlas_page.png" "$url&ev=1" >> "$work/chromium.log" 2>&1
check test -s "$out/atlas_page.png"
echo "screenshot: $out/atlas_page.png"
# Just under the size of every rung, the page shows the first and the last and says so; far
# under it, the generator stops and says why.
total=$(sed -n 's|^wrote .*/page/: \([0-9.]*\) MB.*|\1|p' "$work/report.log")
$py "$src/experiments/atlas_page.py" "$work/atlas" --max-mb "$($py -c "print($total * 0.95)")" > "$work/thin.log" 2>&1
check test $? -eq 0
check grep -q 'rungs shown 2 of 3' "$work/thin.log"
"${chrome[@]}" --dump-dom "file://$work/atlas/index.html#scene=scene5&budget=4" > "$work/thin.html" 2>> "$work/chromium.log"
check grep -q '^rungs shown 1 4$' "$work/thin.html"
check grep -q '2 of the 3 rungs shown (1 spp, 4 spp)' "$work/thin.html"
check grep -q '^status ok' "$work/thin.html"
check table_check "$work/thin.html" 4
$py "$src/experiments/atlas_page.py" "$work/atlas" --max-mb 0.01 > "$work/limit.log" 2>&1
check test $? -ne 0
check grep -q 'over the 0.01 MB limit' "$work/limit.log"
summary
