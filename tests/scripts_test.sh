#!/usr/bin/env bash
# Every command the README shows, run as shown or at a small size: the
# testbed examples verbatim (from the README itself), the gallery,
# the benchmark report in quick form (results/bench/README.md's tables),
# experiments/report.py on each study config's --quick folder and on a runs.csv
# written here (figures against hand-worked ones), and the scene generator's
# byte-for-byte check. (The demo, which builds BUILD_DIR, is demo_test.sh.)
# Nothing here writes to BUILD_DIR. Usage: scripts_test.sh SOURCE_DIR BUILD_DIR
set -u
src=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0 fail=0
check() {  # check NAME COMMAND...
  local name=$1; shift
  if "$@" > "$work/log.txt" 2>&1; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL: $name"; tail -5 "$work/log.txt"; fi
}

# The README's testbed examples, verbatim, in a scratch directory (experiment configs as in the repository).
mkdir -p "$work/examples/results"
ln -s "$src/experiments" "$work/examples/experiments"
# (The atlas's --quick command is the atlas_quick_render test, run once for the
# tests that read its folder.)
n=0
while IFS= read -r line; do
  n=$((n + 1))
  [[ $line == "build/testbed --experiment experiments/configs/atlas.toml --quick" ]] && continue
  # At 160 x 120 (the flags after the README's own; its 640 x 480 costs 4x the time and checks nothing more).
  check "README example: $line" bash -c "cd '$work/examples' && ${line/#build\/testbed/$build/testbed} --width 160 --height 120 -q"
done < <(grep -E '^build/testbed ' "$src/README.md")
[[ $n -ge 4 ]] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: only $n README examples found"; }

