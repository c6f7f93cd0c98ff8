// Figures for the commands' --plot options and the HTML report, drawn with PLplot [PLplot]
// (its SVG driver for .svg, Cairo's PNG driver for .png).
//
// A Figure is one or more panels stacked vertically (the Bode magnitude over the phase, as in
// Fig. 4 of [PerezArancibia2011]); a Panel holds lines and point series with a legend, and
// vertical/horizontal reference lines (a margin, a cut, a notch frequency) with labels.
// Log axes take the data in its own units (Hz, not log10 Hz): Render takes the logarithms and
// drops non-positive values. Text uses PLplot's escape sequences ('#' starts one, so write "##"
// for a literal '#'; "#gw" is omega, "#d...#u" a subscript).
#ifndef FLAPKIT_PLOT_H_
#define FLAPKIT_PLOT_H_

#include <string>
#include <vector>

namespace flapkit::plot {

enum class Scale { kLinear, kLog };
enum class Style { kLine, kPoints, kLinePoints, kDashed };

struct Series {
  std::string label;  ///< legend entry (empty: not in the legend)
  std::vector<double> x, y;
  Style style = Style::kLine;
  int color = -1;  ///< palette index 0..9, -1: next in turn
};

/// A vertical (x = value) or horizontal (y = value) reference line, dashed, with a label.
struct RefLine {
  double value = 0.0;
  std::string label;
  int color = 9;  ///< palette index; 9 is grey
};

/// A shaded x range (the band of a notch depth), drawn under the grid and the data in a light
/// tint, with an optional label at its top.
struct Band {
  double lo = 0.0, hi = 0.0;
  std::string label;
};

/// A labelled point (a margin on the loop gain, a notch).
struct Marker {
  double x = 0.0, y = 0.0;
  std::string label;
  int color = 1;
};

struct Panel {
  std::string title, x_label, y_label;
  Scale x_scale = Scale::kLinear, y_scale = Scale::kLinear;
  std::vector<Series> series;
  std::vector<RefLine> vlines, hlines;
  std::vector<Marker> markers;
  std::vector<Band> vbands;  ///< shaded x ranges
  /// Major tick spacing of a linear y axis (0: PLplot's choice). Phases use multiples of 90.
  double y_tick = 0.0;
  /// Axis limits; both equal (the default) means "from the data".
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;
  bool legend = true;
};

/// Legends are drawn outside the plotted area, to the right of it (they never cover data); every
/// panel of a figure then has the same width, so that panels sharing an x axis stay aligned.
struct Figure {
  std::vector<Panel> panels;   ///< stacked top to bottom, sharing the width
  int width_px = 960;
  int panel_height_px = 380;
};

/// The output format from the file name: ".svg" or ".png" (case-insensitive); otherwise
/// throws std::invalid_argument with a message naming `path` and the choices.
enum class Format { kSvg, kPng };
Format FormatOf(const std::string& path);

/// Draws `figure` to `path` (format from the extension), atomically: a temporary file in the
/// same folder renamed into place, so a failure leaves nothing behind. Throws
/// std::invalid_argument for a bad extension or an empty figure, std::runtime_error when PLplot
/// or the file system fails.
void Render(const Figure& figure, const std::string& path);

/// The palette (index 0..9) as "#rrggbb", for HTML that wants to match the plots.
std::string PaletteColor(int index);

/// The tint of Panel::vbands, "#rrggbb".
std::string BandColor();

/// A major tick spacing for a phase axis spanning [lo, hi] degrees: 90 times a power of 2, the
/// smallest that gives at most 8 intervals.
double PhaseTick(double lo, double hi);

}  // namespace flapkit::plot

#endif  // FLAPKIT_PLOT_H_
