// The drawing of one panel of a figure with PLplot (flapkit/modules/plot_panel.h): the limits,
// bands, grid and axes, reference lines, series (decimated for the file's width), markers with
// labels that keep out of each other's way, and the legend.
#include "flapkit/modules/plot_panel.h"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "flapkit/plot.h"

namespace flapkit::plot::drawing {
namespace plot_panel {  // the file's own helpers
namespace {

// The data window of a panel, in transformed units (log axes in decades).
struct Window {
  double x0, x1, y0, y1;
};

// Shaded bands under everything else.
void DrawBands(const Panel& p, const Window& w) {
  for (const Band& b : p.vbands) {
    const double lo = std::max(w.x0, Transform(b.lo, p.x_scale));
    const double hi = std::min(w.x1, Transform(b.hi, p.x_scale));
    if (!(lo < hi)) continue;
    plcol0(kBandSlot);
    PLFLT bx[4] = {lo, hi, hi, lo}, by[4] = {w.y0, w.y0, w.y1, w.y1};
    plfill(4, bx, by);
    if (!b.label.empty()) {
      plcol0(kAxes);
      CharHeight(0.65);
      plptex(0.5 * (lo + hi), w.y0 + 0.04 * (w.y1 - w.y0), 1.0, 0.0, 0.5, b.label.c_str());
      CharHeight(0.85);
    }
  }
}

// Grid first, in light grey, then the frame and labels in black.
void DrawAxes(const Panel& p, const Window& w) {
  const double x0 = w.x0, x1 = w.x1, y0 = w.y0, y1 = w.y1;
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

// Reference lines: dashed, grey, labelled at the top (vertical) or the right (horizontal); each
// drawn only where its value `v` (transformed) lies in the window.
void DrawRefLines(const Panel& p, const Window& w) {
  pllsty(2);
  for (const bool vertical : {true, false}) {
    for (const RefLine& l : vertical ? p.vlines : p.hlines) {
      const double v = Transform(l.value, vertical ? p.x_scale : p.y_scale);
      const double lo = vertical ? w.x0 : w.y0, hi = vertical ? w.x1 : w.y1;
      if (!std::isfinite(v) || v < lo || v > hi) continue;
      plcol0(Slot(l.color));
      PLFLT lx[2] = {vertical ? v : w.x0, vertical ? v : w.x1};
      PLFLT ly[2] = {vertical ? w.y0 : v, vertical ? w.y1 : v};
      plline(2, lx, ly);
      if (l.label.empty()) continue;
      CharHeight(0.65);
      if (vertical) {
        plptex(v + 0.006 * (w.x1 - w.x0), w.y1 - 0.07 * (w.y1 - w.y0), 1.0, 0.0, 0.0,
               l.label.c_str());
      } else {
        plptex(w.x1 - 0.01 * (w.x1 - w.x0), v + 0.015 * (w.y1 - w.y0), 1.0, 0.0, 1.0,
               l.label.c_str());
      }
      CharHeight(0.85);
    }
  }
  pllsty(1);
}

// The legend's entries, one per labelled series, in pllegend's parallel arrays.
struct Legend {
  std::vector<PLINT> opt, text_colors, line_colors, line_styles, symbol_colors, symbol_numbers;
  std::vector<PLFLT> line_widths, symbol_scales;
  std::vector<std::string> texts;
  std::vector<const char*> symbols;
};

// Series, clipped to the window; returns the legend of the labelled ones.
Legend DrawSeries(const Panel& p, const Window& w, int width_px) {
  Legend g;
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
      DrawLine(x, y, w.x0, w.x1, width_px);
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
    g.opt.push_back((line ? PL_LEGEND_LINE : 0) | (points ? PL_LEGEND_SYMBOL : 0));
    g.text_colors.push_back(kAxes);
    g.line_colors.push_back(Slot(color));
    g.line_styles.push_back(s.style == Style::kDashed ? 2 : 1);
    g.line_widths.push_back(1.6);
    g.symbol_colors.push_back(Slot(color));
    g.symbol_scales.push_back(0.9);
    g.symbol_numbers.push_back(1);
    g.symbols.push_back("#(840)");
    g.texts.push_back(s.label);
  }
  plwidth(1.0);
  return g;
}

// Marker labels: above and to the right of the point, to its left near the right edge, and
// moved down a line while they would overprint a label already placed (boxes estimated from
// the character count: about 0.55 character heights per character).
void DrawMarkers(const Panel& p, const Window& w, double vp_right) {
  const double x0 = w.x0, x1 = w.x1, y0 = w.y0, y1 = w.y1;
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
      const double w_label = char_w * static_cast<double>(m.label.size());
      const bool left = mx + 0.012 * (x1 - x0) + w_label > x1;
      double lx = left ? mx - 0.012 * (x1 - x0) : mx + 0.012 * (x1 - x0);
      double ly = my + 0.035 * (y1 - y0);
      if (ly + line_h > y1) ly = my - 0.035 * (y1 - y0) - 0.6 * line_h;
      auto overlaps = [&](double yy) {
        const Box b{left ? lx - w_label : lx, left ? lx : lx + w_label, yy, yy + line_h};
        for (const Box& o : placed) {
          if (b.x0 < o.x1 && o.x0 < b.x1 && b.y0 < o.y1 && o.y0 < b.y1) return true;
        }
        return false;
      };
      for (int tries = 0; tries < 6 && overlaps(ly); ++tries) ly -= 1.2 * line_h;
      placed.push_back({left ? lx - w_label : lx, left ? lx : lx + w_label, ly, ly + line_h});
      plptex(lx, ly, 1.0, 0.0, left ? 1.0 : 0.0, m.label.c_str());
    }
    CharHeight(0.85);
  }
}

// The legend outside the plotted area, to its right (Render leaves the room): it never covers
// data. PLplot's own box is sized from its estimate of the text length, about twice what the
// svg driver's text takes in a browser: the box is drawn here instead, from LegendWidth.
void DrawLegend(const Legend& g, double vp_bottom, double vp_top, double vp_right) {
  const double vp_width = vp_right - 0.09;
  std::vector<const char*> text_ptrs;
  for (const std::string& t : g.texts) text_ptrs.push_back(t.c_str());
  PLFLT width = 0.0, height = 0.0;
  CharHeight(0.75);
  pllegend(&width, &height, 0, PL_POSITION_RIGHT | PL_POSITION_OUTSIDE, 0.015, 0.0,
           0.06 * 0.88 / vp_width, kBackground, kAxes, 1, 0, 0, static_cast<PLINT>(g.texts.size()),
           g.opt.data(), 0.8, g_legend_scale, 1.7, 0.0, g.text_colors.data(), text_ptrs.data(),
           nullptr, nullptr, nullptr, nullptr, g.line_colors.data(), g.line_styles.data(),
           g.line_widths.data(), g.symbol_colors.data(), g.symbol_scales.data(),
           g.symbol_numbers.data(), g.symbols.data());
  size_t longest = 0;
  for (const std::string& t : g.texts) longest = std::max(longest, VisibleLength(t));
  bool with_symbols = false;
  for (const PLINT o : g.opt) with_symbols = with_symbols || (o & PL_LEGEND_SYMBOL) != 0;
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

}  // namespace
}  // namespace plot_panel

void DrawPanel(const Panel& p, double vp_bottom, double vp_top, double vp_right, int width_px) {
  plot_panel::Window w{};
  Limits(p, true, &w.x0, &w.x1);
  Limits(p, false, &w.y0, &w.y1);
  plvpor(0.09, vp_right, vp_bottom, vp_top);
  plwind(w.x0, w.x1, w.y0, w.y1);
  // Labels as plain numbers: never a "(x10^3)" scaled axis.
  plsxax(10, 0);
  plsyax(10, 0);
  plot_panel::DrawBands(p, w);
  plot_panel::DrawAxes(p, w);
  plot_panel::DrawRefLines(p, w);
  const plot_panel::Legend legend = plot_panel::DrawSeries(p, w, width_px);
  plot_panel::DrawMarkers(p, w, vp_right);
  if (p.legend && !legend.texts.empty()) {
    plot_panel::DrawLegend(legend, vp_bottom, vp_top, vp_right);
  }
}

}  // namespace flapkit::plot::drawing
