// The typed run of `flapkit reduce` (flapkit/reduce.h): the flags' checks, the reduction of a
// flapkit.statespace/1 model or of a sparse descriptor model (--mtx), the reduced model's
// provenance, the model file and the Hankel singular value plot.
#include <chrono>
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

constexpr const char* kSparseMethod = "low-rank square-root balanced truncation (LR-ADI)";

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

int ParseSparseCount(const std::string& flag, const std::string& text, int min,
                     const std::string& what) {
  try {
    size_t pos = 0;
    const long long v = std::stoll(text, &pos);
    if (pos == text.size() && v >= min && v <= 1000000000LL) return static_cast<int>(v);
  } catch (const std::exception&) {
  }
  throw UsageError(flag + " is '" + text + "': give " + what);
}

// The sparse reduction's options (--mtx), after the checks that need no model.
struct SparsePlan {
  double fs = 0;
  sysid::SparseReduceOptions opt;
};

SparsePlan PlanSparse(const ReduceOptions& f) {
  if (!f.order_given) throw UsageError("--order is required (the states to keep)");
  if (f.method != "balanced") {
    throw UsageError("--method " + f.method +
                     " is not available with --mtx (sparse models are "
                     "reduced by low-rank balanced truncation only)");
  }
  if (!f.band.empty()) {
    throw UsageError(
        "--band is not available with --mtx (no frequency-weighted low-rank "
        "method; check the band with flapkit compare)");
  }
  if (f.fs.empty()) {
    throw UsageError("--mtx needs --fs HZ (Matrix Market files carry no sample rate)");
  }
  SparsePlan p;
  p.fs = ParsePositive("--fs", f.fs, "the sample rate in Hz (e.g. --fs 10000)");
  p.opt.order = f.order;
  if (!f.tolerance.empty()) {
    p.opt.tolerance =
        ParsePositive("--tolerance", f.tolerance, "a positive relative residual (default 1e-10)");
  }
  if (!f.max_iterations.empty()) {
    p.opt.max_iterations = ParseSparseCount("--max-iterations", f.max_iterations, 1,
                                            "a positive integer (ADI steps per Gramian, default " +
                                                std::to_string(p.opt.max_iterations) + ")");
  }
  if (!f.shifts.empty()) {
    p.opt.shifts = ParseSparseCount("--shifts", f.shifts, 0,
                                    "a non-negative integer (0: automatic, the default)");
  }
  if (const std::string err = p.opt.Validate(); !err.empty()) throw UsageError(err);
  if (!f.out.empty()) CheckWritable(f.out, "-o");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  CheckOutputs(SparseInputs(f.mtx), {{"-o", f.out}, {"--plot", f.plot}});
  return p;
}

