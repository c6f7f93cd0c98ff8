// flapkit reduce MODEL.json --order R [--method balanced|matchdc] [--band LO:HI] -o OUT.json
// flapkit reduce --mtx PREFIX --fs HZ --order R [--tolerance T] [--max-iterations K] -o OUT.json
//   (a large sparse descriptor model, issue 8: low-rank square-root balanced truncation, LR-ADI)
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "sysid/balanced_truncation.h"
#include "sysid/bode.h"
#include "sysid/mat_file.h"
#include "sysid/sparse_model.h"

namespace flapkit {
namespace reduce_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

struct ReduceFlags {
  std::string model;
  int order = 0;
  bool order_given = false;
  std::string method = "balanced";
  std::string band;
  std::string out;
  std::string plot;  // --plot FILE.svg|.png: the Hankel singular values with the cut
  bool normalize_dc = false;
  bool json = false, quiet = false;
  // Sparse descriptor models (--mtx): strings, so that "given" is "not empty".
  std::string mtx, fs, tolerance, max_iterations, shifts;
};

// "LO:HI" in Hz.
void ParseBand(const std::string& text, double* lo, double* hi) {
  const auto colon = text.find(':');
  auto number = [&](const std::string& s, double* v) {
    try {
      size_t pos = 0;
      *v = std::stod(s, &pos);
      return pos == s.size() && std::isfinite(*v);
    } catch (const std::exception&) {
      return false;
    }
  };
  if (colon == std::string::npos || !number(text.substr(0, colon), lo) ||
      !number(text.substr(colon + 1), hi)) {
    throw UsageError("--band is '" + text + "': give LO:HI in Hz, e.g. --band 50:500");
  }
}

int RunReduce(const ReduceFlags& f) {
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
  if (!f.band.empty()) ParseBand(f.band, &opt.band_lo_hz, &opt.band_hi_hz);
  if (!f.out.empty()) CheckWritable(f.out, "-o");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  CheckOutputs({f.model}, {{"-o", f.out}, {"--plot", f.plot}});
  const sysid::StateSpace sys = sysid::ReadStateSpace(f.model);
  if (const std::string err = opt.Validate(sys.sample_rate_hz); !err.empty()) {
    throw UsageError(err);
  }
  if (f.order >= sys.order()) {
    throw UsageError("--order " + std::to_string(f.order) + " must be below the model's order " +
                     std::to_string(sys.order()) + " (" + f.model + ")");
  }
  sysid::ReduceResult r = sysid::ReduceModel(sys, opt);
  if (r.status != sysid::ReduceStatus::kSuccess) throw NumericalError(r.message);
  for (const std::string& w : r.warnings) Warn(w);

  const bool band = !f.band.empty();
  nlohmann::json prov = sys.provenance;
  prov["reduced_from"] = {{"source", f.model}, {"order", sys.order()}};
  prov["reduction"] = {{"method", f.method},
                       {"order", f.order},
                       {"error_bound", band ? nlohmann::json(nullptr) : nlohmann::json(r.error_bound)},
                       {"band_hz", band ? nlohmann::json({opt.band_lo_hz, opt.band_hi_hz})
                                        : nlohmann::json(nullptr)},
                       {"unstable_states_kept", r.unstable_states}};
  prov["order"] = f.order;
  r.model.provenance = prov;
  if (f.normalize_dc) r.model = sysid::NormalizeDcGain(r.model);  // records the factor
  if (!f.out.empty()) sysid::WriteModel(r.model, f.out);  // MAT file when it ends in .mat
  if (!f.plot.empty()) {
    const std::string what = band ? "band-weighted Hankel singular values"
                                  : "Hankel singular values";
    RenderPlot(HankelFigure(r.hankel_singular_values, f.order - r.unstable_states,
                            what + " of " + ModelLabel(f.model, sys.order())),
               f.plot);
  }

  const Eigen::VectorXd& h = r.hankel_singular_values;
  if (f.json) {
    PrintJson({{"hankel_singular_values", std::vector<double>(h.data(), h.data() + h.size())},
               {"error_bound", band ? nlohmann::json(nullptr) : nlohmann::json(r.error_bound)},
               {"order", f.order},
               {"method", f.method},
               {"band_hz", band ? nlohmann::json({opt.band_lo_hz, opt.band_hi_hz})
                                : nlohmann::json(nullptr)},
               {"unstable_states", r.unstable_states},
               {"max_pole_radius", r.model.MaxPoleRadius()},
               {"dc_gain", r.model.DcGain()},
               {"warnings", r.warnings},
               {"seconds", r.seconds},
               {"output", f.out.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.out)},
               {"plot", f.plot.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.plot)}});
    return 0;
  }
  std::ostringstream o;
  o << "model: " << f.model << ", order " << sys.order() << " -> " << f.order << " ("
    << f.method << (band ? ", band " + Fmt(opt.band_lo_hz) + "-" + Fmt(opt.band_hi_hz) + " Hz" : "")
    << ")\n";
  if (r.unstable_states > 0) {
    o << r.unstable_states << " unstable state(s) kept exactly; Hankel singular values of the "
      << "stable part:\n";
  } else {
    o << (band ? "band-weighted " : "") << "Hankel singular values (| marks the cut):\n";
  }
  const int keep = f.order - r.unstable_states;
  for (Eigen::Index k = 0; k < h.size(); ++k) {
    if (k % 6 == 0) o << (k ? "\n" : "") << "  " << (k + 1 < 10 ? " " : "") << k + 1 << ":";
    char buf[40];
    std::snprintf(buf, sizeof buf, " %11.4e%s", h(k), k + 1 == keep ? "|" : " ");
    o << buf;
  }
  o << "\n";
  if (band) {
    o << "error bound: none for band-weighted truncation (check with flapkit bode)\n";
  } else {
    o << "error bound: ||G - G_r||_inf <= 2 * sum of discarded = " << Fmt(r.error_bound, 6)
      << "\n";
  }
  o << "reduced model: largest pole radius " << Fmt(r.model.MaxPoleRadius(), 8) << ", DC gain "
    << Fmt(r.model.DcGain(), 8) << " (full: " << Fmt(sys.DcGain(), 8) << ")\n";
  if (!f.out.empty()) o << "wrote " << f.out << "\n";
  if (!f.plot.empty()) o << "wrote " << f.plot << "\n";
  std::cout << o.str();
  return 0;
}

