#!/usr/bin/env bash
# Rewrites the integrator tables of integrators/README.md (between its markers)
# from `testbed --list --markdown`, the ParamSpecs' one source.
# Usage: experiments/update_readme_tables.sh   (needs a build in build/ or $TESTBED_BUILD)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
tb=${TESTBED_BUILD:-$root/build}/testbed
tmp=$(mktemp "$root/integrators/README.md.tmpXXXXXX")
trap 'rm -f "$tmp"' EXIT
"$tb" --list --markdown > "$tmp.table"
awk -v b='<!-- integrators:begin -->' -v e='<!-- integrators:end -->' -v t="$tmp.table" '
  $0 == e { while ((getline line < t) > 0) print line; skip = 0 }
  !skip { print }
  $0 == b { skip = 1 }' "$root/integrators/README.md" > "$tmp"
rm -f "$tmp.table"
mv "$tmp" "$root/integrators/README.md"
trap - EXIT
