#!/bin/bash
# The atlas's --quick variant end to end (CI's check that the main study still
# runs): its references (pt combined with bdpt, in batches; on the cloud
# with lt too), every label's runs, runs.csv with the bias^2 interval, precision.csv,
# then report.py's atlas view (report.md, the overview, the Parts table).
# Well under a minute.
# Usage: atlas_quick_test.sh SOURCE_DIR PATH/TO/testbed [RENDERED]
# (RENDERED: a folder the same command wrote, which is copied instead of rendering again.)
set -u
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"
src=$(realpath "$1") TB=$(realpath "$2") rendered=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
start=$(date +%s)
atlas_quick "$work/atlas" "$src" "$TB" "$rendered"
# 11 labels on scene5, 4 on the cloud (pssmlt too), 3 repeats, 3 budgets: one row each, plus the header.
check test "$(wc -l < "$work/atlas/runs.csv")" -eq $(( (11 + 10) * 3 * 3 + 1 ))
check grep -q '"integrator": "bdpt"' "$work/atlas/references/scene5.json"  # the combination's second estimator
check test "$(ls "$work"/atlas/references/scene5-*/b*.exr | wc -l)" -eq 16  # 8 batches of each
check grep -q '^scene5,image,432,' "$work/atlas/precision.csv"
/usr/bin/python3 "$src/experiments/report.py" "$work/atlas" > "$work/report.log" 2>&1
check test $? -eq 0
check grep -q '^## Who wins where' "$work/atlas/report.md"
check grep -q '^| scene5 | image | 432 |' "$work/atlas/report.md"
# The chains against the histogram bound: each chain over its base method, per scene
# and class, with a finite bound and tau (the chains render both scenes).
check grep -q '^## The Markov chains against the histogram bound' "$work/atlas/report.md"
check grep -Eq '^\| scene5 \| caustic \| mmlt / bdpt \| [0-9.e-]+x .* \| [0-9.e-]+ \| [0-9.e-]+ \| [0-9.e-]+ \|$' "$work/atlas/report.md"
check grep -Eq '^\| cloud_small \| image \| pssmlt / pt \| ' "$work/atlas/report.md"
check test -s "$work/atlas/plots/overview.png"
# The Parts table, from the runs' sidecars: a row per label, bdpt_power's own MIS,
# pt's media on the cloud but not on scene5, the one luminaire's light choice.
check grep -q '^| label | integrator | light choice | light paths | sampler | MIS | media |$' "$work/atlas/report.md"
check test "$(sed -n '/^## Parts/,/^## Who/p' "$work/atlas/report.md" | grep -c '^| [a-z]')" -eq $((13 + 1))  # 13 labels and the header
check grep -q '^| bdpt_power | bdpt | spatial (ran power) | image (ran power) | sobol | mis=power ' "$work/atlas/report.md"
check grep -q '^| pt | pt | .* | no (1 scene); yes majorant=grid (1 scene) |$' "$work/atlas/report.md"
echo "atlas --quick and its report: $(( $(date +%s) - start )) s"
summary
