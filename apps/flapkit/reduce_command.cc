// flapkit reduce MODEL.json --order R [--method balanced|matchdc] [--band LO:HI] -o OUT.json
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/common.h"
#include "sysid/balanced_truncation.h"
#include "sysid/bode.h"

namespace flapkit {
namespace {

struct ReduceFlags {
  std::string model;
  int order = 0;
  bool order_given = false;
  std::string method = "balanced";
  std::string band;
  std::string out;
  bool normalize_dc = false;
  bool json = false;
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
  if (!f.out.empty()) sysid::WriteStateSpace(r.model, f.out);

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
               {"output", f.out.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.out)}});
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
  std::cout << o.str();
  return 0;
}

Command AddReduceCommand(CLI::App& root) {
  auto flags = std::make_shared<ReduceFlags>();
  CLI::App* sub = root.add_subcommand(
      "reduce", "Balanced truncation of a model (Hankel singular values, error bound)");
  sub->add_option("model", flags->model, "Model to reduce (flapkit.statespace/1 JSON)")->required();
  sub->add_option("--order", flags->order, "States to keep")
      ->each([flags](const std::string&) { flags->order_given = true; });
  sub->add_option("--method", flags->method,
                  "balanced (square-root balanced truncation, default) or matchdc (singular "
                  "perturbation: keeps the DC gain)");
  sub->add_option("--band", flags->band,
                  "LO:HI in Hz: keep this band accurate (frequency-weighted balanced truncation)");
  sub->add_option("-o", flags->out, "Write the reduced model here");
  sub->add_flag("--normalize-dc", flags->normalize_dc,
                "Scale the reduced model to 0 dB DC gain (as the paper does)");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunReduce(*flags); }};
}

const bool kRegistered = RegisterCommand(20, &AddReduceCommand);

}  // namespace
}  // namespace flapkit
