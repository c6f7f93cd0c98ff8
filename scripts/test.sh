#!/usr/bin/env bash
# The README's second command: install the Debian packages, then
#   (a) Release build in build/ with GCC, warnings as errors (library, app, tests and
#       benchmarks; the benchmarks are compiled, not run) and the whole test suite;
#   (b) ASan + UBSan build in build-asan/ with Clang, warnings as errors, and the whole test
#       suite again.
# (a) and (b) run side by side, (b) in the background with its output printed at the end
# (FLAPKIT_OVERLAP=0: one after the other).
# Both suites include the input readers' fuzz corpora (tests/fuzz/, docs/reliability.md): (a)
# replays every seed once, (b) runs the libFuzzer targets on the seeds and then a fixed number
# of mutated inputs (FLAPKIT_FUZZ_RUNS per target, a count, not a time).
# Both builds go through ccache when it is installed (install_deps.sh installs it); docs/build.md
# says where the time goes and why each setting is safe.
# Exits non-zero if any build or test fails. ctest's summary line
# ("100% tests passed, 0 tests failed out of N") is printed for each suite.
# Works from any current directory.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
JOBS=2
CTEST=(ctest --output-on-failure --no-tests=error -j"$JOBS")

TIMES=()
FAILED=()
T0=$SECONDS
TIMES_FILE=$(mktemp "${TMPDIR:-/tmp}/flapkit-test-times.XXXXXX")

