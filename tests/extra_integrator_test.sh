#!/usr/bin/env bash
# An integrator kept outside the source tree, compiled in by the documented
# route (integrators/README.md: CMake's TESTBED_EXTRA_INTEGRATORS) and run
# through the registry tests: a copy of the guide's example renamed `ptext`
# must pass the scene0 furnace, and a copy with the classic mistake, the path
# throughput f / pdf without |cos theta_i| (`ptnocos`), must fail it; ptext's
# declared parts must pass parts_test. The
# Python module built from the same tree lists both as out of tree.
# Usage: extra_integrator_test.sh SOURCE_DIR [MAIN_BUILD_DIR]
set -euo pipefail
src=$1 main=${2:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# copy NAME CLASS [SED]: integrators/path/ptmis.{h,cpp} as $tmp/NAME/NAME.{h,cpp},
# registered by a RegisterIntegrator object, with SED applied to the .cpp.
copy() {
    local name=$1 class=$2 mistake=${3:-}
    local dir=$tmp/$name
    mkdir -p "$dir"
    local rename="s/ptmis/$name/g; s/Ptmis/$class/g; s|integrators/path/$name.h|$name.h|"
    sed "$rename" "$src/integrators/path/ptmis.h" > "$dir/$name.h"
    sed "$rename" "$src/integrators/path/ptmis.cpp" > "$dir/$name.cpp"
    if [[ -n $mistake ]]; then
        cp "$dir/$name.cpp" "$dir/before.txt"
        sed -i "$mistake" "$dir/$name.cpp"
        if cmp -s "$dir/$name.cpp" "$dir/before.txt"; then
            echo "FAIL: the mistake ($mistake) matches nothing in ptmis.cpp" >&2
            exit 1
        fi
        rm "$dir/before.txt"
    fi
    sed -i '1a #include "integrators/registry.h"' "$dir/$name.cpp"
    cat >> "$dir/$name.cpp" <<REG
static const tb::RegisterIntegrator kRegistration({"$name", "a copy of ptmis built from outside the tree", "Veach 1997, ch. 9",
    tb::${name}Params(), tb::make$class, {},
    {tb::lightChoicePart(), tb::notApplicable(tb::PartKind::LightPaths, "camera paths only, no light subpaths or photons"),
     tb::samplerPart(), tb::appliesPart(tb::PartKind::Mis, {{"strategy", {"mis", "light", "bsdf"}}, {"heuristic", {"balance", "power"}}}),
     tb::notApplicable(tb::PartKind::Media, "surfaces only, no medium tracking")}});
REG
}
copy ptext Ptext
copy ptnocos Ptnocos 's|beta \*= bs->weight;|beta *= bs->weight / std::fabs(dot(hit->ng, bs->wi));|'

# The separate build takes the main build's type, so that it can reuse the main
# build's object files: a target whose compile flags (flags.make) are the same
# byte for byte in both trees gets the main build's objects and dependency
# files, with their times, and its flags.make and compiler_depend.ts get the
# main's times, so make rebuilds exactly what it would rebuild in the main build
# (a changed source or header, changed flags). The route itself is not skipped:
# CMake configures TESTBED_EXTRA_INTEGRATORS, compiles the two folders and links
# their objects into the programs. Without a main build (or another generator,
# type or source), everything is compiled here, unoptimised (type None).
type=None
if [[ -n $main && -f $main/CMakeCache.txt ]] &&
    grep -qxF "CMAKE_HOME_DIRECTORY:INTERNAL=$(realpath "$src")" "$main/CMakeCache.txt"; then
    type=$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$main/CMakeCache.txt")
fi
cmake -S "$src" -B "$tmp/build" "-DCMAKE_BUILD_TYPE=$type" "-DTESTBED_EXTRA_INTEGRATORS=$tmp/ptext;$tmp/ptnocos" > "$tmp/configure.log" ||
    { cat "$tmp/configure.log"; exit 1; }
reused=0
if [[ $type != None ]]; then
    for d in CMakeFiles/testbed_core.dir CMakeFiles/testbed_integrators.dir CMakeFiles/testbed_jobs.dir \
             CMakeFiles/testbed_python.dir tests/CMakeFiles/integrator_test.dir tests/CMakeFiles/parts_test.dir; do
        [[ -f $main/$d/flags.make && -f $main/$d/compiler_depend.ts ]] || continue
        cmp -s "$main/$d/flags.make" "$tmp/build/$d/flags.make" || continue
        while IFS= read -r -d '' o; do
            mkdir -p "$(dirname "$tmp/build/$d/$o")"
            cp -p "$main/$d/$o" "$tmp/build/$d/$o"
            [[ $o == *.o ]] && reused=$((reused + 1))
        done < <(cd "$main/$d" && find . \( -name '*.o' -o -name '*.o.d' \) -print0)
        touch -r "$main/$d/flags.make" "$tmp/build/$d/flags.make"
        touch -r "$main/$d/compiler_depend.ts" "$tmp/build/$d/compiler_depend.ts"
    done
fi
echo "build type $type; $reused object files reused from ${main:-no main build}"
cmake --build "$tmp/build" --target integrator_test parts_test testbed_python -j2 > "$tmp/build.log" 2>&1 || { tail -40 "$tmp/build.log"; exit 1; }
bin=$tmp/build/tests/integrator_test

# Both joined the registry-parameterised tests.
for name in ptext ptnocos; do
    n=$("$bin" --gtest_list_tests | grep -c "/$name\b" || true)
    echo "$name: in $n registry test cases"
    [[ $n -ge 6 ]] || { echo "FAIL: $name is not in the registry tests"; exit 1; }
done

furnace=Registry/AllIntegrators.Scene0FurnaceMatchesClosedForm
"$bin" --gtest_filter="$furnace/ptext" > "$tmp/ptext.log" 2>&1 || { cat "$tmp/ptext.log"; echo "FAIL: ptext fails the furnace"; exit 1; }
grep -q "\[  PASSED  \] 1 test" "$tmp/ptext.log" || { cat "$tmp/ptext.log"; echo "FAIL: the ptext furnace did not run"; exit 1; }
echo "ptext passes the scene0 furnace"
if "$bin" --gtest_filter="$furnace/ptnocos" > "$tmp/ptnocos.log" 2>&1; then
    cat "$tmp/ptnocos.log"
    echo "FAIL: the furnace does not catch the missing cosine"
    exit 1
fi
grep -q "\[  FAILED  \] $furnace/ptnocos" "$tmp/ptnocos.log" || { cat "$tmp/ptnocos.log"; exit 1; }
grep -m2 "image mean" "$tmp/ptnocos.log" || true
echo "ptnocos (no cosine) fails the scene0 furnace, as it must"

# Its declared parts hold (parts_test: every switch read, every variant renders).
"$tmp/build/tests/parts_test" --gtest_filter='*/ptext' > "$tmp/parts.log" 2>&1 || { cat "$tmp/parts.log"; echo "FAIL: ptext's parts"; exit 1; }
grep -q "\[  PASSED  \] 7 tests" "$tmp/parts.log" || { cat "$tmp/parts.log"; echo "FAIL: ptext's parts tests did not all run"; exit 1; }
echo "ptext's declared parts pass parts_test"

# The Python module holds them too, marked as out of tree, and renders one.
PYTHONPATH=$tmp/build/python /usr/bin/python3 - <<'PY' || { echo "FAIL: the Python module lacks the extra integrators"; exit 1; }
import testbed
info = {i["name"]: i for i in testbed.integrators()}
assert info["ptext"]["out_of_tree"] and info["ptnocos"]["out_of_tree"] and not info["ptmis"]["out_of_tree"], info.keys()
assert [p["name"] for p in info["ptext"]["params"]] == [p["name"] for p in info["ptmis"]["params"]]
r = testbed.render("scene4", integrator="ptext", spp=2, width=16, height=12)
assert r.image.mean() > 0 and r.stats["integrator"] == "ptext"
print("the Python module lists ptext and ptnocos as out of tree and renders ptext")
PY
