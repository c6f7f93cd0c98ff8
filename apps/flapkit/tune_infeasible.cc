// The error of a `flapkit tune` search that found no design meeting the constraints
// (flapkit/tune.h, ThrowInfeasible): what the best design found misses, what binds there (each
// with the value of its flag that would accept that design where one is known), and the best
// design in --json's details. Nothing is written (tune_run.cc).
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/tune.h"

namespace flapkit {
namespace tune_infeasible {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

// The worst margins over the plants (a missing margin is infinite).
struct WorstMargins {
  double gm = INFINITY, pm = INFINITY, mm = INFINITY, radius = 0;
  bool stable = true;
};

WorstMargins Worst(const std::vector<afc::Analysis>& analyses) {
  WorstMargins w;
  for (const afc::Analysis& a : analyses) {
    const sysid::Margins& m = a.margins;
    if (m.gain_margin_db) w.gm = std::min(w.gm, *m.gain_margin_db);
    if (m.phase_margin_deg) w.pm = std::min(w.pm, *m.phase_margin_deg);
    w.mm = std::min(w.mm, m.modulus_margin);
    w.radius = std::max(w.radius, m.max_pole_radius);
    w.stable = w.stable && m.closed_loop_stable;
  }
  return w;
}

// The margins that bind at the best design: those it misses, or meets with almost nothing to
// spare, each with the value of its flag that would accept it.
void MarginsBinding(const WorstMargins& w, const afc::TuneOptions& o,
                    std::vector<std::string>* out) {
  // "At its limit": within 1 dB, 2 degrees, 0.02 (the search stops on the constraint it
  // presses against; a constraint met by more than that did not stop it).
  auto limit = [&](const std::string& name, double value, double min, double slack,
                   const std::string& unit, const std::string& flag) {
    if (!std::isfinite(value)) return;
    if (value < min) {
      out->push_back(name + " " + Fmt(value, 4) + unit + " < " + Fmt(min, 4) + unit + " (" + flag +
                     " " + Fmt(std::floor(value * 100) / 100, 4) + " would accept the best found)");
    } else if (value < min + slack) {
      out->push_back(name + " " + Fmt(value, 4) + unit + " at its limit " + Fmt(min, 4) + unit +
                     " (" + flag + ")");
    }
  };
  if (!w.stable) {
    out->push_back("closed loop unstable (largest pole radius " + Fmt(w.radius, 10) +
                   "): no flag value makes the best found acceptable");
  } else if (w.radius > o.max_pole_radius) {
    out->push_back("largest closed-loop pole radius " + Fmt(w.radius, 10) + " > " +
                   Fmt(o.max_pole_radius, 10) + " (--max-pole-radius " + Fmt(w.radius, 10) +
                   " would accept the best found)");
  }
  limit("gain margin", w.gm, o.min_gm_db, 1.0, " dB", "--min-gm-db");
  limit("phase margin", w.pm, o.min_pm_deg, 2.0, " deg", "--min-pm-deg");
  if (o.min_modulus_margin) {
    limit("modulus margin", w.mm, *o.min_modulus_margin, 0.02, "", "--min-modulus-margin");
  }
}

// What binds at the best design of an infeasible search, each with the value of its flag that
// would accept that design where one is known: the margins (MarginsBinding), the notch
// requirement (and the notch half-width at which the best design's notches would meet it,
// afc::LargestBandMeeting), the gamma bounds it sits on.
std::vector<std::string> BindingConstraints(const afc::TuneResult& r, const afc::TuneOptions& o,
                                            const std::vector<sysid::StateSpace>& plants,
                                            const std::string& band_origin) {
  std::vector<std::string> out;
  if (r.analyses.empty()) return out;
  const WorstMargins w = Worst(r.analyses);
  MarginsBinding(w, o, &out);
  const bool margins_missed = !w.stable || w.radius > o.max_pole_radius || w.gm < o.min_gm_db ||
                              w.pm < o.min_pm_deg ||
                              (o.min_modulus_margin && w.mm < *o.min_modulus_margin);
  if (o.max_notch_db && margins_missed) {
    // The notch requirement over the band is what pushes the poles out: a band half as wide
    // asks for poles about half as far from the unit circle.
    const double fr = o.sample_rate_hz / o.samples_per_cycle;
    const double fallback = afc::DefaultBandHz(fr);
    out.push_back("the notches <= " + Fmt(*o.max_notch_db, 4) + " dB over the notch half-width +-" +
                  Fmt(o.band_hz, 4) + " Hz (" + band_origin +
                  ") need poles about that far from the unit circle, which the margins do not "
                  "allow here (" +
                  (o.band_hz > 1.01 * fallback
                       ? "try --notch-half-width-hz " + Fmt(fallback, 3) + ", the default f_r / 210"
                       : std::string("a narrower --notch-half-width-hz or --max-notch-db none")) +
                  ")");
  }
  if (o.max_notch_db && r.worst_notch_db > *o.max_notch_db) {
    std::string s = "notch depth " + Fmt(r.worst_notch_db, 4) + " dB > " + Fmt(*o.max_notch_db, 4) +
                    " dB over the notch half-width +-" + Fmt(o.band_hz, 4) + " Hz (" + band_origin +
                    ") (--max-notch-db " + Fmt(std::ceil(r.worst_notch_db * 100) / 100, 4);
    if (w.stable) {
      const std::optional<double> b =
          afc::LargestBandMeeting(plants, r.config, *o.max_notch_db, o.band_hz);
      if (b) s += ", or --notch-half-width-hz " + Fmt(*b, 2);
    }
    out.push_back(s + " would accept the best found)");
  }
  for (const afc::Harmonic& h : r.config.harmonics) {
    const double g = std::abs(h.gamma);
    if (g >= 0.95 * o.gamma_max) {
      out.push_back("gamma_" + std::to_string(h.index) + " at its upper bound " + Fmt(o.gamma_max) +
                    " (--gamma-max)");
    } else if (g <= 1.05 * o.gamma_min) {
      out.push_back("gamma_" + std::to_string(h.index) + " at its lower bound " + Fmt(o.gamma_min) +
                    " (--gamma-min)");
    }
  }
  if (out.empty()) out.push_back("none identified (see the violations)");
  return out;
}

}  // namespace
}  // namespace tune_infeasible