export TESTBED_BUILD=$build
check gallery bash "$src/experiments/gallery.sh" 1 16 12 "$work/gallery"
[[ $(ls "$work/gallery"/*.png 2>/dev/null | wc -l) -eq 14 ]] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: gallery has $(ls "$work/gallery" | wc -l) files"; }
check bench-report "$src/experiments/bench_report.py" --quick --out "$work/bench"
grep -q 'PT / Embree' "$work/bench/README.md" 2>/dev/null && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: bench README"; }
grep -q '"embree_isa"' "$work/bench/bench.json" 2>/dev/null && grep -q '"cpu_model"' "$work/bench/bench.json" && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: bench.json lacks machine information"; }
grep -q '^testbed_bench, one thread, medians of 2 quick' "$work/bench/README.md" && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: bench README lacks its run line"; }
check media-summary /usr/bin/python3 "$src/experiments/bench/media_summary.py" "$src/results/media/bench.json"

# Each study config in its --quick form, then experiments/report.py on it (FILE: the report
# it writes, as the config's [report] table says; TEXT: a line the report must hold).
report() {  # report CONFIG FILE TEXT [ARGS...]
  local cfg=$1 file=$2 text=$3; shift 3
  check "experiment $cfg" "$build/testbed" --experiment "$src/experiments/configs/$cfg.toml" --quick --out "$work/$cfg" -q
  check "report on $cfg" /usr/bin/python3 "$src/experiments/report.py" "$work/$cfg" "$@"
  grep -qF -- "$text" "$work/$cfg/$file" 2>/dev/null && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: $cfg's $file lacks '$text'"; }
}
check "experiment direct_light" "$build/testbed" --experiment "$src/experiments/configs/direct_light.toml" --quick --out "$work/direct_light" -q
[[ -s $work/direct_light/summary.md ]] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: direct_light wrote no summary.md"; }
report many_lights table.md '| scene | label | spp | s | MSE | MSE not hard | MSE hard | gain (whole) |'
report photon_bias report.md '| pt | '
report photon_equal_time report.md '| pt | '
report photon_media report.md '| pt | '
report vcm_equal_time report.md '### vcm against the better of bdpt and ppm'
report merge_weights report.md '| vcm_all_camis | '
report parts_defaults report.md '| vcm_old | vcm | power | power |'
report mcmc_defaults report.md '| pssmlt_large0.1 |'
report samplers_scene10 samplers_report.md '| pt | sobol |'
report samplers samplers_report.md '## Gains of sobol over independent'
report bdpt_emission report.md '| scene | default x best choice (whole) |' --paired ""
[[ -s $work/bdpt_emission/report.csv ]] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: bdpt_emission wrote no report.csv"; }

# What the report says, on a runs.csv written here (one scene, labels pt and bdpt, two
# repeats, budgets 1 and 2 s), against figures worked by hand:
# - efficiency 1 / (MSE t) at 2 s: pt's repeats 1 / (0.04 x 2) = 12.5 and 1 / (0.02 x 2) = 25,
#   median 18.75; bdpt's 1 / (0.02 x 2) = 25 twice: the ratio bdpt / pt is 25 / 18.75 = 1.33
#   (a ratio of median MSEs would give 0.03 / 0.02 = 1.5);
# - luminaire pixels (luminaire 10 px at MSE 0.1, luminaire_edge 30 px at 0.02): pooled
#   (10 x 0.1 + 30 x 0.02) / 40 = 0.04, and so the hard pool (luminaire, luminaire_edge,
#   specular, caustic; the last two have no pixels);
# - time to relMSE 1e-1 for pt (0.2 at 1 s, 0.05 at 2 s, log-log): 2^0.5 = 1.41 s.
fx=$work/fixture
mkdir -p "$fx"
printf '{"quick": false}\n' > "$fx/experiment.json"
printf '%s\n' 'name = "fixture"' 'scenes = ["scene4.geom"]' 'width = 10' 'height = 10' 'max_bounces = 5' 'repeats = 2' 'seed = 1' \
  '[budget]' 'seconds = [1, 2]' '[reference]' 'integrator = "pt"' 'spp = 16' 'seed = 9' \
  '[[integrators]]' 'label = "pt"' 'integrator = "pt"' '[[integrators]]' 'label = "bdpt"' 'integrator = "bdpt"' \
  '[report]' 'views = ["equal_time", "gains", "targets"]' 'baseline = "pt"' 'targets = [0.1]' > "$fx/experiment.toml"
check "fixture config parses" "$build/testbed" --experiment "$fx/experiment.toml" --status --out "$work/fixture_status"
check "fixture runs.csv" /usr/bin/python3 -c '
import sys
cols = ["scene", "label", "integrator", "params", "repeat", "seed", "budget", "budget_unit", "spp", "time_s", "mse", "rel_mse",
        "bias2", "bias2_lo", "bias2_hi", "mse_indirect", "rel_mse_indirect", "ref_variance", "ref_variance_indirect"]
classes = {"luminaire": (10, 0.1), "luminaire_edge": (30, 0.02), "beside": (0, 0), "specular": (0, 0), "caustic": (0, 0), "rest": (60, None)}
rows = []
for label, runs in (("pt", [(1, 1, 0.08, 0.2), (1, 2, 0.04, 0.05), (2, 1, 0.08, 0.2), (2, 2, 0.02, 0.05)]),
                    ("bdpt", [(1, 1, 0.04, 0.1), (1, 2, 0.02, 0.01), (2, 1, 0.04, 0.1), (2, 2, 0.02, 0.01)])):
    for rep, budget, mse, rel in runs:
        r = dict(scene="scene4", label=label, integrator=label, params="", repeat=rep, seed=1 + rep, budget=budget,
                 budget_unit="s", spp=16 * budget, time_s=budget, mse=mse, rel_mse=rel, bias2="nan", bias2_lo="nan",
                 bias2_hi="nan", mse_indirect=mse, rel_mse_indirect=rel, ref_variance=0, ref_variance_indirect=0)
        for c, (n, m) in classes.items():  # rest makes the classes add up: 100 mse = 1 + 0.6 + 60 mse_rest
            m = (100 * mse - 1.6) / 60 if m is None else m
            r.update({"mse_" + c: m, "rel_mse_" + c: m, "pixels_" + c: n})
        rows.append(r)
keys = cols + [k for k in rows[0] if k not in cols]
with open(sys.argv[1] + "/runs.csv", "w") as f:
    f.write(",".join(keys) + "\n")
    f.writelines(",".join(str(r[k]) for k in keys) + "\n" for r in rows)
' "$fx"
check "report on the fixture" /usr/bin/python3 "$src/experiments/report.py" "$fx"
fixture() {  # fixture WHAT TEXT: the fixture's report.md must hold TEXT
  grep -qF -- "$2" "$fx/report.md" && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: fixture report: $1 (no '$2')"; }
}
fixture "bdpt's efficiency ratio to pt, whole image" '| bdpt | 32 | 2.0 | 0.02 (1.33x'
fixture "the luminaire pixels' MSE" '| pt | 32 | 2.0 | 0.03 (1x (baseline)) | 0.04 (1x (baseline)) |'
fixture "the hard pixels' MSE and the gain (gains view)" '| scene4 | bdpt | 32 | 2.00 | 0.02 | 0.00667 | 0.04 | 1.33x'
fixture "time to relMSE 1e-1" '| scene4 | pt | 1.41 [1.41, 1.41] s |'
check scene-generator python3 "$src/scenes/generate.py" --check

# The 640 x 480 atlas is atlas.toml but for its name, size, threads and ladder
# (the atlas's x the pixel ratio, 44.44): the two cannot drift apart.
check atlas-640-config /usr/bin/python3 -c 'import sys, tomllib
a, b = (tomllib.load(open(f"{sys.argv[1]}/experiments/configs/{n}.toml", "rb")) for n in ("atlas", "atlas_640"))
ratio = 640 * 480 / (96 * 72)
assert (b["width"], b["height"], b["threads"]) == (640, 480, 2), b
assert all(abs(y / (x * ratio) - 1) < 1e-5 for x, y in zip(a["budget"]["seconds"], b["budget"]["seconds"], strict=True))
for k in ("name", "width", "height", "threads", "budget"):
    a.pop(k), b.pop(k)
assert a == b, "atlas_640.toml differs from atlas.toml beyond name, size, threads and ladder"' "$src"
# Its cost from the pilot: the runs of a seconds ladder cost repeats x (largest
# budget + a pass) x threads each; 604 runs of the atlas at 4 s on 2 threads
# are 1.34 CPU-hours plus the last passes, and the 640 x 480 atlas's 44.4x that.
est() { /usr/bin/python3 "$src/experiments/cluster.py" estimate "$src/experiments/configs/$1.toml" --pilot "$src/results/atlas/pilot.md" | sed -n 's/^total: .*(\([0-9.]*\) runs.*/\1/p'; }
r96=$(est atlas) r640=$(est atlas_640)
check estimate-runs awk -v a="$r96" -v b="$r640" 'BEGIN { exit !(a >= 1.33 && a <= 1.37 && b / a > 43.5 && b / a < 45.5) }'

echo "$pass passed, $fail failed"
[[ $fail -eq 0 ]]
