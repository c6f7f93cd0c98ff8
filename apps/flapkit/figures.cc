// flapkit/figures.h: the figures of bode, reduce and analyze, from the library results. The
// pieces every command's figures share are figure_pieces.cc.
#include "flapkit/figures.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "flapkit/common.h"
#include "sysid/frequency_response.h"

namespace flapkit {
namespace figures {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

plot::Series Curve(const std::string& label, const std::vector<double>& x,
                   const std::vector<double>& y, int color = -1,
                   plot::Style style = plot::Style::kLine) {
  plot::Series s;
  s.label = label;
  s.x = x;
  s.y = y;
  s.color = color;
  s.style = style;
  return s;
}

void HarmonicLines(const afc::AfcConfig& c, plot::Panel* p) {
  for (const afc::Harmonic& h : c.harmonics) {
    p->vlines.push_back(
        {h.index * c.reference_hz(),
         h.index == 1 ? Fmt(c.reference_hz(), 5) + " Hz" : std::to_string(h.index) + "f", 9});
  }
}

// The y range of a magnitude plot: the data, but resonances of Q and L (infinite at the
// harmonics) cut at `top` dB so the rest stays readable.
void ClampY(plot::Panel* p, double bottom, double top) {
  auto [lo, hi] = FiniteYRange(*p);
  if (!(lo <= hi)) return;
  lo = std::max(lo, bottom);
  hi = std::min(hi, top);
  const double pad = 0.05 * std::max(hi - lo, 1.0);
  p->y_min = lo - pad;
  p->y_max = hi + pad;
}

// A phase panel: limits at multiples of 90 degrees around the data, ticks at multiples of 90
// (PhaseTick), and the -180 + 360 k lines within it (where the phase margin reads off).
void PhaseAxis(plot::Panel* p, bool minus_180_lines) {
  const auto [lo, hi] = FiniteYRange(*p);
  if (!(lo <= hi)) return;
  p->y_min = 90.0 * std::floor(lo / 90.0 - 1e-9);
  p->y_max = 90.0 * std::ceil(hi / 90.0 + 1e-9);
  p->y_tick = plot::PhaseTick(p->y_min, p->y_max);
  if (minus_180_lines) {
    for (double v = -180.0 + 360.0 * std::ceil((p->y_min + 180.0) / 360.0); v <= p->y_max;
         v += 360.0) {
      p->hlines.push_back({v, Fmt(v, 6) + " deg", 9});
    }
  }
}

}  // namespace
}  // namespace figures

plot::Figure BodeFigure(const std::vector<LabelledResponse>& curves, const std::string& title) {
  using namespace figures;
  plot::Panel mag, phase;
  mag.title = title;
  mag.x_label = "frequency (Hz)";
  mag.y_label = "magnitude (dB)";
  mag.x_scale = phase.x_scale = plot::Scale::kLog;
  phase.x_label = "frequency (Hz)";
  phase.y_label = "phase (degrees)";
  phase.legend = false;
  int color = 1;
  for (const LabelledResponse& c : curves) {
    const plot::Style style = color > 2 ? plot::Style::kDashed : plot::Style::kLine;
    mag.series.push_back(Curve(c.label, c.response.hz, c.response.magnitude_db, color, style));
    phase.series.push_back(Curve(c.label, c.response.hz, c.response.phase_deg, color, style));
    ++color;
  }
  ClampY(&mag, -200.0, 200.0);
  PhaseAxis(&phase, false);
  plot::Figure f;
  f.panels = {mag, phase};
  return f;
}

plot::Figure HankelFigure(const Eigen::VectorXd& hsv, int keep, const std::string& title) {
  using namespace figures;
  plot::Panel p;
  p.title = title;
  p.x_label = "index i";
  p.y_label = "Hankel singular value #gs#di#u";
  p.y_scale = plot::Scale::kLog;
  plot::Series kept, dropped;
  kept.label = "kept (" + std::to_string(std::min<Eigen::Index>(keep, hsv.size())) + ")";
  dropped.label =
      "discarded (" + std::to_string(std::max<Eigen::Index>(hsv.size() - keep, 0)) + ")";
  kept.style = dropped.style = plot::Style::kPoints;
  kept.color = 1;
  dropped.color = 2;
  for (Eigen::Index i = 0; i < hsv.size(); ++i) {
    plot::Series& s = i < keep ? kept : dropped;
    if (hsv(i) > 0) {
      s.x.push_back(static_cast<double>(i + 1));
      s.y.push_back(hsv(i));
    }
  }
  p.series = {kept, dropped};
  p.vlines.push_back({keep + 0.5, "cut: order " + std::to_string(keep), 9});
  p.x_min = 0.0;
  p.x_max = static_cast<double>(hsv.size()) + 1.0;
  plot::Figure f;
  f.panels = {p};
  return f;
}

