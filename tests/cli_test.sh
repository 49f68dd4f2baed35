#!/usr/bin/env bash
# End-to-end checks of the testbed CLI: every error exits non-zero with a
# message naming what was wrong and leaves no output file; a good run writes
# exactly the EXR, PNG and JSON it names. Usage: cli_test.sh PATH/TO/testbed
set -u
TB=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# expect_error NAME REGEX ARGS...: non-zero exit, stderr/stdout matches REGEX, no files written.
expect_error() {
  local name=$1 re=$2; shift 2
  rm -rf out; mkdir out
  local msg rc
  msg=$("$TB" -q "$@" 2>&1); rc=$?
  if [[ $rc -eq 0 ]]; then bad "$name: exit 0"; return; fi
  if ! grep -Eq -- "$re" <<<"$msg"; then bad "$name: message '$msg' lacks /$re/"; return; fi
  if [[ -n $(ls out) ]]; then bad "$name: wrote $(ls out)"; return; fi
  ok
}

printf 'q 0 0 0 1 0 0 1 1 0 0 1 0 d 0.5\n# two\nq 0 0 0 1 0 0 1 1 0 0 1 0 d 1.5\n' > bad.geom
expect_error unknown-integrator 'foo not in \{bdpt,pt,lt(,[a-z]+)*\}' --integrator foo --scene scene3.geom -o out/x.exr
expect_error unknown-flag 'Valid flags:.*--integrator' --scene scene3.geom --bogus -o out/x.exr
expect_error missing-scene 'nope.geom:0: no such scene file' --scene nope.geom -o out/x.exr
expect_error parse-error 'bad.geom:3: reflectance must be in \[0, 1\]' --scene bad.geom -o out/x.exr
expect_error unknown-param "unknown parameter 'bogus' for integrator 'pt' \(valid: nee, rr, rr_depth[,)]" \
  --integrator pt --scene scene3.geom --param bogus=1 -o out/x.exr
expect_error bad-param-value "expected true or false" --integrator pt --scene scene3.geom --param nee=perhaps -o out/x.exr
expect_error out-not-exr 'expected a file name ending in .exr' --scene scene3.geom -o out/x.png
expect_error no-scene '--scene is required' -o out/x.exr
expect_error bad-spp 'spp' --scene scene3.geom --spp 0 -o out/x.exr

# A scene without luminaires warns, renders black, and still succeeds.
printf 'q -1 0 -1  -1 0 1  1 0 1  1 0 -1  d 0.5\n' > dark.geom
msg=$("$TB" -q --integrator pt --scene dark.geom --spp 1 --width 8 --height 6 -o dark.exr 2>&1)
if [[ $? -eq 0 ]] && grep -q 'warning: .*no luminaires' <<<"$msg" && grep -q 'mean         0$' <<<"$msg"; then ok; else bad "dark scene: $msg"; fi

# --help explains every flag the foundation issue names.
help=$("$TB" --help)
for f in --integrator --scene --spp --time --width --height --max-bounces --seed --threads \
         --lookfrom --lookat --vup --vfov --out --param --gamma --force-effects --reference; do
  grep -q -- "$f" <<<"$help" && ok || bad "--help lacks $f"
done
"$TB" --list | grep -q 'bdpt:.*' && ok || bad "--list lacks bdpt"

# A good run, from a directory without scenes/: the scene is found in the project.
mkdir -p elsewhere && cd elsewhere
if "$TB" -q --integrator pt --scene scene4.geom --spp 2 --width 32 --height 24 --out res/x.exr > log.txt 2>&1; then
  for f in res/x.exr res/x.png res/x.json; do [[ -s $f ]] && ok || bad "missing $f"; done
  [[ $(ls res | wc -l) -eq 3 ]] && ok || bad "unexpected files: $(ls res)"
  python3 - res/x.json <<'PY' && ok || bad "sidecar keys"
import json, sys
j = json.load(open(sys.argv[1]))
need = ["integrator", "params", "seed", "spp", "wall_time_s", "samples_per_s", "rays_per_s",
        "mean_radiance", "effects_simulated", "scene_features", "git_revision", "camera", "max_bounces"]
missing = [k for k in need if k not in j]
assert not missing, missing
assert j["integrator"] == "pt" and j["spp"] == 2 and j["params"]["nee"] == "true"
PY
  grep -q 'effects' log.txt && grep -q 'rays/s' log.txt && ok || bad "run report lacks effects or rays/s"
else
  bad "good run failed: $(cat log.txt)"
fi
cd ..

# The design's own command, at its defaults (640x480, 16 spp, bdpt).
if "$TB" -q --integrator bdpt --scene scene4.geom > log.txt 2>&1 && [[ -s scene4_bdpt.exr && -s scene4_bdpt.json ]]; then ok; else bad "default command: $(cat log.txt)"; fi

# A time budget runs whole passes and reports the spp reached.
"$TB" -q --integrator lt --scene scene7.geom --time 0.5 --width 32 --height 24 -o t.exr > log.txt 2>&1 \
  && python3 -c "import json; j=json.load(open('t.json')); assert j['spp'] >= 1 and j['time_limit_s'] == 0.5" && ok || bad "--time"

# Strategy images, and a reference comparison.
"$TB" -q --integrator bdpt --scene scene2.geom --spp 2 --width 32 --height 24 --param strategies=true --param strategies_max=3 -o s.exr > log.txt 2>&1 \
  && [[ -s s.s0_t2_w.exr && -s s.s1_t1_u.exr && -s s.s2_t1_w.exr ]] && ok || bad "strategy images: $(ls)"
"$TB" -q --integrator pt --scene scene2.geom --spp 2 --width 32 --height 24 --reference s.exr -o r.exr > log.txt 2>&1 \
  && grep -q 'relative rmse' log.txt && python3 -c "import json; assert json.load(open('r.json'))['reference']['rmse'] > 0" && ok || bad "--reference"

echo "$pass passed, $fail failed"
[[ $fail -eq 0 ]]
