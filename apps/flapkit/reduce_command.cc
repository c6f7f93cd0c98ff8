// flapkit reduce MODEL.json --order R [--method balanced|matchdc] [--band LO:HI] -o OUT.json
// flapkit reduce --mtx PREFIX --fs HZ --order R [--tolerance T] [--max-iterations K] -o OUT.json
//   (a large sparse descriptor model, issue 8: low-rank square-root balanced truncation, LR-ADI)
// The flags and the rendering; the run is reduce_run.cc (flapkit/reduce.h).
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/reduce.h"
#include "flapkit/run_support.h"

namespace flapkit {
namespace reduce_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<ReduceOptions>* flags) {
  ReduceOptions& f = flags->options;
  sub->add_option("model", f.model,
                  "Model to reduce (flapkit.statespace/1 JSON); or give --mtx PREFIX");
  sub->add_option("--order", f.order, "States to keep")
      ->each([flags](const std::string&) { flags->options.order_given = true; });
  sub->add_option("--method", f.method,
                  "balanced (square-root balanced truncation, default) or matchdc (singular "
                  "perturbation: keeps the DC gain)");
  sub->add_option("--band", f.band,
                  "LO:HI in Hz: keep this band accurate (frequency-weighted balanced truncation)");
  sub->add_option("-o,--out", f.out, "Write the reduced model here (a MAT file if it ends in .mat)");
  sub->add_option("--plot", f.plot,
                  "Draw the Hankel singular values with the cut here (.svg or .png)");
  sub->add_flag("--normalize-dc", f.normalize_dc,
                "Scale the reduced model to 0 dB DC gain (as the paper does)");
  AddJsonFlag(sub, flags);
  sub->add_flag("--quiet", f.quiet,
                "No progress lines on stderr (shown only on a terminal, for --mtx)");
  sub->add_option("--mtx", f.mtx,
                  "Sparse descriptor model E x(k+1) = A x(k) + B u(k), y = C x(k) + D u(k) from "
                  "PREFIX_{E,A,B,C,D}.mtx (E, D optional): low-rank balanced truncation (LR-ADI)");
  sub->add_option("--fs", f.fs, "Sample rate of the --mtx model, Hz (required with --mtx)");
  sub->add_option("--tolerance", f.tolerance,
                  "--mtx: stop the ADI iteration at this relative residual (default 1e-10)");
  sub->add_option("--max-iterations", f.max_iterations,
                  "--mtx: ADI steps per Gramian before giving up (default 300)");
  sub->add_option("--shifts", f.shifts, "--mtx: number of ADI shifts (default 0: automatic)");
}

const bool kRegistered = RegisterRendered<&Flags, &RunReduce, &ReduceJson, &ReduceText>(
    20, "reduce", "Balanced truncation of a model (Hankel singular values, error bound)");

constexpr const char* kSparseMethod = "low-rank square-root balanced truncation (LR-ADI)";

// The keys of both forms: the Hankel singular values and the reduced model's summary.
nlohmann::json CommonJson(const ReduceOutcome& o, const Eigen::VectorXd& h,
                          const sysid::StateSpace& model, double seconds) {
  return {{"hankel_singular_values", std::vector<double>(h.data(), h.data() + h.size())},
          {"max_pole_radius", model.MaxPoleRadius()},
          {"dc_gain", model.DcGain()},
          {"warnings", o.warnings},
          {"seconds", seconds},
          {"output", PathOrNull(o.output)},
          {"plot", PathOrNull(o.plot)}};
}

nlohmann::json DenseJson(const ReduceOutcome& o) {
  const sysid::ReduceResult& r = o.dense;
  const bool band = o.band_hz.has_value();
  nlohmann::json j = CommonJson(o, r.hankel_singular_values, r.model, r.seconds);
  j.update({{"error_bound", band ? nlohmann::json(nullptr) : nlohmann::json(r.error_bound)},
            {"order", o.order},
            {"method", o.method},
            {"band_hz", band ? nlohmann::json({o.band_hz->first, o.band_hz->second})
                             : nlohmann::json(nullptr)},
            {"unstable_states", r.unstable_states}});
  return j;
}

