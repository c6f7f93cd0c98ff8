// The typed run of `flapkit tune` (flapkit/tune.h): the flags' checks, the plants, the search
// (afc::Tune, every design re-checked by the analyzer), and the controller and header files. A
// search that finds no design meeting the constraints writes nothing and says what binds.
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "afc/controller_header.h"
#include "flapkit/common.h"
#include "flapkit/run_support.h"
#include "flapkit/tune.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace tune_run {
namespace {

std::vector<double> NumberList(const std::string& s, const std::string& flag) {
  return ParseNumbers(s, ',', [&](const std::string& part) {
    return flag + " \"" + s + "\": \"" + part + "\" is not a number (give a comma-separated list)";
  });
}

// Whether two output paths name the same file (their folders exist: CheckWritable ran).
bool SameFile(const std::string& a, const std::string& b) {
  std::error_code ea, eb;
  const std::filesystem::path pa = std::filesystem::weakly_canonical(a, ea);
  const std::filesystem::path pb = std::filesystem::weakly_canonical(b, eb);
  if (ea || eb) return a == b;
  return pa == pb;
}

void CheckFlags(const TuneOptions& f) {
  if (f.plants.empty()) throw UsageError("give at least one --plant MODEL.json");
  if (f.reference_hz.has_value() == f.samples_per_cycle.has_value()) {
    throw UsageError("give one of --reference-hz F and --samples-per-cycle N");
  }
  if (f.harmonics.has_value() == !f.indices.empty()) {
    throw UsageError("give one of --harmonics n (harmonics 1..n) and --indices 1,2,...");
  }
  if (!f.output.empty()) CheckWritable(f.output, "-o");
  if (!f.header.empty()) CheckWritable(f.header, "--header");
  // The header prefix must be a C identifier: checked before the search, not after it.
  if (!afc::IsCIdentifier(f.header_prefix)) {
    throw UsageError("--header-prefix: \"" + f.header_prefix +
                     "\" is not a C identifier (letters, digits and _, not starting with a digit)");
  }
  // The same file however spelled (x.json, ./x.json, a symlink): the header would replace the
  // controller after both were reported written.
  if (!f.output.empty() && !f.header.empty() && SameFile(f.output, f.header)) {
    throw UsageError(f.output + " is given for both -o and --header: give each its own file");
  }
  std::vector<std::string> inputs = f.plants;
  inputs.push_back(f.compare);
  CheckOutputs(inputs, {{"-o", f.output}, {"--header", f.header}});
}

std::vector<sysid::StateSpace> ReadPlants(const TuneOptions& f) {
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
  return plants;
}

std::vector<int> Harmonics(const TuneOptions& f) {
  std::vector<int> out;
  if (f.harmonics) {
    if (*f.harmonics <= 0 || *f.harmonics > 32) {
      throw UsageError("--harmonics is " + std::to_string(*f.harmonics) + ": give 1 to 32");
    }
    for (int i = 1; i <= *f.harmonics; ++i) out.push_back(i);
    return out;
  }
  for (double v : NumberList(f.indices, "--indices")) {
    if (v != std::floor(v) || v < 1 || v > 1e6) {
      throw UsageError("--indices: " + Fmt(v) + " is not a positive whole number");
    }
    out.push_back(static_cast<int>(v));
  }
  if (out.size() > 32) throw UsageError("--indices: at most 32 harmonics");
  return out;
}

// The search's options from the flags and the plants' sample rate `fs`.
afc::TuneOptions SearchOptions(const TuneOptions& f, double fs) {
  afc::TuneOptions o = f.search;
  o.sample_rate_hz = fs;
  if (f.reference_hz) {
    if (!(*f.reference_hz > 0)) throw UsageError("--reference-hz must be positive");
    o.samples_per_cycle = fs / *f.reference_hz;
  } else {
    o.samples_per_cycle = *f.samples_per_cycle;
  }
  o.harmonics = Harmonics(f);
  if (!f.weights.empty()) o.weights = NumberList(f.weights, "--weights");
  if (f.max_notch_db == "none") {
    o.max_notch_db.reset();
  } else {
    const auto v = NumberList(f.max_notch_db, "--max-notch-db");
    if (v.size() != 1) throw UsageError("--max-notch-db: give one number (dB) or none");
    o.max_notch_db = v[0];
  }
  // The notch half-width: given, or the default that scales with f_r (0.5 Hz at 105 Hz).
  o.band_hz = f.band_hz ? *f.band_hz : afc::DefaultBandHz(fs / o.samples_per_cycle);
  if (f.max_pole_radius) o.max_pole_radius = *f.max_pole_radius;
  if (f.gamma_min) o.gamma_min = *f.gamma_min;
  if (f.gamma_max) o.gamma_max = *f.gamma_max;
  if (f.u_limit == "none") {
    o.u_limit.reset();
  } else {
    const auto v = NumberList(f.u_limit, "--u-limit");
    if (v.size() != 1 || !(v[0] > 0)) throw UsageError("--u-limit: give a positive number or none");
    o.u_limit = v[0];
  }
  if (const std::string err = o.Validate(); !err.empty()) throw UsageError(err);
  o.progress = nullptr;
  if (!f.quiet) o.progress = [](const std::string& m) { Progress("tune: " + m); };
  return o;
}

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

// No design meets the constraints: the error, with the best found in its details.
[[noreturn]] void ThrowInfeasible(const TuneOptions& f, const afc::TuneResult& r,
                                  const afc::TuneOptions& o,
                                  const std::vector<sysid::StateSpace>& plants,
                                  const std::string& band_origin) {
  std::string best;
  for (size_t h = 0; h < r.config.harmonics.size(); ++h) {
    best += (h ? ", " : "") + std::string("gamma_") + std::to_string(r.config.harmonics[h].index) +
            " " + Fmt(r.config.harmonics[h].gamma, 4) + " phi " +
            Fmt(r.config.harmonics[h].phi_rad, 4);
  }
  std::string what;
  for (const std::string& v : r.violations) what += (what.empty() ? "" : "; ") + v;
  const std::vector<std::string> binding = BindingConstraints(r, o, plants, band_origin);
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
  details["warnings"] = r.warnings;
  details["seconds"] = r.seconds;
  throw DetailedError(1, message, details);
}

// -o and --header, each written whole or not at all; returns the files written.
std::vector<std::string> WriteOutputs(const TuneOptions& f, const afc::AfcConfig& config) {
  std::vector<std::pair<std::string, std::string>> files;
  if (!f.output.empty()) files.emplace_back(f.output, sysid::DumpJson(afc::ToJson(config)));
  if (!f.header.empty()) {
    try {
      files.emplace_back(f.header,
                         afc::ControllerHeader(config, f.header_prefix,
                                               "Written by flapkit tune " + std::string(kVersion) +
                                                   " for " + f.plants.front()));
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--header-prefix: ") + e.what());
    }
  }
  std::vector<std::string> written;
  flapkit::WriteOutputs(files, &written);
  return written;
}

}  // namespace
}  // namespace tune_run

