#!/usr/bin/env bash
# The Debian package (issue 19, docs/install.md): cpack in BUILD writes flapkit_<version>_amd64.deb;
# its control fields, declared dependencies and contents are checked with dpkg-deb; then it is
# installed with `apt-get install ./flapkit_*.deb`, the installed `flapkit identify` and
# `python3 -c 'import flapkit'` are run on the sample data, and the package is removed again
# (with any package apt installed for it), leaving the machine as it was.
# Needs root (CI runs as root): exits 77, which ctest reports as skipped, when not root or when a
# flapkit package is already installed (removing it would change the machine).
# Usage: deb_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
SRC=$1 BUILD=$2
WORK=$BUILD/deb-test
fail() { echo "deb_test: FAIL: $*" >&2; exit 1; }
skip() { echo "deb_test: SKIPPED: $*"; exit 77; }

[[ $(id -u) -eq 0 ]] || skip "installing a package needs root (run ctest as root, as CI does)"
if dpkg-query -W -f='${Status}' flapkit 2>/dev/null | grep -q 'installed'; then
  skip "a flapkit package is already installed; remove it first (apt-get purge flapkit)"
fi
version=$(sed -n 's/^project(flapkit VERSION \([0-9.]*\).*/\1/p' "$SRC/CMakeLists.txt")
rm -rf "$WORK"
mkdir -p "$WORK"
(cd "$BUILD" && cpack -G DEB -B "$WORK") >"$WORK/cpack.log" 2>&1 || { cat "$WORK/cpack.log"; fail "cpack"; }
deb=$WORK/flapkit_${version}_amd64.deb
[[ -f $deb ]] || { ls "$WORK"; fail "cpack wrote no flapkit_${version}_amd64.deb"; }

field() { dpkg-deb --field "$deb" "$1"; }
[[ $(field Package) == flapkit ]] || fail "Package is '$(field Package)'"
[[ $(field Version) == "$version" ]] || fail "Version is '$(field Version)', expected $version"
[[ $(field Architecture) == amd64 ]] || fail "Architecture is '$(field Architecture)'"
depends=$(field Depends)
echo "Depends: $depends"
for dep in libfftw3-double3 libnlopt0 libumfpack5 libklu1 libplplot17 libstdc++6 libc6 \
           libeigen3-dev nlohmann-json3-dev python3-numpy 'python3 (>='; do
  [[ $depends == *"$dep"* ]] || fail "Depends does not name $dep"
done
dpkg-deb --contents "$deb" | awk '{print $6}' >"$WORK/contents.txt"
for f in ./usr/bin/flapkit ./usr/include/sysid/subspace.h ./usr/include/afc/tune.h \
         ./usr/include/flapkit/version.h ./usr/lib/cmake/flapkit/flapkitConfig.cmake \
         ./usr/lib/pkgconfig/flapkit-afc.pc ./usr/lib/libflapkit_afc.a \
         "./usr/lib/libflapkit_sysid.so.$version" ./usr/share/flapkit/rt/afc_rt.c \
         ./usr/lib/python3/dist-packages/flapkit/__init__.py ./usr/share/doc/flapkit/README.md \
         ./usr/lib/flapkit/libflapkit_mat.so ./usr/lib/flapkit/libflapkit_plot.so; do
  grep -qxF "$f" "$WORK/contents.txt" || fail "the package does not contain $f"
done
grep -q '^./usr/lib/python3/dist-packages/flapkit/_flapkit\..*\.so$' "$WORK/contents.txt" ||
  fail "the package does not contain the Python module's _flapkit*.so"
# No -march=native: the program carries no instruction-set note beyond the baseline either way,
# so the build flags are checked where CMake recorded them.
grep -q 'FLAPKIT_NATIVE:BOOL=OFF' "$BUILD/CMakeCache.txt" || fail "the build is -march=native"

export DEBIAN_FRONTEND=noninteractive
# What apt would install besides flapkit: removed again afterwards.
apt-get install -s "$deb" </dev/null >"$WORK/simulate.log" 2>&1 || { cat "$WORK/simulate.log"; fail "apt-get install -s"; }
extra=$(awk '$1 == "Inst" && $2 != "flapkit" {print $2}' "$WORK/simulate.log")
cleanup() {
  # shellcheck disable=SC2086
  apt-get purge -y flapkit $extra </dev/null >"$WORK/purge.log" 2>&1 || { cat "$WORK/purge.log"; echo "deb_test: FAIL: apt-get purge" >&2; exit 1; }
}
trap cleanup EXIT
apt-get install -y "$deb" </dev/null >"$WORK/install.log" 2>&1 || { cat "$WORK/install.log"; fail "apt-get install ./$(basename "$deb")"; }
[[ -z $extra ]] || echo "deb_test: apt also installed: $extra (removed again)"

[[ $(/usr/bin/flapkit --version) == "$version" ]] || fail "installed flapkit --version"
/usr/bin/flapkit identify "$SRC/data/ident.csv" --order 8 -o "$WORK/model.json" >"$WORK/identify.txt" ||
  fail "installed flapkit identify exited $?"
head -3 "$WORK/identify.txt"
# The modules loaded on first use (MAT files, plots) are found from /usr/bin in /usr/lib/flapkit.
/usr/bin/flapkit identify "$SRC/tests/data/mat/record_v5.mat" --order 4 -o "$WORK/model.mat" \
  >/dev/null || fail "installed flapkit identify of a MAT file exited $?"
/usr/bin/flapkit bode "$WORK/model.json" --plot "$WORK/bode.svg" >/dev/null ||
  fail "installed flapkit bode --plot exited $?"
# Debian's interpreter, outside the checkout and without PYTHONPATH: the installed module.
(cd / && env -u PYTHONPATH /usr/bin/python3 -c "
import flapkit, sys
assert flapkit.__file__.startswith('/usr/lib/python3/dist-packages/flapkit/'), flapkit.__file__
assert flapkit.__version__ == '$version', flapkit.__version__
m = flapkit.StateSpace.load('$WORK/model.json')
g = flapkit.margins(flapkit.StateSpace([[1.0]], [1.0], [0.5], 0.0, m.fs))
print('python3: import flapkit', flapkit.__version__, 'from', flapkit.__file__)
print('python3: model order', m.order, 'at', m.fs, 'Hz; integrator loop PM', round(g.phase_margin_deg, 4), 'deg')
") || fail "python3 -c 'import flapkit' on the installed package"

trap - EXIT
cleanup
! dpkg-query -W -f='${Status}' flapkit 2>/dev/null | grep -q 'install ok' || fail "flapkit still installed"
[[ ! -e /usr/bin/flapkit ]] || fail "/usr/bin/flapkit left behind"
echo "deb_test: OK (installed, ran and removed $(basename "$deb"))"
