// Speed and effect of prediction-error refinement (`identify --refine`, sysid/refine.h): on a
// 1,000-sample record at order 8 and on the 200,000-sample sample record at order 48, the time
// of RefineModel and the validation fit (from zero state, on the next 1,000 samples of
// data/validate.csv or on all of its 100,000) before and after, as counters.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "bench_paths.h"
#include "sysid/csv.h"
#include "sysid/refine.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"

namespace {

using namespace sysid;

const IoRecord& Record(const char* name) {
  static IoRecord ident = ReadIoCsv(flapkit_bench::SourcePath("data/ident.csv"));
  static IoRecord validate = ReadIoCsv(flapkit_bench::SourcePath("data/validate.csv"));
  return std::string(name) == "ident" ? ident : validate;
}

void Refine(benchmark::State& state, long samples, int order) {
  const IoRecord& est = Record("ident");
  const IoRecord& val = Record("validate");
  const Eigen::VectorXd u = est.u.head(samples), y = est.y.head(samples);
  const Eigen::Index nv = std::min<Eigen::Index>(samples, val.u.size());  // 100,000 samples
  const Eigen::VectorXd uv = val.u.head(nv), yv = val.y.head(nv);
  SubspaceOptions so;
  so.order = order;
  const IdentifyResult id = IdentifySubspace(u, y, est.sample_rate_hz, so);
  RefineResult r;
  for (auto _ : state) {
    r = RefineModel(id.model, u, y);
    benchmark::DoNotOptimize(r.model.A.data());
  }
  state.counters["iterations"] = r.iterations;
  state.counters["evaluations"] = r.evaluations;
  state.counters["cost_ratio"] = r.cost_after / r.cost_before;
  state.counters["fit_est_before"] = r.fit_before;
  state.counters["fit_est_after"] = r.fit_after;
  state.counters["fit_val_before"] = ValidateModel(id.model, uv, yv).fit_percent;
  state.counters["fit_val_after"] = ValidateModel(r.model, uv, yv).fit_percent;
  state.SetLabel(ToString(r.status));
}

void BM_RefineOrder8Samples1000(benchmark::State& state) { Refine(state, 1000, 8); }
BENCHMARK(BM_RefineOrder8Samples1000)->Unit(benchmark::kMillisecond);

// One run: each LM iteration forms J^T J of a 200,000 x 145 Jacobian.
void BM_RefineOrder48Samples200000(benchmark::State& state) { Refine(state, 200000, 48); }
BENCHMARK(BM_RefineOrder48Samples200000)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
