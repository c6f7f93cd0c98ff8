// Bode data and frequency-domain summaries of a discrete SISO model G(z) = D + C (zI - A)^{-1} B
// (the symbols of state_space.h), sampled at f_s, evaluated on the unit circle z = e^{j w},
// w = 2 pi f / f_s:
//  - BodeResponse: magnitude (dB), unwrapped phase (degrees), real and imaginary parts on a grid.
//  - SummarizeResponse: DC gain G(1), the peak of |G| over (0, f_s/2), and the natural
//    frequencies and damping ratios of the lightly damped pole pairs (poles mapped to the
//    s-plane by s = f_s ln z, as MATLAB's damp() does for discrete models).
//  - SummarizeSparseResponse: the DC gain and the peak of a large sparse model by sparse solves.
//  - NormalizeDcGain: scales C and D so that G(1) = 1, as Section III-A of
//    [PerezArancibia2011] does with the identified 48th-, 12th- and 4th-order models ("each
//    normalized to 0 dB DC gain").
#ifndef SYSID_BODE_H_
#define SYSID_BODE_H_

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

#include "sysid/state_space.h"

namespace sysid {

class SparseFrequencyEvaluator;  // sysid/sparse_model.h

/// G(e^{j 2 pi f / f_s}) at each frequency of a grid: the columns of `flapkit bode --csv`
/// (hz, magnitude_db, phase_deg, re, im). All vectors have the grid's length.
struct FrequencyResponseTable {
  std::vector<double> hz;            ///< the grid, as given
  std::vector<double> magnitude_db;  ///< 20 log10 |G|; -inf where G = 0 exactly
  /// arg G in degrees, unwrapped along the grid: the first entry is the principal value in
  /// (-180, 180], each next one differs from the principal value of arg G by a multiple of 360
  /// chosen to make the step from its predecessor lie in [-180, 180). Continuous when the grid
  /// resolves the phase (steps below 180 degrees); each entry is the principal value plus an
  /// exact multiple of 360, so rounding does not accumulate along the grid.
  std::vector<double> phase_deg;
  std::vector<double> re, im;  ///< Re G, Im G
  bool modal = false;          ///< evaluated by the modal path of FrequencyEvaluator

  size_t size() const { return hz.size(); }
};

/// The frequency response on `hz` (any order; usually increasing). Cost: one eigen- or
/// Hessenberg decomposition, then O(n) per point (modal) or O(n^2) (Hessenberg), see
/// frequency_response.h.
/// Throws std::invalid_argument when `sys` is invalid (StateSpace::Validate) or a frequency is
/// negative or not finite (the message names the index and value).
FrequencyResponseTable BodeResponse(const StateSpace& sys, const std::vector<double>& hz);

/// The table of already evaluated values g[k] = G at hz[k] (g.size() == hz.size(), else
/// std::invalid_argument): magnitude, phase unwrapped by the rule of FrequencyResponseTable,
/// real and imaginary parts. Non-finite values are kept as they are (BodeResponse refuses
/// them before; the sparse evaluator's pole at a grid point comes out as +inf dB). `modal` is
/// left false.
FrequencyResponseTable ResponseTable(const std::vector<double>& hz, const Eigen::VectorXcd& g);

/// The table as CSV text: the header `hz,magnitude_db,phase_deg,re,im`, then one row per point,
/// numbers in the shortest form that reads back to the same double (std::to_chars), so that
/// downstream tools can compare them to 1e-12 (contract: round-trip precision).
std::string FrequencyResponseCsv(const FrequencyResponseTable& table);

struct BodeSummaryOptions {
  /// A complex pole pair is "lightly damped" (reported as a mode) when its damping ratio
  /// zeta = -Re(s)/|s|, s = f_s ln z, is below this. Valid: (0, 1]. Default 0.3: the modes that
  /// show a resonance peak (a continuous 2nd-order mode peaks when zeta < 1/sqrt(2); 0.3 keeps
  /// those whose peak stands out by more than ~5 dB).
  double damping_threshold = 0.3;
  /// Points of the logarithmic grid from f_s/2 * 1e-6 to f_s/2 on which the peak is searched
  /// before refinement; the frequency of every pole, 0 and f_s/2 are added to it so that no
  /// resonance narrower than the grid spacing is missed. Valid: [16, 10,000,000].
  int peak_grid_points = 20000;
  /// The peak frequency is refined until it is known to this (Hz), or to a few ulps of the
  /// frequency when that is larger. Valid: >= 0.
  double peak_tolerance_hz = 1e-9;

