// Frequency response of a 48-state model (the paper's identified order) at 10,000 points.
// Target: under 5 ms on the modal path of FrequencyEvaluator. For comparison: its Hessenberg path
// (forced by appending an uncontrollable, unobservable 2 x 2 Jordan block: the same G, 50 states),
// a dense LU per point (StateSpace::Evaluate), the one-off decomposition, and the bode pieces
// built on them (BodeResponse, SummarizeResponse, the CSV text).
// The model: a stable random 48-state system in modal form (24 pole pairs, radii 0.6-0.995,
// fixed seed) rotated into a random orthogonal basis. If /tmp/m48.json exists (an identified
// 48th-order model, `flapkit identify ... --order 48 -o /tmp/m48.json`) it is timed too.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "bench_plants.h"
#include "sysid/bode.h"
#include "sysid/frequency_response.h"
#include "sysid/state_space.h"
#include "util/plants.h"

namespace {

constexpr int kPoints = 10000;
constexpr double kFsHz = 10000.0;

sysid::StateSpace RandomModalSystem(int n, uint64_t seed) {
  return flapkit_test::RandomStableSystem(n, seed, kFsHz, [](int m, std::mt19937_64& rng) {
    return flapkit_bench::OrthogonalFactor(flapkit_test::GaussianMatrix(m, rng));
  });
}

const sysid::StateSpace& Model48() {
  static const sysid::StateSpace s = RandomModalSystem(48, 48);
  return s;
}

const std::vector<double>& Grid() {
  static const std::vector<double> g = sysid::LogGrid(1.0, 0.5 * kFsHz, kPoints);
  return g;
}

void SetCounters(benchmark::State& state, int points) {
  state.SetItemsProcessed(state.iterations() * points);
  state.counters["ns_per_point"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * points,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// G at 10,000 points with a ready evaluator (decomposition excluded).
void EvaluatePoints(benchmark::State& state, const sysid::StateSpace& sys, bool expect_modal) {
  const sysid::FrequencyEvaluator ev(sys);
  if (ev.modal() != expect_modal) {
    state.SkipWithError(expect_modal ? "evaluator is not modal" : "evaluator is modal");
    return;
  }
  for (auto _ : state) {
    Eigen::VectorXcd g = ev.AtHz(Grid());
    benchmark::DoNotOptimize(g.data());
  }
  SetCounters(state, kPoints);
}

void BM_Modal48(benchmark::State& state) { EvaluatePoints(state, Model48(), true); }
BENCHMARK(BM_Modal48)->Unit(benchmark::kMillisecond);

void BM_Hessenberg48(benchmark::State& state) {
  static const sysid::StateSpace s = flapkit_test::WithHiddenJordanBlock(Model48());
  EvaluatePoints(state, s, false);
}
BENCHMARK(BM_Hessenberg48)->Unit(benchmark::kMillisecond);

// A dense LU of zI - A per point (StateSpace::Evaluate), on 1,000 of the points.
void BM_DenseLu48(benchmark::State& state) {
  const sysid::StateSpace& s = Model48();
  const std::vector<double>& grid = Grid();
  for (auto _ : state) {
    for (int k = 0; k < kPoints; k += 10) {
      std::complex<double> g = s.Evaluate(grid[static_cast<size_t>(k)]);
      benchmark::DoNotOptimize(g);
    }
  }
  SetCounters(state, kPoints / 10);
}
BENCHMARK(BM_DenseLu48)->Unit(benchmark::kMillisecond);

// The one-off decomposition: eigen-decomposition, cond(V) by SVD, residues.
void BM_EvaluatorSetup48(benchmark::State& state) {
  for (auto _ : state) {
    sysid::FrequencyEvaluator ev(Model48());
    benchmark::DoNotOptimize(&ev);
  }
}
BENCHMARK(BM_EvaluatorSetup48)->Unit(benchmark::kMillisecond);

// BodeResponse end to end: setup, 10,000 points, dB and unwrapped phase.
void BM_BodeResponse48(benchmark::State& state) {
  for (auto _ : state) {
    sysid::FrequencyResponseTable t = sysid::BodeResponse(Model48(), Grid());
    benchmark::DoNotOptimize(t.phase_deg.data());
  }
  SetCounters(state, kPoints);
}
BENCHMARK(BM_BodeResponse48)->Unit(benchmark::kMillisecond);

// The CSV text of 10,000 rows (std::to_chars, shortest round-trip).
void BM_FrequencyResponseCsv(benchmark::State& state) {
  const sysid::FrequencyResponseTable t = sysid::BodeResponse(Model48(), Grid());
  for (auto _ : state) {
    std::string csv = sysid::FrequencyResponseCsv(t);
    benchmark::DoNotOptimize(csv.data());
  }
  SetCounters(state, kPoints);
}
BENCHMARK(BM_FrequencyResponseCsv)->Unit(benchmark::kMillisecond);

// SummarizeResponse: 20,000-point peak grid, refinement, poles and modes.
void BM_SummarizeResponse48(benchmark::State& state) {
  int evaluations = 0;
  for (auto _ : state) {
    sysid::BodeSummary s = sysid::SummarizeResponse(Model48());
    evaluations = s.peak_evaluations;
    benchmark::DoNotOptimize(s.peak_hz);
  }
  state.counters["evaluations"] = evaluations;
}
BENCHMARK(BM_SummarizeResponse48)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  // The identified model, when there is one.
  const std::string identified = "/tmp/m48.json";
  std::error_code ec;
  if (std::filesystem::exists(identified, ec)) {
    try {
      static const sysid::StateSpace m = sysid::ReadStateSpace(identified);
      static const bool modal = sysid::FrequencyEvaluator(m).modal();
      benchmark::RegisterBenchmark("BM_Identified/m48.json", [](benchmark::State& state) {
        EvaluatePoints(state, m, modal);
        state.SetLabel(std::to_string(m.order()) + " states, " + (modal ? "modal" : "Hessenberg"));
      })->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark("BM_IdentifiedSummary/m48.json", [](benchmark::State& state) {
        for (auto _ : state) {
          sysid::BodeSummary s = sysid::SummarizeResponse(m);
          benchmark::DoNotOptimize(s.peak_hz);
        }
      })->Unit(benchmark::kMillisecond);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "skipping %s: %s\n", identified.c_str(), e.what());
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
