// `fly`'s cost: 10 s of hover at 10 kHz with the AFC loop in the loop (the loop's time constant
// from afc::Analyze, as the command computes it). Issue 6: under 0.5 s.
#include <benchmark/benchmark.h>

#include "afc/analyze.h"
#include "afc/flight.h"
#include "afc/tune.h"
#include "bench_paths.h"
#include "sysid/state_space.h"

namespace {

void BM_FlyTenSecondsHover(benchmark::State& state) {
  const sysid::StateSpace plant = sysid::ReadStateSpace(
      flapkit_bench::SourcePath("data/reference/appendix_plant_4th_order.json"));
  const afc::LiftRecord rec =
      afc::ReadLiftCsv(flapkit_bench::SourcePath("data/lift/lift_lookup.csv"));
  for (auto _ : state) {
    const afc::LiftLines lines = afc::FitLiftLines(rec.points);
    const afc::LiftPlan plan = afc::PlanLift(lines, plant, 28.0, 1.0);
    afc::AfcConfig c;
    c.sample_rate_hz = 10000;
    c.samples_per_cycle = 10000 / 150.0;
    c.harmonics = {afc::StartingHarmonic(plant, c.samples_per_cycle, 1, 1e-4 / 0.02)};
    const afc::Analysis an = afc::Analyze(plant, c);
    afc::FlightOptions o;
    o.line = lines.lines[3];
    o.max_amplitude = plan.feasibility[3].max_amplitude;
    o.amplitude_time_constant_s = an.harmonics[0].time_constant_s;
    o.mass_mg = 56;
    o.seconds = 10;
    benchmark::DoNotOptimize(afc::SimulateFlight(o));
  }
}
BENCHMARK(BM_FlyTenSecondsHover)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
