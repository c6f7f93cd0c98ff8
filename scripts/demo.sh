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
  ./scripts/install_deps.sh demo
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
  # states, each normalised to 0 dB DC gain. The 4th-order model is weighted to 50-500 Hz, the
  # band where the AFC works: plain truncation to 4 states keeps the synthetic plant's 1 kHz
  # structural modes (large Hankel singular values) and misses the main resonance near 119 Hz.
  run "$FLAPKIT" reduce out/model48.json --order 12 --normalize-dc -o out/model12.json \
    | tee out/reduce12.txt
  run "$FLAPKIT" reduce out/model48.json --order 4 --band 50:500 --normalize-dc \
    -o out/model4.json | tee out/reduce4.txt
  output out/model12.json out/reduce12.txt out/model4.json out/reduce4.txt
}

step_bode() {
  for r in 48 12 4; do
    run "$FLAPKIT" bode "out/model$r.json" --csv "out/bode$r.csv" | tee "out/bode$r.txt"
    output "out/bode$r.csv" "out/bode$r.txt"
  done
  # Fig. 4: the three models in one Bode plot.
  run "$FLAPKIT" bode out/model48.json --overlay out/model12.json --overlay out/model4.json \
    --from 1 --plot out/bode.svg >/dev/null
  output out/bode.svg
}

step_analyze() {
  # The paper's Case 2 (AFC) and Case 3 (HRS, gains as printed) on the identified 4th-order
  # model; the loop of Case 2 is written and its margins recomputed by `flapkit margins`.
  run "$FLAPKIT" analyze --plant out/model4.json --afc data/afc/case2_afc.json \
    --csv-prefix out/case2_ --loop-out out/case2_loop.json -o out/case2_predicted.json \
    | tee out/analyze_case2.txt
  run "$FLAPKIT" margins out/case2_loop.json | tee out/margins_case2.txt
  run "$FLAPKIT" analyze --plant out/model4.json --afc data/afc/case3_hrs.json \
    | tee out/analyze_case3.txt
  output out/case2_q.csv out/case2_se.csv out/case2_l.csv out/case2_loop.json \
    out/case2_predicted.json out/analyze_case2.txt out/margins_case2.txt out/analyze_case3.txt
}

step_simulate() {
  # Case 2 on the identified model; Case 4 (Fig. 6): the identified 4th-order model drives the
  # law while the loop runs on the SYNTHETIC truth plant, so model mismatch shows.
  run "$FLAPKIT" simulate --plant out/model4.json --afc data/afc/case2_afc.json \
    --csv out/simulate_case2.csv --psd out/simulate_case2_psd.csv | tee out/simulate_case2.txt
  run "$FLAPKIT" simulate --plant data/truth_plant.json --model out/model4.json \
    --afc data/afc/case4_model_based.json | tee out/simulate_case4.txt
  output out/simulate_case2.csv out/simulate_case2_psd.csv out/simulate_case2.txt \
    out/simulate_case4.txt
}

step_tune() {
  # 4 harmonics (Case 3's task) tuned for the 48th-, 12th- and 4th-order models at once, beside
  # the paper's printed Case 3; then the design on the SYNTHETIC truth plant it never saw.
  run "$FLAPKIT" tune --plant out/model48.json --plant out/model12.json --plant out/model4.json \
    --samples-per-cycle 95.238 --harmonics 4 --compare data/afc/case3_hrs.json \
    -o out/tuned_hrs4.json --header out/tuned_hrs4.h | tee out/tune.txt
  run "$FLAPKIT" analyze --plant data/truth_plant.json --afc out/tuned_hrs4.json \
    | tee out/analyze_tuned_on_truth.txt
  output out/tuned_hrs4.json out/tuned_hrs4.h out/tune.txt out/analyze_tuned_on_truth.txt
}

step_lift() {
  # Table II on the SYNTHETIC lookup record (data/lift/PROVENANCE.md) with the Appendix plant;
  # Table II's RMS values need |u| up to 1.33 (docs/lift_and_flight.md), hence --u-limit 1.4.
  run "$FLAPKIT" lift data/lift/lift_lookup.csv --plant data/reference/appendix_plant_4th_order.json \
    --target-mg 35 --u-limit 1.4 | tee out/lift.txt
  output out/lift.txt
}

step_fly() {
  # The paper's hover demonstration: a 56 mg robot at 2.5 cm, PID altitude loop with a noisy,
  # delayed sensor (Fig. 18).
  run "$FLAPKIT" fly --lift data/lift/lift_lookup.csv \
    --plant data/reference/appendix_plant_4th_order.json --mass-mg 56 --hover-m 0.025 \
    --seconds 6 --csv out/hover.csv | tee out/fly.txt
  output out/hover.csv out/fly.txt
}

step_report() {
  # The whole pipeline in one command and one HTML page with every table and plot (issue 7):
  # identify 48, reduce to 12 and 4 (weighted to 50-500 Hz, see step_reduce), tune 4 harmonics
  # of 105 Hz, analyze, simulate; lift and fly on the lift record's plant.
  run "$FLAPKIT" report --data data/ident.csv --validate data/validate.csv --order 48 \
    --reduce 12,4 --band 50:500 --reference-hz 105 --harmonics 4 \
    --lift data/lift/lift_lookup.csv --lift-plant data/reference/appendix_plant_4th_order.json \
    --u-limit 1.4 --mass-mg 56 --out out/report --force
  output out/report/index.html
}

STEPS=(deps build identify reduce bode analyze simulate tune lift fly report)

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
