#!/usr/bin/env bash
# Regenerates results/gallery/: every seed scene in the default view (bdpt; the
# cloud scenes with pt, which handles media,
# 320x240, scene0 with 18 levels of reflection as in the seed's images, the
# rest with 5), PNG previews with white = 1 and gamma 1, plus JSON sidecars.
# Usage: experiments/gallery.sh [SPP [WIDTH HEIGHT [OUTDIR]]]  (needs a Release build in build/)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
tb=${TESTBED_BUILD:-$root/build}/testbed
spp=${1:-64}
width=${2:-320}
height=${3:-240}
out=${4:-$root/results/gallery}
mkdir -p "$out"
for i in $(seq 0 10); do
  bounces=5
  [[ $i -eq 0 ]] && bounces=18
  "$tb" -q --integrator bdpt --scene scene$i.geom --spp "$spp" --width "$width" --height "$height" \
    --max-bounces $bounces --out "$out/scene$i.exr" | sed -n 's/^time */scene'"$i"': /p'
  rm -f "$out/scene$i.exr"  # the PNG and JSON are the gallery; EXRs are regenerated on demand
done
# The cloud scenes (participating media): pt, since bdpt does not handle participating media.
for c in cloud cloud64 cloud_small; do
  "$tb" -q --integrator pt --scene $c.geom --spp "$spp" --width "$width" --height "$height" \
    --out "$out/$c.exr" | sed -n 's/^time */'"$c"': /p'
  rm -f "$out/$c.exr"
done
