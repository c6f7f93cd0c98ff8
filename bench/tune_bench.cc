// Speed of afc::Tune (afc/tune.h): gamma_i and phi_i of the AFC/HRS law of [PerezArancibia2011]
// under margin constraints (NLopt COBYLA on a grid model of the loop, every design re-checked by
// the analyzer). Issue 5's target: a 4-harmonic tune on a 48-state plant in under 2 s.
//  - BM_TuneSynthetic48: a synthetic stable 48-state plant (24 lightly damped modes, damping
//    0.002-0.05, 80 Hz - 4.5 kHz, unit DC gain) in a dense random basis (fixed seed), the plant
//    of margins_bench.cc, analyze_bench.cc and simulate_bench.cc.
//  - BM_TuneIdentified48: the plant identified (CVA, order 48) from data/ident.csv in the setup,
//    as `flapkit identify data/ident.csv --order 48` does.
//  - BM_TuneAppendix: the seed paper's Appendix 4th-order plant (the acceptance run).
// All: N = 95.238 (f_r = 105 Hz), harmonics 1..4, the defaults (GM >= 6 dB, PM >= 45 deg, band
// +-0.5 Hz). Times in seconds per tune. Counters: feasible (1 when the analyzer's check met every
// constraint), worst_notch_db, gm_db, pm_deg, evaluations (of the grid model), rounds, and
// tune_seconds (TuneResult::seconds of the last call).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "afc/tune.h"
#include "bench_paths.h"
#include "bench_plants.h"
#include "sysid/csv.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"

namespace {

using sysid::StateSpace;

constexpr double kN = 95.238;  // f_r = 105 Hz, Section IV-A

const StateSpace& SyntheticPlant() { return flapkit_bench::SyntheticPlant48(); }

const StateSpace& IdentifiedPlant() {
  static const StateSpace P = [] {
    const sysid::IoRecord rec = sysid::ReadIoCsv(flapkit_bench::SourcePath("data/ident.csv"));
    sysid::SubspaceOptions opt;
    opt.order = 48;
    return sysid::IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, opt).model;
  }();
  return P;
}

// The seed paper's Appendix 4th-order plant (data/reference/appendix_plant_4th_order.json).
const StateSpace& AppendixPlant() { return flapkit_bench::AppendixPlant4(); }

void Run(benchmark::State& state, const StateSpace& P) {
  afc::TuneOptions o;  // the defaults: GM >= 6 dB, PM >= 45 deg, band +-0.5 Hz
  o.sample_rate_hz = P.sample_rate_hz;
  o.samples_per_cycle = kN;
  o.harmonics = {1, 2, 3, 4};
  const std::vector<StateSpace> plants = {P};
  afc::TuneResult r;
  for (auto _ : state) {
    r = afc::Tune(plants, o);
    benchmark::DoNotOptimize(r.config.harmonics.data());
  }
  const sysid::Margins& m = r.analyses.front().margins;
  state.counters["states"] = P.order();
  state.counters["feasible"] = r.feasible ? 1 : 0;
  state.counters["worst_notch_db"] = r.worst_notch_db;
  state.counters["gm_db"] = m.gain_margin_db ? *m.gain_margin_db : INFINITY;
  state.counters["pm_deg"] = m.phase_margin_deg ? *m.phase_margin_deg : INFINITY;
  state.counters["stable"] = m.closed_loop_stable ? 1 : 0;
  state.counters["evaluations"] = r.evaluations;
  state.counters["rounds"] = r.rounds;
  state.counters["tune_seconds"] = r.seconds;
}

// The three plants, registered under the names BENCHMARK(BM_...) would give them (docs/install.md
// quotes BM_TuneAppendix), each with its fixed number of iterations (a tuning takes seconds).
struct Case {
  const char* name;
  const StateSpace& (*plant)();
  int iterations;
};
[[maybe_unused]] const bool kRegistered = [] {
  for (const Case& c : {Case{"BM_TuneSynthetic48", SyntheticPlant, 3},
                        Case{"BM_TuneIdentified48", IdentifiedPlant, 2},
                        Case{"BM_TuneAppendix", AppendixPlant, 3}}) {
    const auto plant = c.plant;
    benchmark::RegisterBenchmark(c.name, [plant](benchmark::State& state) { Run(state, plant()); })
        ->Unit(benchmark::kSecond)
        ->Iterations(c.iterations);
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
