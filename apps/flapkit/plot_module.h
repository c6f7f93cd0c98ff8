// The entry point of libflapkit_plot.so (apps/flapkit/modules/plot_module.cc), the PLplot
// drawing that plot.cc's Render loads on the first plot (libsysid's internal/module_loader.h).
// Built with the same compiler and flags as the program, so the table passes plot.h's types; the
// drawing reports a failure as text (no exception crosses the module's boundary).
#ifndef FLAPKIT_PLOT_MODULE_H_
#define FLAPKIT_PLOT_MODULE_H_

#include <string>

#include "flapkit/plot.h"

namespace flapkit::plot {

// The palette (index 0..9: Okabe-Ito, colour-blind-safe, with black first, then grey for
// reference lines) and the tint of Panel::vbands, shared by the program (PaletteColor,
// BandColor) and the module.
struct Rgb {
  int r, g, b;
};
inline constexpr Rgb kPalette[10] = {
    {0, 0, 0},     {0, 114, 178},  {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
    {230, 159, 0}, {86, 180, 233}, {240, 228, 66}, {120, 60, 20}, {140, 140, 140}};
inline constexpr Rgb kBandTint = {214, 232, 246};

struct PlotModule {
  int abi;  ///< kPlotModuleAbi of the module's build
  /// Draws `figure` (at least one panel) into `file` in `format`; *error is PLplot's message
  /// when it failed, else empty.
  void (*draw)(const Figure& figure, Format format, const std::string& file, std::string* error);
};

/// Changes whenever PlotModule or plot.h's types change.
constexpr int kPlotModuleAbi = 1;
constexpr const char* kPlotModuleFile = "libflapkit_plot.so";
constexpr const char* kPlotModuleEntry = "flapkit_plot_module_v1";

}  // namespace flapkit::plot

extern "C" const flapkit::plot::PlotModule* flapkit_plot_module_v1();

#endif  // FLAPKIT_PLOT_MODULE_H_
