#!/usr/bin/env bash
# End-to-end checks of the testbed CLI: every error exits non-zero with a
# message naming what was wrong and leaves no output file; a good run writes
# exactly the EXR, PNG and JSON it names. Usage: cli_test.sh PATH/TO/testbed
set -u
source "$(dirname "${BASH_SOURCE[0]}")/checks.sh"
TB=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"

# expect_error NAME REGEX ARGS...: non-zero exit, stderr/stdout matches REGEX, no files written.
expect_error() {
  local name=$1 re=$2; shift 2
  rm -rf out; mkdir out
  local msg rc
  msg=$(timeout 60 "$TB" -q "$@" 2>&1); rc=$?
  if [[ $rc -eq 0 ]]; then bad "$name: exit 0"; return; fi
  if ! grep -Eq -- "$re" <<<"$msg"; then bad "$name: message '$msg' lacks /$re/"; return; fi
  if [[ -n $(ls out) ]]; then bad "$name: wrote $(ls out)"; return; fi
  ok
}

printf 'q 0 0 0 1 0 0 1 1 0 0 1 0 d 0.5\n# two\nq 0 0 0 1 0 0 1 1 0 0 1 0 d 1.5\n' > bad.geom
expect_error unknown-integrator 'foo not in \{bdpt,pt,ptmis,lt(,[a-z]+)*\}' --integrator foo --scene scene3.geom -o out/x.exr
expect_error unknown-flag 'Valid flags:.*--integrator' --scene scene3.geom --bogus -o out/x.exr
expect_error missing-scene 'nope.geom:0: no such scene file' --scene nope.geom -o out/x.exr
expect_error parse-error 'bad.geom:3: reflectance must be in \[0, 1\]' --scene bad.geom -o out/x.exr
# Participating media: refused by integrators without media support; a truncated cloud file.
expect_error media-refused "integrator 'ppm' does not handle participating media.*integrators that do: bdpt, pt, lt, vpm, vcm, bpm, pssmlt, mmlt" --integrator ppm --scene cloud.geom -o out/x.exr
mkdir -p vol && printf '\x40\0\0\0\x40\0\0\0\x40\0\0\0' > vol/c.64 && head -c 988 /dev/zero >> vol/c.64
printf 'q -3 0 -3  -3 0 3  3 0 3  3 0 -3  d 0.5\nv -1 0 -1 1 1 1 vol/c.64 1 1 0\n' > cloudbad.geom
expect_error cloud-truncated 'cloudbad.geom:2: volume grid: .*1000 bytes, expected 12 \+ 64 x 64 x 64 bytes \(it is truncated\)' --integrator pt --scene cloudbad.geom -o out/x.exr
expect_error unknown-param "unknown parameter 'bogus' for integrator 'pt' \(valid: nee, rr, rr_depth(, [a-z_]+)*\)" \
  --integrator pt --scene scene3.geom --param bogus=1 -o out/x.exr
expect_error bad-param-value "expected true or false" --integrator pt --scene scene3.geom --param nee=perhaps -o out/x.exr
expect_error out-not-exr 'expected a file name ending in .exr' --scene scene3.geom -o out/x.png
expect_error no-scene '--scene is required' -o out/x.exr
expect_error bad-spp '--spp must be an integer from 1 to 2147483647, got 0' --scene scene3.geom --spp 0 -o out/x.exr

