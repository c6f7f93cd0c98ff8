// flapkit tune --plant MODEL.json [--plant MODEL2.json ...] (--reference-hz F | --samples-per-cycle N)
//              (--harmonics n | --indices 1,2,3) [--min-gm-db 6] [--min-pm-deg 45]
//              [--min-modulus-margin M] [--notch-half-width-hz B] [--weights w1,w2,...]
//              [-o CONFIG.json]
//              [--header FILE.h] [--compare CONFIG.json] [--json]
//
// Chooses gamma_i and phi_i of the AFC/HRS law under margin constraints (afc/tune.h,
// docs/tuning.md). Every design is re-checked by the analyzer before it is written; a design
// that misses a constraint is never written (exit 1 with the best found).
// The flags and the rendering; the run is tune_run.cc (flapkit/tune.h).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/tune.h"

namespace flapkit {
namespace tune_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<TuneOptions>* flags) {
  TuneOptions& f = flags->options;
  sub->add_option("--plant", f.plants, "Plant model (flapkit.statespace/1); repeat for robust tuning")
      ->required();
  sub->add_option("--reference-hz", f.reference_hz, "Reference frequency f_r, Hz");
  sub->add_option("--samples-per-cycle", f.samples_per_cycle, "N = f_s / f_r (real)");
  sub->add_option("--harmonics", f.harmonics, "Tune harmonics 1..n");
  sub->add_option("--indices", f.indices, "Tune these harmonics, e.g. 1,2,3,5");
  sub->add_option("--min-gm-db", f.search.min_gm_db, "Smallest gain margin, dB (default 6)");
  sub->add_option("--min-pm-deg", f.search.min_pm_deg, "Smallest phase margin, deg (default 45)");
  sub->add_option("--min-modulus-margin", f.search.min_modulus_margin,
                  "Smallest modulus margin min |1 + L| (optional)");
  sub->add_option("--max-notch-db", f.max_notch_db,
                  "Require every notch depth at or below this, dB (default -3; none: no "
                  "requirement, margins only)");
  AddNotchBandFlags(sub, &f.band_hz,
                    "Half-width B of each notch band |f - i f_r| <= B, Hz (default f_r / 210: "
                    "0.5 Hz at 105 Hz)");
  sub->add_option("--weights", f.weights, "Per-harmonic weights of the notch depths, w1,w2,...");
  sub->add_option("--max-pole-radius", f.max_pole_radius,
                  "Closed-loop poles must lie within this radius (default 1 - 1e-6)");
  sub->add_option("--gamma-min", f.gamma_min, "Lower bound of gamma_i (default 1e-7)");
  sub->add_option("--gamma-max", f.gamma_max, "Upper bound of gamma_i (default 1)");
  sub->add_option("--scheme", f.search.scheme, "afc (one harmonic) or hrs (default by count)");
  sub->add_option("--u-limit", f.u_limit, "u_limit written to the config (default 1; none)");
  sub->add_option("--max-evaluations", f.search.max_evaluations,
                  "Evaluations per start of the local search (default 400)");
  sub->add_option("-o,--out", f.output, "Write the controller (flapkit.afc/1)");
  sub->add_option("--header", f.header,
                  "Write a C99 header with the parameters for libafc/rt/afc_rt.h");
  sub->add_option("--header-prefix", f.header_prefix,
                  "Symbol prefix in the header (default flapkit_afc)");
  sub->add_option("--compare", f.compare, "Show a given design (flapkit.afc/1) beside the tuned one");
  AddJsonFlag(sub, flags);
  sub->add_flag("--quiet", f.quiet, "No progress lines on stderr (shown only on a terminal)");
}

const bool kRegistered = RegisterRendered<&Flags, &RunTune, &TuneJson, &TuneText>(
    70, "tune",
    "Choose the AFC/HRS gains gamma_i and phases phi_i for deep notches under gain- and "
    "phase-margin constraints; write the controller (and a C99 header)");

