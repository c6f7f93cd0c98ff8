// The pieces of the figures of every command (bode's, reduce's and analyze's in figures.h,
// simulate's, lift's and fly's): y ranges that leave room for the legend, time series decimated
// to their envelope, the frequency grid around the harmonics, and the label of a model file.
#ifndef FLAPKIT_FIGURE_PIECES_H_
#define FLAPKIT_FIGURE_PIECES_H_

#include <Eigen/Dense>
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "afc/config.h"
#include "flapkit/plot.h"

namespace flapkit {

/// A log grid from `lo_hz` to Nyquist plus 0.01 Hz steps within +-5 Hz of every harmonic (so
/// the notches show), never exactly at a harmonic (Q and L are infinite there).
std::vector<double> HarmonicGrid(const afc::AfcConfig& config, double lo_hz, int points);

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

#endif  // FLAPKIT_FIGURE_PIECES_H_
