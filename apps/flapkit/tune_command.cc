// flapkit tune --plant MODEL.json [--plant MODEL2.json ...] (--reference-hz F | --samples-per-cycle N)
//              (--harmonics n | --indices 1,2,3) [--min-gm-db 6] [--min-pm-deg 45]
//              [--min-modulus-margin M] [--notch-half-width-hz B] [--weights w1,w2,...]
//              [-o CONFIG.json]
//              [--header FILE.h] [--compare CONFIG.json] [--json]
//
// Chooses gamma_i and phi_i of the AFC/HRS law under margin constraints (afc/tune.h,
// docs/tuning.md). Every design is re-checked by the analyzer before it is written; a design
// that misses a constraint is never written (exit 1 with the best found).
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include "afc/analyze.h"
#include "afc/controller_header.h"
#include "afc/tune.h"
#include "flapkit/common.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace tune_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

struct TuneFlags {
  std::vector<std::string> plants;
  std::optional<double> reference_hz, samples_per_cycle;
  std::optional<int> harmonics;
  std::string indices, weights, output, header, compare, scheme;
  std::string header_prefix = "flapkit_afc";
  double min_gm_db = 6, min_pm_deg = 45;
  std::optional<double> band_hz;  // --notch-half-width-hz (alias --band-hz); unset: f_r / 210
  std::optional<double> min_modulus_margin, max_pole_radius, gamma_min, gamma_max;
  std::string max_notch_db = "-3";
  std::string u_limit = "1";
  int max_evaluations = 400;
  bool json = false, quiet = false;
};

std::vector<double> NumberList(const std::string& s, const std::string& flag) {
  std::vector<double> out;
  size_t pos = 0;
  while (pos <= s.size()) {
    const size_t comma = s.find(',', pos);
    const std::string part =
        s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    double v = 0;
    const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size() ||
        !std::isfinite(v)) {
      throw UsageError(flag + " \"" + s + "\": \"" + part + "\" is not a number (give a "
                       "comma-separated list)");
    }
    out.push_back(v);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

// Whether two output paths name the same file (their folders exist: CheckWritable ran).
bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ea, eb;
  const std::filesystem::path pa = std::filesystem::weakly_canonical(a, ea);
  const std::filesystem::path pb = std::filesystem::weakly_canonical(b, eb);
  if (ea || eb) return a == b;
  return pa == pb;
}

