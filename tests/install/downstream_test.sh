#!/usr/bin/env bash
# The installed C++ library, as a user's project sees it (issue 19, docs/install.md):
#   1. `cmake --install BUILD --prefix PREFIX` (PREFIX in BUILD/downstream-test/, so that the
#      compiler cache shares the downstream build between clones);
#   2. checks the libraries' SONAME and the installed files;
#   3. configures and builds tests/install/downstream with find_package(flapkit) (one object,
#      linked against flapkit::afc and flapkit::afc_static), and links the same object a third
#      time with nothing but `pkg-config --libs flapkit-afc`;
#   4. runs the three programs (identify the sample record, tune one harmonic, print the
#      margins): their outputs must be the same, and the margins must be those the installed
#      `flapkit analyze` computes from the model and controller they wrote.
# Usage: downstream_test.sh SOURCE_DIR BUILD_DIR [CMAKE_ARGS...]
set -euo pipefail
SRC=$1 BUILD=$2
shift 2
WORK=$BUILD/downstream-test
PREFIX=$WORK/prefix
PY=/usr/bin/python3  # Debian's (not a pyenv python3 that may come first on PATH)
fail() { echo "downstream_test: FAIL: $*" >&2; exit 1; }

rm -rf "$WORK"
mkdir -p "$WORK"
cmake --install "$BUILD" --prefix "$PREFIX" >"$WORK/install.log" 2>&1 || { cat "$WORK/install.log"; fail "cmake --install"; }

version=$(sed -n 's/^project(flapkit VERSION \([0-9.]*\).*/\1/p' "$SRC/CMakeLists.txt")
[[ -n $version ]] || fail "no project(flapkit VERSION ...) in $SRC/CMakeLists.txt"
IFS=. read -r major minor _ <<<"$version"
soversion=$major; [[ $major == 0 ]] && soversion=$major.$minor
libdir=$(dirname "$(find "$PREFIX" -name "libflapkit_sysid.so.$version" | head -1)")
[[ -d $libdir ]] || fail "libflapkit_sysid.so.$version not installed"
for lib in sysid afc; do
  soname=$(readelf -d "$libdir/libflapkit_$lib.so.$version" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
  [[ $soname == "libflapkit_$lib.so.$soversion" ]] || fail "libflapkit_$lib SONAME is '$soname', expected libflapkit_$lib.so.$soversion"
  [[ -f $libdir/libflapkit_$lib.a ]] || fail "libflapkit_$lib.a not installed"
done
for f in bin/flapkit include/flapkit/version.h include/sysid/subspace.h include/afc/tune.h \
         share/flapkit/rt/afc_rt.c share/flapkit/rt/afc_rt.h share/doc/flapkit/README.md \
         share/doc/flapkit/docs/cli.md; do
  [[ -f $PREFIX/$f ]] || fail "$f not installed"
done
[[ $("$PREFIX/bin/flapkit" --version) == "$version" ]] || fail "flapkit --version is not $version"

cmake -S "$SRC/tests/install/downstream" -B "$WORK/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$PREFIX" "$@" >"$WORK/configure.log" 2>&1 || { cat "$WORK/configure.log"; fail "configure"; }
cmake --build "$WORK/build" >"$WORK/build.log" 2>&1 || { cat "$WORK/build.log"; fail "build"; }
readelf -d "$WORK/build/downstream" | grep -q "NEEDED.*\[libflapkit_afc.so.$soversion\]" ||
  fail "downstream does not load libflapkit_afc.so.$soversion"
! readelf -d "$WORK/build/downstream_static" | grep -q 'NEEDED.*libflapkit' ||
  fail "downstream_static loads a shared flapkit library"

# pkg-config alone: the same object, linked with `pkg-config --libs`.
export PKG_CONFIG_PATH=$libdir/pkgconfig
[[ $(pkg-config --modversion flapkit-afc) == "$version" ]] || fail "pkg-config --modversion flapkit-afc"
# The static link line names every library (-lNAME) and folder (-LDIR), nothing empty.
for word in $(pkg-config --libs --static flapkit-afc); do
  [[ $word =~ ^-l[A-Za-z0-9_+.-]+$ || $word =~ ^-L/.+ || $word == -pthread ]] ||
    fail "pkg-config --libs --static flapkit-afc has '$word'"
done
object=$(find "$WORK/build" -name 'main.cc.o' | head -1)
# shellcheck disable=SC2046
c++ "$object" -o "$WORK/downstream_pc" $(pkg-config --libs flapkit-afc) ||
  fail "link with pkg-config --libs flapkit-afc"

run() {  # run NAME PROGRAM [ENV...]
  local name=$1 prog=$2
  shift 2
  env "$@" "$prog" "$SRC/data/ident.csv" 8 95.238 "$WORK/$name.model.json" "$WORK/$name.afc.json" \
    >"$WORK/$name.out" || fail "$name exited $?"
}
run shared "$WORK/build/downstream"
run static "$WORK/build/downstream_static"
run pkgconfig "$WORK/downstream_pc" LD_LIBRARY_PATH="$libdir"
cat "$WORK/shared.out"
cmp -s "$WORK/shared.out" "$WORK/static.out" || fail "shared and static programs differ"
cmp -s "$WORK/shared.out" "$WORK/pkgconfig.out" || fail "CMake- and pkg-config-linked programs differ"

# The margins again, from what the program wrote, by the installed flapkit.
"$PREFIX/bin/flapkit" analyze --plant "$WORK/shared.model.json" --afc "$WORK/shared.afc.json" \
  --json >"$WORK/analyze.json" || fail "flapkit analyze exited $?"
"$PY" - "$WORK/shared.out" "$WORK/analyze.json" <<'PYEOF' || fail "margins differ from flapkit analyze"
import json, sys
printed = dict(l.split() for l in open(sys.argv[1]).read().splitlines()[1:])
cli = json.load(open(sys.argv[2]))
for key in ("gain_margin_db", "phase_margin_deg", "modulus_margin"):
    a, b = float(printed[key]), cli[key]
    if b is None or abs(a - b) > 1e-9 * max(1.0, abs(b)):
        sys.exit(f"{key}: program {a}, flapkit analyze {b}")
    print(f"{key}: {a} (flapkit analyze: {b})")
PYEOF
echo "downstream_test: OK"
