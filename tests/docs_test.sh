#!/usr/bin/env bash
# The integrator tables (integrators/README.md) are generated from the ParamSpecs: what
# stands between its markers must equal `testbed --list --markdown`, so a
# parameter, default or help text changed in code and not in the README (or
# the other way round) fails here. Regenerate with:
#   experiments/update_readme_tables.sh
# Usage: docs_test.sh ROOT TESTBED
set -euo pipefail
root=$1 tb=$2
readme=$root/integrators/README.md
begin='<!-- integrators:begin -->' end='<!-- integrators:end -->'
grep -qxF "$begin" "$readme" || { echo "README.md: no line '$begin'"; exit 1; }
grep -qxF "$end" "$readme" || { echo "README.md: no line '$end'"; exit 1; }
have=$(awk -v b="$begin" -v e="$end" '$0 == e {p = 0} p {print} $0 == b {p = 1}' "$readme")
want=$("$tb" --list --markdown)
if [[ "$have" != "$want" ]]; then
  echo "README.md's integrator tables differ from 'testbed --list --markdown' (run experiments/update_readme_tables.sh):"
  diff <(printf '%s\n' "$have") <(printf '%s\n' "$want") || true
  exit 1
fi
echo "integrators/README.md's tables match the ParamSpecs ($(printf '%s\n' "$want" | grep -c '^| `') rows)"
# The top README's guide names every registered integrator.
for name in $(printf '%s\n' "$want" | sed -n 's/^| `\([a-z0-9_]*\)` | .*/\1/p' | sort -u); do
  grep -qF "\`$name\`" "$root/README.md" || { echo "README.md does not name the integrator '$name'"; exit 1; }
done
