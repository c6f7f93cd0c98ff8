// The figures of bode, reduce and analyze (and so of the report), built from library results.
// Each returns a plot::Figure (plot.h); the commands draw it with RenderPlot (common.h).
#ifndef FLAPKIT_FIGURES_H_
#define FLAPKIT_FIGURES_H_

#include <Eigen/Dense>
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "afc/analyze.h"
#include "afc/config.h"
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

/// A log grid from `lo_hz` to Nyquist plus 0.01 Hz steps within +-5 Hz of every harmonic (so
/// the notches show), never exactly at a harmonic (Q and L are infinite there).
std::vector<double> HarmonicGrid(const afc::AfcConfig& config, double lo_hz, int points);

/// Pieces of the figures of every command (simulate's, fly's and the ones above).

/// The smallest and largest finite y of the panel's series ({+inf, -inf} when there is none).
std::pair<double, double> FiniteYRange(const plot::Panel& p);

/// The envelope of v over the samples [lo, hi) (lo < hi): calls keep(k) for the first, the
/// smallest, the largest (these two in time order) and the last sample, each index once.
template <class Keep>
void KeepEnvelope(const Eigen::VectorXd& v, long lo, long hi, Keep keep) {
  long kmin = lo, kmax = lo;
  for (long k = lo; k < hi; ++k) {
    if (v(k) < v(kmin)) kmin = k;
    if (v(k) > v(kmax)) kmax = k;
  }
  const long ks[4] = {lo, std::min(kmin, kmax), std::max(kmin, kmax), hi - 1};
  for (int i = 0; i < 4; ++i) {
    if (i == 0 || ks[i] != ks[i - 1]) keep(ks[i]);
  }
}

/// A time series for a plot, scale * y against t, decimated to its envelope when long: a run of
/// more than 4 kPlotBuckets samples is drawn as the first, smallest, largest and last sample of
/// each of kPlotBuckets equal slices of time (in time order), so a 10 s run at 10 kHz keeps its
/// envelope (the band that a 105 Hz sine, or the noisy F_L* of a hover, fills at that width) in
/// ~8,000 points instead of 100,000 per line.
inline constexpr long kPlotBuckets = 2000;
plot::Series EnvelopeSeries(const std::string& label, const Eigen::VectorXd& t,
                            const Eigen::VectorXd& y, int color,
                            plot::Style style = plot::Style::kLine, double scale = 1.0);

/// The y range from the data and the reference lines (Panel::hlines), with the fraction `top`
/// of the height left free above them for the legend and the reference lines' labels (the
/// legend sits at the top right). A flat or empty panel is left to plot.cc, which pads it.
void LeaveRoomAtTop(plot::Panel* p, double top);

/// A label for a model file: "m48.json (48 states)".
std::string ModelLabel(const std::string& path, int order);

}  // namespace flapkit

#endif  // FLAPKIT_FIGURES_H_