// ---------------------------------------------------------------------------------------------
// --mtx PREFIX: large sparse descriptor models (issue 8).

constexpr const char* kSparseMethod = "low-rank square-root balanced truncation (LR-ADI)";

double ParseSparseNumber(const std::string& flag, const std::string& text,
                         const std::string& what) {
  try {
    size_t pos = 0;
    const double v = std::stod(text, &pos);
    if (pos == text.size() && std::isfinite(v) && v > 0.0) return v;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + " is '" + text + "': give " + what);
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

template <typename T>
nlohmann::json Pair(T controllability, T observability) {
  return {{"controllability", controllability}, {"observability", observability}};
}

int RunSparseReduce(const ReduceFlags& f) {
  if (!f.order_given) throw UsageError("--order is required (the states to keep)");
  if (f.method != "balanced") {
    throw UsageError("--method " + f.method + " is not available with --mtx (sparse models are "
                     "reduced by low-rank balanced truncation only)");
  }
  if (!f.band.empty()) {
    throw UsageError("--band is not available with --mtx (no frequency-weighted low-rank "
                     "method; check the band with flapkit compare)");
  }
  if (f.fs.empty()) {
    throw UsageError("--mtx needs --fs HZ (Matrix Market files carry no sample rate)");
  }
  const double fs = ParseSparseNumber("--fs", f.fs, "the sample rate in Hz (e.g. --fs 10000)");
  sysid::SparseReduceOptions opt;
  opt.order = f.order;
  if (!f.tolerance.empty()) {
    opt.tolerance = ParseSparseNumber("--tolerance", f.tolerance,
                                      "a positive relative residual (default 1e-10)");
  }
  if (!f.max_iterations.empty()) {
    opt.max_iterations = ParseSparseCount("--max-iterations", f.max_iterations, 1,
                                          "a positive integer (ADI steps per Gramian, default " +
                                              std::to_string(opt.max_iterations) + ")");
  }
  if (!f.shifts.empty()) {
    opt.shifts = ParseSparseCount("--shifts", f.shifts, 0,
                                  "a non-negative integer (0: automatic, the default)");
  }
  if (const std::string err = opt.Validate(); !err.empty()) throw UsageError(err);
  if (!f.out.empty()) CheckWritable(f.out, "-o");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  CheckOutputs(SparseInputs(f.mtx), {{"-o", f.out}, {"--plot", f.plot}});

  const sysid::SparseDescriptor sys = sysid::ReadSparseDescriptor(f.mtx, fs);
  if (f.order >= sys.order()) {
    throw UsageError("--order " + std::to_string(f.order) + " must be below the model's order " +
                     std::to_string(sys.order()) + " (" + f.mtx + ")");
  }
  if (!f.quiet) {
    Progress("reduce: low-rank ADI on " + std::to_string(sys.order()) +
             " states (sparse LU solves; --quiet hides this) ...");
  }
  const auto adi_start = std::chrono::steady_clock::now();
  sysid::SparseReduceResult r = sysid::ReduceSparse(sys, opt);
  if (!f.quiet) {
    Progress("reduce: ADI done in " +
             Fmt(std::chrono::duration<double>(std::chrono::steady_clock::now() - adi_start)
                     .count(),
                 3) +
             " s");
  }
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
  // The approximate Hankel singular values come from Gramians known to a relative residual
  // `tolerance`; a perturbation of that size moves sigma_i^2 by up to about tolerance *
  // sigma_1^2, so values (and a bound) below sqrt(tolerance) * sigma_1 are not resolved. Measured
  // on the 200-state beam of scripts/gen_beam.py: at --order 8 the bound 9.9e-8 is below that
  // level (4.5e-5) and the actual error, 1.0e-7, exceeds it; at --order 6 (bound 4.8e-5) it does
  // not (2.2e-5).
  std::vector<std::string> warnings = r.warnings;  // e.g. the order cut at the numerical rank
  const Eigen::VectorXd& hsv = r.hankel_singular_values;
  if (hsv.size() > 0 && r.error_bound < std::sqrt(opt.tolerance) * hsv(0)) {
    warnings.push_back("the error bound " + Fmt(r.error_bound, 3) +
                       " is below the resolution of the approximate Hankel singular values "
                       "(about sqrt(--tolerance) * sigma_1 = " +
                       Fmt(std::sqrt(opt.tolerance) * hsv(0), 3) +
                       "): the actual error can be larger (check with flapkit compare, or lower "
                       "--tolerance)");
  }
  for (const std::string& w : warnings) Warn(w);
  // G(1) of the full model by one sparse solve (the model is stable, so z = 1 is regular).
  double dc_full = std::numeric_limits<double>::quiet_NaN();
  try {
    const sysid::SparseFrequencyEvaluator ev(sys);
    dc_full = ev.AtZ(1.0).real();
  } catch (const std::exception&) {
  }

  nlohmann::json prov = r.model.provenance.is_object() ? r.model.provenance
                                                       : nlohmann::json::object();
  prov["method"] = kSparseMethod;
  prov["order"] = r.model.order();
  prov["source"] = f.mtx;
  prov["states"] = sys.order();
  prov["flapkit_version"] = kVersion;
  prov["reduced_from"] = {{"source", f.mtx},
                          {"order", sys.order()},
                          {"format", "Matrix Market descriptor (PREFIX_{E,A,B,C,D}.mtx)"},
                          {"identity_E", sys.identity_E()}};
  prov["reduction"] = {
      {"method", kSparseMethod},
      {"order", r.model.order()},
      {"error_bound", r.error_bound},
      {"tolerance", opt.tolerance},
      {"max_iterations", opt.max_iterations},
      {"iterations", Pair(r.adi.iterations_controllability, r.adi.iterations_observability)},
      {"residuals", Pair(r.adi.residual_controllability, r.adi.residual_observability)},
      {"ranks", Pair(r.adi.rank_controllability, r.adi.rank_observability)},
      {"shifts", r.adi.shifts.size()}};
  r.model.provenance = prov;
  if (f.normalize_dc) r.model = sysid::NormalizeDcGain(r.model);  // records the factor
  if (!f.out.empty()) sysid::WriteModel(r.model, f.out);  // MAT file when it ends in .mat
  if (!f.plot.empty()) {
    RenderPlot(HankelFigure(r.hankel_singular_values, f.order,
                            "approximate Hankel singular values of " +
                                ModelLabel(f.mtx, sys.order())),
               f.plot);
  }

  const Eigen::VectorXd& h = r.hankel_singular_values;
  auto or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  if (f.json) {
    PrintJson(
        {{"hankel_singular_values", std::vector<double>(h.data(), h.data() + h.size())},
         {"error_bound", r.error_bound},
         {"order", r.model.order()},
         {"method", "lr-adi"},
         {"source", f.mtx},
         {"states", sys.order()},
         {"sample_rate_hz", fs},
         {"identity_E", sys.identity_E()},
         {"converged", r.converged},
         {"iterations", Pair(r.adi.iterations_controllability, r.adi.iterations_observability)},
         {"residuals", Pair(r.adi.residual_controllability, r.adi.residual_observability)},
         {"ranks", Pair(r.adi.rank_controllability, r.adi.rank_observability)},
         {"shifts", r.adi.shifts.size()},
         {"factorizations", r.adi.factorizations},
         {"tolerance", opt.tolerance},
         {"max_iterations", opt.max_iterations},
         {"max_pole_radius", r.model.MaxPoleRadius()},
         {"dc_gain", r.model.DcGain()},
         {"dc_gain_full", or_null(dc_full)},
         {"warnings", warnings},
         {"seconds", r.seconds},
         {"output", f.out.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.out)},
         {"plot", f.plot.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.plot)}});
    return 0;
  }
  std::ostringstream o;
  o << "model: " << f.mtx << "_*.mtx, " << sys.order() << " states (sparse descriptor"
    << (sys.identity_E() ? ", E = I" : "") << "), sample rate " << Fmt(fs) << " Hz -> order " << f.order << " (" << kSparseMethod
    << ")\n";
  o << "LR-ADI (" << r.adi.shifts.size() << " shifts, " << r.adi.factorizations
    << " sparse LU factorizations): controllability Gramian " << r.adi.iterations_controllability
    << " steps, rank " << r.adi.rank_controllability << ", relative residual "
    << Fmt(r.adi.residual_controllability, 3) << "; observability Gramian "
    << r.adi.iterations_observability << " steps, rank " << r.adi.rank_observability
    << ", relative residual " << Fmt(r.adi.residual_observability, 3) << " (tolerance "
    << Fmt(opt.tolerance, 3) << ")\n";
  o << "approximate Hankel singular values (| marks the cut):\n";
  for (Eigen::Index k = 0; k < h.size(); ++k) {
    if (k % 6 == 0) o << (k ? "\n" : "") << "  " << (k + 1 < 10 ? " " : "") << k + 1 << ":";
    char buf[40];
    std::snprintf(buf, sizeof buf, " %11.4e%s", h(k), k + 1 == f.order ? "|" : " ");
    o << buf;
  }
  o << "\n";
  o << "error bound: ||G - G_r||_inf <= 2 * sum of discarded (approximate) = "
    << Fmt(r.error_bound, 6) << "\n";
  o << "reduced model: largest pole radius " << Fmt(r.model.MaxPoleRadius(), 8) << ", DC gain "
    << Fmt(r.model.DcGain(), 8) << " (full: " << Fmt(dc_full, 8) << ")\n";
  o << "time: " << Fmt(r.seconds, 3) << " s\n";
  if (!f.out.empty()) o << "wrote " << f.out << "\n";
  if (!f.plot.empty()) o << "wrote " << f.plot << "\n";
  std::cout << o.str();
  return 0;
}