# Hostile input: each case exits non-zero under a timeout, names the
# problem and writes nothing (expect_error runs every command under `timeout`).
expect_error width-zero '^--width must be an integer from 1 to 65536, got 0$' --scene scene3.geom --width 0 -o out/x.exr
expect_error width-huge '--width must be an integer from 1 to 65536, got 100000' --scene scene3.geom --width 100000 --height 100000 -o out/x.exr
expect_error width-text '--height must be an integer from 1 to 65536, got abc' --scene scene3.geom --height abc -o out/x.exr
expect_error seed-negative '--seed must be an integer from 0 to 18446744073709551615, got -1' --scene scene3.geom --seed -1 -o out/x.exr
expect_error seed-too-big '--seed must be an integer from 0 to 18446744073709551615, got 18446744073709551616' --scene scene3.geom --seed 18446744073709551616 -o out/x.exr
expect_error spp-fraction '--spp must be an integer from 1 to 2147483647, got 1.5' --scene scene3.geom --spp 1.5 -o out/x.exr
expect_error time-negative '--time must be a number of seconds greater than 0 and at most 1e\+09, got -1' --scene scene3.geom --time -1 -o out/x.exr
expect_error vfov-range '--vfov must be a number of degrees from 0.01 to 179, got 180' --scene scene3.geom --vfov 180 -o out/x.exr
expect_error bounces-range '--max-bounces must be an integer from 0 to 64, got 65' --scene scene3.geom --max-bounces 65 -o out/x.exr
expect_error threads-range '--threads must be an integer from 0 to 1024, got -1' --scene scene3.geom --threads -1 -o out/x.exr
expect_error gamma-range '--gamma must be a number greater than 0 and at most 1e\+06, got 0' --scene scene3.geom --gamma 0 -o out/x.exr
expect_error white-nan '--white must be a number greater than 0 and at most 1e\+30, got nan' --scene scene3.geom --white nan -o out/x.exr
expect_error lookfrom-inf '--lookfrom must be a number from -1e\+30 to 1e\+30, got inf' --scene scene3.geom --lookfrom 1 inf 2 -o out/x.exr
expect_error max-input-range '--max-input-mb must be an integer from 1 to 2047, got 0' --scene scene3.geom --max-input-mb 0 -o out/x.exr
expect_error scene-dev-zero '/dev/zero:0: is a character device, expected a regular scene file' --scene /dev/zero -o out/x.exr
mkfifo fifo.geom
expect_error scene-fifo 'fifo.geom:0: is a FIFO \(named pipe\), expected a regular scene file' --scene fifo.geom -o out/x.exr
mkdir -p adir.geom
expect_error scene-directory 'adir.geom:0: is a directory, expected a regular scene file' --scene adir.geom -o out/x.exr
expect_error scene-too-big 'scene10.geom:0: is 2.1 MiB, larger than scene files may be \(the limit is 1.0 MiB; raise it with --max-input-mb\)' \
  --scene scene10.geom --max-input-mb 1 -o out/x.exr
expect_error reference-dev-zero '/dev/zero: is a character device, expected a regular EXR image' --scene scene3.geom --reference /dev/zero -o out/x.exr
expect_error reference-fifo 'fifo.geom: is a FIFO' --scene scene3.geom --reference fifo.geom -o out/x.exr
head -c 100 /dev/urandom > garbage.exr
expect_error reference-garbage 'garbage.exr: cannot read EXR' --scene scene3.geom --reference garbage.exr --width 8 --height 6 -o out/x.exr
expect_error memory-limit '^error: 4000x3000 with bdpt needs about 183.1 MiB \(film and images 183.1 MiB\), more than the --max-memory limit of 100.0 MiB$' \
  --scene scene3.geom --width 4000 --height 3000 --max-memory 100 -o out/x.exr
expect_error memory-splats 'with lt needs about .*integrator .*more than the --max-memory limit of 50.0 MiB' \
  -i lt --scene scene3.geom --width 1000 --height 1000 --max-memory 50 -o out/x.exr
expect_error config-dev-zero '/dev/zero: is a character device, expected a regular input file' --experiment /dev/zero -o out/e
expect_error config-fifo 'fifo.geom: is a FIFO' --experiment fifo.geom -o out/e
# The largest image the flags allow needs more than most machines have: refused
# with the figure from MemAvailable (skipped on a machine with more than 64 GiB).
if (( $(awk '/MemAvailable/ {print $2}' /proc/meminfo) < 64 * 1024 * 1024 )); then
  expect_error memory-available 'needs about 64.0 GiB .*the .* this machine has available \(MemAvailable; --max-memory overrides\)' \
    --scene scene3.geom --width 65536 --height 65536 -o out/x.exr
fi

# A scene without luminaires warns, renders black, and still succeeds.
printf 'q -1 0 -1  -1 0 1  1 0 1  1 0 -1  d 0.5\n' > dark.geom
msg=$("$TB" -q --integrator pt --scene dark.geom --spp 1 --width 8 --height 6 -o dark.exr 2>&1)
if [[ $? -eq 0 ]] && grep -q 'warning: .*no luminaires' <<<"$msg" && grep -q 'mean         0$' <<<"$msg"; then ok; else bad "dark scene: $msg"; fi

# --help explains every flag the foundation issue names.
help=$("$TB" --help)
for f in --integrator --scene --spp --time --width --height --max-bounces --seed --threads \
         --lookfrom --lookat --vup --vfov --out --param --gamma --force-effects --reference \
         --max-input-mb --max-memory; do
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
  && grep -q 'rmse / mean(reference)' log.txt && python3 -c "import json; assert json.load(open('r.json'))['reference']['rmse'] > 0" && ok || bad "--reference"

summary
