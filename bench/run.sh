#!/usr/bin/env bash
# Builds the Release tree and runs every benchmark and study of bench/, printing the numbers
# quoted in issue closing notes. Pin to one core with taskset when available (the issue's
# targets are for one core). Usage: bench/run.sh [--quick] [--long]
#   --quick  skips the long studies
#   --long   adds the 20,000,000-sample record to the identify scaling series (about 700 MB of
#            CSV in a temporary folder, a minute or two)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
quick=
long=
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    --long) long=1 ;;
    *) echo "usage: bench/run.sh [--quick] [--long]" >&2; exit 2 ;;
  esac
done
build=${FLAPKIT_BENCH_BUILD:-build-bench}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFLAPKIT_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" -j2 >/dev/null
pin=()
command -v taskset >/dev/null && pin=(taskset -c 0)

echo "== CSV reading (200,000 rows; target well under 30 ms)"
"${pin[@]}" "$build/bin/csv_bench" --benchmark_min_time=1

echo "== identification (targets: read + order 48 under 150 ms on one core; linear in N)"
"${pin[@]}" "$build/bin/identify_bench" ${quick:+--benchmark_filter=ReadAndIdentify}

echo "== whole command, peak memory (target under 64 MB)"
out=$(mktemp -d)
for k in 1 2 3; do
  /usr/bin/time -f "wall %e s, user %U s, peak RSS %M kB" "${pin[@]}" "$build/bin/flapkit" \
    identify data/ident.csv --order 48 -o "$out/m48.json" 2>&1 >/dev/null | tail -1
done
/usr/bin/time -f "with --validate: wall %e s, peak RSS %M kB" "${pin[@]}" "$build/bin/flapkit" \
  identify data/ident.csv --order 48 --validate data/validate.csv -o "$out/m48.json" 2>&1 \
  >/dev/null | tail -1

echo "== whole command, wall time (target: under 100 ms on one core; median of 21 runs)"
# The whole process: start-up, reading, identification, the default summary, the model file.
cmd=("$build/bin/flapkit" identify data/ident.csv --order 48 -o "$out/m48.json")
if command -v hyperfine >/dev/null; then
  hyperfine -N --warmup 3 --runs 21 "${pin[*]} ${cmd[*]}" 2>/dev/null | grep -E "Time|Range"
else
  times=()
  for k in $(seq 21); do
    s=$(date +%s.%N)
    "${pin[@]}" "${cmd[@]}" >/dev/null
    times+=("$(echo "$(date +%s.%N) - $s" | bc)")
  done
  printf '%s\n' "${times[@]}" | sort -n | awk '{a[NR] = $1} END {
    printf "  median %.1f ms, min %.1f ms, max %.1f ms (21 runs)\n", 1000 * a[int((NR + 1) / 2)],
      1000 * a[1], 1000 * a[NR]}'
fi
echo "  order scan 2:48 on the same record (one projection, 47 models, each validated):"
/usr/bin/time -f "  wall %e s, peak RSS %M kB" "${pin[@]}" "$build/bin/flapkit" identify \
  data/ident.csv --order 2:48 -o "$out/scan.json" 2>&1 >/dev/null | tail -1

echo "== identify scaling (whole command, order 48; time and memory linear in N)"
# Records of scripts/gen_long_record.py (data/ident.csv repeated) in a temporary folder; the
# 20M record's 740 MB are above the default input limit of 256 MB (docs/reliability.md).
for n in 20000 200000 2000000 ${long:+20000000}; do
  python3 scripts/gen_long_record.py --samples "$n" --out "$out/long.csv"
  FLAPKIT_MAX_INPUT_BYTES=4000000000 /usr/bin/time \
    -f "  N = $n: wall %e s, user %U s, peak RSS %M kB" "${pin[@]}" \
    "$build/bin/flapkit" identify "$out/long.csv" --order 48 -o "$out/m48.json" 2>&1 \
    >/dev/null | tail -1
  rm -f "$out/long.csv"
done
rm -rf "$out"

echo "== refinement, identify --refine (issue 15, item 3): order 8 on 1,000 samples, order 48 on 200,000"
"${pin[@]}" "$build/bin/refine_bench"
out=$(mktemp -d)
/usr/bin/time -f "identify --order 48 --refine, whole command: wall %e s, peak RSS %M kB" "${pin[@]}" \
  "$build/bin/flapkit" identify data/ident.csv --order 48 --refine --validate data/validate.csv \
  -o "$out/m48r.json" 2>&1 | grep -E "refined|cost|fit on|wall"
rm -rf "$out"

echo "== reduction (target: 48 -> 12 under 5 ms)"
"${pin[@]}" "$build/bin/reduce_bench"

echo "== frequency response (target: 10,000 points of a 48-state model under 5 ms)"
"${pin[@]}" "$build/bin/frequency_response_bench"

echo "== margins (target: a 56-state loop under 20 ms)"
"${pin[@]}" "$build/bin/margins_bench"

echo "== AFC analysis (target: 48-state plant, 4 harmonics, under 30 ms)"
"${pin[@]}" "$build/bin/analyze_bench"

echo "== AFC simulation (target: 10 s at 10 kHz, 4 harmonics, 48-state plant, under 50 ms)"
"${pin[@]}" "$build/bin/simulate_bench"

echo "== tuning (target: 4 harmonics, 48-state plant, under 2 s)"
"${pin[@]}" "$build/bin/tune_bench"

echo "== flight (target: 10 s hover under 0.5 s)"
"${pin[@]}" "$build/bin/fly_bench"

echo "== sparse reduction (issue 8 target: 200,000 states -> 20 under 60 s and 4 GB, ~linear in n)"
# The strip model of scripts/gen_beam.py (50 elements per strip; docs/sparse.md): 20k, 50k, 200k.
out=$(mktemp -d)
for strips in 100 250 1000; do
  python3 scripts/gen_beam.py "$out/m" --elements 50 --strips "$strips" >/dev/null
  /usr/bin/time -f "  peak RSS %M kB, wall %e s" "${pin[@]}" "$build/bin/sparse_study" "$out/m" 20 \
    2>&1 | tail -2
done
rm -rf "$out"

echo "== report (target: the whole report of the 200,000-sample record under 5 s)"
out=$(mktemp -d)
for k in 1 2 3; do
  /usr/bin/time -f "report: wall %e s, user %U s, peak RSS %M kB" "${pin[@]}" \
    "$build/bin/flapkit" report --data data/ident.csv --validate data/validate.csv --order 48 \
    --reduce 12,4 --band 50:500 --reference-hz 105 --harmonics 4 \
    --lift data/lift/lift_lookup.csv --lift-plant data/reference/appendix_plant_4th_order.json \
    --u-limit 1.4 --mass-mg 56 --out "$out/report" --force --quiet 2>&1 >/dev/null | tail -1
done
rm -rf "$out"

if [[ -z "$quick" ]]; then
  echo "== weighting and horizon study (docs/identification.md)"
  "$build/bin/identify_study" 8 2>/dev/null
fi