  /// Empty when valid, else what is wrong (naming the field, the value and the valid range).
  std::string Validate() const;
};

/// A complex pole pair p, conj(p) (the one with Im p > 0 reported), with s = f_s ln p.
struct Mode {
  double natural_frequency_hz = 0;  ///< |s| / (2 pi)
  double damping_ratio = 0;         ///< -Re(s) / |s|; negative for an unstable pair
  double damped_frequency_hz = 0;   ///< Im(s) / (2 pi) = arg(p) f_s / (2 pi)
  std::complex<double> pole;        ///< the pole in z with Im p > 0
  double pole_radius = 0;           ///< |p|
};

struct BodeSummary {
  /// G(1) = D + C (I - A)^{-1} B (StateSpace::DcGain); +inf or NaN when A has a pole at z = 1.
  double dc_gain = 0;
  /// 20 log10 |G(1)|. Meaningful only when `dc_gain_defined`.
  double dc_gain_db = 0;
  /// False when G(1) is not a finite nonzero number: A has a pole at z = 1 (the DC gain is
  /// infinite) or G has a zero at z = 1 (the DC gain is 0, -inf dB). `dc_gain_message` says which.
  bool dc_gain_defined = false;
  std::string dc_gain_message;

  /// Frequency (Hz) and level of the global maximum of |G(e^{j w})| over 0 < f < f_s/2. When
  /// |G| is largest at an end of the band (e.g. a low-pass: its supremum is approached as f -> 0)
  /// `peak_hz` is that end, 0 or f_s/2, and `peak_at_band_edge` is true. `peak_db` is +inf when a
  /// pole lies on the unit circle.
  double peak_hz = 0;
  double peak_gain = 0;  ///< |G| at peak_hz
  double peak_db = 0;    ///< 20 log10 peak_gain
  bool peak_at_band_edge = false;
  int peak_evaluations = 0;  ///< evaluations of G (and dG/dz) the search took

  /// The lightly damped pole pairs (damping ratio below options.damping_threshold), sorted by
  /// natural frequency (then damping ratio): the `natural_frequencies_hz` of `flapkit bode`.
  std::vector<Mode> modes;
  /// Every complex pole pair, sorted the same way (a superset of `modes`). The Appendix plant of
  /// [PerezArancibia2011] shows why both are kept: its resonance (peak near 117.4 Hz, the
  /// paper's "natural frequency 118.36 Hz") comes from a pair with zeta = 0.39, s-plane natural
  /// frequency 130.7 Hz; only its 747 Hz pair (zeta = 0.088) is lightly damped at zeta < 0.3.
  std::vector<Mode> pole_pairs;

  /// Every pole inside the unit circle by more than rounding (16 eps max(1, ||A||_inf)): an
  /// integrator whose computed pole is 1 - 1e-16 is not stable.
  bool stable = true;
  double max_pole_radius = 0;
  bool modal = false;  ///< G was evaluated by the modal path of FrequencyEvaluator
  /// e.g. the model is unstable (|G(e^{jw})| is then not its steady-state response).
  std::vector<std::string> warnings;
};

/// DC gain, peak and lightly damped modes of `sys`.
///
/// Method. Peak: |G|^2 on the dense grid of `options.peak_grid_points` (plus the pole
/// frequencies); every local maximum of the grid is bracketed by its neighbours, refined by
/// Brent's method (golden section with parabolic steps; R. P. Brent, "Algorithms for
/// Minimization without Derivatives", 1973, ch. 5) to about sqrt(eps) relative, then polished
/// by bisection on the sign of d|G|^2/dw, computed exactly from dG/dz = -C (zI - A)^{-2} B
/// (Hessenberg form, O(n^2) per point): comparing |G| values alone cannot locate a maximum
/// better than sqrt(eps) times the width of the resonance, the derivative's sign can, to a few
/// ulps. The largest refined maximum is the peak (the 64 highest grid maxima are refined).
/// Modes: the eigenvalues of A with Im p > 0, s = f_s ln p, kept in `modes` when
/// -Re(s)/|s| < options.damping_threshold. Real poles (including negative ones, which
/// oscillate at f_s/2) are not modes.
///
/// Throws std::invalid_argument when `sys` is invalid or `options.Validate()` is not empty.
BodeSummary SummarizeResponse(const StateSpace& sys, const BodeSummaryOptions& options = {});

/// A sparse model's summary (SummarizeSparseResponse): the DC gain and the peak of |G|, by
/// sparse solves only (natural frequencies and damping need the eigenvalues of the pencil
/// z E - A, which are not cheap for large n: reduce the model first).
struct SparseSummaryOptions {
  /// Points of the logarithmic grid from f_s/2 * 1e-6 to f_s/2 (plus 0) on which the peak is
  /// searched before refinement. Adjacent points of the default grid are 0.7 % apart, so a
  /// resonance with damping ratio above ~0.004 (half-power width 2 zeta f) spans at least one
  /// grid step and is not missed. Valid: [16, 10,000,000].
  long peak_grid_points = 2000;

