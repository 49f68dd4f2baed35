#!/usr/bin/env bash
# The first README command: set up (apt + Release build), then render the
# default job, scene4 (0.1 m luminaire at radiance 1800) with bdpt, into
# results/demo/ (EXR, PNG preview, JSON sidecar).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
# DEMO_SPP and DEMO_OUT override the defaults; other testbed flags may follow.
"$TESTBED_BUILD/testbed" --integrator bdpt --scene scene4.geom --spp "${DEMO_SPP:-128}" \
  --out "${DEMO_OUT:-$TESTBED_ROOT/results/demo/scene4_bdpt.exr}" "$@"