nlohmann::json SparseJson(const ReduceOutcome& o) {
  const sysid::SparseReduceResult& r = o.reduced_sparse;
  nlohmann::json j = CommonJson(o, r.hankel_singular_values, r.model, r.seconds);
  j.update({{"error_bound", r.error_bound},
            {"order", r.model.order()},
            {"method", "lr-adi"},
            {"source", o.source},
            {"states", o.full_order},
            {"sample_rate_hz", o.sample_rate_hz},
            {"identity_E", o.identity_E},
            {"converged", r.converged},
            {"factorizations", r.adi.factorizations},
            {"tolerance", o.tolerance},
            {"max_iterations", o.max_iterations},
            {"dc_gain_full", FiniteOrNull(o.full_dc_gain)}});
  j.update(AdiJson(r.adi));
  return j;
}

std::string DenseText(const ReduceOutcome& o) {
  const sysid::ReduceResult& r = o.dense;
  const bool band = o.band_hz.has_value();
  std::ostringstream t;
  t << "model: " << o.source << ", order " << o.full_order << " -> " << o.order << " ("
    << o.method
    << (band ? ", band " + Fmt(o.band_hz->first) + "-" + Fmt(o.band_hz->second) + " Hz" : "")
    << ")\n";
  if (r.unstable_states > 0) {
    t << r.unstable_states << " unstable state(s) kept exactly; Hankel singular values of the "
      << "stable part:\n";
  } else {
    t << (band ? "band-weighted " : "") << "Hankel singular values (| marks the cut):\n";
  }
  t << MarkedValueTable(r.hankel_singular_values, o.order - r.unstable_states);
  if (band) {
    t << "error bound: none for band-weighted truncation (check with flapkit bode)\n";
  } else {
    t << "error bound: ||G - G_r||_inf <= 2 * sum of discarded = " << Fmt(r.error_bound, 6)
      << "\n";
  }
  t << "reduced model: largest pole radius " << Fmt(r.model.MaxPoleRadius(), 8) << ", DC gain "
    << Fmt(r.model.DcGain(), 8) << " (full: " << Fmt(o.full_dc_gain, 8) << ")\n";
  return t.str();
}

std::string SparseText(const ReduceOutcome& o) {
  const sysid::SparseReduceResult& r = o.reduced_sparse;
  std::ostringstream t;
  t << "model: " << o.source << "_*.mtx, " << o.full_order << " states (sparse descriptor"
    << (o.identity_E ? ", E = I" : "") << "), sample rate " << Fmt(o.sample_rate_hz)
    << " Hz -> order " << o.order << " (" << kSparseMethod << ")\n";
  t << "LR-ADI (" << r.adi.shifts.size() << " shifts, " << r.adi.factorizations
    << " sparse LU factorizations): controllability Gramian " << r.adi.iterations_controllability
    << " steps, rank " << r.adi.rank_controllability << ", relative residual "
    << Fmt(r.adi.residual_controllability, 3) << "; observability Gramian "
    << r.adi.iterations_observability << " steps, rank " << r.adi.rank_observability
    << ", relative residual " << Fmt(r.adi.residual_observability, 3) << " (tolerance "
    << Fmt(o.tolerance, 3) << ")\n";
  t << "approximate Hankel singular values (| marks the cut):\n"
    << MarkedValueTable(r.hankel_singular_values, o.order);
  t << "error bound: ||G - G_r||_inf <= 2 * sum of discarded (approximate) = "
    << Fmt(r.error_bound, 6) << "\n";
  t << "reduced model: largest pole radius " << Fmt(r.model.MaxPoleRadius(), 8) << ", DC gain "
    << Fmt(r.model.DcGain(), 8) << " (full: " << Fmt(o.full_dc_gain, 8) << ")\n";
  t << "time: " << Fmt(r.seconds, 3) << " s\n";
  return t.str();
}

}  // namespace
}  // namespace reduce_command

nlohmann::json ReduceJson(const ReduceOutcome& o) {
  return o.sparse ? reduce_command::SparseJson(o) : reduce_command::DenseJson(o);
}

std::string ReduceText(const ReduceOutcome& o) {
  std::string t = o.sparse ? reduce_command::SparseText(o) : reduce_command::DenseText(o);
  if (!o.output.empty()) t += "wrote " + o.output + "\n";
  if (!o.plot.empty()) t += "wrote " + o.plot + "\n";
  return t;
}

}  // namespace flapkit