void ThrowInfeasible(const TuneOptions& f, const afc::TuneResult& r, const afc::TuneOptions& o,
                     const std::vector<sysid::StateSpace>& plants, const std::string& band_origin) {
  std::string best;
  for (size_t h = 0; h < r.config.harmonics.size(); ++h) {
    best += (h ? ", " : "") + std::string("gamma_") + std::to_string(r.config.harmonics[h].index) +
            " " + Fmt(r.config.harmonics[h].gamma, 4) + " phi " +
            Fmt(r.config.harmonics[h].phi_rad, 4);
  }
  std::string what;
  for (const std::string& v : r.violations) what += (what.empty() ? "" : "; ") + v;
  const std::vector<std::string> binding =
      tune_infeasible::BindingConstraints(r, o, plants, band_origin);
  std::string binding_text;
  for (const std::string& b : binding) binding_text += (binding_text.empty() ? "" : "; ") + b;
  const std::string message =
      "no design meets the constraints (GM >= " + Fmt(o.min_gm_db) +
      " dB, PM >= " + Fmt(o.min_pm_deg) + " deg" +
      (o.min_modulus_margin ? ", modulus margin >= " + Fmt(*o.min_modulus_margin) : "") +
      (o.max_notch_db ? ", notches <= " + Fmt(*o.max_notch_db) + " dB" : "") + " over +-" +
      Fmt(o.band_hz, 4) + " Hz); the best found (" + best + ", worst notch " +
      Fmt(r.worst_notch_db, 4) + " dB) has: " + what + "; binding: " + binding_text +
      " (relax one of these, or tune fewer harmonics); nothing written";
  nlohmann::json details;
  details["feasible"] = false;
  details["violations"] = r.violations;
  details["binding"] = binding;
  details["band_hz"] = o.band_hz;
  details["best"] = TuneDesignJson(r.config, r.analyses, f.plants);
  details["best"]["config"] = afc::ToJson(r.config);
  details["worst_notch_db"] = r.worst_notch_db;
  details["evaluations"] = r.evaluations;
  details["warnings"] = r.summary.warnings;
  details["seconds"] = r.summary.seconds;
  throw DetailedError(1, message, details);
}

}  // namespace flapkit