# cpu_ms: sets CPU_MS to the user + system CPU time of all finished child processes, in ms.
# Printed next to wall time because wall time depends on what else the machine is running.
cpu_ms() {
  times >"$TIMES_FILE"  # a builtin, redirected, so it reports this shell's children
  local shell_line child_line part
  { read -r shell_line; read -r child_line; } <"$TIMES_FILE"
  CPU_MS=0
  for part in $child_line; do  # "1m2.345s 0m0.678s"
    if [[ $part =~ ^([0-9]+)m([0-9]+)\.([0-9]{3})s$ ]]; then
      CPU_MS=$((CPU_MS + BASH_REMATCH[1] * 60000 + 10#${BASH_REMATCH[2]} * 1000 +
                10#${BASH_REMATCH[3]}))
    fi
  done
}

# stage NAME COMMAND...: runs COMMAND, prints its wall and CPU time, remembers a failure.
stage() {
  local name=$1 start=$SECONDS rc=0 cpu0 line
  shift
  echo "==> $name"
  cpu_ms
  cpu0=$CPU_MS
  "$@" || rc=$?
  cpu_ms
  line=$(printf '%-28s %5d s wall %6d s cpu%s' "$name" $((SECONDS - start)) \
    $(((CPU_MS - cpu0) / 1000)) "$([[ $rc -eq 0 ]] || echo "  FAILED (exit $rc)")")
  echo "<== $line"
  TIMES+=("$line")
  [[ $rc -eq 0 ]] || FAILED+=("$name")
  return $rc
}

summary() {
  cpu_ms
  rm -f "$TIMES_FILE"
  echo
  echo "==> elapsed per stage ($(nproc) cores)"
  printf '    %s\n' "${TIMES[@]}"
  printf '    %-28s %5d s wall %6d s cpu\n' "total" $((SECONDS - T0)) $((CPU_MS / 1000))
  if [[ ${#FAILED[@]} -gt 0 ]]; then
    echo "FAILED: ${FAILED[*]}"
  else
    echo "all stages passed"
  fi
}
trap summary EXIT

# The stage functions run where `set -e` is ignored (inside `||`), so every step ends in
# `|| return`.
# The compiler cache (docs/build.md). Its cache is ccache's own folder (~/.cache/ccache unless
# the user configured another), outside the checkout. A hit needs the same compiler, flags,
# source and headers (precompiled ones included); a failed compile is never cached, so a cache
# cannot turn a failing build green. BASEDIR hashes paths under the checkout relative to it and
# NOHASHDIR leaves the build folder out of the key, so that a fresh clone (as CI makes) reuses
# what the last run compiled; the sloppiness is what ccache needs for precompiled headers.
# DEPEND keys on the headers the compiler itself lists (-MD) instead of running the preprocessor
# once more on every miss (a cold build pays for that: 7 % of its time).
# FLAPKIT_CCACHE=0 builds without it.
LAUNCHER=()
if [[ ${FLAPKIT_CCACHE:-1} != 0 ]] && command -v ccache >/dev/null 2>&1; then
  export CCACHE_BASEDIR="$PWD"
  export CCACHE_NOHASHDIR=true
  export CCACHE_SLOPPINESS=pch_defines,time_macros
  export CCACHE_DEPEND=true
  LAUNCHER=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi

release_build() {
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DFLAPKIT_WERROR=ON \
    -DFLAPKIT_BUILD_TESTS=ON -DFLAPKIT_BUILD_BENCH=ON -DFLAPKIT_PYTHON=ON "${LAUNCHER[@]}" \
    >/dev/null || return
  if ! grep -q '^benchmark_DIR:PATH=/' build/CMakeCache.txt; then
    echo "test.sh: Google Benchmark not found by CMake (is libbenchmark-dev installed?)" >&2
    return 1
  fi
  cmake --build build -j"$JOBS"
}

release_test() {
  "${CTEST[@]}" --test-dir build
}

# The Python module of the Release build (python/, docs/python.md) with Debian's interpreter and
# pytest; pytest's closing line ("N passed in S s") is its count.
release_pytest() {
  PYTHONPATH="$PWD/build/python" FLAPKIT_BINARY="$PWD/build/bin/flapkit" \
    /usr/bin/python3 -m pytest -q -p no:cacheprovider tests/python
}

# The sanitizer build uses Clang: it compiles the project in 55 % of GCC's time with
# -fsanitize=address,undefined and its instrumented suite runs in 55 % of the time (docs/build.md);
# the Release build keeps GCC, so both compilers' warnings are errors in CI.
# Debug with -O1 -g0: assertions (Eigen's bounds and size checks) stay on, and -O1 keeps the
# instrumented Eigen code fast enough to run. No line tables (-g0): they were a quarter of the
# sanitizer build's compile time with Clang (docs/build.md); a report still names every function
# of its stack, from the symbol table. For file:line in a report, rerun with
# FLAPKIT_ASAN_FLAGS="-O1 -g1".
ASAN_FLAGS=${FLAPKIT_ASAN_FLAGS:-"-O1 -g0"}
asan_build() {
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_CXX_FLAGS_DEBUG="$ASAN_FLAGS" -DCMAKE_C_FLAGS_DEBUG="$ASAN_FLAGS" \
    -DFLAPKIT_SANITIZERS="address;undefined" -DFLAPKIT_WERROR=ON \
    -DFLAPKIT_BUILD_TESTS=ON -DFLAPKIT_BUILD_BENCH=OFF "${LAUNCHER[@]}" >/dev/null || return
  cmake --build build-asan -j"$JOBS"
}

asan_test() {
  "${CTEST[@]}" --test-dir build-asan
}

# Test discovery at build time runs the instrumented test programs, so set these for both.
export ASAN_OPTIONS=detect_leaks=1
# PLplot's driver loader and fontconfig keep caches they never free (tests/lsan.supp).
export LSAN_OPTIONS="suppressions=$(pwd)/tests/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

# The two stages run side by side (docs/build.md, "Side by side"): the sanitizer build and suite
# in the background, the Release build and suite in the foreground, each with -j2. Either alone
# keeps the two cores busy only part of the time (linking, precompiled headers, a suite's waits
# on processes and files and its longest tests running alone at its end); together they fill
# it. The background stage's output goes to a log, printed when it has finished, after the
# Release stage's; its lines in the table are measured inside its own shell (the wall time of
# each step while both ran, and its own CPU time). FLAPKIT_OVERLAP=0 runs them one after the
# other.
BG_LOG=$(mktemp "${TMPDIR:-/tmp}/flapkit-asan.XXXXXX")
BG_PID=
asan_stage() {
  local rc=0
  stage "asan+ubsan: configure+build" asan_build || rc=$?
  if [[ $rc -eq 0 ]]; then
    stage "asan+ubsan: ctest" asan_test || rc=$?
  fi
  return $rc
}
start_asan_stage() {
  (
    trap - EXIT
    # A file of its own for cpu_ms: the foreground shell writes to the other one meanwhile. Its
    # own table lines only (the foreground shell has the rest).
    TIMES_FILE=$BG_LOG.times
    TIMES=()
    FAILED=()
    rc=0
    asan_stage || rc=$?
    rm -f "$TIMES_FILE"
    printf '%s\n' "${TIMES[@]}" >"$BG_LOG.lines"
    printf '%s\n' "${FAILED[@]}" >"$BG_LOG.failed"
  ) >"$BG_LOG" 2>&1 &
  BG_PID=$!
}
wait_asan_stage() {
  local line
  wait "$BG_PID" || true
  echo
  echo "==> the sanitizer stage (ran alongside the Release stage); its output:"
  cat "$BG_LOG"
  if [[ -f $BG_LOG.lines ]]; then
    while IFS= read -r line; do [[ -n $line ]] && TIMES+=("$line"); done <"$BG_LOG.lines"
    while IFS= read -r line; do [[ -n $line ]] && FAILED+=("$line"); done <"$BG_LOG.failed"
  else
    FAILED+=("asan+ubsan (no result)")
  fi
  rm -f "$BG_LOG" "$BG_LOG.lines" "$BG_LOG.failed"
}

stage "install deps" ./scripts/install_deps.sh test
# A test failure does not stop the script: the other suite still runs, and the exit status
# is non-zero at the end. A build failure stops its own stage (the other one finishes).
if [[ ${FLAPKIT_OVERLAP:-1} != 0 ]]; then
  start_asan_stage
  if stage "release: configure+build" release_build; then
    stage "release: ctest" release_test || true
    stage "release: pytest" release_pytest || true
  fi
  wait_asan_stage
else
  stage "release: configure+build" release_build
  stage "release: ctest" release_test || true
  stage "release: pytest" release_pytest || true
  asan_stage || true
fi

[[ ${#FAILED[@]} -eq 0 ]]
