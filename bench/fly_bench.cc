// `fly`'s cost: 10 s of hover at 10 kHz with the AFC loop in the loop (the loop's time constant
// from afc::Analyze, as the command computes it). Issue 6: under 0.5 s.
#include <benchmark/benchmark.h>

#include <string>

#include "afc/analyze.h"
#include "afc/flight.h"
#include "afc/lift.h"
#include "afc/tune.h"
#include "bench_paths.h"
#include "sysid/state_space.h"
#include "util/flight_options.h"

namespace {

void BM_FlyTenSecondsHover(benchmark::State& state) {
  const sysid::StateSpace plant = sysid::ReadStateSpace(
      flapkit_bench::SourcePath("data/reference/appendix_plant_4th_order.json"));
  const afc::LiftRecord rec =
      afc::ReadLiftCsv(flapkit_bench::SourcePath("data/lift/lift_lookup.csv"));
  for (auto _ : state) {
    afc::FlightOptions o = flapkit_test::FlightOptionsAt150(rec, plant, 1.0);
    o.mass_mg = 56;
    o.seconds = 10;
    benchmark::DoNotOptimize(afc::SimulateFlight(o));
  }
}
BENCHMARK(BM_FlyTenSecondsHover)->Unit(benchmark::kMillisecond);

// `lift`'s reading and line fits of a record of N rows (N/2 frequencies, two amplitudes each).
// Issue 16: quadratic in the rows before (100,000 rows took 19.7 s); the grouping is now one
// sort (tests/afc/lift_test.cc counts its comparisons).
void BM_LiftRecordOfNRows(benchmark::State& state) {
  const long rows = state.range(0);
  std::string text = "frequency_hz,amplitude,lift_mg\n";
  for (long k = 0; k < rows / 2; ++k) {
    const std::string hz = std::to_string(100.0 + 0.001 * static_cast<double>(k));
    text += hz + ",1," + std::to_string(10 + k) + "\n" + hz + ",2," + std::to_string(30 + k) + "\n";
  }
  for (auto _ : state) {
    const afc::LiftRecord rec = afc::ParseLiftCsv(text, "bench.csv");
    benchmark::DoNotOptimize(afc::FitLiftLines(rec.points));
  }
  state.SetComplexityN(rows);
}
BENCHMARK(BM_LiftRecordOfNRows)
    ->RangeMultiplier(10)
    ->Range(1000, 100000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity();

}  // namespace

BENCHMARK_MAIN();
