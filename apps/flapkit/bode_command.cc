// flapkit bode MODEL.json [--from HZ] [--to HZ] [--points K] [--csv FILE] [--normalize-dc]
//              [--damping-threshold Z] [--json]
// Summary (DC gain, peak, natural frequencies and damping) and, with --csv, the frequency response
// on a log grid: columns hz,magnitude_db,phase_deg,re,im (contract: shared/design/cli.md).
#include <charconv>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "flapkit/common.h"
#include "sysid/bode.h"
#include "sysid/file_io.h"
#include "sysid/frequency_response.h"

namespace flapkit {
namespace {

// --points above this is a mistake, not a request: 10 million rows are ~1 GB of CSV.
constexpr long kMaxPoints = 10000000;
constexpr long kDefaultPoints = 1000;
// Default --from: f_s / 10^4 (1 Hz at the paper's 10 kHz), so the default grid spans four
// decades up to the Nyquist frequency whatever the sample rate.
constexpr double kDefaultFromFraction = 1e-4;

struct BodeFlags {
  std::string model;
  std::string from, to, points;
  std::string csv;
  bool normalize_dc = false;
  double damping_threshold = sysid::BodeSummaryOptions{}.damping_threshold;
  bool json = false;
};

// A finite decimal number, or UsageError naming the flag.
double ParseHz(const std::string& flag, const std::string& text) {
  try {
    size_t pos = 0;
    const double v = std::stod(text, &pos);
    if (pos == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + " is '" + text + "': give a frequency in Hz (e.g. " + flag + " 100)");
}

long ParsePoints(const std::string& text) {
  try {
    size_t pos = 0;
    const long long v = std::stoll(text, &pos);
    if (pos == text.size() && v >= 2 && v <= kMaxPoints) return static_cast<long>(v);
  } catch (const std::exception&) {
  }
  throw UsageError("--points is '" + text + "': give an integer from 2 to " +
                   std::to_string(kMaxPoints) + " (default " + std::to_string(kDefaultPoints) +
                   ")");
}

// The shortest decimal that reads back to v (for frequencies in messages: 0.1, not
// 0.10000000000000001).
std::string Shortest(double v) {
  char buf[64];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

nlohmann::json NumberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

int RunBode(const BodeFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  // Flags that do not depend on the model first, then the model, then the grid against it.
  const long points = f.points.empty() ? kDefaultPoints : ParsePoints(f.points);
  const bool has_from = !f.from.empty(), has_to = !f.to.empty();
  double from = has_from ? ParseHz("--from", f.from) : 0.0;
  double to = has_to ? ParseHz("--to", f.to) : 0.0;
  if (has_from && !(from > 0.0)) {
    throw UsageError("--from is " + f.from +
                     " Hz: give a positive frequency (the grid is logarithmic)");
  }
  if (has_to && !(to > 0.0)) {
    throw UsageError("--to is " + f.to + " Hz: give a positive frequency");
  }
  sysid::BodeSummaryOptions options;
  options.damping_threshold = f.damping_threshold;
  if (const std::string err = options.Validate(); !err.empty()) {
    throw UsageError("--damping-threshold: " + err);
  }
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");

  sysid::StateSpace model = sysid::ReadStateSpace(f.model);
  const double fs = model.sample_rate_hz;
  const double nyquist = 0.5 * fs;
  if (!has_from) from = kDefaultFromFraction * fs;
  if (!has_to) to = nyquist;
  if (to > nyquist) {
    throw UsageError("--to is " + f.to + " Hz, above the Nyquist frequency " + Shortest(nyquist) +
                     " Hz of " + f.model + " (sample rate " + Shortest(fs) + " Hz): give --to " +
                     Shortest(nyquist) + " or less");
  }
  if (!(from < to)) {
    throw UsageError("--from (" + (has_from ? f.from : Shortest(from)) + " Hz" +
                     (has_from ? "" : ", the default") + ") must be below --to (" +
                     (has_to ? f.to : Shortest(to)) + " Hz" +
                     (has_to ? "" : ", the Nyquist frequency") + ")");
  }

  double dc_before = 0.0;
  if (f.normalize_dc) {
    dc_before = model.DcGain();
    try {
      model = sysid::NormalizeDcGain(model);
    } catch (const std::invalid_argument& e) {
      throw UsageError(f.model + ": --normalize-dc: " + e.what());
    }
  }

  const sysid::BodeSummary s = sysid::SummarizeResponse(model, options);
  for (const std::string& w : s.warnings) Warn(w);

  if (!f.csv.empty()) {
    const sysid::FrequencyResponseTable table =
        sysid::BodeResponse(model, sysid::LogGrid(from, to, static_cast<int>(points)));
    try {
      sysid::WriteFileAtomic(f.csv, sysid::FrequencyResponseCsv(table));
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string(e.what()) + " (check the folder's permissions and free space)");
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double factor =
      f.normalize_dc ? model.provenance.value("dc_normalization_factor", 1.0) : 1.0;

  if (f.json) {
    nlohmann::json modes = nlohmann::json::array();
    for (const sysid::Mode& m : s.pole_pairs) {
      modes.push_back({{"natural_frequency_hz", m.natural_frequency_hz},
                       {"damping_ratio", m.damping_ratio},
                       {"damped_frequency_hz", m.damped_frequency_hz},
                       {"pole_re", m.pole.real()},
                       {"pole_im", m.pole.imag()},
                       {"pole_radius", m.pole_radius},
                       {"lightly_damped", m.damping_ratio < options.damping_threshold}});
    }
    nlohmann::json fn = nlohmann::json::array(), zeta = nlohmann::json::array();
    for (const sysid::Mode& m : s.modes) {
      fn.push_back(m.natural_frequency_hz);
      zeta.push_back(m.damping_ratio);
    }
    PrintJson(
        {{"model", f.model},
         {"order", model.order()},
         {"sample_rate_hz", fs},
         {"nyquist_hz", nyquist},
         {"dc_gain", NumberOrNull(s.dc_gain)},
         {"dc_gain_db", s.dc_gain_defined ? nlohmann::json(s.dc_gain_db) : nlohmann::json(nullptr)},
         {"dc_gain_note",
          s.dc_gain_defined ? nlohmann::json(nullptr) : nlohmann::json(s.dc_gain_message)},
         {"peak_hz", s.peak_hz},
         {"peak_db", NumberOrNull(s.peak_db)},
         {"peak_gain", NumberOrNull(s.peak_gain)},
         {"peak_at_band_edge", s.peak_at_band_edge},
         {"natural_frequencies_hz", fn},
         {"damping_ratios", zeta},
         {"damping_threshold", options.damping_threshold},
         {"modes", modes},
         {"stable", s.stable},
         {"max_pole_radius", s.max_pole_radius},
         {"normalized_dc", f.normalize_dc},
         {"dc_normalization_factor",
          f.normalize_dc ? nlohmann::json(factor) : nlohmann::json(nullptr)},
         {"evaluation", s.modal ? "modal" : "hessenberg"},
         {"from_hz", from},
         {"to_hz", to},
         {"points", points},
         {"csv", f.csv.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.csv)},
         {"warnings", s.warnings},
         {"seconds", seconds}});
    return 0;
  }

  std::ostringstream o;
  o << "model: " << f.model << ", order " << model.order() << ", sample rate " << Fmt(fs)
    << " Hz (Nyquist " << Fmt(nyquist) << " Hz), " << (s.stable ? "stable" : "UNSTABLE")
    << ", largest pole radius " << Fmt(s.max_pole_radius, 8) << "\n";
  if (f.normalize_dc) {
    o << "normalized to 0 dB DC gain: C and D scaled by " << Fmt(factor, 10) << " (DC gain was "
      << Fmt(dc_before, 10) << ")\n";
  }
  if (s.dc_gain_defined) {
    o << "DC gain: " << Fmt(s.dc_gain_db, 8) << " dB (G(1) = " << Fmt(s.dc_gain, 10) << ")\n";
  } else {
    o << "DC gain: undefined: " << s.dc_gain_message << "\n";
  }
  o << "peak: " << (std::isfinite(s.peak_db) ? Fmt(s.peak_db, 8) + " dB" : std::string("infinite"))
    << " at " << Fmt(s.peak_hz, 12) << " Hz";
  if (s.peak_at_band_edge) {
    o << (s.peak_hz == 0.0 ? " (|G| is largest at DC: no resonance peak)"
                           : " (|G| is largest at the Nyquist frequency)");
  }
  o << "\n";
  if (s.pole_pairs.empty()) {
    o << "pole pairs: none (no complex poles)\n";
  } else {
    o << "pole pairs (s = fs ln z; * = lightly damped, zeta < " << Fmt(options.damping_threshold)
      << "):\n";
    for (const sysid::Mode& m : s.pole_pairs) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "  %s %12.6f Hz  zeta %-10.4g |p| %.8f\n",
                    m.damping_ratio < options.damping_threshold ? "*" : " ", m.natural_frequency_hz,
                    m.damping_ratio, m.pole_radius);
      o << buf;
    }
  }
  if (!f.csv.empty()) {
    o << "wrote " << f.csv << " (" << points << " points, " << Fmt(from, 8) << " to " << Fmt(to, 8)
      << " Hz, log grid; " << (s.modal ? "modal" : "Hessenberg") << " evaluation)\n";
  }
  std::cout << o.str();
  return 0;
}

Command AddBodeCommand(CLI::App& root) {
  auto flags = std::make_shared<BodeFlags>();
  CLI::App* sub = root.add_subcommand(
      "bode", "Frequency response: DC gain, peak, natural frequencies; the response as CSV");
  sub->add_option("model", flags->model, "Model (flapkit.statespace/1 JSON)")->required();
  sub->add_option("--from", flags->from,
                  "Lowest frequency of the --csv grid, Hz (default fs/10000)");
  sub->add_option("--to", flags->to, "Highest frequency of the --csv grid, Hz (default fs/2)");
  sub->add_option("--points", flags->points, "Points of the --csv log grid (default 1000)");
  sub->add_option("--csv", flags->csv,
                  "Write the response here: hz,magnitude_db,phase_deg,re,im (phase unwrapped)");
  sub->add_flag("--normalize-dc", flags->normalize_dc,
                "Scale the model to 0 dB DC gain first (as the paper does)");
  sub->add_option("--damping-threshold", flags->damping_threshold,
                  "Pole pairs with damping ratio below this are lightly damped (default 0.3)");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunBode(*flags); }};
}

static const bool kRegistered = RegisterCommand(30, &AddBodeCommand);

}  // namespace
}  // namespace flapkit