nlohmann::json DesignJson(const afc::AfcConfig& c, const std::vector<afc::Analysis>& as,
                          const std::vector<std::string>& names) {
  nlohmann::json per_plant = nlohmann::json::array();
  for (size_t l = 0; l < as.size(); ++l) {
    nlohmann::json p = afc::PredictedJson(as[l]);
    p["plant"] = names[l];
    p["phase_margin_hz"] = as[l].margins.phase_margin_hz ? nlohmann::json(*as[l].margins.phase_margin_hz) : nullptr;
    p["gain_margin_hz"] = as[l].margins.gain_margin_hz ? nlohmann::json(*as[l].margins.gain_margin_hz) : nullptr;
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

// What binds at the best design of an infeasible search, each with the value of its flag that
// would accept that design where one is known: the margins it misses or meets with almost
// nothing to spare, the notch requirement (and the notch half-width at which the best design's
// notches would meet it, afc::LargestBandMeeting), the gamma bounds it sits on.
std::vector<std::string> BindingConstraints(const afc::TuneResult& r, const afc::TuneOptions& o,
                                            const std::vector<sysid::StateSpace>& plants,
                                            const std::string& band_origin) {
  std::vector<std::string> out;
  if (r.analyses.empty()) return out;
  // Worst over the plants (a missing margin is infinite).
  double gm = INFINITY, pm = INFINITY, mm = INFINITY, radius = 0;
  bool stable = true;
  for (const afc::Analysis& a : r.analyses) {
    const sysid::Margins& m = a.margins;
    if (m.gain_margin_db) gm = std::min(gm, *m.gain_margin_db);
    if (m.phase_margin_deg) pm = std::min(pm, *m.phase_margin_deg);
    mm = std::min(mm, m.modulus_margin);
    radius = std::max(radius, m.max_pole_radius);
    stable = stable && m.closed_loop_stable;
  }
  // "At its limit": within 1 dB, 2 degrees, 0.02 (the search stops on the constraint it
  // presses against; a constraint met by more than that did not stop it).
  auto limit = [&](const std::string& name, double value, double min, double slack,
                   const std::string& unit, const std::string& flag) {
    if (!std::isfinite(value)) return;
    if (value < min) {
      out.push_back(name + " " + Fmt(value, 4) + unit + " < " + Fmt(min, 4) + unit + " (" + flag +
                    " " + Fmt(std::floor(value * 100) / 100, 4) + " would accept the best found)");
    } else if (value < min + slack) {
      out.push_back(name + " " + Fmt(value, 4) + unit + " at its limit " + Fmt(min, 4) + unit +
                    " (" + flag + ")");
    }
  };
  if (!stable) {
    out.push_back("closed loop unstable (largest pole radius " + Fmt(radius, 10) +
                  "): no flag value makes the best found acceptable");
  } else if (radius > o.max_pole_radius) {
    out.push_back("largest closed-loop pole radius " + Fmt(radius, 10) + " > " +
                  Fmt(o.max_pole_radius, 10) + " (--max-pole-radius " + Fmt(radius, 10) +
                  " would accept the best found)");
  }
  limit("gain margin", gm, o.min_gm_db, 1.0, " dB", "--min-gm-db");
  limit("phase margin", pm, o.min_pm_deg, 2.0, " deg", "--min-pm-deg");
  if (o.min_modulus_margin) {
    limit("modulus margin", mm, *o.min_modulus_margin, 0.02, "", "--min-modulus-margin");
  }
  const bool margins_missed = !stable || radius > o.max_pole_radius || gm < o.min_gm_db ||
                              pm < o.min_pm_deg ||
                              (o.min_modulus_margin && mm < *o.min_modulus_margin);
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
    std::string s = "notch depth " + Fmt(r.worst_notch_db, 4) + " dB > " +
                    Fmt(*o.max_notch_db, 4) + " dB over the notch half-width +-" +
                    Fmt(o.band_hz, 4) + " Hz (" + band_origin + ") (--max-notch-db " +
                    Fmt(std::ceil(r.worst_notch_db * 100) / 100, 4);
    if (stable) {
      const std::optional<double> b =
          afc::LargestBandMeeting(plants, r.config, *o.max_notch_db, o.band_hz);
      if (b) s += ", or --notch-half-width-hz " + Fmt(*b, 2);
    }
    out.push_back(s + " would accept the best found)");
  }
  for (const afc::Harmonic& h : r.config.harmonics) {
    const double g = std::abs(h.gamma);
    if (g >= 0.95 * o.gamma_max) {
      out.push_back("gamma_" + std::to_string(h.index) + " at its upper bound " +
                    Fmt(o.gamma_max) + " (--gamma-max)");
    } else if (g <= 1.05 * o.gamma_min) {
      out.push_back("gamma_" + std::to_string(h.index) + " at its lower bound " +
                    Fmt(o.gamma_min) + " (--gamma-min)");
    }
  }
  if (out.empty()) out.push_back("none identified (see the violations)");
  return out;
}

int RunTune(const TuneFlags& f) {
  if (f.plants.empty()) throw UsageError("give at least one --plant MODEL.json");
  if (f.reference_hz.has_value() == f.samples_per_cycle.has_value()) {
    throw UsageError("give one of --reference-hz F and --samples-per-cycle N");
  }
  if (f.harmonics.has_value() == !f.indices.empty()) {
    throw UsageError("give one of --harmonics n (harmonics 1..n) and --indices 1,2,...");
  }
  if (!f.output.empty()) CheckWritable(f.output, "-o");
  if (!f.header.empty()) CheckWritable(f.header, "--header");
  // The same file however spelled (x.json, ./x.json, a symlink): the header would replace the
  // controller after both were reported written.
  {
    // The header prefix must be a C identifier: checked before the search, not after it.
    const std::string& p = f.header_prefix;
    if (!afc::IsCIdentifier(p)) {
      throw UsageError("--header-prefix: \"" + p + "\" is not a C identifier (letters, digits and "
                       "_, not starting with a digit)");
    }
  }
  if (!f.output.empty() && !f.header.empty() && SameFile(f.output, f.header)) {
    throw UsageError(f.output + " is given for both -o and --header: give each its own file");
  }
  {
    std::vector<std::string> inputs = f.plants;
    inputs.push_back(f.compare);
    CheckOutputs(inputs, {{"-o", f.output}, {"--header", f.header}});
  }

  std::vector<sysid::StateSpace> plants;
  for (const std::string& p : f.plants) plants.push_back(sysid::ReadStateSpace(p));
  const double fs = plants.front().sample_rate_hz;
  for (size_t l = 1; l < plants.size(); ++l) {
    if (!sysid::SameSampleRate(plants[l].sample_rate_hz, fs)) {
      throw UsageError(f.plants[l] + ": sampled at " + Fmt(plants[l].sample_rate_hz, 10) +
                       " Hz, but " + f.plants[0] + " at " + Fmt(fs, 10) +
                       " Hz (robust tuning needs one sample rate)");
    }
  }
  afc::TuneOptions o;
  o.sample_rate_hz = fs;
  if (f.reference_hz) {
    if (!(*f.reference_hz > 0)) throw UsageError("--reference-hz must be positive");
    o.samples_per_cycle = fs / *f.reference_hz;
  } else {
    o.samples_per_cycle = *f.samples_per_cycle;
  }
  if (f.harmonics) {
    if (*f.harmonics <= 0 || *f.harmonics > 32) {
      throw UsageError("--harmonics is " + std::to_string(*f.harmonics) + ": give 1 to 32");
    }
    for (int i = 1; i <= *f.harmonics; ++i) o.harmonics.push_back(i);
  } else {
    for (double v : NumberList(f.indices, "--indices")) {
      if (v != std::floor(v) || v < 1 || v > 1e6) {
        throw UsageError("--indices: " + Fmt(v) + " is not a positive whole number");
      }
      o.harmonics.push_back(static_cast<int>(v));
    }
    if (o.harmonics.size() > 32) throw UsageError("--indices: at most 32 harmonics");
  }
  if (!f.weights.empty()) o.weights = NumberList(f.weights, "--weights");
  o.min_gm_db = f.min_gm_db;
  o.min_pm_deg = f.min_pm_deg;
  o.min_modulus_margin = f.min_modulus_margin;
  if (f.max_notch_db == "none") {
    o.max_notch_db.reset();
  } else {
    const auto v = NumberList(f.max_notch_db, "--max-notch-db");
    if (v.size() != 1) throw UsageError("--max-notch-db: give one number (dB) or none");
    o.max_notch_db = v[0];
  }
  // The notch half-width: given, or the default that scales with f_r (0.5 Hz at 105 Hz).
  o.band_hz = f.band_hz ? *f.band_hz : afc::DefaultBandHz(fs / o.samples_per_cycle);
  const std::string band_origin = f.band_hz ? "given" : "the default f_r / 210";
  if (f.max_pole_radius) o.max_pole_radius = *f.max_pole_radius;
  if (f.gamma_min) o.gamma_min = *f.gamma_min;
  if (f.gamma_max) o.gamma_max = *f.gamma_max;
  o.max_evaluations = f.max_evaluations;
  o.scheme = f.scheme;
  if (f.u_limit == "none") {
    o.u_limit.reset();
  } else {
    const auto v = NumberList(f.u_limit, "--u-limit");
    if (v.size() != 1 || !(v[0] > 0)) throw UsageError("--u-limit: give a positive number or none");
    o.u_limit = v[0];
  }
  if (const std::string err = o.Validate(); !err.empty()) throw UsageError(err);
  if (!f.quiet) o.progress = [](const std::string& m) { Progress("tune: " + m); };

  std::optional<afc::AfcConfig> compare;
  std::vector<afc::Analysis> compare_analyses;
  if (!f.compare.empty()) {
    compare = afc::ReadAfcConfig(f.compare);
    if (!sysid::SameSampleRate(compare->sample_rate_hz, fs)) {
      throw UsageError(f.compare + ": runs at " + Fmt(compare->sample_rate_hz, 10) +
                       " Hz, the plants at " + Fmt(fs, 10) + " Hz");
    }
  }

  const afc::TuneResult r = afc::Tune(plants, o);
  for (const std::string& w : r.warnings) Warn(w);
  if (compare) {
    afc::AnalyzeOptions ao;
    ao.band_hz = o.band_hz;
    for (const sysid::StateSpace& p : plants) compare_analyses.push_back(afc::Analyze(p, *compare, ao));
  }
  if (!r.feasible) {
    std::string best;
    for (size_t h = 0; h < r.config.harmonics.size(); ++h) {
      best += (h ? ", " : "") + std::string("gamma_") + std::to_string(r.config.harmonics[h].index) +
              " " + Fmt(r.config.harmonics[h].gamma, 4) + " phi " +
              Fmt(r.config.harmonics[h].phi_rad, 4);
    }
    std::string what;
    for (const std::string& v : r.violations) what += (what.empty() ? "" : "; ") + v;
    std::string binding;
    for (const std::string& b : BindingConstraints(r, o, plants, band_origin)) {
      binding += (binding.empty() ? "" : "; ") + b;
    }
    const std::string message =
        "no design meets the constraints (GM >= " + Fmt(o.min_gm_db) + " dB, PM >= " +
        Fmt(o.min_pm_deg) + " deg" +
        (o.min_modulus_margin ? ", modulus margin >= " + Fmt(*o.min_modulus_margin) : "") +
        (o.max_notch_db ? ", notches <= " + Fmt(*o.max_notch_db) + " dB" : "") +
        " over +-" + Fmt(o.band_hz, 4) + " Hz); the best found (" + best + ", worst notch " +
        Fmt(r.worst_notch_db, 4) + " dB) has: " + what + "; binding: " + binding +
        " (relax one of these, or tune fewer harmonics); nothing written";
    nlohmann::json details;
    details["feasible"] = false;
    details["violations"] = r.violations;
    details["binding"] = BindingConstraints(r, o, plants, band_origin);
    details["band_hz"] = o.band_hz;
    details["best"] = DesignJson(r.config, r.analyses, f.plants);
    details["best"]["config"] = afc::ToJson(r.config);
    details["worst_notch_db"] = r.worst_notch_db;
    details["evaluations"] = r.evaluations;
    details["warnings"] = r.warnings;
    details["seconds"] = r.seconds;
    throw DetailedError(1, message, details);
  }

  afc::AfcConfig config = r.config;
  config.predicted["tuned"] = {{"min_gm_db", o.min_gm_db},
                               {"min_pm_deg", o.min_pm_deg},
                               {"min_modulus_margin", o.min_modulus_margin ? nlohmann::json(*o.min_modulus_margin) : nullptr},
                               {"band_hz", o.band_hz},
                               {"plants", f.plants},
                               {"flapkit_version", kVersion}};
  std::vector<std::pair<std::string, std::string>> files;
  if (!f.output.empty()) files.emplace_back(f.output, sysid::DumpJson(afc::ToJson(config)));
  if (!f.header.empty()) {
    std::string prefix = f.header_prefix;
    try {
      files.emplace_back(f.header,
                         afc::ControllerHeader(config, prefix,
                                               "Written by flapkit tune " + std::string(kVersion) +
                                                   " for " + f.plants.front()));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--header-prefix: ") + e.what());
    }
  }
  for (const auto& [name, text] : files) {
    try {
      sysid::WriteFileAtomic(name, text);
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
  }

  if (f.json) {
    nlohmann::json j = afc::PredictedJson(r.analyses.front());
    const sysid::Margins& m = r.analyses.front().margins;
    j["gain_margin_hz"] = m.gain_margin_hz ? nlohmann::json(*m.gain_margin_hz) : nullptr;
    j["phase_margin_hz"] = m.phase_margin_hz ? nlohmann::json(*m.phase_margin_hz) : nullptr;
    j["delay_margin_samples"] = m.delay_margin_samples ? nlohmann::json(*m.delay_margin_samples) : nullptr;
    j["feasible"] = true;
    j["config"] = afc::ToJson(config);
    j["design"] = DesignJson(config, r.analyses, f.plants);
    j["worst_notch_db"] = r.worst_notch_db;
    j["evaluations"] = r.evaluations;
    j["rounds"] = r.rounds;
    if (compare) {
      j["compare"] = DesignJson(*compare, compare_analyses, f.plants);
      j["compare"]["file"] = f.compare;
    }
    nlohmann::json outs = nlohmann::json::array();
    for (const auto& fl : files) outs.push_back(fl.first);
    j["outputs"] = outs;
    j["warnings"] = r.warnings;
    j["seconds"] = r.seconds;
    PrintJson(j);
    return 0;
  }
  std::ostringstream out;
  out << "tuned " << o.harmonics.size() << " harmonic(s) at N = " << Fmt(o.samples_per_cycle, 10)
      << " (f_r = " << Fmt(fs / o.samples_per_cycle, 10) << " Hz) for " << plants.size()
      << " plant(s): GM >= " << Fmt(o.min_gm_db) << " dB, PM >= " << Fmt(o.min_pm_deg)
      << " deg, notch half-width +-" << Fmt(o.band_hz, 4) << " Hz (" << band_origin << "); "
      << r.evaluations << " evaluations, "
      << Fmt(r.seconds, 3) << " s\n";
  out << Table("tuned design (checked by the analyzer):", config, r.analyses, f.plants);
  if (compare) out << Table("compared with " + f.compare + ":", *compare, compare_analyses, f.plants);
  for (const auto& fl : files) out << "wrote " << fl.first << "\n";
  std::cout << out.str();
  return 0;
}

Command AddTuneCommand(CLI::App& root) {
  auto flags = std::make_shared<TuneFlags>();
  CLI::App* sub = root.add_subcommand(
      "tune",
      "Choose the AFC/HRS gains gamma_i and phases phi_i for deep notches under gain- and "
      "phase-margin constraints; write the controller (and a C99 header)");
  sub->add_option("--plant", flags->plants,
                  "Plant model (flapkit.statespace/1); repeat for robust tuning")
      ->required();
  sub->add_option("--reference-hz", flags->reference_hz, "Reference frequency f_r, Hz");
  sub->add_option("--samples-per-cycle", flags->samples_per_cycle, "N = f_s / f_r (real)");
  sub->add_option("--harmonics", flags->harmonics, "Tune harmonics 1..n");
  sub->add_option("--indices", flags->indices, "Tune these harmonics, e.g. 1,2,3,5");
  sub->add_option("--min-gm-db", flags->min_gm_db, "Smallest gain margin, dB (default 6)");
  sub->add_option("--min-pm-deg", flags->min_pm_deg, "Smallest phase margin, deg (default 45)");
  sub->add_option("--min-modulus-margin", flags->min_modulus_margin,
                  "Smallest modulus margin min |1 + L| (optional)");
  sub->add_option("--max-notch-db", flags->max_notch_db,
                  "Require every notch depth at or below this, dB (default -3; none: no "
                  "requirement, margins only)");
  sub->add_option("--notch-half-width-hz", flags->band_hz,
                  "Half-width B of each notch band |f - i f_r| <= B, Hz (default f_r / 210: "
                  "0.5 Hz at 105 Hz)");
  sub->add_option("--band-hz", flags->band_hz, "Alias of --notch-half-width-hz");
  sub->add_option("--weights", flags->weights, "Per-harmonic weights of the notch depths, w1,w2,...");
  sub->add_option("--max-pole-radius", flags->max_pole_radius,
                  "Closed-loop poles must lie within this radius (default 1 - 1e-6)");
  sub->add_option("--gamma-min", flags->gamma_min, "Lower bound of gamma_i (default 1e-7)");
  sub->add_option("--gamma-max", flags->gamma_max, "Upper bound of gamma_i (default 1)");
  sub->add_option("--scheme", flags->scheme, "afc (one harmonic) or hrs (default by count)");
  sub->add_option("--u-limit", flags->u_limit, "u_limit written to the config (default 1; none)");
  sub->add_option("--max-evaluations", flags->max_evaluations,
                  "Evaluations per start of the local search (default 400)");
  sub->add_option("-o,--out", flags->output, "Write the controller (flapkit.afc/1)");
  sub->add_option("--header", flags->header,
                  "Write a C99 header with the parameters for libafc/rt/afc_rt.h");
  sub->add_option("--header-prefix", flags->header_prefix,
                  "Symbol prefix in the header (default flapkit_afc)");
  sub->add_option("--compare", flags->compare,
                  "Show a given design (flapkit.afc/1) beside the tuned one");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  sub->add_flag("--quiet", flags->quiet, "No progress lines on stderr (shown only on a terminal)");
  return {sub, [flags]() { return RunTune(*flags); }};
}

static const bool kRegistered = RegisterCommand(70, &AddTuneCommand);

}  // namespace
}  // namespace tune_command
}  // namespace flapkit
