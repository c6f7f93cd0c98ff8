// The margins report shared by `flapkit margins` and `flapkit analyze`: JSON keys and text.
#include "flapkit/margins_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "flapkit/common.h"

namespace flapkit {

nlohmann::json OptionalNumber(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}

nlohmann::json MarginsJson(const sysid::Margins& m, const sysid::StateSpace& L) {
  using nlohmann::json;
  json gains = json::array(), phases = json::array(), circle = json::array();
  for (const sysid::GainCrossing& c : m.gain_crossings) {
    gains.push_back({{"hz", c.hz},
                     {"phase_margin_deg", c.phase_margin_deg},
                     {"phase_deg", c.phase_deg},
                     {"delay_margin_samples", OptionalNumber(c.delay_margin_samples)},
                     {"destabilizing_delay_samples", OptionalNumber(c.destabilizing_delay_samples)}});
  }
  for (const sysid::PhaseCrossing& c : m.phase_crossings) {
    phases.push_back(
        {{"hz", c.hz}, {"gain_margin_db", c.gain_margin_db}, {"loop_gain", c.loop_gain}});
  }
  const double fs = L.sample_rate_hz;
  for (double w : m.unit_circle_pole_w) circle.push_back(w * fs / (2 * M_PI));
  return {{"gain_margin_db", OptionalNumber(m.gain_margin_db)},
          {"gain_margin_hz", OptionalNumber(m.gain_margin_hz)},
          {"gain_margin_certificate_residual", OptionalNumber(m.gain_margin_certificate_residual)},
          {"phase_margin_deg", OptionalNumber(m.phase_margin_deg)},
          {"phase_margin_hz", OptionalNumber(m.phase_margin_hz)},
          {"phase_margin_certificate_residual", OptionalNumber(m.phase_margin_certificate_residual)},
          {"modulus_margin", m.modulus_margin},
          {"modulus_margin_hz", m.modulus_margin_hz},
          {"delay_margin_samples", OptionalNumber(m.delay_margin_samples)},
          {"delay_margin_hz", OptionalNumber(m.delay_margin_hz)},
          {"destabilizing_delay_samples", OptionalNumber(m.destabilizing_delay_samples)},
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

std::string MarginsText(const sysid::Margins& m, const sysid::StateSpace& L,
                        const std::string& title) {
  std::ostringstream o;
  const double fs = L.sample_rate_hz;
  o << title << ", " << L.order() << " states at " << Fmt(fs) << " Hz";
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

}  // namespace flapkit
