// Speed of afc::Analyze (afc/analyze.h): Q(z) of eq. (25) of [PerezArancibia2011], L = -P Q,
// S_e = 1 / (1 + L), the margins of L (sysid::ComputeMargins), and per harmonic the notch depth
// (pole-aware band grid + golden section) and the time constant. Target: a 48-state plant with
// 4 harmonics (56-state loop) in under 30 ms.
//  - BM_AnalyzeSynthetic48: a synthetic stable 48-state plant (24 lightly damped modes, damping
//    0.002-0.05, 80 Hz - 4.5 kHz, unit DC gain) in a dense random basis (fixed seed), as in
//    margins_bench.cc and simulate_bench.cc; 4 harmonics of 105 Hz with a tenth of case 3's gains
//    and phases phi_i = arg P(e^{j w_i}) - w_i (the design of simulate_bench.cc).
//  - BM_AnalyzeSynthetic48Case3: the same plant with case 3's Q as printed.
//  - BM_AnalyzeCase2: the paper's case 2 on the Appendix 4th-order plant (6-state loop).
//  - BM_AnalyzeCase3: the paper's case 3 as printed on the Appendix plant (12-state loop).
// Counters: loop states, grid points and evaluations of ComputeMargins, and analysis_ms, the
// Analysis::seconds of the last call.
#include <benchmark/benchmark.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "afc/analyze.h"
#include "afc/config.h"
#include "bench_plants.h"
#include "sysid/state_space.h"

namespace {

using sysid::StateSpace;

constexpr double kFs = 10000.0;
constexpr double kN = 95.238;  // f_r = 105 Hz, Section IV-A

const StateSpace& SyntheticPlant() { return flapkit_bench::SyntheticPlant48(); }

// The seed paper's Appendix 4th-order plant (data/reference/appendix_plant_4th_order.json).
const StateSpace& AppendixPlant() { return flapkit_bench::AppendixPlant4(); }

afc::AfcConfig Config(afc::Scheme scheme, const std::vector<double>& gamma,
                      const std::vector<double>& phi) {
  afc::AfcConfig c;
  c.sample_rate_hz = kFs;
  c.samples_per_cycle = kN;
  c.scheme = scheme;
  for (size_t i = 0; i < gamma.size(); ++i) {
    c.harmonics.push_back({static_cast<int>(i) + 1, gamma[i], phi[i]});
  }
  return c;
}

afc::AfcConfig SyntheticDesign() {
  std::vector<double> phi;
  for (int i = 1; i <= 4; ++i) {
    const double w = 2 * M_PI * i / kN;
    phi.push_back(std::arg(SyntheticPlant().Evaluate(w * kFs / (2 * M_PI))) - w);
  }
  return Config(afc::Scheme::kHrs, {0.0001, 0.0001, 0.00005, 0.000001}, phi);
}

afc::AfcConfig Case2() { return Config(afc::Scheme::kAfc, {-0.001}, {0.4}); }
afc::AfcConfig Case3() {
  return Config(afc::Scheme::kHrs, {0.001, 0.001, 0.0005, 0.00001}, {0.4, 0.0, -0.1, -0.8});
}

void Run(benchmark::State& state, const StateSpace& P, const afc::AfcConfig& c) {
  afc::Analysis a;
  for (auto _ : state) {
    a = afc::Analyze(P, c);
    benchmark::DoNotOptimize(a.harmonics.data());
  }
  state.counters["states"] = a.loop.order();
  state.counters["grid_points"] = a.margins.grid_points;
  state.counters["evaluations"] = a.margins.evaluations;
  state.counters["analysis_ms"] = a.seconds * 1e3;
  state.counters["stable"] = a.margins.closed_loop_stable ? 1 : 0;
  if (a.margins.status != sysid::MarginsStatus::kSuccess) {
    state.SkipWithError(a.margins.message.c_str());
  }
}

void BM_AnalyzeSynthetic48(benchmark::State& state) {
  Run(state, SyntheticPlant(), SyntheticDesign());
}
BENCHMARK(BM_AnalyzeSynthetic48)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_AnalyzeSynthetic48Case3(benchmark::State& state) { Run(state, SyntheticPlant(), Case3()); }
BENCHMARK(BM_AnalyzeSynthetic48Case3)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_AnalyzeCase2(benchmark::State& state) { Run(state, AppendixPlant(), Case2()); }
BENCHMARK(BM_AnalyzeCase2)->Unit(benchmark::kMillisecond)->MinTime(0.5);

void BM_AnalyzeCase3(benchmark::State& state) { Run(state, AppendixPlant(), Case3()); }
BENCHMARK(BM_AnalyzeCase3)->Unit(benchmark::kMillisecond)->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
