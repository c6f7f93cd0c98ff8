// The figures of `flapkit simulate --plot-prefix P` (flapkit/simulate.h; plot.h): Figs. 7-10,
// 19-20 and 23 of [PerezArancibia2011] from a simulation result.
#include <algorithm>
#include <cmath>

#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "flapkit/simulate.h"

namespace flapkit {
namespace simulate_figures {  // one per file, like the command files (unity batches)
namespace {

// The reference frequencies of the run: f_r at t = 0 and after each frequency step.
std::vector<double> ReferenceFrequencies(const afc::AfcConfig& c) {
  std::vector<double> out = {c.reference_hz()};
  for (const afc::FrequencyStep& s : c.simulation.frequency_steps)
    if (s.t_s < c.simulation.seconds) out.push_back(s.reference_hz);
  return out;
}

std::string HarmonicName(const afc::AfcConfig& c, size_t i) {
  const int index = c.harmonics[i].index;
  std::string name =
      "harmonic " + std::to_string(index) + " (" + Fmt(index * c.reference_hz(), 4) + " Hz";
  if (!c.simulation.frequency_steps.empty()) {
    name += " -> " + Fmt(index * ReferenceFrequencies(c).back(), 4) + " Hz";
  }
  return name + ")";
}

// 10 log10 of a density; a floor keeps an exact zero (a noiseless run) finite.
std::vector<double> Decibels(const std::vector<double>& density) {
  std::vector<double> out(density.size());
  for (size_t k = 0; k < density.size(); ++k) {
    out[k] = 10.0 * std::log10(std::max(density[k], 1e-300));
  }
  return out;
}

}  // namespace
}  // namespace simulate_figures

using simulate_figures::Decibels;
using simulate_figures::HarmonicName;
using simulate_figures::ReferenceFrequencies;

// Three panels (Figs. 7-10, 19 and 23 of [PerezArancibia2011]): y_d and y over the whole run
// (at this width a 105 Hz sine fills a band: its envelope); the last 5 reference cycles, where
// the sine itself reads; and the envelope of the error e = y - y_d, the largest |e| in each
// reference cycle on a log axis, on which the exponential transient is a straight line over
// the whole run instead of a spike in its first tenth of a second.
plot::Figure SimulationTimeFigure(const afc::SimulationResult& res, const std::string& loop,
                                  double samples_per_cycle) {
  plot::Panel top, zoom, bottom;
  top.title = "Reference y#dd#u and output y (" + loop + ")";
  top.x_label = zoom.x_label = bottom.x_label = "time (s)";
  top.y_label = zoom.y_label = "displacement (y units)";
  // y first, y_d over it in black: where the output departs from the reference (the transient,
  // a clipped input) the blue shows. Both solid: PLplot dashes a line of thousands of points
  // into one SVG element per dash.
  top.series.push_back(EnvelopeSeries("y (output)", res.t, res.y, 1));
  top.series.push_back(EnvelopeSeries("y#dd#u (reference)", res.t, res.y_d, 9));
  const long n = res.t.size();
  const long cycle = std::max<long>(2, static_cast<long>(std::ceil(samples_per_cycle)));
  const long from = std::max<long>(0, n - 5 * cycle);
  if (n - from >= 2) {
    zoom.title = "The last 5 reference cycles";
    zoom.series.push_back(EnvelopeSeries("y (output)", res.t.segment(from, n - from),
                                         res.y.segment(from, n - from), 1));
    zoom.series.push_back(EnvelopeSeries("y#dd#u (reference)", res.t.segment(from, n - from),
                                         res.y_d.segment(from, n - from), 9));
  }
  bottom.title = "Tracking error e = y - y#dd#u: envelope (largest |e| per reference cycle)";
  bottom.y_label = "max |e| (y units)";
  bottom.y_scale = plot::Scale::kLog;
  plot::Series env;
  env.label = "max |e| per cycle";
  env.color = 2;
  env.style = plot::Style::kLinePoints;
  for (long b = 0; b < n; b += cycle) {
    const long e = std::min(n, b + cycle);
    double m = 0.0;
    for (long k = b; k < e; ++k) m = std::max(m, std::abs(res.e(k)));
    if (m > 0.0) {
      env.x.push_back(0.5 * (res.t(b) + res.t(e - 1)));
      env.y.push_back(m);
    }
  }
  if (env.x.size() > 60) env.style = plot::Style::kLine;  // points would merge into a bar
  bottom.series.push_back(env);
  zoom.legend = bottom.legend = false;
  plot::Figure fig;
  fig.panels = {top};
  if (!zoom.series.empty()) fig.panels.push_back(zoom);
  fig.panels.push_back(bottom);
  return fig;
}

// alpha_i (top) and beta_i (bottom) of eqs. (17)-(18) over time, one line per harmonic (Fig. 20).
plot::Figure SimulationParamsFigure(const afc::SimulationResult& res, const afc::AfcConfig& c) {
  plot::Panel a, b;
  a.title = "Adaptive parameters #ga#di#u (eq. 17)";
  b.title = "Adaptive parameters #gb#di#u (eq. 18)";
  a.x_label = b.x_label = "time (s)";
  a.y_label = "#ga#di#u (u units)";
  b.y_label = "#gb#di#u (u units)";
  for (size_t i = 0; i < c.harmonics.size() && static_cast<long>(i) < res.alpha.cols(); ++i) {
    const int color = 1 + static_cast<int>(i % 8);
    const long col = static_cast<long>(i);
    a.series.push_back(EnvelopeSeries(HarmonicName(c, i), res.t, res.alpha.col(col), color));
    b.series.push_back(EnvelopeSeries(HarmonicName(c, i), res.t, res.beta.col(col), color));
  }
  // The legends sit outside the frame (plot.h): only a little room above the data.
  LeaveRoomAtTop(&a, 0.04);
  LeaveRoomAtTop(&b, 0.04);
  b.legend = false;  // the same lines as above
  plot::Figure fig;
  fig.panels = {a, b};
  return fig;
}

// Welch PSD of y with the controller and without it (Figs. 7-10), dB against Hz on a log axis,
// with the harmonics of the law marked.
plot::Figure SimulationPsdFigure(const afc::Psd& with, const afc::Psd& without,
                                 const afc::AfcConfig& c, const std::string& loop) {
  plot::Panel p;
  p.title = "PSD of the error e, " + loop + "; without controller = Case 1, u = y#dd#u; " +
            Fmt(with.hz.size() > 1 ? with.hz[1] : 0.0, 3) + " Hz bins";
  p.x_label = "frequency (Hz)";
  p.y_label = "PSD of e (dB re 1 unit#u2#d/Hz)";
  p.x_scale = plot::Scale::kLog;
  plot::Series open, closed;
  open.label = "without controller";
  open.x = without.hz;
  open.y = Decibels(without.density);
  open.color = 2;
  closed.label = "with controller";
  closed.x = with.hz;
  closed.y = Decibels(with.density);
  closed.color = 1;
  p.series = {open, closed};
  // The y range: the data, but no deeper than 160 dB below the highest peak, so that the
  // rounding floor of a noiseless run (~1e-30) does not squash the spectrum into a line.
  double hi = -INFINITY, lo = INFINITY;
  for (const plot::Series& s : p.series) {
    for (size_t k = 1; k < s.y.size(); ++k) {
      hi = std::max(hi, s.y[k]);
      lo = std::min(lo, s.y[k]);
    }
  }
  if (std::isfinite(hi) && std::isfinite(lo)) {
    lo = std::max(lo, hi - 160.0);
    const double pad = 0.05 * std::max(hi - lo, 10.0);
    p.y_min = lo - pad;
    p.y_max = hi + 3.0 * pad;  // room for the harmonics' labels above the peaks
  }
  if (with.hz.size() > 1) {
    p.x_min = with.hz[1];
    p.x_max = with.hz.back();
  }
  const double nyquist = c.sample_rate_hz / 2;
  std::vector<double> marks;
  for (double fr : ReferenceFrequencies(c)) {
    for (const afc::Harmonic& h : c.harmonics) {
      if (h.index * fr < nyquist) marks.push_back(h.index * fr);
    }
  }
  std::sort(marks.begin(), marks.end());
  marks.erase(std::unique(marks.begin(), marks.end()), marks.end());
  // A label character is ~8 px, 0.035 decade of the ~840 px frame over ~3.6 decades: a line
  // whose label would start inside the previous label joins it ("105, 135 Hz") instead of
  // overprinting it.
  const double kDecadesPerChar = 0.035;
  size_t labelled = 0;
  std::vector<std::string> names;
  auto label_end = [&](size_t k) {
    return std::log10(marks[k]) + kDecadesPerChar * static_cast<double>(names[k].size() + 4);
  };
  for (size_t k = 0; k < marks.size(); ++k) {
    if (k > 0 && std::log10(marks[k]) < label_end(labelled)) {
      names[labelled] += ", " + Fmt(marks[k], 4);
      names.push_back("");
    } else {
      labelled = k;
      names.push_back(Fmt(marks[k], 4));
    }
  }
  for (size_t k = 0; k < marks.size(); ++k) {
    p.vlines.push_back({marks[k], names[k].empty() ? "" : names[k] + " Hz", 9});
  }
  plot::Figure fig;
  fig.panels = {p};
  fig.panel_height_px = 480;
  return fig;
}

}  // namespace flapkit
