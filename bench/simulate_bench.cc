// Speed of the AFC simulators and of WelchPsd (afc/simulate.h, afc/psd.h). Issue target: 10 s
// at 10 kHz (100,000 samples) of the 4-harmonic HRS law, eqs. (16)-(18) of [PerezArancibia2011],
// on a 48-state plant in under 50 ms.
//  - BM_SimulateHrsSynthetic48: a synthetic stable 48-state plant (24 lightly damped modes,
//    damping 0.002-0.05, 80 Hz - 4.5 kHz, unit DC gain) in a dense random basis (fixed seed), as
//    in margins_bench.cc; the simulator takes the modal path.
//  - BM_SimulateHrsHessenberg50: the same plant with a hidden 2 x 2 Jordan block appended
//    (neither controllable nor observable): the eigenvectors are singular, so the simulator
//    falls back to the upper Hessenberg form, O(n^2 / 2) per step.
//  - BM_SimulateLtiSynthetic48: the LTI loop with Q of eq. (25) on the same plant.
//  - BM_MakeScenario: the exogenous signals alone (reference, two disturbance harmonics, noise).
//  - BM_WelchPsd100k: the PSD of the simulated e (100,000 samples, segments of 8192, 50 %).
// Time per call includes first-touching the result's ~12 MB (K x 4 alpha and beta, and the
// signal vectors); the loop_ms counter is SimulationResult::seconds of the last call.
#include <benchmark/benchmark.h>

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "afc/config.h"
#include "afc/simulate.h"
#include "bench_plants.h"
#include "sysid/state_space.h"
#include "util/plants.h"

namespace {

using sysid::StateSpace;

constexpr double kFs = 10000.0;

const StateSpace& SyntheticPlant() { return flapkit_bench::SyntheticPlant48(); }

const StateSpace& HessenbergPlant() {
  static const StateSpace P = flapkit_test::WithHiddenJordanBlock(SyntheticPlant());
  return P;
}

// A tenth of case 3's gains, phases phi_i = arg P(e^{j w_i}) - w_i: the first-order rule that
// moves each closed-loop pole near e^{j w_i} inward for gamma_i > 0 (tests/afc/simulate_test.cc,
// StableCase3). Closed-loop pole radius 0.99999986 by the LTI analysis; with case 3's full gains
// other lightly damped modes of this plant go unstable (radius 1.0011), and a run that diverges
// stops early.
afc::AfcConfig Config() {
  afc::AfcConfig c;
  c.sample_rate_hz = kFs;
  c.samples_per_cycle = 95.238;
  c.scheme = afc::Scheme::kHrs;
  const double gamma[] = {0.0001, 0.0001, 0.00005, 0.000001};
  for (int i = 1; i <= 4; ++i) {
    const double w = 2 * M_PI * i / c.samples_per_cycle;
    const double phi = std::arg(SyntheticPlant().Evaluate(w * kFs / (2 * M_PI))) - w;
    c.harmonics.push_back({i, gamma[i - 1], phi});
  }
  c.simulation.seconds = 10.0;
  c.simulation.disturbance = {{2, 0.1, 0.3}, {3, 0.05, -1.0}};
  c.simulation.noise_std = 0.01;
  return c;
}

void Report(benchmark::State& state, const afc::SimulationResult& r, int order) {
  state.counters["samples"] = static_cast<double>(r.e.size());
  state.counters["states"] = order;
  state.counters["rms_error"] = r.rms_error;
  state.counters["loop_ms"] = r.seconds * 1e3;  // the last run's loop alone
  if (r.e.size() != 100000) state.SkipWithError("the run was truncated (diverged)");
}

void RunAdaptive(benchmark::State& state, const StateSpace& P) {
  const afc::AfcConfig c = Config();
  const afc::Scenario sc = afc::MakeScenario(c);
  afc::SimulationResult r;
  for (auto _ : state) {
    r = afc::SimulateAdaptive(P, c, sc);
    benchmark::DoNotOptimize(r.e.data());
  }
  Report(state, r, P.order());
}

void BM_SimulateHrsSynthetic48(benchmark::State& state) { RunAdaptive(state, SyntheticPlant()); }
BENCHMARK(BM_SimulateHrsSynthetic48)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_SimulateHrsHessenberg50(benchmark::State& state) { RunAdaptive(state, HessenbergPlant()); }
BENCHMARK(BM_SimulateHrsHessenberg50)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_SimulateLtiSynthetic48(benchmark::State& state) {
  const afc::AfcConfig c = Config();
  const afc::Scenario sc = afc::MakeScenario(c);
  afc::SimulationResult r;
  for (auto _ : state) {
    r = afc::SimulateLti(SyntheticPlant(), c, sc);
    benchmark::DoNotOptimize(r.e.data());
  }
  Report(state, r, SyntheticPlant().order());
}
BENCHMARK(BM_SimulateLtiSynthetic48)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_MakeScenario(benchmark::State& state) {
  const afc::AfcConfig c = Config();
  for (auto _ : state) {
    afc::Scenario sc = afc::MakeScenario(c);
    benchmark::DoNotOptimize(sc.v.data());
  }
}
BENCHMARK(BM_MakeScenario)->Unit(benchmark::kMillisecond)->MinTime(0.5);

void BM_WelchPsd100k(benchmark::State& state) {
  const afc::AfcConfig c = Config();
  const afc::SimulationResult r = afc::SimulateAdaptive(SyntheticPlant(), c, afc::MakeScenario(c));
  afc::Psd psd;
  for (auto _ : state) {
    psd = afc::WelchPsd(r.e, kFs);
    benchmark::DoNotOptimize(psd.density.data());
  }
  state.counters["bins"] = static_cast<double>(psd.density.size());
}
BENCHMARK(BM_WelchPsd100k)->Unit(benchmark::kMillisecond)->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
