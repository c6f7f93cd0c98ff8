#!/usr/bin/env bash
# The README's first command: install the Debian packages, build build/bin/flapkit (Release) and
# run flapkit on the SYNTHETIC sample records in data/ (see data/PROVENANCE.md).
# Outputs go to out/. Works from any current directory.
#
# To add a step: write a function step_NAME that runs it (and calls `output FILE` for each file
# it writes), then append NAME to STEPS.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
JOBS=2
FLAPKIT=build/bin/flapkit
OUTPUTS=()

output() { OUTPUTS+=("$@"); }

run() {  # echo a command, then run it
  echo "+ $*"
  "$@"
}

step_deps() {
  ./scripts/install_deps.sh
}

step_build() {
  local configure=(cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
                   -DFLAPKIT_BUILD_TESTS=OFF)
  echo "+ ${configure[*]}"
  "${configure[@]}" >/dev/null
  run cmake --build build -j"$JOBS" --target flapkit
}

step_identify() {
  mkdir -p out
  # Order 48 on the 200,000-sample identification record; fit and residual tests on the
  # independent validation record. The report is also kept in out/identify48.txt.
  local cmd=("$FLAPKIT" identify data/ident.csv --order 48 --validate data/validate.csv
             -o out/model48.json)
  echo "+ ${cmd[*]}"
  "${cmd[@]}" | tee out/identify48.txt
  output out/model48.json out/identify48.txt
}

step_reduce() {
  # As the paper (Section III-A, Fig. 4): balance the 48th-order model, truncate to 12 and 4
  # states, each normalised to 0 dB DC gain.
  for r in 12 4; do
    run "$FLAPKIT" reduce out/model48.json --order "$r" --normalize-dc -o "out/model$r.json" \
      | tee "out/reduce$r.txt"
    output "out/model$r.json" "out/reduce$r.txt"
  done
}

step_bode() {
  for r in 48 12 4; do
    run "$FLAPKIT" bode "out/model$r.json" --csv "out/bode$r.csv" | tee "out/bode$r.txt"
    output "out/bode$r.csv" "out/bode$r.txt"
  done
}

STEPS=(deps build identify reduce bode)

for s in "${STEPS[@]}"; do
  echo "==> $s"
  start=$SECONDS
  "step_$s"
  echo "<== $s done ($((SECONDS - start)) s)"
done

echo
echo "flapkit binary: $ROOT/$FLAPKIT"
echo "outputs:"
for f in "${OUTPUTS[@]}"; do echo "  $ROOT/$f"; done
