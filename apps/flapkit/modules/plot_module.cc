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

#include "flapkit/plot.h"

namespace flapkit::plot {
namespace {

// cmap0 slots: 0 background (white), 1 axes (black), 2..11 the palette (plot_module.h), 12 the
// band tint.
constexpr int kBackground = 0;
constexpr int kAxes = 1;
constexpr int kBandSlot = 12;

int Slot(int palette_index) { return 2 + std::clamp(palette_index, 0, 9); }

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

// Text height factor of the current figure (see Render: the svg driver needs its own).
double g_char_scale = 1.0;
void CharHeight(double scale) { plschr(0.0, scale * g_char_scale); }
double g_legend_scale = 0.8;

double Transform(double v, Scale s) {
  if (s == Scale::kLinear) return v;
  return v > 0.0 ? std::log10(v) : std::numeric_limits<double>::quiet_NaN();
}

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

// Limits in plotting coordinates (log10 for log axes), padded so lines do not touch the frame.
void Limits(const Panel& p, bool x_axis, double* lo, double* hi) {
  const Scale s = x_axis ? p.x_scale : p.y_scale;
  const double given_lo = x_axis ? p.x_min : p.y_min, given_hi = x_axis ? p.x_max : p.y_max;
  if (given_lo != given_hi) {
    *lo = Transform(given_lo, s);
    *hi = Transform(given_hi, s);
    if (std::isfinite(*lo) && std::isfinite(*hi) && *lo < *hi) return;
  }
  Range r;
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

// Draws the finite runs of a polyline (NaN or a non-positive value on a log axis breaks it).
void DrawLine(const std::vector<double>& x, const std::vector<double>& y, double x0, double x1,
              int columns) {
  std::vector<PLFLT> px, py;
  auto flush = [&]() {
    Decimate(&px, &py, x0, x1, columns);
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

// Characters a label shows: PLplot's escapes (#d, #u, #g + a letter, ##) take none or one.
size_t VisibleLength(const std::string& label) {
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

// Width of a legend, as a fraction of the page, for entries of `chars` characters: the line
// sample (0.053), the gap before the text and the padding (0.025; 0.035 more for a symbol
// sample), and per character 0.0063 at the text height of a 2-panel figure, 0.0073 of a
// 1-panel one (measured on the svg driver's output in Chromium).
double LegendWidth(size_t chars, bool symbols) {
  return 0.078 + (symbols ? 0.035 : 0.0) +
         0.0063 * std::sqrt(g_char_scale / 0.9) * static_cast<double>(chars);
}

// The plotting window of a panel, in plotting coordinates (log10 for a log axis).
struct Window {
  double x0, x1, y0, y1;
};

// The legend's entries, one per labelled series, as pllegend takes them.
struct LegendEntries {
  std::vector<PLINT> opt, text_colors, line_colors, line_styles, symbol_colors, symbol_numbers;
  std::vector<PLFLT> line_widths, symbol_scales;
  std::vector<std::string> texts;
  std::vector<const char*> symbols;
};

void DrawBands(const Panel& p, const Window& win) {
  const double x0 = win.x0, x1 = win.x1, y0 = win.y0, y1 = win.y1;
  // Shaded bands under everything else.
  for (const Band& b : p.vbands) {
    const double lo = std::max(x0, Transform(b.lo, p.x_scale));
    const double hi = std::min(x1, Transform(b.hi, p.x_scale));
    if (!(lo < hi)) continue;
    plcol0(kBandSlot);
    PLFLT bx[4] = {lo, hi, hi, lo}, by[4] = {y0, y0, y1, y1};
    plfill(4, bx, by);
    if (!b.label.empty()) {
      plcol0(kAxes);
      CharHeight(0.65);
      plptex(0.5 * (lo + hi), y0 + 0.04 * (y1 - y0), 1.0, 0.0, 0.5, b.label.c_str());
      CharHeight(0.85);
    }
  }
}

// The grid, the frame, the tick labels, the axis titles and the title.
void DrawAxes(const Panel& p, const Window& win) {
  const double x0 = win.x0, x1 = win.x1, y0 = win.y0, y1 = win.y1;
  // Grid first, in light grey, then the frame and labels in black.
  plcol0(Slot(9));
  plwidth(0.5);
  // Log axes: a grid line per decade, and per minor tick as well when the axis spans few
  // decades; a label every decade up to 8 decades, every 2 or more beyond (no crowding).
  // A y axis gets at most 6 decade labels (its labels are one text line high each and must
  // not touch: a panel is about 10 lines high).
  auto log_opts = [](double span, double max_labels, double* step) {
    *step = span > max_labels ? std::ceil(span / max_labels) : 0.0;
    return std::string(span <= 4.0 ? "lh" : "l");
  };
  double xstep = 0.0, ystep = 0.0;
  const std::string xl = p.x_scale == Scale::kLog ? log_opts(x1 - x0, 8.0, &xstep) : "";
  const std::string yl = p.y_scale == Scale::kLog ? log_opts(y1 - y0, 6.0, &ystep) : "";
  if (p.y_scale == Scale::kLinear && p.y_tick > 0.0) ystep = p.y_tick;
  const std::string xg = "g" + xl, yg = "g" + yl;
  plbox(xg.c_str(), xstep, 0, yg.c_str(), ystep, 0);
  plcol0(kAxes);
  plwidth(1.0);
  const std::string xo = std::string("bcnst") + (p.x_scale == Scale::kLog ? "l" : "");
  // PLplot labels every decade of a log axis whatever the tick interval: beyond 6 decades the
  // labels are written here, every ystep-th decade, so that they do not run into each other.
  const bool own_decades = p.y_scale == Scale::kLog && ystep > 1.0;
  const std::string yo =
      std::string(own_decades ? "bcstv" : "bcnstv") + (p.y_scale == Scale::kLog ? "l" : "");
  plbox(xo.c_str(), xstep, 0, yo.c_str(), ystep, 0);
  if (own_decades) {
    for (double d = std::ceil(y0); d <= std::floor(y1); d += 1.0) {
      if (std::fmod(std::abs(d), ystep) != 0.0) continue;
      const std::string label = "10#u" + std::to_string(static_cast<int>(d)) + "#d";
      plmtex("lv", 0.6, (d - y0) / (y1 - y0), 1.0, label.c_str());
    }
  }
  plmtex("b", 2.6, 0.5, 0.5, p.x_label.c_str());
  // Decade labels (10 with a superscript, up to 4 characters wide) need more room than plain
  // numbers: the axis title moves out so that they do not collide.
  double title_offset = 5.4;
  if (p.y_scale == Scale::kLinear) {
    // Plain numbers: as many characters as the longest end of the axis (a sign and up to 5
    // digits), about 0.8 character heights each, and a gap.
    char buf[32];
    const double big = std::max(std::abs(y0), std::abs(y1));
    const int chars = std::snprintf(buf, sizeof buf, "%.0f", big) + (std::min(y0, y1) < 0 ? 1 : 0);
    title_offset = std::max(4.2, 1.2 + 0.8 * chars);
  }
  plmtex("l", title_offset, 0.5, 0.5, p.y_label.c_str());
  plmtex("t", 0.8, 0.5, 0.5, p.title.c_str());
}

// One reference line from (x[0], y[0]) to (x[1], y[1]), its label (if any) at (tx, ty), justified
// by `just` (0 left, 1 right).
void DrawRefLine(const RefLine& l, PLFLT x[2], PLFLT y[2], double tx, double ty, double just) {
  plcol0(Slot(l.color));
  plline(2, x, y);
  if (l.label.empty()) return;
  CharHeight(0.65);
  plptex(tx, ty, 1.0, 0.0, just, l.label.c_str());
  CharHeight(0.85);
}

// Reference lines: dashed, grey, labelled at the top (vertical) or the right (horizontal).
void DrawRefLines(const Panel& p, const Window& win) {
  const double x0 = win.x0, x1 = win.x1, y0 = win.y0, y1 = win.y1;
  pllsty(2);
  for (const RefLine& l : p.vlines) {
    const double v = Transform(l.value, p.x_scale);
    if (!std::isfinite(v) || v < x0 || v > x1) continue;
    PLFLT lx[2] = {v, v}, ly[2] = {y0, y1};
    DrawRefLine(l, lx, ly, v + 0.006 * (x1 - x0), y1 - 0.07 * (y1 - y0), 0.0);
  }
  for (const RefLine& l : p.hlines) {
    const double v = Transform(l.value, p.y_scale);
    if (!std::isfinite(v) || v < y0 || v > y1) continue;
    PLFLT lx[2] = {x0, x1}, ly[2] = {v, v};
    DrawRefLine(l, lx, ly, x1 - 0.01 * (x1 - x0), v + 0.015 * (y1 - y0), 1.0);
  }
  pllsty(1);
}

// The series; returns the legend's entries for those with a label.
LegendEntries DrawSeries(const Panel& p, const Window& win, int width_px) {
  // Series, clipped to the window.
  const double x0 = win.x0, x1 = win.x1;
  LegendEntries e;
  int next_color = 1;
  for (const Series& s : p.series) {
    const int color = s.color >= 0 ? s.color : next_color++ % 9;
    std::vector<double> x(s.x.size()), y(s.y.size());
    for (size_t k = 0; k < x.size(); ++k) x[k] = Transform(s.x[k], p.x_scale);
    for (size_t k = 0; k < y.size(); ++k) y[k] = Transform(s.y[k], p.y_scale);
    plcol0(Slot(color));
    const bool line = s.style != Style::kPoints;
    const bool points = s.style == Style::kPoints || s.style == Style::kLinePoints;
    if (line) {
      plwidth(1.6);
      pllsty(s.style == Style::kDashed ? 2 : 1);
      DrawLine(x, y, x0, x1, width_px);
      pllsty(1);
    }
    if (points) {
      std::vector<PLFLT> px, py;
      for (size_t k = 0; k < x.size() && k < y.size(); ++k) {
        if (std::isfinite(x[k]) && std::isfinite(y[k])) {
          px.push_back(x[k]);
          py.push_back(y[k]);
        }
      }
      CharHeight(0.9);
      if (!px.empty()) plstring(static_cast<PLINT>(px.size()), px.data(), py.data(), "#(840)");
      CharHeight(0.85);
    }
    if (s.label.empty()) continue;
    e.opt.push_back((line ? PL_LEGEND_LINE : 0) | (points ? PL_LEGEND_SYMBOL : 0));
    e.text_colors.push_back(kAxes);
    e.line_colors.push_back(Slot(color));
    e.line_styles.push_back(s.style == Style::kDashed ? 2 : 1);
    e.line_widths.push_back(1.6);
    e.symbol_colors.push_back(Slot(color));
    e.symbol_scales.push_back(0.9);
    e.symbol_numbers.push_back(1);
    e.symbols.push_back("#(840)");
    e.texts.push_back(s.label);
  }
  plwidth(1.0);
  return e;
}

void DrawMarkers(const Panel& p, const Window& win, double vp_right) {
  const double x0 = win.x0, x1 = win.x1, y0 = win.y0, y1 = win.y1;
  // Marker labels: above and to the right of the point, to its left near the right edge, and
  // moved down a line while they would overprint a label already placed (boxes estimated from
  // the character count: about 0.55 character heights per character).
  struct Box {
    double x0, x1, y0, y1;
  };
  std::vector<Box> placed;
  const double vp_width = vp_right - 0.09;
  const double char_w = 0.0075 / vp_width * (x1 - x0) * g_char_scale / 0.9;
  const double line_h = 0.09 * (y1 - y0) * g_char_scale / 0.9;
  for (const Marker& m : p.markers) {
    const PLFLT mx = Transform(m.x, p.x_scale), my = Transform(m.y, p.y_scale);
    if (!std::isfinite(mx) || !std::isfinite(my)) continue;
    plcol0(Slot(m.color));
    CharHeight(1.3);
    plstring(1, &mx, &my, "#(841)");
    CharHeight(0.7);
    if (!m.label.empty()) {
      const double w = char_w * static_cast<double>(m.label.size());
      const bool left = mx + 0.012 * (x1 - x0) + w > x1;
      double lx = left ? mx - 0.012 * (x1 - x0) : mx + 0.012 * (x1 - x0);
      double ly = my + 0.035 * (y1 - y0);
      if (ly + line_h > y1) ly = my - 0.035 * (y1 - y0) - 0.6 * line_h;
      auto overlaps = [&](double yy) {
        const Box b{left ? lx - w : lx, left ? lx : lx + w, yy, yy + line_h};
        for (const Box& o : placed) {
          if (b.x0 < o.x1 && o.x0 < b.x1 && b.y0 < o.y1 && o.y0 < b.y1) return true;
        }
        return false;
      };
      for (int tries = 0; tries < 6 && overlaps(ly); ++tries) ly -= 1.2 * line_h;
      placed.push_back({left ? lx - w : lx, left ? lx : lx + w, ly, ly + line_h});
      plptex(lx, ly, 1.0, 0.0, left ? 1.0 : 0.0, m.label.c_str());
    }
    CharHeight(0.85);
  }
}

void DrawLegend(const LegendEntries& e, double vp_bottom, double vp_top, double vp_right) {
  const double vp_width = vp_right - 0.09;
  std::vector<const char*> text_ptrs;
  for (const std::string& t : e.texts) text_ptrs.push_back(t.c_str());
  PLFLT width = 0.0, height = 0.0;
  CharHeight(0.75);
  // Outside the plotted area, to its right (Render leaves the room): it never covers data.
  // PLplot's own box is sized from its estimate of the text length, about twice what the
  // svg driver's text takes in a browser: the box is drawn here instead, from LegendWidth.
  pllegend(&width, &height, 0, PL_POSITION_RIGHT | PL_POSITION_OUTSIDE, 0.015, 0.0,
           0.06 * 0.88 / vp_width, kBackground, kAxes, 1, 0, 0, static_cast<PLINT>(e.texts.size()),
           e.opt.data(), 0.8, g_legend_scale, 1.7, 0.0, e.text_colors.data(), text_ptrs.data(),
           nullptr, nullptr, nullptr, nullptr, e.line_colors.data(), e.line_styles.data(),
           e.line_widths.data(), e.symbol_colors.data(), e.symbol_scales.data(),
           e.symbol_numbers.data(), e.symbols.data());
  size_t longest = 0;
  for (const std::string& t : e.texts) longest = std::max(longest, VisibleLength(t));
  bool with_symbols = false;
  for (const PLINT o : e.opt) with_symbols = with_symbols || (o & PL_LEGEND_SYMBOL) != 0;
  const double bx0 = vp_right + 0.015 * vp_width - 0.006;
  const double bx1 = vp_right + 0.015 * vp_width + LegendWidth(longest, with_symbols);
  const double mid = 0.5 * (vp_bottom + vp_top), half = 0.5 * height * (vp_top - vp_bottom);
  plvpor(0.0, 1.0, 0.0, 1.0);
  plwind(0.0, 1.0, 0.0, 1.0);
  plcol0(kAxes);
  plwidth(0.8);
  PLFLT lx[5] = {bx0, bx1, bx1, bx0, bx0},
        ly[5] = {mid - half, mid - half, mid + half, mid + half, mid - half};
  plline(5, lx, ly);
  plwidth(1.0);
  CharHeight(0.85);
}

void DrawPanel(const Panel& p, double vp_bottom, double vp_top, double vp_right, int width_px) {
  Window w{};
  Limits(p, true, &w.x0, &w.x1);
  Limits(p, false, &w.y0, &w.y1);
  plvpor(0.09, vp_right, vp_bottom, vp_top);
  plwind(w.x0, w.x1, w.y0, w.y1);
  // Labels as plain numbers: never a "(x10^3)" scaled axis.
  plsxax(10, 0);
  plsyax(10, 0);
  DrawBands(p, w);
  DrawAxes(p, w);
  DrawRefLines(p, w);
  const LegendEntries legend = DrawSeries(p, w, width_px);
  DrawMarkers(p, w, vp_right);
  if (p.legend && !legend.texts.empty()) DrawLegend(legend, vp_bottom, vp_top, vp_right);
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
}  // namespace flapkit::plot

extern "C" __attribute__((visibility("default"))) const flapkit::plot::PlotModule*
flapkit_plot_module_v1() {
  return &flapkit::plot::kModule;
}