// MODEL.json or --mtx PREFIX, exactly one; the sparse-only flags only with --mtx.
int RunReduceCommand(const ReduceFlags& f) {
  if (!f.mtx.empty() && !f.model.empty()) {
    throw UsageError("give a model file " + f.model + " or --mtx " + f.mtx + ", not both");
  }
  if (!f.mtx.empty()) return RunSparseReduce(f);
  if (f.model.empty()) {
    throw UsageError("reduce needs a model: MODEL.json, or --mtx PREFIX --fs HZ for a sparse "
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
  return RunReduce(f);
}

Command AddReduceCommand(CLI::App& root) {
  auto flags = std::make_shared<ReduceFlags>();
  CLI::App* sub = root.add_subcommand(
      "reduce", "Balanced truncation of a model (Hankel singular values, error bound)");
  sub->add_option("model", flags->model,
                  "Model to reduce (flapkit.statespace/1 JSON); or give --mtx PREFIX");
  sub->add_option("--order", flags->order, "States to keep")
      ->each([flags](const std::string&) { flags->order_given = true; });
  sub->add_option("--method", flags->method,
                  "balanced (square-root balanced truncation, default) or matchdc (singular "
                  "perturbation: keeps the DC gain)");
  sub->add_option("--band", flags->band,
                  "LO:HI in Hz: keep this band accurate (frequency-weighted balanced truncation)");
  sub->add_option("-o,--out", flags->out, "Write the reduced model here (a MAT file if it ends in .mat)");
  sub->add_option("--plot", flags->plot,
                  "Draw the Hankel singular values with the cut here (.svg or .png)");
  sub->add_flag("--normalize-dc", flags->normalize_dc,
                "Scale the reduced model to 0 dB DC gain (as the paper does)");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  sub->add_flag("--quiet", flags->quiet,
                "No progress lines on stderr (shown only on a terminal, for --mtx)");
  sub->add_option("--mtx", flags->mtx,
                  "Sparse descriptor model E x(k+1) = A x(k) + B u(k), y = C x(k) + D u(k) from "
                  "PREFIX_{E,A,B,C,D}.mtx (E, D optional): low-rank balanced truncation (LR-ADI)");
  sub->add_option("--fs", flags->fs, "Sample rate of the --mtx model, Hz (required with --mtx)");
  sub->add_option("--tolerance", flags->tolerance,
                  "--mtx: stop the ADI iteration at this relative residual (default 1e-10)");
  sub->add_option("--max-iterations", flags->max_iterations,
                  "--mtx: ADI steps per Gramian before giving up (default 300)");
  sub->add_option("--shifts", flags->shifts, "--mtx: number of ADI shifts (default 0: automatic)");
  return {sub, [flags]() { return RunReduceCommand(*flags); }};
}

const bool kRegistered = RegisterCommand(20, &AddReduceCommand);

}  // namespace
}  // namespace reduce_command
}  // namespace flapkit
