# What the shell tests share, sourced by each: counters, a check and the
# closing line ctest's output shows ("N passed, M failed"; the status of the
# last command is 0 only when nothing failed).
#   source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"
#   check test -s out.exr          # runs the command; counts it passed or failed
#   summary                        # the closing line; end the script with it
#   atlas_quick OUT SRC TB [RENDERED]  # the atlas's --quick folder at OUT: RENDERED copied, or rendered
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }
check() { if "$@"; then ok; else bad "${FUNCNAME[1]:-main}: $*"; fi; }
summary() {
  echo "$pass passed, $fail failed"
  [[ $fail -eq 0 ]]
}
# The atlas's --quick folder at OUT: a copy of RENDERED (the folder the
# atlas_quick_render test wrote) if given, else rendered here by TB.
atlas_quick() {
  local out=$1 src=$2 tb=$3 rendered=${4:-}
  if [[ -n $rendered ]]; then
    cp -r "$rendered" "$out"
    check test -s "$out/runs.csv"
  else
    "$tb" --experiment "$src/experiments/configs/atlas.toml" --quick --out "$out" -q > "$out.log" 2>&1
    check test $? -eq 0
  fi
}
