#!/usr/bin/env bash
# The second README command: set up (apt + Release build), then run the whole
# suite through ctest. Extra arguments go to ctest (e.g. -R Furnace).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/../experiments/setup.sh"
cd "$TESTBED_BUILD"
ctest --output-on-failure -j2 "$@"
