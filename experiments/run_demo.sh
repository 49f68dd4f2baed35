#!/usr/bin/env bash
# The first README command: set up (apt + Release build), then render the
# default job, scene4 (0.1 m luminaire at radiance 1800) with bdpt, into
# results/demo/ (EXR, PNG preview, JSON sidecar).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
"$TESTBED_BUILD/testbed" --integrator bdpt --scene scene4.geom --spp 128 \
  --out "$TESTBED_ROOT/results/demo/scene4_bdpt.exr" "$@"