plot::Figure SensitivityFigure(const afc::Analysis& a, const afc::AfcConfig& c,
                               const std::string& title, double band_hz) {
  using namespace figures;
  const std::vector<double> hz = HarmonicGrid(c, 10.0, 2000);
  const sysid::FrequencyResponseTable q = sysid::BodeResponse(a.q, hz);
  const sysid::FrequencyResponseTable se = sysid::BodeResponse(a.sensitivity, hz);
  plot::Panel wide;
  wide.title = title;
  wide.x_label = "frequency (Hz)";
  wide.y_label = "magnitude (dB)";
  wide.x_scale = plot::Scale::kLog;
  wide.series = {Curve("|S#de#u|", hz, se.magnitude_db, 1), Curve("|Q|", hz, q.magnitude_db, 2)};
  HarmonicLines(c, &wide);
  wide.hlines.push_back({0.0, "0 dB", 9});
  ClampY(&wide, -80.0, 40.0);

  // The notch of the first harmonic on a linear axis (Figs. 12 and 14 zoomed): a window of 6
  // notch half-widths either side, so that it scales with the band, and the band of the notch
  // depth shaded. Its own grid: 1200 points, the harmonic itself left out (a zero of S_e).
  const double f1 = c.harmonics.front().index * c.reference_hz();
  const double window = 6.0 * band_hz;
  std::vector<double> zx;
  for (int k = -600; k <= 600; ++k) {
    const double x = f1 + window * k / 600.0;
    if (k != 0 && x > 0 && x < c.sample_rate_hz / 2) zx.push_back(x);
  }
  const std::vector<double> zy = sysid::BodeResponse(a.sensitivity, zx).magnitude_db;
  plot::Panel zoom;
  zoom.title = "notch of |S#de#u| at " + Fmt(f1, 6) + " Hz; shaded: the band +-" + Fmt(band_hz, 3) +
               " Hz of the notch depth";
  zoom.x_label = "frequency (Hz)";
  zoom.y_label = "|S#de#u| (dB)";
  zoom.series = {Curve("|S#de#u|", zx, zy, 1)};
  zoom.vbands.push_back({f1 - band_hz, f1 + band_hz, ""});
  zoom.legend = false;
  zoom.hlines.push_back({0.0, "0 dB", 9});
  if (!a.harmonics.empty()) {
    zoom.hlines.push_back({a.harmonics.front().notch_depth_db,
                           "notch depth " + Fmt(a.harmonics.front().notch_depth_db, 4) + " dB", 2});
  }
  ClampY(&zoom, -120.0, 40.0);
  plot::Figure f;
  f.panels = {wide, zoom};
  return f;
}

plot::Figure LoopFigure(const afc::Analysis& a, const afc::AfcConfig& c, const std::string& title) {
  using namespace figures;
  const std::vector<double> hz = HarmonicGrid(c, 10.0, 3000);
  const sysid::FrequencyResponseTable l = sysid::BodeResponse(a.loop, hz);
  plot::Panel mag, phase;
  mag.title = title;
  mag.x_label = phase.x_label = "frequency (Hz)";
  mag.y_label = "|L| (dB)";
  phase.y_label = "arg L (degrees)";
  mag.x_scale = phase.x_scale = plot::Scale::kLog;
  mag.series = {Curve("L = -P Q", hz, l.magnitude_db, 1)};
  // Phase unwrapped along the grid as in bode (sysid::BodeResponse), ticks at multiples of 90
  // and the -180 + 360 k lines, against which the phase margin reads off.
  const std::vector<double>& unwrapped = l.phase_deg;
  phase.series = {Curve("L = -P Q", hz, unwrapped, 1)};
  phase.legend = false;
  PhaseAxis(&phase, true);
  mag.hlines.push_back({0.0, "0 dB", 9});
  HarmonicLines(c, &mag);
  ClampY(&mag, -100.0, 40.0);
  const sysid::Margins& m = a.margins;
  const sysid::FrequencyEvaluator eval(a.loop);
  if (m.gain_margin_hz && m.gain_margin_db) {
    const double at = 20.0 * std::log10(std::abs(eval.AtHz(*m.gain_margin_hz)));
    mag.markers.push_back(
        {*m.gain_margin_hz, at,
         "GM " + Fmt(*m.gain_margin_db, 4) + " dB at " + Fmt(*m.gain_margin_hz, 5) + " Hz", 2});
  }
  if (m.phase_margin_hz && m.phase_margin_deg) {
    // The phase at the crossing, from the unwrapped curve (nearest grid point), so the marker
    // sits on the plotted line.
    const auto it = std::lower_bound(hz.begin(), hz.end(), *m.phase_margin_hz);
    const size_t k = std::min<size_t>(it - hz.begin(), hz.size() - 1);
    phase.markers.push_back(
        {*m.phase_margin_hz, unwrapped[k],
         "PM " + Fmt(*m.phase_margin_deg, 4) + " deg at " + Fmt(*m.phase_margin_hz, 5) + " Hz", 3});
    mag.markers.push_back({*m.phase_margin_hz, 0.0, "", 3});  // the gain crossing
  }
  plot::Figure f;
  f.panels = {mag, phase};
  return f;
}

}  // namespace flapkit