  /// Empty when valid, else what is wrong (naming the field, the value and the valid range).
  std::string Validate() const;
};

struct SparseResponseSummary {
  /// Re G(1) = D + C (E - A)^{-1} B; NaN or infinite when E - A is singular (a pole at z = 1).
  double dc_gain = 0;
  /// False when G(1) is not a finite nonzero number; `dc_gain_message` then says why.
  bool dc_gain_defined = false;
  std::string dc_gain_message;
  /// The largest |G| over [0, f_s/2] and its frequency; `peak_at_band_edge` when it is at 0 or
  /// f_s/2 (no interior maximum on the grid).
  double peak_hz = 0;
  double peak_gain = 0;
  bool peak_at_band_edge = false;
  long peak_evaluations = 0;  ///< sparse solves the peak search took
};

/// DC gain and peak of a sparse model G(z) = D + C (z E - A)^{-1} B (sysid/sparse_model.h)
/// sampled at `sample_rate_hz`. Peak: |G| on the grid of `options.peak_grid_points`, then golden
/// section (80 steps of 0.618: the two-grid-step bracket shrinks below 1e-16 relative, beyond
/// which |G| values no longer order; or until it is 4 ulps wide) between the neighbours of the
/// largest grid value. Throws std::invalid_argument when options.Validate() is not empty or
/// the sample rate is not positive and finite.
SparseResponseSummary SummarizeSparseResponse(const SparseFrequencyEvaluator& ev,
                                              double sample_rate_hz,
                                              const SparseSummaryOptions& options = {});

/// The stability judgement of `bode` (and of `lift` and `fly`, which use |G(e^{jw})| as a
/// steady-state gain): the largest pole radius of the balanced realisation (balancing.h), and
/// stable when it is below 1 - 16 eps max(1, ||A_balanced||_inf), a few rounding errors of the
/// eigenvalues inside the circle (docs/reliability.md, "Numerical limits and judgements").
/// Throws std::runtime_error when the eigenvalues do not converge or are not finite.
struct StabilityJudgement {
  bool stable = true;
  double max_pole_radius = 0.0;
  /// Empty when stable; otherwise the warning bode prints, ending in `consequence`.
  std::string warning;
};
StabilityJudgement JudgeStability(const StateSpace& sys,
                                  const std::string& consequence =
                                      "G(e^{jw}) is not its steady-state response");

/// The model scaled to unit DC gain: C and D divided by G(1), so that G(1) = 1 (0 dB) while
/// poles, zeros and the shape of the response stay the same (a negative DC gain flips the sign
/// of G, i.e. adds 180 degrees of phase). After the first division G(1) is recomputed and its
/// rounding residue divided out again while that brings it closer to 1 (at most twice):
/// DcGain() is then 1 to a few ulps (tests: within 1e-14 on the Appendix plant and resonators).
/// Provenance: `dc_normalization_factor` is the factor C and D were multiplied by (1 / G(1),
/// multiplied by any factor already recorded, so it always relates to the un-normalized model),
/// `dc_gain_before_normalization` is G(1) before this call.
/// Throws std::invalid_argument when the DC gain is 0 (a zero at z = 1), infinite or not finite
/// (a pole at z = 1), or so small that the scaled C or D would overflow.
StateSpace NormalizeDcGain(const StateSpace& sys);

}  // namespace sysid

#endif  // SYSID_BODE_H_
