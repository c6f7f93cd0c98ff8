#include "afc/config.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <sstream>

#include "internal/enum_name.h"
#include "internal/number_format.h"
#include "sysid/error.h"
#include "sysid/file_io.h"

namespace afc {
namespace {

using nlohmann::json;
using sysid::InputError;

std::string Num(double v) { return sysid::internal::FormatShortest(v); }

// Readers for one key: they name the key's path in the file when the value is wrong.
struct Reader {
  const std::string& source;

  [[noreturn]] void Fail(const std::string& what) const { throw InputError(source, 0, 0, what); }

  double Number(const json& j, const std::string& path) const {
    if (!j.is_number()) {
      Fail("\"" + path + "\" is " + (j.is_null() ? std::string("null") : j.dump()) +
           ", expected a number");
    }
    const double v = j.get<double>();
    if (!std::isfinite(v)) Fail("\"" + path + "\" is not finite (write a finite number)");
    return v;
  }

  int Integer(const json& j, const std::string& path) const {
    const double v = Number(j, path);
    if (v != std::floor(v) || std::abs(v) > 1e6) {
      Fail("\"" + path + "\" is " + Num(v) + ", expected a whole number");
    }
    return static_cast<int>(v);
  }

  const json& Object(const json& j, const std::string& path) const {
    if (!j.is_object()) Fail("\"" + path + "\" must be a JSON object, not " + j.dump());
    return j;
  }

  const json& Array(const json& j, const std::string& path) const {
    if (!j.is_array()) Fail("\"" + path + "\" must be a JSON array, not " + j.dump());
    return j;
  }

