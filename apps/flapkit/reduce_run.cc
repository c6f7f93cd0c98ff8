// The typed run of `flapkit reduce` (flapkit/reduce.h): the flags' checks, the reduction of a
// flapkit.statespace/1 model, the reduced model's provenance, the model file and the Hankel
// singular value plot. A sparse descriptor model (--mtx) is reduce_sparse.cc.
#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "flapkit/reduce.h"
#include "flapkit/run_support.h"
#include "sysid/bode.h"
#include "sysid/mat_file.h"

namespace flapkit {
namespace reduce_run {
namespace {

// The dense reduction's options, after the checks that need no model.
sysid::ReduceOptions PlanDense(const ReduceOptions& f) {
  if (!f.order_given) throw UsageError("--order is required (the states to keep)");
  sysid::ReduceOptions opt;
  opt.order = f.order;
  if (f.method == "balanced") {
    opt.method = sysid::ReductionMethod::kBalanced;
  } else if (f.method == "matchdc") {
    opt.method = sysid::ReductionMethod::kMatchDc;
  } else {
    throw UsageError("--method is '" + f.method + "': choose balanced or matchdc");
  }
  if (!f.band.empty()) std::tie(opt.band_lo_hz, opt.band_hi_hz) = ParseBandHz(f.band);
  if (!f.out.empty()) CheckWritable(f.out, "-o");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  CheckOutputs({f.model}, {{"-o", f.out}, {"--plot", f.plot}});
  return opt;
}

// MODEL.json or --mtx PREFIX, exactly one; the sparse-only flags only with --mtx.
void CheckModelFlags(const ReduceOptions& f) {
  if (SparseModelGiven("reduce", f.model, f.mtx)) return;
  for (const auto& [flag, value] : {std::pair<const char*, const std::string*>{"--fs", &f.fs},
                                    {"--tolerance", &f.tolerance},
                                    {"--max-iterations", &f.max_iterations},
                                    {"--shifts", &f.shifts}}) {
    if (!value->empty()) {
      throw UsageError(std::string(flag) + " applies only with --mtx PREFIX (sparse models)");
    }
  }
}

ReduceOutcome RunDense(const ReduceOptions& f) {
  const sysid::ReduceOptions opt = PlanDense(f);
  const sysid::StateSpace sys = sysid::ReadStateSpace(f.model);
  // The band's Nyquist limit depends on the model: ReduceModel checks it.
  if (const std::string err = opt.Validate(); !err.empty()) throw UsageError(err);
  if (f.order >= sys.order()) {
    throw UsageError("--order " + std::to_string(f.order) + " must be below the model's order " +
                     std::to_string(sys.order()) + " (" + f.model + ")");
  }
  ReduceOutcome o;
  o.dense = sysid::ReduceModel(sys, opt);
  sysid::ReduceResult& r = o.dense;
  if (!r.summary.ok()) throw NumericalError(r.summary.message);
  WarningLog log;
  log.Add(r.summary.warnings);
  const bool band = !f.band.empty();
  if (band) o.band_hz = std::make_pair(opt.band_lo_hz, opt.band_hi_hz);
  nlohmann::json prov = sys.provenance;
  prov["reduced_from"] = {{"source", f.model}, {"order", sys.order()}};
  prov["reduction"] = {
      {"method", f.method},
      {"order", f.order},
      {"error_bound", band ? nlohmann::json(nullptr) : nlohmann::json(r.error_bound)},
      {"band_hz",
       band ? nlohmann::json({opt.band_lo_hz, opt.band_hi_hz}) : nlohmann::json(nullptr)},
      {"unstable_states_kept", r.unstable_states}};
  prov["order"] = f.order;
  r.model.provenance = prov;
  if (f.normalize_dc) r.model = sysid::NormalizeDcGain(r.model);  // records the factor
  if (!f.out.empty()) sysid::WriteModel(r.model, f.out);          // MAT file when it ends in .mat
  if (!f.plot.empty()) {
    const std::string what =
        band ? "band-weighted Hankel singular values" : "Hankel singular values";
    RenderPlot(HankelFigure(r.hankel_singular_values, f.order - r.unstable_states,
                            what + " of " + ModelLabel(f.model, sys.order())),
               f.plot);
  }
  o.full_order = sys.order();
  o.full_dc_gain = sys.DcGain();
  o.warnings = log.Take();
  return o;
}

}  // namespace
}  // namespace reduce_run

void ReduceOptions::Validate() const {
  DenseOrSparse(
      *this, &reduce_run::CheckModelFlags,
      [](const ReduceOptions& f) { (void)reduce_run::PlanDense(f); }, &CheckSparseReduce);
}

ReduceOutcome RunReduce(const ReduceOptions& f) {
  ReduceOutcome o =
      DenseOrSparse(f, &reduce_run::CheckModelFlags, &reduce_run::RunDense, &RunSparseReduce);
  o.sparse = !f.mtx.empty();
  o.source = o.sparse ? f.mtx : f.model;
  o.method = f.method;
  o.order = f.order;
  o.output = f.out;
  o.plot = f.plot;
  return o;
}

}  // namespace flapkit
