// The --mtx path of `flapkit reduce` (flapkit/reduce.h): a sparse descriptor model (Matrix
// Market PREFIX_{E,A,B,C,D}.mtx) reduced by low-rank square-root balanced truncation
// (sysid::ReduceSparse), the --mtx flags' checks, why an ADI iteration that did not converge
// stopped, and the reduced model's provenance.
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "flapkit/reduce.h"
#include "flapkit/run_support.h"
#include "sysid/bode.h"
#include "sysid/mat_file.h"

namespace flapkit {
namespace reduce_sparse {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

constexpr const char* kSparseMethod = "low-rank square-root balanced truncation (LR-ADI)";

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

// The ADI iteration did not converge: why, and what to change.
void CheckConverged(const ReduceOptions& f, const sysid::SparseReduceOptions& opt,
                    const sysid::SparseReduceResult& r) {
  const bool adi_short = !(r.adi.residual_controllability < opt.tolerance) ||
                         !(r.adi.residual_observability < opt.tolerance);
  if (r.summary.ok()) return;
  if (!adi_short) throw NumericalError(f.mtx + ": " + r.summary.message);
  throw NumericalError(f.mtx + ": the LR-ADI iteration did not converge within --max-iterations " +
                       std::to_string(opt.max_iterations) + ": relative residual reached " +
                       Fmt(r.adi.residual_controllability, 3) + " (controllability Gramian, " +
                       std::to_string(r.adi.iterations_controllability) + " steps) and " +
                       Fmt(r.adi.residual_observability, 3) + " (observability, " +
                       std::to_string(r.adi.iterations_observability) + " steps), --tolerance " +
                       Fmt(opt.tolerance, 3) +
                       " (raise --max-iterations or --tolerance); nothing written");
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

}  // namespace
}  // namespace reduce_sparse

void CheckSparseReduce(const ReduceOptions& f) { (void)reduce_sparse::PlanSparse(f); }

ReduceOutcome RunSparseReduce(const ReduceOptions& f) {
  using namespace reduce_sparse;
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
  const Stopwatch adi_clock;
  ReduceOutcome o;
  o.reduced_sparse = sysid::ReduceSparse(sys, opt);
  sysid::SparseReduceResult& r = o.reduced_sparse;
  if (!f.quiet) {
    Progress("reduce: ADI done in " + Fmt(adi_clock.Seconds(), 3) + " s");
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
