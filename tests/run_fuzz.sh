#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang, -fsanitize=fuzzer,address,
# undefined) in their own small build and runs each for a fixed number of
# executions from a seed corpus, after replaying every saved regression input.
# Any crash, sanitizer report, leak, timeout (10 s per input) or
# out-of-memory (2 GB RSS, 512 MB per allocation) fails the run; the input is
# kept under BUILD/artifacts/.
#
#   tests/run_fuzz.sh                          # 3000 executions per target (the ctest smoke run)
#   tests/run_fuzz.sh --runs 1000000 --out results/fuzz   # the long run; writes summary.md there
#
# Options: --runs N, --build DIR (default build-fuzz/), --out DIR, --targets "a b".
# Seeds: scenes/*.geom and *.quad up to 8 KB and every line the parser tests
# feed to expectBadLine (fuzz_scene); small clouds of several shapes
# (fuzz_cloud); EXRs written by make_exr_seeds in several layouts (fuzz_exr);
# experiments/configs/*.toml and the configs in the config tests (fuzz_config).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
runs=3000 build=$root/build-fuzz out="" targets="fuzz_scene fuzz_cloud fuzz_exr fuzz_config"
while (($#)); do
  case $1 in
    --runs) runs=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --targets) targets=$2; shift 2 ;;
    *) echo "run_fuzz.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
command -v clang++ >/dev/null || { echo "run_fuzz.sh: clang++ not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 1; }

CXX=clang++ cmake -S "$root/tests/fuzz" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j2 >/dev/null

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/fuzz_scene" "$work/fuzz_cloud" "$work/fuzz_exr" "$work/fuzz_config" "$build/artifacts"

# Seed corpora (written fresh each run, so the committed tree is never touched).
find "$root/scenes" -maxdepth 1 \( -name '*.geom' -o -name '*.quad' \) -size -8k -exec cp {} "$work/fuzz_scene/" \;
python3 - "$root/tests/parser_test.cpp" "$work/fuzz_scene" <<'PY'
import re, sys, codecs
src = open(sys.argv[1]).read()
for i, m in enumerate(re.finditer(r'expectBadLine\(\s*"((?:[^"\\]|\\.)*)"', src)):
    line = codecs.decode(m.group(1), 'unicode_escape')
    open(f"{sys.argv[2]}/bad_line_{i:03d}.geom", "w").write("q -1 0 -1  -1 0 1  1 0 1  1 0 -1  d 0.5\n" + line + "\n")
PY
python3 - "$work/fuzz_cloud" <<'PY'
import struct, sys
for nx, ny, nz in [(1, 1, 1), (2, 2, 2), (3, 2, 4), (4, 4, 4), (8, 8, 8)]:
    data = bytes((x * 37 + y * 11 + z * 5) % 256 for z in range(nz) for y in range(ny) for x in range(nx))
    open(f"{sys.argv[1]}/cloud_{nx}x{ny}x{nz}", "wb").write(struct.pack("<3I", nx, ny, nz) + data)
open(f"{sys.argv[1]}/header_only", "wb").write(struct.pack("<3I", 64, 64, 64))
PY
"$build/make_exr_seeds" "$work/fuzz_exr"
cp "$root"/experiments/configs/*.toml "$work/fuzz_config/"
python3 - "$root/tests/experiment_config_test.cpp" "$work/fuzz_config" <<'PY'
import re, sys
for i, m in enumerate(re.finditer(r'R"\((.*?)\)"', open(sys.argv[1]).read(), re.S)):
    open(f"{sys.argv[2]}/test_{i:02d}.toml", "w").write(m.group(1))
PY

declare -A maxlen=([fuzz_scene]=8192 [fuzz_cloud]=4096 [fuzz_exr]=4096 [fuzz_config]=8192)
status=0
rows=()
for t in $targets; do
  log=$work/$t.log
  # Saved inputs that once crashed or exhausted memory must now pass.
  reg=$root/tests/fuzz/regressions/${t#fuzz_}
  if compgen -G "$reg/*" >/dev/null; then
    if ! "$build/$t" -rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10 "$reg"/* > "$work/$t.reg.log" 2>&1; then
      echo "FAIL: $t regression inputs"; tail -30 "$work/$t.reg.log"; status=1
    fi
  fi
  start=$(date +%s.%N)
  if "$build/$t" -runs="$runs" -seed=1 -max_len="${maxlen[$t]}" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=512 \
       -print_final_stats=1 -artifact_prefix="$build/artifacts/$t-" "$work/$t" > "$log" 2>&1; then
    result=pass
  else
    result=FAIL status=1
    echo "FAIL: $t"; grep -E 'ERROR|SUMMARY|artifact' "$log" | head -10
  fi
  secs=$(python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$start" "$(date +%s.%N)")
  done_line=$(grep -E '^Done [0-9]+ runs' "$log" | tail -1 || true)
  execs=$(sed -E 's/^Done ([0-9]+) runs.*/\1/' <<<"$done_line")
  cov=$(grep -E '#[0-9]+.*DONE' "$log" | tail -1 | sed -E 's/.*cov: ([0-9]+) ft: ([0-9]+) corp: ([0-9]+)\/([^ ]+).*/\1 edges, \2 features, corpus \3 inputs (\4)/' || true)
  peak=$(grep -E 'stat::peak_rss_mb' "$log" | awk '{print $2}' || true)
  echo "$t: ${execs:-0} executions in $secs s, $result; ${cov:-no stats}; peak RSS ${peak:-?} MB"
  rows+=("| $t | ${execs:-0} | $secs | ${cov:-} | ${peak:-} | $result |")
done

if [[ -n $out ]]; then
  # One row file per target, so that a run of some targets (--targets) updates
  # their rows and keeps the others'; summary.md is rebuilt from all of them.
  mkdir -p "$out/rows"
  rev=$(git -C "$root" rev-parse --short=12 HEAD)$(git -C "$root" diff --quiet HEAD -- core experiments tests || echo -dirty)
  for r in "${rows[@]}"; do
    t=$(awk -F'|' '{gsub(/ /, "", $2); print $2}' <<<"$r")
    echo "$r $(date -u +%Y-%m-%d) | $rev |" > "$out/rows/$t.md"
  done
  {
    echo "# Fuzzing runs"
    echo
    echo "Command: \`tests/run_fuzz.sh --runs $runs --out ${out#$root/}\` (one process per target, \`-seed=1\`),"
    echo "$(clang++ --version | head -1), \`-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined\`;"
    echo "limits per input: 10 s, 2 GB RSS, 512 MB per allocation."
    echo
    echo "| target | executions | seconds | coverage at the end | peak RSS MB | result | date | revision |"
    echo "|---|---|---|---|---|---|---|---|"
    cat "$out"/rows/*.md
  } > "$out/summary.md"
  echo "wrote $out/summary.md"
fi
exit $status
