#!/usr/bin/env bash
# The README's first command, experiments/run_demo.sh, at a small size: its
# set-up (packages, then cmake configure and build of BUILD_DIR, the build
# the other tests run from) and the render, with its EXR, PNG and JSON.
# Apart from scripts_test.sh and RUN_SERIAL in ctest because the set-up
# re-configures and builds BUILD_DIR: nothing else may run from it meanwhile.
# Usage: demo_test.sh SOURCE_DIR BUILD_DIR
set -u
src=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export TESTBED_BUILD=$build
if ! env DEMO_SPP=1 DEMO_OUT="$work/demo/d.exr" bash "$src/experiments/run_demo.sh" --width 32 --height 24 -q > "$work/log.txt" 2>&1; then
  echo "FAIL: demo"; tail -5 "$work/log.txt"; exit 1
fi
[[ -s $work/demo/d.exr && -s $work/demo/d.png && -s $work/demo/d.json ]] || { echo "FAIL: demo files"; exit 1; }
echo "demo: passed"
