// Speed of ComputeMargins (sysid/margins.h). Issue: the margins of a 56-state AFC loop (a 48th-
// order plant times a 4-harmonic Q, eq. (25) of [PerezArancibia2011], 8 states) in under 20 ms.
//  - BM_MarginsIdentified48: the plant identified (CVA, order 48) from data/ident.csv in the
//    setup, as `flapkit identify data/ident.csv --order 48` does; L = -P Q, case 3's Q.
//  - BM_MarginsSynthetic48: a synthetic stable 48-state plant (24 lightly damped modes, damping
//    0.002-0.05, 80 Hz - 4.5 kHz) in a dense random basis (fixed seed), times the same Q.
//  - BM_MarginsCase2: the paper's case-2 loop (6 states), for scale.
// Counters: grid points and evaluations of L per call.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "bench_paths.h"
#include "bench_plants.h"
#include "sysid/csv.h"
#include "sysid/margins.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"
#include "util/plants.h"

namespace {

using sysid::StateSpace;

constexpr double kFs = 10000.0;

StateSpace Make(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, const Eigen::RowVectorXd& C,
                double D) {
  return flapkit_test::MakeStateSpace(A, B, C, D, kFs);
}

// Eq. (25): Q = -sum_i gamma_i (z cos phi_i - cos(w_i + phi_i)) / (z^2 - 2 z cos w_i + 1).
StateSpace HrsQ(const std::vector<double>& gamma, const std::vector<double>& phi, double N) {
  const int h = static_cast<int>(gamma.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * h, 2 * h);
  Eigen::VectorXd B = Eigen::VectorXd::Zero(2 * h);
  Eigen::RowVectorXd C = Eigen::RowVectorXd::Zero(2 * h);
  for (int i = 0; i < h; ++i) {
    const double w = 2 * M_PI * (i + 1) / N;
    A(2 * i, 2 * i) = 2 * std::cos(w);
    A(2 * i, 2 * i + 1) = -1;
    A(2 * i + 1, 2 * i) = 1;
    B(2 * i) = 1;
    C(2 * i) = -gamma[i] * std::cos(phi[i]);
    C(2 * i + 1) = gamma[i] * std::cos(w + phi[i]);
  }
  return Make(A, B, C, 0.0);
}

// Eq. (24): L = -P Q (Q first): the series connection Q then P (util/plants.h), negated.
StateSpace Loop(const StateSpace& P, const StateSpace& Q) {
  StateSpace L = flapkit_test::SeriesOf(Q, P);
  L.C = -L.C;
  L.D = -L.D;
  return L;
}

StateSpace CaseThreeQ() {
  return HrsQ({0.001, 0.001, 0.0005, 0.00001}, {0.4, 0.0, -0.1, -0.8}, 95.238);
}

const StateSpace& IdentifiedLoop() {
  static const StateSpace L = [] {
    const sysid::IoRecord rec = sysid::ReadIoCsv(flapkit_bench::SourcePath("data/ident.csv"));
    sysid::SubspaceOptions opt;
    opt.order = 48;
    sysid::IdentifyResult r = sysid::IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, opt);
    return Loop(r.model, CaseThreeQ());
  }();
  return L;
}

const StateSpace& SyntheticLoop() {
  static const StateSpace L = Loop(flapkit_bench::SyntheticPlant48(), CaseThreeQ());
  return L;
}

const StateSpace& Case2Loop() {
  static const StateSpace L = Loop(flapkit_bench::AppendixPlant4(), HrsQ({-0.001}, {0.4}, 95.238));
  return L;
}

void Run(benchmark::State& state, const StateSpace& L) {
  sysid::Margins m;
  for (auto _ : state) {
    m = sysid::ComputeMargins(L);
    benchmark::DoNotOptimize(m.modulus_margin);
  }
  state.counters["states"] = L.order();
  state.counters["grid_points"] = m.grid_points;
  state.counters["evaluations"] = m.evaluations;
  state.counters["gain_crossings"] = static_cast<double>(m.gain_crossings.size());
  state.counters["phase_crossings"] = static_cast<double>(m.phase_crossings.size());
  if (m.status != sysid::MarginsStatus::kSuccess) state.SkipWithError(m.message.c_str());
}

void BM_MarginsIdentified48(benchmark::State& state) { Run(state, IdentifiedLoop()); }
BENCHMARK(BM_MarginsIdentified48)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_MarginsSynthetic48(benchmark::State& state) { Run(state, SyntheticLoop()); }
BENCHMARK(BM_MarginsSynthetic48)->Unit(benchmark::kMillisecond)->MinTime(1.0);

void BM_MarginsCase2(benchmark::State& state) { Run(state, Case2Loop()); }
BENCHMARK(BM_MarginsCase2)->Unit(benchmark::kMillisecond)->MinTime(0.5);

}  // namespace

BENCHMARK_MAIN();