  void OnlyKeys(const json& j, const std::string& path, std::initializer_list<const char*> keys)
      const {
    for (auto it = j.begin(); it != j.end(); ++it) {
      bool known = false;
      for (const char* k : keys) known = known || it.key() == k;
      if (!known) {
        std::string list;
        for (const char* k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        Fail("unknown key \"" + it.key() + "\" in \"" + path + "\" (known keys: " + list + ")");
      }
    }
  }

  // Each entry of the array j at `path`: an object with only `keys`, the first two of them
  // required; each(entry, its path "path[i]").
  template <typename Each>
  void ForEachEntry(const json& j, const std::string& path, std::initializer_list<const char*> keys,
                    Each each) const {
    const json& a = Array(j, path);
    const char* first = keys.begin()[0];
    const char* second = keys.begin()[1];
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      Object(a[i], p);
      OnlyKeys(a[i], p, keys);
      if (!a[i].contains(first) || !a[i].contains(second)) {
        Fail("\"" + p + "\" needs \"" + first + "\" and \"" + second + "\"");
      }
      each(a[i], p);
    }
  }
};

Scheme ParseScheme(const std::string& s, const Reader& rd) {
  if (s == "afc") return Scheme::kAfc;
  if (s == "hrs") return Scheme::kHrs;
  if (s == "model-based") return Scheme::kModelBased;
  rd.Fail("\"scheme\" is \"" + s + "\", expected \"afc\", \"hrs\" or \"model-based\"");
}

}  // namespace

const char* ToString(Scheme scheme) {
  static constexpr const char* kNames[] = {"afc", "hrs", "model-based"};
  return sysid::internal::EnumName<Scheme::kModelBased>(scheme, kNames, "?");
}

double AfcConfig::Omega(int index) const { return 2.0 * M_PI * index / samples_per_cycle; }

std::string AfcConfig::Validate() const {
  if (!std::isfinite(sample_rate_hz) || !(sample_rate_hz > 0)) {
    return "\"sample_rate_hz\" is " + Num(sample_rate_hz) + ", it must be positive";
  }
  if (!std::isfinite(samples_per_cycle) || !(samples_per_cycle > 2.0)) {
    return "N = \"samples_per_cycle\" is " + Num(samples_per_cycle) +
           ", it must be above 2 (the reference must be below Nyquist, f_r < f_s / 2)";
  }
  if (harmonics.empty()) {
    return "no harmonics: give at least one {\"index\": 1, \"gamma\": ..., \"phi_rad\": ...}";
  }
  std::set<int> seen;
  for (const Harmonic& h : harmonics) {
    if (h.index <= 0) {
      return "harmonic index " + std::to_string(h.index) +
             " is not positive (1 is the fundamental, 2 the next harmonic, ...)";
    }
    if (!seen.insert(h.index).second) {
      return "harmonic index " + std::to_string(h.index) + " is given twice (list each once)";
    }
    if (2.0 * h.index >= samples_per_cycle) {
      return "harmonic " + std::to_string(h.index) + " is at " +
             Num(h.index * reference_hz()) + " Hz, at or above Nyquist (" +
             Num(sample_rate_hz / 2) + " Hz): remove it or lower the reference frequency";
    }
    if (!std::isfinite(h.gamma) || !std::isfinite(h.phi_rad)) {
      return "harmonic " + std::to_string(h.index) + ": gamma and phi_rad must be finite";
    }
  }
  if (scheme == Scheme::kAfc && harmonics.size() != 1) {
    return "scheme \"afc\" has one harmonic (Fig. 5); use \"hrs\" for " +
           std::to_string(harmonics.size());
  }
  if (u_limit && !(std::isfinite(*u_limit) && *u_limit > 0)) {
    return "\"u_limit\" is " + Num(*u_limit) + ", it must be positive (or null for no limit)";
  }
  const Simulation& s = simulation;
  if (!(std::isfinite(s.amplitude) && s.amplitude >= 0)) {
    return "the reference amplitude is " + Num(s.amplitude) + ", it must be >= 0";
  }
  if (!(std::isfinite(s.seconds) && s.seconds > 0)) {
    return "the duration is " + Num(s.seconds) + " s, it must be positive";
  }
  if (s.seconds * sample_rate_hz > 1e9) {
    return "the duration " + Num(s.seconds) + " s is over 1e9 samples (shorten it)";
  }
  for (const AmplitudeStep& a : s.amplitude_steps) {
    if (!(std::isfinite(a.t_s) && a.t_s >= 0)) {
      return "an amplitude step is at t = " + Num(a.t_s) + " s, it must be >= 0";
    }
    if (!(std::isfinite(a.amplitude) && a.amplitude >= 0)) {
      return "an amplitude step sets A_r = " + Num(a.amplitude) + ", it must be >= 0";
    }
  }
  for (const FrequencyStep& f : s.frequency_steps) {
    if (!(std::isfinite(f.t_s) && f.t_s >= 0)) {
      return "a frequency step is at t = " + Num(f.t_s) + " s, it must be >= 0";
    }
    if (!(std::isfinite(f.reference_hz) && f.reference_hz > 0)) {
      return "a frequency step sets f_r = " + Num(f.reference_hz) + " Hz, it must be positive";
    }
    for (const Harmonic& h : harmonics) {
      if (2.0 * h.index * f.reference_hz >= sample_rate_hz) {
        return "after the frequency step to " + Num(f.reference_hz) + " Hz, harmonic " +
               std::to_string(h.index) + " is at or above Nyquist (" + Num(sample_rate_hz / 2) +
               " Hz)";
      }
    }
  }
  for (const DisturbanceHarmonic& d : s.disturbance) {
    if (d.index <= 0) {
      return "disturbance harmonic index " + std::to_string(d.index) + " is not positive";
    }
    if (!(std::isfinite(d.amplitude) && d.amplitude >= 0) || !std::isfinite(d.phase_rad)) {
      return "disturbance harmonic " + std::to_string(d.index) +
             ": amplitude must be >= 0 and phase_rad finite";
    }
  }
  if (!(std::isfinite(s.noise_std) && s.noise_std >= 0)) {
    return "the noise standard deviation is " + Num(s.noise_std) + ", it must be >= 0";
  }
  if (s.steady_from_s && s.steady_to_s && !(*s.steady_from_s < *s.steady_to_s)) {
    return "the steady-state window [" + Num(*s.steady_from_s) + ", " + Num(*s.steady_to_s) +
           "] s is empty (give FROM < TO)";
  }
  return "";
}

AfcConfig AfcConfigFromJson(const json& j, const std::string& source) {
  const Reader rd{source};
  if (!j.is_object()) {
    rd.Fail("a controller file must be a JSON object with \"format\": \"" +
            std::string(kAfcFormat) + "\"");
  }
  const auto fmt = j.find("format");
  if (fmt == j.end() || !fmt->is_string() || fmt->get<std::string>() != kAfcFormat) {
    rd.Fail(std::string("\"format\" is ") +
            (fmt == j.end() ? std::string("missing") : fmt->dump()) + ", expected \"" +
            kAfcFormat + "\" (is this a controller file?)");
  }
  rd.OnlyKeys(j, "(top level)",
              {"format", "sample_rate_hz", "reference_hz", "samples_per_cycle", "scheme",
               "harmonics", "u_limit", "predicted", "simulation", "provenance", "comment"});
  AfcConfig c;
  if (!j.contains("sample_rate_hz")) rd.Fail("missing key \"sample_rate_hz\" (in Hz)");
  c.sample_rate_hz = rd.Number(j["sample_rate_hz"], "sample_rate_hz");
  if (!(c.sample_rate_hz > 0)) {
    rd.Fail("\"sample_rate_hz\" is " + Num(c.sample_rate_hz) + ", it must be positive");
  }
  const bool has_f = j.contains("reference_hz") && !j["reference_hz"].is_null();
  const bool has_n = j.contains("samples_per_cycle") && !j["samples_per_cycle"].is_null();
  if (!has_f && !has_n) {
    rd.Fail("give \"reference_hz\" (f_r) or \"samples_per_cycle\" (N = f_s / f_r), or both");
  }
  if (has_n) {
    c.samples_per_cycle = rd.Number(j["samples_per_cycle"], "samples_per_cycle");
  }
  if (has_f) {
    const double f = rd.Number(j["reference_hz"], "reference_hz");
    if (!(f > 0)) rd.Fail("\"reference_hz\" is " + Num(f) + ", it must be positive");
    if (!has_n) {
      c.samples_per_cycle = c.sample_rate_hz / f;
    } else if (std::abs(c.sample_rate_hz / c.samples_per_cycle - f) > 1e-4 * f) {
      rd.Fail("\"reference_hz\" " + Num(f) + " and \"samples_per_cycle\" " +
              Num(c.samples_per_cycle) + " disagree: f_s / N = " +
              Num(c.sample_rate_hz / c.samples_per_cycle) +
              " Hz (they must agree to 1e-4 relative; give one of them)");
    }
  }
  const auto& hs = j.contains("harmonics") ? rd.Array(j["harmonics"], "harmonics")
                                           : (rd.Fail("missing key \"harmonics\""), j);
  for (size_t i = 0; i < hs.size(); ++i) {
    const std::string path = "harmonics[" + std::to_string(i) + "]";
    const json& h = rd.Object(hs[i], path);
    rd.OnlyKeys(h, path, {"index", "gamma", "phi_rad"});
    Harmonic hm;
    if (!h.contains("index")) rd.Fail("missing key \"" + path + ".index\"");
    if (!h.contains("gamma")) rd.Fail("missing key \"" + path + ".gamma\"");
    hm.index = rd.Integer(h["index"], path + ".index");
    hm.gamma = rd.Number(h["gamma"], path + ".gamma");
    if (h.contains("phi_rad")) hm.phi_rad = rd.Number(h["phi_rad"], path + ".phi_rad");
    c.harmonics.push_back(hm);
  }
  if (j.contains("scheme")) {
    if (!j["scheme"].is_string()) rd.Fail("\"scheme\" must be a string");
    c.scheme = ParseScheme(j["scheme"].get<std::string>(), rd);
  } else {
    c.scheme = c.harmonics.size() == 1 ? Scheme::kAfc : Scheme::kHrs;
  }
  if (j.contains("u_limit") && !j["u_limit"].is_null()) {
    c.u_limit = rd.Number(j["u_limit"], "u_limit");
  }
  if (j.contains("predicted")) c.predicted = j["predicted"];
  if (j.contains("simulation")) {
    const json& s = rd.Object(j["simulation"], "simulation");
    rd.OnlyKeys(s, "simulation",
                {"amplitude", "seconds", "amplitude_steps", "frequency_steps", "disturbance",
                 "noise_std", "seed", "steady_window_s"});
    Simulation& sim = c.simulation;
    if (s.contains("amplitude")) sim.amplitude = rd.Number(s["amplitude"], "simulation.amplitude");
    if (s.contains("seconds")) sim.seconds = rd.Number(s["seconds"], "simulation.seconds");
    if (s.contains("amplitude_steps")) {
      rd.ForEachEntry(
          s["amplitude_steps"], "simulation.amplitude_steps", {"t_s", "amplitude"},
          [&](const json& e, const std::string& p) {
            sim.amplitude_steps.push_back(
                {rd.Number(e["t_s"], p + ".t_s"), rd.Number(e["amplitude"], p + ".amplitude")});
          });
    }
    if (s.contains("frequency_steps")) {
      rd.ForEachEntry(
          s["frequency_steps"], "simulation.frequency_steps", {"t_s", "reference_hz"},
          [&](const json& e, const std::string& p) {
            sim.frequency_steps.push_back({rd.Number(e["t_s"], p + ".t_s"),
                                           rd.Number(e["reference_hz"], p + ".reference_hz")});
          });
    }
    if (s.contains("disturbance")) {
      rd.ForEachEntry(s["disturbance"], "simulation.disturbance",
                      {"index", "amplitude", "phase_rad"},
                      [&](const json& e, const std::string& p) {
                        DisturbanceHarmonic d;
                        d.index = rd.Integer(e["index"], p + ".index");
                        d.amplitude = rd.Number(e["amplitude"], p + ".amplitude");
                        if (e.contains("phase_rad")) {
                          d.phase_rad = rd.Number(e["phase_rad"], p + ".phase_rad");
                        }
                        sim.disturbance.push_back(d);
                      });
    }
    if (s.contains("noise_std")) sim.noise_std = rd.Number(s["noise_std"], "simulation.noise_std");
    if (s.contains("seed")) {
      const double v = rd.Number(s["seed"], "simulation.seed");
      if (v < 0 || v != std::floor(v) || v > 9007199254740992.0) {
        rd.Fail("\"simulation.seed\" must be a whole number >= 0");
      }
      sim.seed = static_cast<std::uint64_t>(v);
    }
    if (s.contains("steady_window_s") && !s["steady_window_s"].is_null()) {
      const json& w = rd.Array(s["steady_window_s"], "simulation.steady_window_s");
      if (w.size() != 2) rd.Fail("\"simulation.steady_window_s\" must be [FROM, TO] in seconds");
      sim.steady_from_s = rd.Number(w[0], "simulation.steady_window_s[0]");
      sim.steady_to_s = rd.Number(w[1], "simulation.steady_window_s[1]");
    }
    auto by_time = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
    std::stable_sort(sim.amplitude_steps.begin(), sim.amplitude_steps.end(), by_time);
    std::stable_sort(sim.frequency_steps.begin(), sim.frequency_steps.end(), by_time);
  }
  const std::string problem = c.Validate();
  if (!problem.empty()) rd.Fail(problem);
  return c;
}

AfcConfig ReadAfcConfig(const std::string& path) {
  return AfcConfigFromJson(sysid::ParseJson(sysid::ReadFile(path), path), path);
}

json ToJson(const AfcConfig& c) {
  json j;
  j["format"] = kAfcFormat;
  j["sample_rate_hz"] = c.sample_rate_hz;
  j["reference_hz"] = c.reference_hz();
  j["samples_per_cycle"] = c.samples_per_cycle;
  j["scheme"] = ToString(c.scheme);
  json hs = json::array();
  for (const Harmonic& h : c.harmonics) {
    hs.push_back({{"index", h.index}, {"gamma", h.gamma}, {"phi_rad", h.phi_rad}});
  }
  j["harmonics"] = hs;
  j["u_limit"] = c.u_limit ? json(*c.u_limit) : json(nullptr);
  const Simulation& s = c.simulation;
  json sim = {{"amplitude", s.amplitude}, {"seconds", s.seconds}};
  json a = json::array(), f = json::array(), d = json::array();
  for (const AmplitudeStep& x : s.amplitude_steps) {
    a.push_back({{"t_s", x.t_s}, {"amplitude", x.amplitude}});
  }
  for (const FrequencyStep& x : s.frequency_steps) {
    f.push_back({{"t_s", x.t_s}, {"reference_hz", x.reference_hz}});
  }
  for (const DisturbanceHarmonic& x : s.disturbance) {
    d.push_back({{"index", x.index}, {"amplitude", x.amplitude}, {"phase_rad", x.phase_rad}});
  }
  sim["amplitude_steps"] = a;
  sim["frequency_steps"] = f;
  sim["disturbance"] = d;
  sim["noise_std"] = s.noise_std;
  sim["seed"] = s.seed;
  if (s.steady_from_s && s.steady_to_s) {
    sim["steady_window_s"] = {*s.steady_from_s, *s.steady_to_s};
  }
  j["simulation"] = sim;
  if (!c.predicted.is_null()) j["predicted"] = c.predicted;
  return j;
}

void WriteAfcConfig(const AfcConfig& config, const std::string& path) {
  sysid::WriteFileAtomic(path, sysid::DumpJson(ToJson(config)));
}

}  // namespace afc
