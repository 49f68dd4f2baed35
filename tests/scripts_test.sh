#!/usr/bin/env bash
# Every command the README shows, run as shown or at a small size: the
# testbed examples verbatim (from the README itself), the demo, the gallery,
# the benchmark report in quick form (the README's benchmark tables regenerated from its JSON), and the scene
# generator's byte-for-byte check. Usage: scripts_test.sh SOURCE_DIR BUILD_DIR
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
n=0
while IFS= read -r line; do
  n=$((n + 1))
  check "README example: $line" bash -c "cd '$work/examples' && ${line/#build\/testbed/$build/testbed} -q"
done < <(grep -E '^build/testbed ' "$src/README.md")
[[ $n -ge 4 ]] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: only $n README examples found"; }

export TESTBED_BUILD=$build
check demo env DEMO_SPP=1 DEMO_OUT="$work/demo/d.exr" bash "$src/experiments/run_demo.sh" --width 32 --height 24 -q
[[ -s $work/demo/d.exr && -s $work/demo/d.png && -s $work/demo/d.json ]] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: demo files"; }
check gallery bash "$src/experiments/gallery.sh" 1 16 12 "$work/gallery"
[[ $(ls "$work/gallery"/*.png 2>/dev/null | wc -l) -eq 14 ]] && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: gallery has $(ls "$work/gallery" | wc -l) files"; }
cp "$src/README.md" "$work/README.md"
check bench-report "$src/experiments/bench_report.py" --quick --out "$work/bench" --readme "$work/README.md"
grep -q 'PT / Embree' "$work/bench/summary.md" 2>/dev/null && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: bench summary"; }
grep -q '"embree_isa"' "$work/bench/bench.json" 2>/dev/null && grep -q '"cpu_model"' "$work/bench/bench.json" && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: bench.json lacks machine information"; }
grep -q '^This run: testbed_bench, one thread, medians of 2 quick' "$work/README.md" && pass=$((pass + 1)) || { fail=$((fail + 1)); echo "FAIL: README bench tables not regenerated"; }
check scene-generator python3 "$src/scenes/generate.py" --check

echo "$pass passed, $fail failed"
[[ $fail -eq 0 ]]
