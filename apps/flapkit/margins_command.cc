// flapkit margins LOOP.json [--json]
//
// Margins of the loop gain L (a flapkit.statespace/1 model) in negative feedback, closed loop
// 1/(1 + L): docs/cli.md ("margins" row and "Definitions used throughout"), method in
// docs/margins.md and sysid/margins.h.
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "flapkit/common.h"
#include "sysid/margins.h"

namespace flapkit {
namespace {

struct MarginsFlags {
  std::string loop;
  bool json = false;
};

nlohmann::json Opt(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}

nlohmann::json ToJson(const sysid::Margins& m, const sysid::StateSpace& L) {
  using nlohmann::json;
  json gains = json::array(), phases = json::array(), circle = json::array();
  for (const sysid::GainCrossing& c : m.gain_crossings) {
    gains.push_back({{"hz", c.hz},
                     {"phase_margin_deg", c.phase_margin_deg},
                     {"phase_deg", c.phase_deg},
                     {"delay_margin_samples", Opt(c.delay_margin_samples)},
                     {"destabilizing_delay_samples", Opt(c.destabilizing_delay_samples)}});
  }
  for (const sysid::PhaseCrossing& c : m.phase_crossings) {
    phases.push_back(
        {{"hz", c.hz}, {"gain_margin_db", c.gain_margin_db}, {"loop_gain", c.loop_gain}});
  }
  const double fs = L.sample_rate_hz;
  for (double w : m.unit_circle_pole_w) circle.push_back(w * fs / (2 * M_PI));
  return {{"gain_margin_db", Opt(m.gain_margin_db)},
          {"gain_margin_hz", Opt(m.gain_margin_hz)},
          {"gain_margin_certificate_residual", Opt(m.gain_margin_certificate_residual)},
          {"phase_margin_deg", Opt(m.phase_margin_deg)},
          {"phase_margin_hz", Opt(m.phase_margin_hz)},
          {"phase_margin_certificate_residual", Opt(m.phase_margin_certificate_residual)},
          {"modulus_margin", m.modulus_margin},
          {"modulus_margin_hz", m.modulus_margin_hz},
          {"delay_margin_samples", Opt(m.delay_margin_samples)},
          {"delay_margin_hz", Opt(m.delay_margin_hz)},
          {"destabilizing_delay_samples", Opt(m.destabilizing_delay_samples)},
          {"closed_loop_stable", m.closed_loop_stable},
          {"max_pole_radius", m.max_pole_radius},
          {"gain_crossings", gains},
          {"phase_crossings", phases},
          {"unit_circle_poles_hz", circle},
          {"order", L.order()},
          {"sample_rate_hz", fs},
          {"grid_points", m.grid_points},
          {"warnings", m.warnings},
          {"seconds", m.seconds}};
}

std::string Text(const sysid::Margins& m, const sysid::StateSpace& L, const std::string& path) {
  std::ostringstream o;
  const double fs = L.sample_rate_hz;
  o << "loop: " << path << ", " << L.order() << " states at " << Fmt(fs) << " Hz";
  if (!m.unit_circle_pole_w.empty()) {
    o << "; poles on the unit circle (L infinite) at";
    for (double w : m.unit_circle_pole_w) o << " " << Fmt(w * fs / (2 * M_PI), 9) << " Hz";
  }
  o << "\n";
  auto certificate = [](const std::optional<double>& r) {
    return r ? "  (certificate " + Fmt(*r, 2) + ")" : std::string();
  };
  o << "gain margin:    ";
  if (m.gain_margin_db) {
    o << Fmt(*m.gain_margin_db, 6) << " dB (x" << Fmt(*m.gain_margin, 6) << ") at "
      << Fmt(*m.gain_margin_hz, 8) << " Hz" << certificate(m.gain_margin_certificate_residual);
  } else {
    o << "none (no phase crossing with |L| < 1)";
  }
  o << "\nphase margin:   ";
  if (m.phase_margin_deg) {
    o << Fmt(*m.phase_margin_deg, 6) << " deg at " << Fmt(*m.phase_margin_hz, 8) << " Hz"
      << certificate(m.phase_margin_certificate_residual);
  } else {
    o << "none (|L| never crosses 1)";
  }
  o << "\nmodulus margin: " << Fmt(m.modulus_margin, 6) << " at " << Fmt(m.modulus_margin_hz, 8)
    << " Hz\ndelay margin:   ";
  if (m.delay_margin_samples) {
    o << Fmt(*m.delay_margin_samples, 6) << " samples ("
      << Fmt(*m.delay_margin_samples / fs * 1e3, 6) << " ms) at " << Fmt(*m.delay_margin_hz, 8)
      << " Hz";
    if (m.destabilizing_delay_samples &&
        *m.destabilizing_delay_samples != *m.delay_margin_samples) {
      o << "; smallest destabilizing delay " << Fmt(*m.destabilizing_delay_samples, 6)
        << " samples";
    }
  } else {
    o << "none (no gain crossing)";
  }
  o << "\nclosed loop:    " << (m.closed_loop_stable ? "stable" : "UNSTABLE")
    << ", largest pole radius " << Fmt(m.max_pole_radius, 10) << "\n";
  o << "gain crossings (|L| = 1): " << m.gain_crossings.size() << "\n";
  char buf[160];
  for (const sysid::GainCrossing& c : m.gain_crossings) {
    std::snprintf(buf, sizeof buf, "  %14.6f Hz   phase %9.4f deg   phase margin %8.4f deg\n", c.hz,
                  c.phase_deg, c.phase_margin_deg);
    o << buf;
  }
  o << "phase crossings (Im L = 0, Re L < 0): " << m.phase_crossings.size() << "\n";
  for (const sysid::PhaseCrossing& c : m.phase_crossings) {
    std::snprintf(buf, sizeof buf, "  %14.6f Hz   L %13.6g   gain margin %9.4f dB\n", c.hz,
                  c.loop_gain, c.gain_margin_db);
    o << buf;
  }
  return o.str();
}

int RunMargins(const MarginsFlags& f) {
  const sysid::StateSpace L = sysid::ReadStateSpace(f.loop);
  sysid::Margins m;
  try {
    m = sysid::ComputeMargins(L);
  } catch (const std::invalid_argument& e) {
    // The model itself is the problem (e.g. D = -1): name the file.
    std::string what = e.what();
    const std::string prefix = "ComputeMargins: ";
    if (what.compare(0, prefix.size(), prefix) == 0) what = what.substr(prefix.size());
    throw UsageError(f.loop + ": " + what);
  }
  for (const std::string& w : m.warnings) Warn(w);
  if (m.status != sysid::MarginsStatus::kSuccess) {
    throw NumericalError(f.loop + ": margins not computed reliably (" +
                         std::string(sysid::ToString(m.status)) + "): " + m.message);
  }
  if (f.json) {
    PrintJson(ToJson(m, L));
  } else {
    std::cout << Text(m, L, f.loop);
  }
  return 0;
}

Command AddMarginsCommand(CLI::App& root) {
  auto flags = std::make_shared<MarginsFlags>();
  CLI::App* sub = root.add_subcommand(
      "margins",
      "Gain, phase, modulus and delay margins of a loop gain L (flapkit.statespace/1) in "
      "negative feedback, 1/(1 + L), with closed-loop stability");
  sub->add_option("loop", flags->loop, "Loop gain L (flapkit.statespace/1 JSON)")->required();
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunMargins(*flags); }};
}

static const bool kRegistered = RegisterCommand(40, &AddMarginsCommand);

}  // namespace
}  // namespace flapkit
