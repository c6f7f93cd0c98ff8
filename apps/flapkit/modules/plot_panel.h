// The drawing of one panel of a figure (plot_panel.cc) and what it shares with the module's
// entry point (plot_module.cc): the colour slots, the text heights, the axis transform. Internal
// to libflapkit_plot.so (flapkit/plot_module.h).
#ifndef FLAPKIT_MODULES_PLOT_PANEL_H_
#define FLAPKIT_MODULES_PLOT_PANEL_H_

#include <plplot.h>

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "flapkit/plot.h"

namespace flapkit::plot::drawing {

// cmap0 slots: 0 background (white), 1 axes (black), 2..11 the palette (plot_module.h), 12 the
// band tint.
constexpr int kBackground = 0;
constexpr int kAxes = 1;
constexpr int kBandSlot = 12;

inline int Slot(int palette_index) { return 2 + std::clamp(palette_index, 0, 9); }

// Text height factor of the current figure (see Draw: the svg driver needs its own), and of the
// legends' text.
inline double g_char_scale = 1.0;
inline double g_legend_scale = 0.8;
inline void CharHeight(double scale) { plschr(0.0, scale * g_char_scale); }

/// `v` in plotting coordinates: itself on a linear axis, log10 on a log one (NaN for v <= 0).
double Transform(double v, Scale s);

/// The limits of `p`'s x axis (`x_axis`) or y axis in plotting coordinates: the given ones, else
/// the data's, padded so that lines do not touch the frame.
void Limits(const Panel& p, bool x_axis, double* lo, double* hi);

/// Draws the finite runs of the polyline (x, y) (NaN or a non-positive value on a log axis breaks
/// it), each decimated to at most 4 points per one of `columns` slices of [x0, x1].
void DrawLine(const std::vector<double>& x, const std::vector<double>& y, double x0, double x1,
              int columns);

/// Characters a label shows: PLplot's escapes (#d, #u, #g + a letter, ##) take none or one.
std::size_t VisibleLength(const std::string& label);

/// Width of a legend, as a fraction of the page, for entries of `chars` characters: the line
/// sample (0.053), the gap before the text and the padding (0.025; 0.035 more for a symbol
/// sample), and per character 0.0063 at the text height of a 2-panel figure, 0.0073 of a
/// 1-panel one (measured on the svg driver's output in Chromium).
double LegendWidth(std::size_t chars, bool symbols);

/// Draws panel `p` into the viewport from 0.09 to `vp_right` across and `vp_bottom` to `vp_top`
/// up the page (`width_px` wide): bands, grid and axes, reference lines, series, markers and the
/// legend, in that order.
void DrawPanel(const Panel& p, double vp_bottom, double vp_top, double vp_right, int width_px);

}  // namespace flapkit::plot::drawing

#endif  // FLAPKIT_MODULES_PLOT_PANEL_H_
