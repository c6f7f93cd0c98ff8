// Speed of identification (issue: order 48 from 200,000 samples, CSV reading included, under
// 150 ms on one core; time linear in the record length from 20,000 to 2,000,000 samples).
// Peak memory is measured on the whole command by bench/run.sh (/usr/bin/time).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "bench_paths.h"
#include "sysid/arx.h"
#include "sysid/csv.h"
#include "sysid/input_matrices.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"

namespace {

using namespace sysid;

const std::string kIdent = flapkit_bench::SourcePath("data/ident.csv");

// The truth plant driven by clipped white noise (std 0.3) plus white output noise at 30 dB,
// of any length: the scaling study needs records longer than the shipped one.
const IoRecord& SyntheticRecord(long n) {
  static std::map<long, IoRecord> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  const StateSpace truth = ReadStateSpace(flapkit_bench::SourcePath("data/truth_plant.json"));
  std::mt19937_64 gen(2024);
  std::normal_distribution<double> nd(0.0, 1.0);
  IoRecord r;
  r.u.resize(n);
  for (long k = 0; k < n; ++k) r.u(k) = std::clamp(0.3 * nd(gen), -1.0, 1.0);
  r.y = Simulate(truth, r.u);
  const double noise = std::sqrt(r.y.squaredNorm() / n / 1000.0);
  for (long k = 0; k < n; ++k) r.y(k) += noise * nd(gen);
  r.sample_rate_hz = 10000.0;
  return cache.emplace(n, std::move(r)).first->second;
}

// The measure: read data/ident.csv and identify order 48 (default CVA, horizon 60).
void BM_ReadAndIdentifyOrder48(benchmark::State& state) {
  for (auto _ : state) {
    const IoRecord rec = ReadIoCsv(kIdent);
    SubspaceOptions opt;
    opt.order = 48;
    IdentifyResult r = IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, opt);
    benchmark::DoNotOptimize(r.model.A.data());
  }
  state.SetItemsProcessed(state.iterations() * 200000);
}
BENCHMARK(BM_ReadAndIdentifyOrder48)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_IdentifyOrder48ByWeighting(benchmark::State& state) {
  const IoRecord rec = ReadIoCsv(kIdent);
  const auto w = static_cast<SubspaceWeighting>(state.range(0));
  for (auto _ : state) {
    SubspaceOptions opt;
    opt.order = 48;
    opt.weighting = w;
    IdentifyResult r = IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, opt);
    benchmark::DoNotOptimize(r.model.A.data());
  }
  state.SetLabel(ToString(w));
}
BENCHMARK(BM_IdentifyOrder48ByWeighting)
    ->Arg(static_cast<int>(SubspaceWeighting::kN4sid))
    ->Arg(static_cast<int>(SubspaceWeighting::kMoesp))
    ->Arg(static_cast<int>(SubspaceWeighting::kCva))
    ->Unit(benchmark::kMillisecond);

// Time against record length: O(N) means the per-sample time stays flat.
void BM_IdentifyOrder48Scaling(benchmark::State& state) {
  const IoRecord& rec = SyntheticRecord(state.range(0));
  for (auto _ : state) {
    SubspaceOptions opt;
    opt.order = 48;
    IdentifyResult r = IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, opt);
    benchmark::DoNotOptimize(r.model.A.data());
  }
  state.SetComplexityN(state.range(0));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_IdentifyOrder48Scaling)
    ->Arg(20000)
    ->Arg(50000)
    ->Arg(200000)
    ->Arg(500000)
    ->Arg(2000000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);

// The two projection paths (sysid/subspace.h) on the same records: the cost of the LQ
// factorisation, O(N (4i)^2), against the Gram matrix's O(N i). Args: samples, order (the
// default horizon: 30 at order 6, 60 at 48), projection (1 gram, 2 lq). The label gives
// N (4i)^2, the quantity kLqAutoMaxWork bounds (docs/identification.md).
void BM_IdentifyProjection(benchmark::State& state) {
  const IoRecord& rec = SyntheticRecord(state.range(0));
  const auto projection = static_cast<SubspaceProjection>(state.range(2));
  SubspaceOptions opt;
  opt.order = static_cast<int>(state.range(1));
  opt.projection = projection;
  for (auto _ : state) {
    IdentifyResult r = IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, opt);
    benchmark::DoNotOptimize(r.model.A.data());
  }
  const double rows = 4.0 * DefaultHorizon(opt.order, state.range(0));
  char label[64];
  std::snprintf(label, sizeof label, "%s N(4i)^2=%.3g", ToString(projection),
                static_cast<double>(state.range(0)) * rows * rows);
  state.SetLabel(label);
}
BENCHMARK(BM_IdentifyProjection)
    ->ArgsProduct({{1000, 5000, 20000}, {6, 48}, {1, 2}})
    ->Unit(benchmark::kMillisecond);

// The B, D, x0 fit with the order-48 poles of the sample record (issue 15, item 8): its normal
// equations in closed form (1: Stein equations, O(n N)) or from one outer product per sample
// (0: O(n^2 N)), as identify runs it (initial state estimated).
void BM_ModalFitOrder48(benchmark::State& state) {
  const IoRecord rec = ReadIoCsv(kIdent);
  SubspaceOptions opt;
  opt.order = 48;
  const Eigen::VectorXcd poles =
      IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, opt).model.Poles();
  InputMatricesOptions fit;
  fit.estimate_x0 = true;
  fit.closed_form = state.range(0) != 0;
  for (auto _ : state) {
    ModalFitResult r = FitWithFixedPoles(poles, rec.u, rec.y, fit);
    benchmark::DoNotOptimize(r.model.B.data());
    if (fit.closed_form && (!r.closed_form || r.closed_form_summed > 0)) {
      state.SkipWithError("the closed form was not used throughout");
    }
  }
  state.SetLabel(state.range(0) ? "closed form" : "per-sample products");
}
BENCHMARK(BM_ModalFitOrder48)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// ARX 48/48 (Octave's arx takes 6.9 s and 1.1 GB on such a record, per the issue).
void BM_Arx48(benchmark::State& state) {
  const IoRecord rec = ReadIoCsv(kIdent);
  for (auto _ : state) {
    ArxOptions opt;
    opt.na = 48;
    opt.nb = 48;
    opt.nk = 1;
    ArxResult r = IdentifyArx(rec.u, rec.y, rec.sample_rate_hz, opt);
    benchmark::DoNotOptimize(r.model.A.data());
  }
}
BENCHMARK(BM_Arx48)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