void TuneOptions::Validate() const { tune_run::CheckFlags(*this); }

TuneOutcome RunTune(const TuneOptions& f) {
  using namespace tune_run;
  CheckFlags(f);
  const std::vector<sysid::StateSpace> plants = ReadPlants(f);
  const double fs = plants.front().sample_rate_hz;
  TuneOutcome out;
  out.plants = f.plants;
  out.options = SearchOptions(f, fs);
  const afc::TuneOptions& o = out.options;
  out.band_origin = f.band_hz ? "given" : "the default f_r / 210";
  if (!f.compare.empty()) {
    out.compare = afc::ReadAfcConfig(f.compare);
    out.compare_file = f.compare;
    if (!sysid::SameSampleRate(out.compare->sample_rate_hz, fs)) {
      throw UsageError(f.compare + ": runs at " + Fmt(out.compare->sample_rate_hz, 10) +
                       " Hz, the plants at " + Fmt(fs, 10) + " Hz");
    }
  }
  out.result = afc::Tune(plants, o);
  WarningLog log;
  log.Add(out.result.warnings);
  if (out.compare) {
    afc::AnalyzeOptions ao;
    ao.band_hz = o.band_hz;
    for (const sysid::StateSpace& p : plants) {
      out.compare_analyses.push_back(afc::Analyze(p, *out.compare, ao));
    }
  }
  if (!out.result.feasible) ThrowInfeasible(f, out.result, o, plants, out.band_origin);
  out.config = out.result.config;
  out.config.predicted["tuned"] = {
      {"min_gm_db", o.min_gm_db},
      {"min_pm_deg", o.min_pm_deg},
      {"min_modulus_margin",
       o.min_modulus_margin ? nlohmann::json(*o.min_modulus_margin) : nullptr},
      {"band_hz", o.band_hz},
      {"plants", f.plants},
      {"flapkit_version", kVersion}};
  out.outputs = WriteOutputs(f, out.config);
  out.warnings = log.Take();
  return out;
}

}  // namespace flapkit
