#include "flapkit/refine_report.h"

#include <sstream>
#include <vector>

#include "flapkit/common.h"

namespace flapkit {

sysid::RefineOptions RefineOptionsFromFlags(bool refine, bool noise_model,
                                            const std::string& iterations, bool allow_unstable,
                                            bool detrend) {
  sysid::RefineOptions o;
  if (noise_model && !refine) {
    throw UsageError(
        "--noise-model is a kind of refinement: give it with --refine (--refine --noise-model)");
  }
  if (!iterations.empty()) {
    if (!refine) {
      throw UsageError("--refine-iterations " + iterations +
                       " counts the iterations of --refine: give --refine too");
    }
    long v = 0;
    size_t pos = 0;
    bool ok = false;
    try {
      v = std::stol(iterations, &pos);
      ok = pos == iterations.size() && v >= 1 && v <= 10000;
    } catch (const std::exception&) {
    }
    if (!ok) {
      throw UsageError("--refine-iterations is '" + iterations +
                       "': give a whole number from 1 to 10000 (default 20)");
    }
    o.max_iterations = static_cast<int>(v);
  }
  o.noise_model = noise_model;
  o.keep_stable = !allow_unstable;
  o.detrend = detrend;
  if (const std::string err = o.Validate(); !err.empty()) throw UsageError(err);
  return o;
}

nlohmann::json RefineJson(const sysid::RefineResult& r, const sysid::RefineOptions& o) {
  nlohmann::json K = nullptr;
  if (r.K.size() > 0) K = std::vector<double>(r.K.data(), r.K.data() + r.K.size());
  return {{"status", sysid::ToString(r.status)},
          {"message", r.message},
          {"criterion", r.criterion},
          {"noise_model", o.noise_model},
          {"max_iterations", o.max_iterations},
          {"function_tolerance", o.function_tolerance},
          {"parameter_tolerance", o.parameter_tolerance},
          {"keep_stable", o.keep_stable},
          {"iterations", r.iterations},
          {"evaluations", r.evaluations},
          {"rejected_unstable_steps", r.rejected_unstable},
          {"cost_before", r.cost_before},
          {"cost_after", r.cost_after},
          {"fit_percent_before", r.fit_before},
          {"fit_percent_after", r.fit_after},
          {"simulation_cost_after", r.simulation_cost_after},
          {"max_pole_radius", r.max_pole_radius},
          {"predictor_max_pole_radius", r.predictor_max_pole_radius},
          {"K", K},
          {"seconds", r.summary.seconds}};
}

std::string RefineText(const sysid::RefineResult& r) {
  std::ostringstream o;
  const bool pe = std::string(r.criterion) == "prediction";
  o << "refined (" << (pe ? "one-step prediction error, with a noise model K" : "simulation error")
    << "): " << sysid::ToString(r.status) << " after " << r.iterations << " iteration(s), "
    << Fmt(r.summary.seconds, 3) << " s: " << r.message << "\n";
  o << "  on the identification record: cost (mean square error) " << Fmt(r.cost_before, 6)
    << " -> " << Fmt(r.cost_after, 6) << ", fit " << Fmt(r.fit_before, 5) << " % -> "
    << Fmt(r.fit_after, 5) << " %" << (pe ? " (one step ahead)" : "") << "\n";
  if (pe) {
    o << "  predictor A - K C: largest pole radius " << Fmt(r.predictor_max_pole_radius, 8) << "\n";
  }
  return o.str();
}

}  // namespace flapkit
