// Speed of model reduction (issue: reduce 48 -> 12 in under 5 ms).
#include <benchmark/benchmark.h>

#include "bench_paths.h"
#include "sysid/balanced_truncation.h"
#include "sysid/csv.h"
#include "sysid/subspace.h"

namespace {

using namespace sysid;

// The order-48 model identified from the shipped record (what a user reduces).
const StateSpace& Model48() {
  static const StateSpace m = [] {
    const IoRecord rec = ReadIoCsv(flapkit_bench::SourcePath("data/ident.csv"));
    SubspaceOptions opt;
    opt.order = 48;
    return IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, opt).model;
  }();
  return m;
}

// ReduceModel(Model48(), opt), timed.
void TimeReduce(benchmark::State& state, const ReduceOptions& opt) {
  for (auto _ : state) {
    ReduceResult r = ReduceModel(Model48(), opt);
    benchmark::DoNotOptimize(r.model.A.data());
  }
}

void BM_Reduce48To12(benchmark::State& state) {
  ReduceOptions opt;
  opt.order = 12;
  TimeReduce(state, opt);
}
BENCHMARK(BM_Reduce48To12)->Unit(benchmark::kMillisecond);

void BM_Reduce48To4MatchDc(benchmark::State& state) {
  ReduceOptions opt;
  opt.order = 4;
  opt.method = ReductionMethod::kMatchDc;
  TimeReduce(state, opt);
}
BENCHMARK(BM_Reduce48To4MatchDc)->Unit(benchmark::kMillisecond);

void BM_Reduce48To4Band(benchmark::State& state) {
  ReduceOptions opt;
  opt.order = 4;
  opt.band_lo_hz = 50;
  opt.band_hi_hz = 500;
  TimeReduce(state, opt);
}
BENCHMARK(BM_Reduce48To4Band)->Unit(benchmark::kMillisecond);

void BM_HankelSingularValues48(benchmark::State& state) {
  for (auto _ : state) {
    Eigen::VectorXd h = HankelSingularValues(Model48());
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_HankelSingularValues48)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
