// libflapkit_plot.so: the PLplot drawing of flapkit/plot.h [PLplot] (its SVG driver for .svg,
// Cairo's PNG driver for .png). A module of its own, loaded on the first plot (plot.cc,
// libsysid/src/internal/module_loader.h), so that the program does not load PLplot, Cairo, Pango
// and fontconfig for the commands that draw nothing (issue 15, item 8).
#include "flapkit/plot_module.h"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "flapkit/modules/plot_panel.h"
#include "flapkit/plot.h"

namespace flapkit::plot::drawing {

double Transform(double v, Scale s) {
  if (s == Scale::kLinear) return v;
  return v > 0.0 ? std::log10(v) : std::numeric_limits<double>::quiet_NaN();
}

std::size_t VisibleLength(const std::string& label) {
  size_t n = 0;
  for (size_t k = 0; k < label.size(); ++k) {
    if (label[k] == '#' && k + 1 < label.size()) {
      const char c = label[k + 1];
      if (c == 'g' && k + 2 < label.size()) {
        ++n;
        k += 2;
      } else if (c == '#') {
        ++n;
        ++k;
      } else {
        ++k;
      }
      continue;
    }
    ++n;
  }
  return n;
}

double LegendWidth(std::size_t chars, bool symbols) {
  return 0.078 + (symbols ? 0.035 : 0.0) +
         0.0063 * std::sqrt(g_char_scale / 0.9) * static_cast<double>(chars);
}

namespace plot_module {  // the file's own helpers
namespace {

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool Empty() const { return !(lo <= hi); }
};

// Keeps, of each run of points that fall into one of `columns` equal slices of [x0, x1], the
// first, the smallest, the largest and the last (in their order), so a line of 10^5 points
// draws the same picture from at most 4 * columns points (files stay small).
void Decimate(std::vector<PLFLT>* px, std::vector<PLFLT>* py, double x0, double x1, int columns) {
  if (px->size() <= static_cast<size_t>(4 * columns) || !(x1 > x0)) return;
  std::vector<PLFLT> ox, oy;
  size_t begin = 0;
  auto column = [&](double x) {
    return static_cast<long>(std::floor((x - x0) / (x1 - x0) * columns));
  };
  while (begin < px->size()) {
    size_t end = begin + 1;
    const long c = column((*px)[begin]);
    while (end < px->size() && column((*px)[end]) == c) ++end;
    size_t lo = begin, hi = begin;
    for (size_t k = begin; k < end; ++k) {
      if ((*py)[k] < (*py)[lo]) lo = k;
      if ((*py)[k] > (*py)[hi]) hi = k;
    }
    size_t keep[4] = {begin, std::min(lo, hi), std::max(lo, hi), end - 1};
    for (int i = 0; i < 4; ++i) {
      if (i > 0 && keep[i] == keep[i - 1]) continue;
      ox.push_back((*px)[keep[i]]);
      oy.push_back((*py)[keep[i]]);
    }
    begin = end;
  }
  px->swap(ox);
  py->swap(oy);
}

}  // namespace
}  // namespace plot_module

// Limits in plotting coordinates (log10 for log axes), padded so lines do not touch the frame.
void Limits(const Panel& p, bool x_axis, double* lo, double* hi) {
  const Scale s = x_axis ? p.x_scale : p.y_scale;
  const double given_lo = x_axis ? p.x_min : p.y_min, given_hi = x_axis ? p.x_max : p.y_max;
  if (given_lo != given_hi) {
    *lo = Transform(given_lo, s);
    *hi = Transform(given_hi, s);
    if (std::isfinite(*lo) && std::isfinite(*hi) && *lo < *hi) return;
  }
  plot_module::Range r;
  for (const Series& ser : p.series) {
    for (double v : x_axis ? ser.x : ser.y) r.Add(Transform(v, s));
  }
  for (const Marker& m : p.markers) r.Add(Transform(x_axis ? m.x : m.y, s));
  for (const RefLine& l : x_axis ? p.vlines : p.hlines) r.Add(Transform(l.value, s));
  if (r.Empty()) {
    r.lo = 0.0;
    r.hi = 1.0;
  }
  double span = r.hi - r.lo;
  if (!(span > 0.0)) span = std::max(1.0, std::abs(r.lo));
  const double pad = x_axis && !p.series.empty() && given_lo == given_hi ? 0.0 : 0.05 * span;
  *lo = r.lo - pad - (r.hi == r.lo ? 0.5 * span : 0.0);
  *hi = r.hi + pad + (r.hi == r.lo ? 0.5 * span : 0.0);
}

