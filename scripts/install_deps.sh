#!/usr/bin/env bash
# Installs the Debian 12 packages flapkit needs, only when missing.
# Run as root, or as a user with sudo. Prints one line per action and nothing when all are present.
set -euo pipefail

# install_deps.sh [demo|test]: the demo set builds and runs the program (scripts/demo.sh);
# the test set (the default) adds what scripts/test.sh needs: the second compiler, the test and
# benchmark frameworks, the test browser, the Python module's build and test packages.
SET=${1:-test}

DEMO_PACKAGES=(
  build-essential   # gcc/g++ 12 (the Release build), make, libc headers
  cmake
  ninja-build
  pkg-config
  libeigen3-dev
  libcli11-dev
  nlohmann-json3-dev
  libfftw3-dev
  libsuitesparse-dev
  libnlopt-cxx-dev
  libplplot-dev         # plots (apps/flapkit/plot.h): PLplot with its SVG driver
  plplot-driver-cairo   # PLplot's PNG driver (pngcairo)
  libmatio-dev          # MATLAB/Octave MAT files (sysid/mat_file.h), v7.3 through HDF5
)
TEST_PACKAGES=(
  clang             # clang 14: the ASan+UBSan build of scripts/test.sh
  libclang-rt-14-dev  # clang's sanitizer runtimes (not a dependency of clang-14)
  ccache            # compiler cache for scripts/test.sh (docs/build.md)
  lld               # LLVM's linker: scripts/test.sh's builds link with it (docs/build.md)
  libgtest-dev
  libgmock-dev
  libbenchmark-dev
  chromium              # tests/apps/report_cli_test.cc renders the HTML report headless
  libpng-dev            # the report test decodes Chromium's screenshot
  python3           # scripts/gen_sample_data.py, the test scripts' JSON checks
  python3-dev       # the Python module (python/): headers and the interpreter CMake builds for
  python3-pybind11  # ... its bindings (Debian's pybind11-dev with it)
  python3-numpy     # ... numpy arrays in and out
  python3-scipy     # tests/python: scipy.signal references
  python3-pytest    # tests/python
  dpkg-dev          # dpkg-shlibdeps: the Debian package's dependencies (cpack, tests/install)
  time              # /usr/bin/time: peak memory in bench/run.sh
  util-linux        # taskset: bench/run.sh pins to one core
)
case $SET in
  demo) PACKAGES=("${DEMO_PACKAGES[@]}") ;;
  test) PACKAGES=("${DEMO_PACKAGES[@]}" "${TEST_PACKAGES[@]}") ;;
  *) echo "install_deps: error: unknown set '$SET': give demo or test" >&2; exit 2 ;;
esac

say() { echo "install_deps: $*"; }
die() { echo "install_deps: error: $*" >&2; exit 2; }

command -v dpkg-query >/dev/null 2>&1 ||
  die "dpkg-query not found: this script is for Debian 12; install the packages listed in it by hand"

missing=()
for pkg in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

SUDO=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null 2>&1 ||
    die "not root and sudo not found; as root run: apt-get install ${missing[*]}"
  SUDO=(sudo)
fi

log=$(mktemp "${TMPDIR:-/tmp}/install_deps.XXXXXX.log")
trap 'rm -f "$log"' EXIT
apt() {
  if ! "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive "$@" >"$log" 2>&1 </dev/null; then
    cat "$log" >&2
    die "'$*' failed (output above)"
  fi
}

say "apt-get update"
apt apt-get update
say "installing ${missing[*]}"
apt apt-get install -y --no-install-recommends "${missing[@]}"
