// The figures of bode, reduce and analyze (and so of the report), built from library results.
// Each returns a plot::Figure (plot.h); the commands draw it with RenderPlot (output_files.h).
// The pieces every command's figures share: figure_pieces.h (included here).
#ifndef FLAPKIT_FIGURES_H_
#define FLAPKIT_FIGURES_H_

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "afc/analyze.h"
#include "afc/config.h"
#include "flapkit/figure_pieces.h"
#include "flapkit/plot.h"
#include "sysid/bode.h"
#include "sysid/state_space.h"

namespace flapkit {

/// One curve of a Bode plot: the legend label and the response.
struct LabelledResponse {
  std::string label;
  sysid::FrequencyResponseTable response;
};

/// Fig. 4: magnitude (dB) over phase (degrees) against Hz on a log axis, the models overlaid.
plot::Figure BodeFigure(const std::vector<LabelledResponse>& curves, const std::string& title);

/// Hankel singular values on a log scale against their index, the cut after `keep` marked.
plot::Figure HankelFigure(const Eigen::VectorXd& hsv, int keep, const std::string& title);

/// The analyze figures (Figs. 12-15): |Q| and |S_e| in dB against Hz around the harmonics and
/// over the whole band; and the loop gain L (magnitude and phase) with the gain and phase
/// margins marked. S_e is the analysis's map r -> e_y (model mismatch included for the model-based
/// scheme of Fig. 6).
/// `band_hz` is the notch half-width of the depths: shaded in the zoom of the first harmonic,
/// whose window is 6 half-widths either side.
plot::Figure SensitivityFigure(const afc::Analysis& analysis, const afc::AfcConfig& config,
                               const std::string& title, double band_hz);
plot::Figure LoopFigure(const afc::Analysis& analysis, const afc::AfcConfig& config,
                        const std::string& title);

}  // namespace flapkit

#endif  // FLAPKIT_FIGURES_H_
