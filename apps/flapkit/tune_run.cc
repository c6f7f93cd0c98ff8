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
  log.Add(out.result.summary.warnings);
  if (out.compare) {
    afc::AnalyzeOptions ao;
    ao.band_hz = o.band_hz;
    for (const sysid::StateSpace& p : plants) {
      out.compare_analyses.push_back(afc::Analyze(p, *out.compare, ao));
    }
  }
  if (!out.result.summary.ok()) ThrowInfeasible(f, out.result, o, plants, out.band_origin);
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
