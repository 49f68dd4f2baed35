#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (gcc, -fsanitize=address,undefined -fno-sanitize-recover=undefined), in its
# own build directory. Passes only if every test passes AND no sanitizer wrote
# a report: reports go to files (log_path), so a report inside a test that
# expects a failing command (the CLI error cases) is not hidden by that
# test's own exit status.
#
#   tests/run_sanitized.sh            # build build-asan/ and run ctest -j2
#   tests/run_sanitized.sh -R Parser  # extra arguments go to ctest
#
# Environment: ASAN_BUILD (default build-asan/), JOBS (default 2).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${ASAN_BUILD:-$root/build-asan}
jobs=${JOBS:-2}
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# Release, as experiments/setup.sh configures: the scripts test runs the demo,
# whose set-up step re-runs cmake on this build dir and would otherwise
# switch it to Release and rebuild everything inside the test.
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS="$flags -g" \
  -DCMAKE_EXE_LINKER_FLAGS="$flags" >/dev/null
cmake --build "$build" -j"$jobs"

reports=$build/sanitizer-reports
rm -rf "$reports"
mkdir -p "$reports"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:log_path=$reports/asan:suppressions=$root/tests/sanitizer/asan.supp"
export LSAN_OPTIONS="suppressions=$root/tests/sanitizer/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:log_path=$reports/ubsan"
status=0
# fuzz_smoke is left out: its targets are an ASan + UBSan build already
# (clang), and they run in the normal suite.
(cd "$build" && ctest --output-on-failure -j"$jobs" -E '^fuzz_smoke$' "$@") || status=1
if compgen -G "$reports/*" >/dev/null; then
  echo "run_sanitized.sh: sanitizer reports:" >&2
  for f in "$reports"/*; do echo "== $f" >&2; head -40 "$f" >&2; done
  status=1
else
  echo "run_sanitized.sh: no sanitizer report"
fi
exit $status