// MODEL.json or --mtx PREFIX, exactly one; the sparse-only flags only with --mtx.
void CheckModelFlags(const ReduceOptions& f) {
  if (!f.mtx.empty() && !f.model.empty()) {
    throw UsageError("give a model file " + f.model + " or --mtx " + f.mtx + ", not both");
  }
  if (!f.mtx.empty()) return;
  if (f.model.empty()) {
    throw UsageError(
        "reduce needs a model: MODEL.json, or --mtx PREFIX --fs HZ for a sparse "
        "descriptor model (see 'flapkit help reduce')");
  }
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
  if (r.status != sysid::ReduceStatus::kSuccess) throw NumericalError(r.message);
  WarningLog log;
  log.Add(r.warnings);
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

// The ADI iteration did not converge: why, and what to change.
void CheckConverged(const ReduceOptions& f, const sysid::SparseReduceOptions& opt,
                    const sysid::SparseReduceResult& r) {
  const bool adi_short = !(r.adi.residual_controllability < opt.tolerance) ||
                         !(r.adi.residual_observability < opt.tolerance);
  if (!r.converged && !adi_short) throw NumericalError(f.mtx + ": " + r.message);
  if (!r.converged) {
    throw NumericalError(
        f.mtx + ": the LR-ADI iteration did not converge within --max-iterations " +
        std::to_string(opt.max_iterations) + ": relative residual reached " +
        Fmt(r.adi.residual_controllability, 3) + " (controllability Gramian, " +
        std::to_string(r.adi.iterations_controllability) + " steps) and " +
        Fmt(r.adi.residual_observability, 3) + " (observability, " +
        std::to_string(r.adi.iterations_observability) + " steps), --tolerance " +
        Fmt(opt.tolerance, 3) + " (raise --max-iterations or --tolerance); nothing written");
  }
}

nlohmann::json SparseProvenance(const ReduceOptions& f, const sysid::SparseDescriptor& sys,
                                const sysid::SparseReduceOptions& opt,
                                const sysid::SparseReduceResult& r) {
  nlohmann::json prov =
      r.model.provenance.is_object() ? r.model.provenance : nlohmann::json::object();
  prov["method"] = kSparseMethod;
  prov["order"] = r.model.order();
  prov["source"] = f.mtx;
  prov["states"] = sys.order();
  prov["flapkit_version"] = kVersion;
  prov["reduced_from"] = {{"source", f.mtx},
                          {"order", sys.order()},
                          {"format", "Matrix Market descriptor (PREFIX_{E,A,B,C,D}.mtx)"},
                          {"identity_E", sys.identity_E()}};
  prov["reduction"] = {{"method", kSparseMethod},
                       {"order", r.model.order()},
                       {"error_bound", r.error_bound},
                       {"tolerance", opt.tolerance},
                       {"max_iterations", opt.max_iterations}};
  prov["reduction"].update(AdiJson(r.adi));
  return prov;
}

ReduceOutcome RunSparse(const ReduceOptions& f) {
  const SparsePlan p = PlanSparse(f);
  const sysid::SparseReduceOptions& opt = p.opt;
  const sysid::SparseDescriptor sys = sysid::ReadSparseDescriptor(f.mtx, p.fs);
  if (f.order >= sys.order()) {
    throw UsageError("--order " + std::to_string(f.order) + " must be below the model's order " +
                     std::to_string(sys.order()) + " (" + f.mtx + ")");
  }
  if (!f.quiet) {
    Progress("reduce: low-rank ADI on " + std::to_string(sys.order()) +
             " states (sparse LU solves; --quiet hides this) ...");
  }
  const auto adi_start = std::chrono::steady_clock::now();
  ReduceOutcome o;
  o.reduced_sparse = sysid::ReduceSparse(sys, opt);
  sysid::SparseReduceResult& r = o.reduced_sparse;
  if (!f.quiet) {
    Progress(
        "reduce: ADI done in " +
        Fmt(std::chrono::duration<double>(std::chrono::steady_clock::now() - adi_start).count(),
            3) +
        " s");
  }
  CheckConverged(f, opt, r);
  WarningLog log;
  // e.g. the order cut at the numerical rank, the error bound below the HSVs' resolution
  log.Add(r.summary.warnings);
  // G(1) of the full model by one sparse solve (the model is stable, so z = 1 is regular).
  o.full_dc_gain = std::numeric_limits<double>::quiet_NaN();
  try {
    const sysid::SparseFrequencyEvaluator ev(sys);
    o.full_dc_gain = ev.AtZ(1.0).real();
  } catch (const std::exception&) {
  }
  r.model.provenance = SparseProvenance(f, sys, opt, r);
  if (f.normalize_dc) r.model = sysid::NormalizeDcGain(r.model);  // records the factor
  if (!f.out.empty()) sysid::WriteModel(r.model, f.out);          // MAT file when it ends in .mat
  if (!f.plot.empty()) {
    RenderPlot(
        HankelFigure(r.hankel_singular_values, f.order,
                     "approximate Hankel singular values of " + ModelLabel(f.mtx, sys.order())),
        f.plot);
  }
  o.full_order = sys.order();
  o.sample_rate_hz = p.fs;
  o.identity_E = sys.identity_E();
  o.tolerance = opt.tolerance;
  o.max_iterations = opt.max_iterations;
  o.warnings = log.Take();
  return o;
}

}  // namespace
}  // namespace reduce_run

void ReduceOptions::Validate() const {
  reduce_run::CheckModelFlags(*this);
  if (!mtx.empty()) {
    (void)reduce_run::PlanSparse(*this);
  } else {
    (void)reduce_run::PlanDense(*this);
  }
}

ReduceOutcome RunReduce(const ReduceOptions& f) {
  reduce_run::CheckModelFlags(f);
  ReduceOutcome o = f.mtx.empty() ? reduce_run::RunDense(f) : reduce_run::RunSparse(f);
  o.sparse = !f.mtx.empty();
  o.source = o.sparse ? f.mtx : f.model;
  o.method = f.method;
  o.order = f.order;
  o.output = f.out;
  o.plot = f.plot;
  return o;
}

nlohmann::json AdiJson(const sysid::LowRankAdiSummary& adi) {
  auto pair = [](auto controllability, auto observability) {
    return nlohmann::json{{"controllability", controllability}, {"observability", observability}};
  };
  return {{"iterations", pair(adi.iterations_controllability, adi.iterations_observability)},
          {"residuals", pair(adi.residual_controllability, adi.residual_observability)},
          {"ranks", pair(adi.rank_controllability, adi.rank_observability)},
          {"shifts", adi.shifts.size()}};
}

}  // namespace flapkit