std::string Table(const std::string& title, const afc::AfcConfig& c,
                  const std::vector<afc::Analysis>& as, const std::vector<std::string>& names) {
  std::ostringstream o;
  char buf[256];
  o << title << "\n";
  for (size_t l = 0; l < as.size(); ++l) {
    const sysid::Margins& m = as[l].margins;
    o << "  on " << names[l] << ": " << (m.closed_loop_stable ? "stable" : "UNSTABLE")
      << ", largest pole radius " << Fmt(m.max_pole_radius, 10) << ", GM "
      << (m.gain_margin_db ? Fmt(*m.gain_margin_db, 5) + " dB" : std::string("none")) << ", PM "
      << (m.phase_margin_deg ? Fmt(*m.phase_margin_deg, 5) + " deg" : std::string("none"))
      << ", modulus margin " << Fmt(m.modulus_margin, 4) << "\n";
  }
  o << "     i        Hz        gamma     phi (rad)   notch (dB)   time constant\n";
  for (size_t h = 0; h < c.harmonics.size(); ++h) {
    const afc::HarmonicAnalysis& a = as.front().harmonics[h];
    std::string tau = !std::isfinite(a.time_constant_s) ? "infinite"
                      : a.time_constant_s < 0 ? "grows (" + Fmt(-a.time_constant_s, 4) + " s)"
                                              : Fmt(a.time_constant_s, 4) + " s";
    std::snprintf(buf, sizeof buf, "  %4d  %9.3f  %11.5g  %10.4f  %10.2f    %s\n",
                  c.harmonics[h].index, a.hz, c.harmonics[h].gamma, c.harmonics[h].phi_rad,
                  a.notch_depth_db, tau.c_str());
    o << buf;
  }
  return o.str();
}

nlohmann::json OptionalJson(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace
}  // namespace tune_command

nlohmann::json TuneDesignJson(const afc::AfcConfig& c, const std::vector<afc::Analysis>& as,
                              const std::vector<std::string>& names) {
  using tune_command::OptionalJson;
  nlohmann::json per_plant = nlohmann::json::array();
  for (size_t l = 0; l < as.size(); ++l) {
    nlohmann::json p = afc::PredictedJson(as[l]);
    p["plant"] = names[l];
    p["phase_margin_hz"] = OptionalJson(as[l].margins.phase_margin_hz);
    p["gain_margin_hz"] = OptionalJson(as[l].margins.gain_margin_hz);
    per_plant.push_back(p);
  }
  nlohmann::json hs = nlohmann::json::array();
  for (size_t h = 0; h < c.harmonics.size(); ++h) {
    const afc::HarmonicAnalysis& a = as.front().harmonics[h];
    hs.push_back({{"index", c.harmonics[h].index},
                  {"hz", a.hz},
                  {"gamma", c.harmonics[h].gamma},
                  {"phi_rad", c.harmonics[h].phi_rad},
                  {"notch_depth_db", a.notch_depth_db},
                  {"time_constant_s",
                   std::isfinite(a.time_constant_s) ? nlohmann::json(a.time_constant_s) : nullptr}});
  }
  return {{"harmonics", hs}, {"plants", per_plant}};
}

nlohmann::json TuneJson(const TuneOutcome& t) {
  using tune_command::OptionalJson;
  const afc::TuneResult& r = t.result;
  nlohmann::json j = afc::PredictedJson(r.analyses.front());
  const sysid::Margins& m = r.analyses.front().margins;
  j["gain_margin_hz"] = OptionalJson(m.gain_margin_hz);
  j["phase_margin_hz"] = OptionalJson(m.phase_margin_hz);
  j["delay_margin_samples"] = OptionalJson(m.delay_margin_samples);
  j["feasible"] = true;
  j["config"] = afc::ToJson(t.config);
  j["design"] = TuneDesignJson(t.config, r.analyses, t.plants);
  j["worst_notch_db"] = r.worst_notch_db;
  j["evaluations"] = r.evaluations;
  j["rounds"] = r.rounds;
  if (t.compare) {
    j["compare"] = TuneDesignJson(*t.compare, t.compare_analyses, t.plants);
    j["compare"]["file"] = t.compare_file;
  }
  j["outputs"] = t.outputs;
  j["warnings"] = t.warnings;
  j["seconds"] = r.seconds;
  return j;
}

std::string TuneText(const TuneOutcome& t) {
  const afc::TuneOptions& o = t.options;
  const afc::TuneResult& r = t.result;
  std::ostringstream out;
  out << "tuned " << o.harmonics.size() << " harmonic(s) at N = " << Fmt(o.samples_per_cycle, 10)
      << " (f_r = " << Fmt(o.sample_rate_hz / o.samples_per_cycle, 10) << " Hz) for "
      << t.plants.size() << " plant(s): GM >= " << Fmt(o.min_gm_db) << " dB, PM >= "
      << Fmt(o.min_pm_deg) << " deg, notch half-width +-" << Fmt(o.band_hz, 4) << " Hz ("
      << t.band_origin << "); " << r.evaluations << " evaluations, " << Fmt(r.seconds, 3)
      << " s\n";
  out << tune_command::Table("tuned design (checked by the analyzer):", t.config, r.analyses,
                             t.plants);
  if (t.compare) {
    out << tune_command::Table("compared with " + t.compare_file + ":", *t.compare,
                               t.compare_analyses, t.plants);
  }
  for (const std::string& f : t.outputs) out << "wrote " << f << "\n";
  return out.str();
}

}  // namespace flapkit