// Draws the finite runs of a polyline (NaN or a non-positive value on a log axis breaks it).
void DrawLine(const std::vector<double>& x, const std::vector<double>& y, double x0, double x1,
              int columns) {
  std::vector<PLFLT> px, py;
  auto flush = [&]() {
    plot_module::Decimate(&px, &py, x0, x1, columns);
    if (px.size() >= 2) plline(static_cast<PLINT>(px.size()), px.data(), py.data());
    if (px.size() == 1) plstring(1, px.data(), py.data(), "#(850)");
    px.clear();
    py.clear();
  };
  for (size_t k = 0; k < x.size() && k < y.size(); ++k) {
    if (std::isfinite(x[k]) && std::isfinite(y[k])) {
      px.push_back(x[k]);
      py.push_back(y[k]);
    } else {
      flush();
    }
  }
  flush();
}

namespace plot_module {
namespace {

// PLplot reports a failure through plexit, which calls exit() unless a handler returns 0; the
// handler records the message so that Render can throw instead.
std::string g_plplot_error;
int OnPlplotExit(PLCHAR_VECTOR message) {
  g_plplot_error = message ? message : "unknown PLplot error";
  return 0;
}
void OnPlplotAbort(PLCHAR_VECTOR message) {
  if (g_plplot_error.empty()) g_plplot_error = message ? message : "unknown PLplot error";
}

// PlotModule::draw: the figure into `file` with PLplot; *error empty on success.
void Draw(const Figure& figure, Format format, const std::string& file, std::string* error) {
  const int height = figure.panel_height_px * static_cast<int>(figure.panels.size());
  const std::string& tmp = file;
  g_plplot_error.clear();
  plsexit(&OnPlplotExit);
  plsabort(&OnPlplotAbort);
  plsdev(format == Format::kSvg ? "svg" : "pngcairo");
  // The svg driver sizes text differently from Cairo and differently with the page height, and
  // legend text differently again: factors chosen by viewing 1- and 2-panel figures in Chromium
  // next to the PNGs.
  g_char_scale = format == Format::kSvg ? 0.9 * std::sqrt(760.0 / height) : 1.0;
  // Legend text (drawn at character height 0.75) wants 0.76 * 380 / height in SVG.
  g_legend_scale = format == Format::kSvg ? 0.76 * (380.0 / height) / (0.75 * g_char_scale) : 0.8;
  plsfnam(tmp.c_str());
  plspage(0.0, 0.0, figure.width_px, height, 0, 0);
  plscolbg(255, 255, 255);
  plscmap0n(13);
  plscol0(kAxes, 0, 0, 0);
  plscol0(kBandSlot, kBandTint.r, kBandTint.g, kBandTint.b);
  for (int k = 0; k < 10; ++k) plscol0(Slot(k), kPalette[k].r, kPalette[k].g, kPalette[k].b);
  plsfont(PL_FCI_SANS, PL_FCI_UPRIGHT, PL_FCI_MEDIUM);
  plinit();
  if (g_plplot_error.empty()) {
    pladv(0);
    CharHeight(0.85);
    const int n = static_cast<int>(figure.panels.size());
    // Room on the right for the legends: the widest (LegendWidth of its longest entry) and
    // its offset from the frame.
    size_t longest = 0;
    bool symbols = false;
    for (const Panel& p : figure.panels) {
      if (!p.legend) continue;
      for (const Series& s : p.series) {
        if (s.label.empty()) continue;
        longest = std::max(longest, VisibleLength(s.label));
        symbols = symbols || s.style == Style::kPoints || s.style == Style::kLinePoints;
      }
    }
    const double right =
        longest == 0 ? 0.97 : std::max(0.55, 0.985 - LegendWidth(longest, symbols) - 0.015 * 0.88);
    // Each panel gets an equal share of the page; inside it, room for the title above and the
    // axis label below.
    for (int k = 0; k < n; ++k) {
      const double top = 1.0 - static_cast<double>(k) / n;
      const double bottom = 1.0 - static_cast<double>(k + 1) / n;
      const double share = top - bottom;
      DrawPanel(figure.panels[k], bottom + 0.17 * share, top - 0.09 * share, right,
                figure.width_px);
    }
  }
  plend();
  *error = g_plplot_error;
}

const PlotModule kModule = {kPlotModuleAbi, &Draw};

}  // namespace
}  // namespace plot_module
}  // namespace flapkit::plot::drawing

extern "C" __attribute__((visibility("default"))) const flapkit::plot::PlotModule*
flapkit_plot_module_v1() {
  return &flapkit::plot::drawing::plot_module::kModule;
}
