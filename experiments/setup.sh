#!/usr/bin/env bash
# Shared set-up for the README's two commands: install the Debian 12 packages
# that are missing (as root, idempotent), then configure and build Release.
# Sourced by experiments/run_demo.sh and tests/run_tests.sh; sets $TESTBED_ROOT
# and $TESTBED_BUILD.
set -euo pipefail
TESTBED_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
TESTBED_BUILD=${TESTBED_BUILD:-$TESTBED_ROOT/build}

packages=(cmake g++ make pkg-config git
          libembree-dev libtbb-dev libopenexr-dev libimath-dev libpng-dev
          libflann-dev liblz4-dev libnanoflann-dev libgtest-dev libbenchmark-dev
          libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
          python3 python3-matplotlib parallel
          chromium  # headless, opens the atlas page in its test (tests/atlas_page_test.sh)
          pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module (experiments/python/)
          clang libclang-rt-14-dev  # libFuzzer and sanitizer runtimes (tests/run_fuzz.sh)
          slurmctld slurmd slurm-client munge)  # the cluster path and its one-node test (tests/slurm_test.sh)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  if [[ $(id -u) -ne 0 ]]; then
    echo "setup: missing Debian packages: ${missing[*]}" >&2
    echo "setup: run as root, or: sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
  echo "setup: installing ${missing[*]} (the first time pulls in ~500 MB, mostly FLANN's HDF5/MPI; a few minutes)" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

cmake -S "$TESTBED_ROOT" -B "$TESTBED_BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$TESTBED_BUILD" -j"$(nproc)"
