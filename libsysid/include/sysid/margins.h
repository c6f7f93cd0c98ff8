// Stability margins of a discrete SISO loop gain L(z) in negative feedback, closed loop 1/(1 + L).
//
// The model. L(z) = D + C (zI - A)^{-1} B is a `StateSpace` (A n x n, B n x 1, C 1 x n, D scalar,
// the paper's symbols) sampled at fs; w in [0, pi] is the normalized frequency in rad/sample
// (hz = w fs / (2 pi)). In the AFC analysis of [PerezArancibia2011] the loop gain is
// L(z) = -P(z) Q(z), eq. (24), with Q(z) the LTI equivalent of the adaptive law, eq. (22) (one
// harmonic) or eq. (25) (n harmonics), and the error sensitivity S_e = 1/(1 - P Q) = 1/(1 + L),
// eq. (23). Q has one resonator z^2 - 2 z cos(w_i) + 1 per harmonic: poles EXACTLY on the unit
// circle, where L is infinite. The plants have very lightly damped modes. Both are handled here.
//
// Definitions (docs/cli.md, "Definitions used throughout"):
//  - Gain crossing: a frequency w_c with |L(e^{j w_c})| = 1. Its phase margin is the angular
//    distance of L(e^{j w_c}) from -1: PM_c = 180 - |arg L| degrees, in [0, 180].
//    Phase margin: the smallest PM_c over all gain crossings, with its frequency (none: null).
//  - Phase crossing: a frequency w_p with Im L = 0 and Re L < 0, including w = 0 and w = pi when
//    L is real and negative there. Its gain margin is 20 log10(1/|L(e^{j w_p})|) dB (negative
//    when |L| > 1). Gain margin: the smallest factor k > 1 by which L can be multiplied before a
//    closed-loop pole reaches the unit circle at a phase crossing, i.e. min 1/|L| over the phase
//    crossings with |L| < 1, in dB, with its frequency; null when there is none.
//  - Modulus margin: min over w of |1 + L(e^{jw})|, with its frequency.
//  - Delay margin: min over gain crossings of PM_c [rad] / w_c [rad/sample], in samples (the
//    contract's "phase margin over crossover frequency"). Also reported: the smallest delay that
//    actually destabilizes, min over gain crossings of lag_c / w_c with lag_c in [0, 2 pi) the
//    phase lag that brings L(e^{j w_c}) onto -1 (MATLAB allmargin's DelayMargin); it equals the
//    contract value at crossings where L lies below the real axis and is larger elsewhere.
//  - Closed-loop stability: every eigenvalue of A_cl = A - B (1 + D)^{-1} C strictly inside the
//    unit circle. 1 + D = 0 is an ill-posed loop (std::invalid_argument).
//
// Method (docs/margins.md):
//  1. Critical points: the poles of L (eigenvalues of A) and its finite zeros (generalized
//     eigenvalues of the pencil ([A B; C D], diag(I, 0))) within `local_radius` of the unit
//     circle. A pole with ||p| - 1| <= unit_circle_tol is ON the circle: L is infinite at its
//     angle, which is never evaluated.
//  2. Grid in w: 0 and pi; a linear grid over (0, pi]; a logarithmic grid over [min_log_w, pi];
//     and around each critical point at angle theta and distance d = ||p| - 1| geometric offsets
//     theta +- delta, delta from max(min_offset, 0.01 d) (min_offset = 1e-10 rad for poles on the
//     circle) with ratio `local_ratio` up to where the linear grid is finer. The spacing near a
//     critical point is thus a fixed fraction of the distance to it, which resolves every
//     resonance of L whatever its damping. L is evaluated in the modal form of
//     FrequencyEvaluator (frequency_response.h), D + sum r_l / (z - p_l), reusing the
//     eigen-decomposition of step 1; FrequencyEvaluator itself (Hessenberg form) when the
//     eigenvectors are ill conditioned (cond > 1e6).
//  3. Brackets: sign changes of log|L| (gain crossings) and of Im L / |L| (phase crossings)
//     between neighbouring grid points; brackets that contain the angle of a pole on the circle
//     are skipped (Im L jumps there through infinity, not through zero). Each root is polished
//     with Brent's method to `root_tol` in w; a phase root is accepted when |Im L / |L|| <= 1e-4
//     there (a sign change through a jump leaves O(1)), Re L < 0 and |L| is above 1000 times
//     the rounding level of its evaluation (below that it is a zero of L on the circle, e.g.
//     at z = -1, evaluated as rounding noise of random sign).
//  4. Modulus margin: the smallest local minima of |1 + L| on the grid, each refined with Brent's
//     minimizer.
//  5. Closed loop: eigenvalues of A_cl, their largest modulus.
//  6. Certificates (the defining equations, checked with fresh eigenvalue computations):
//     - gain margin k at w_g: the closed loop of k L, A - B k (1 + k D)^{-1} C, has an eigenvalue
//       at e^{j w_g}; the residual is min |lambda - e^{j w_g}|.
//     - phase margin PM at w_c: with c = e^{j alpha}, alpha = +-PM the rotation that moves
//       L(e^{j w_c}) onto -1, the complex closed loop A - B c (1 + c D)^{-1} C has an eigenvalue
//       at e^{j w_c}; the residual is min |lambda - e^{j w_c}|.
//     A residual above `certificate_tol` makes the status kCertificateFailed.
//
// Accuracy: crossing frequencies to ~1e-13 rad/sample in the root finder; the values of L
// themselves carry the model's conditioning, ~1e-11 to 2e-10 relative next to the resonators
// (a pole moved by one rounding error eps changes L by eps / |z - p| relative; measured against
// an analytic Q in tests/sysid/margins_test.cc). Crossing frequencies then agree with any other
// evaluation to ~1e-10 rad/sample, margins to ~1e-8 dB or degrees, and up to ~1e-6 dB at a
// phase crossing beside a resonance, where 20 log10|L| moves by ~1e4 dB per rad/sample.
//
// Cost: O(n^3) for the eigenvalue problems (poles, zeros, closed loop, two certificates) plus
// O(n) per grid point, about 5,000 + 400 per critical point near the circle evaluations; a
// 56-state AFC loop (48-state plant, 4 harmonics) takes ~5-10 ms (bench/margins_bench.cc).
#ifndef SYSID_MARGINS_H_
#define SYSID_MARGINS_H_

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <vector>

#include "sysid/state_space.h"
#include "sysid/summary.h"

namespace sysid {

struct MarginsOptions {
  /// Points of the linear base grid w = pi k / linear_points, k = 1..linear_points. >= 16.
  int linear_points = 4096;
  /// Points of the logarithmic base grid over [min_log_w, pi]. >= 2.
  int log_points = 1024;
  /// Lower end of the logarithmic grid, rad/sample, in (0, 0.1].
  double min_log_w = 1e-6;
  /// Poles and zeros with ||p| - 1| <= local_radius get a local grid. In [0, 1].
  double local_radius = 0.5;
  /// Geometric ratio of successive offsets of a local grid, in (1, 2]. 1.1 puts ten points per
  /// resonance half-width d around a pole at distance d from the circle.
  double local_ratio = 1.1;
  /// Smallest offset from a critical point, rad/sample, in (0, 1e-3]. Poles on the circle get
  /// offsets down to this value on both sides.
  double min_offset = 1e-10;
  /// Poles with ||p| - 1| <= unit_circle_tol are treated as on the unit circle, in [0, 1e-3].
  /// Eigenvalues of the paper's resonators come out within ~1e-15 of the circle; a pole at
  /// 1e-9 has a time constant of 1e9 samples (28 hours at 10 kHz).
  double unit_circle_tol = 1e-9;
  /// Root tolerance in w, rad/sample, in (0, 1e-6].
  double root_tol = 1e-13;
  /// Compute the certificates of the gain and phase margins (two n x n eigenvalue problems).
  bool certify = true;
  /// Largest accepted certificate residual, in (0, 1).
  double certificate_tol = 1e-8;

  /// Empty when valid; otherwise which option is wrong, its value and the valid range.
  std::string Validate() const;
};

enum class MarginsStatus {
  kSuccess,
  /// An eigenvalue computation (poles, zeros or closed loop) did not converge.
  kEigenvalueFailure,
  /// A certificate residual is above MarginsOptions::certificate_tol: the reported margin does
  /// not put a closed-loop pole on the unit circle to the required accuracy.
  kCertificateFailed,
};

const char* ToString(MarginsStatus status);

struct GainCrossing {
  double w = 0;  ///< rad/sample, in [0, pi]
  double hz = 0;
  double phase_deg = 0;                    ///< arg L(e^{jw}) in (-180, 180]
  double phase_margin_deg = 0;             ///< 180 - |phase_deg|, in [0, 180]
  double delay_margin_samples = 0;         ///< PM [rad] / w (infinite at w = 0 unless PM = 0)
  double destabilizing_delay_samples = 0;  ///< lag [rad] / w, lag in [0, 2 pi)
};

struct PhaseCrossing {
  double w = 0;  ///< rad/sample, in [0, pi]
  double hz = 0;
  double loop_gain = 0;       ///< L(e^{jw}), real and negative
  double gain_margin_db = 0;  ///< 20 log10(1 / |L|); negative when |L| > 1
};

struct Margins {
  MarginsStatus status = MarginsStatus::kSuccess;
  std::string message;  ///< empty on success; otherwise what failed
  std::vector<std::string> warnings;

  // Gain margin: the smallest k > 1 over phase crossings (null when no phase crossing has
  // |L| < 1).
  std::optional<double> gain_margin;     ///< factor k
  std::optional<double> gain_margin_db;  ///< 20 log10 k
  std::optional<double> gain_margin_w;   ///< rad/sample
  std::optional<double> gain_margin_hz;
  std::optional<double> gain_margin_certificate_residual;  ///< min |lambda - e^{j w_g}|

  // Phase margin: the smallest PM over gain crossings (null when there is none).
  std::optional<double> phase_margin_deg;
  std::optional<double> phase_margin_w;
  std::optional<double> phase_margin_hz;
  /// The rotation alpha (degrees, |alpha| = PM) with e^{j alpha} L(e^{j w_c}) = -1.
  std::optional<double> phase_margin_rotation_deg;
  std::optional<double> phase_margin_certificate_residual;  ///< min |lambda - e^{j w_c}|

  // Modulus margin: min_w |1 + L(e^{jw})| (infinite-free: L is finite away from its poles).
  double modulus_margin = 0;
  double modulus_margin_w = 0;
  double modulus_margin_hz = 0;

  // Delay margin (null when there is no gain crossing; may be +inf for a crossing at w = 0).
  std::optional<double> delay_margin_samples;
  std::optional<double> delay_margin_hz;  ///< the gain crossing where it is attained
  std::optional<double> destabilizing_delay_samples;

  // Closed loop 1/(1 + L): poles of A - B (1 + D)^{-1} C.
  bool closed_loop_stable = false;
  double max_pole_radius = 0;
  Eigen::VectorXcd closed_loop_poles;

  std::vector<GainCrossing> gain_crossings;    ///< sorted by w
  std::vector<PhaseCrossing> phase_crossings;  ///< sorted by w, all of them (any |L|)

  /// Angles (rad/sample, in [0, pi]) of the poles of L on the unit circle, never evaluated.
  std::vector<double> unit_circle_pole_w;

  int grid_points = 0;  ///< size of the frequency grid
  int evaluations = 0;  ///< evaluations of L in all (grid, root polishing, minimization)
  double seconds = 0;   ///< wall time of ComputeMargins
  /// The common summary (sysid/summary.h): kOk, or kFailed (status not kSuccess; message).
  Summary summary;
};

/// Margins of the loop gain L in negative feedback. Throws std::invalid_argument when L is not
/// a valid model (StateSpace::Validate), when `options` are invalid (Options::Validate) or when
/// the loop is ill-posed (1 + D = 0). Numerical failures are statuses.
Margins ComputeMargins(const StateSpace& L, const MarginsOptions& options = {});

/// Certificate of a gain margin: min over the eigenvalues lambda of A - B k (1 + k D)^{-1} C
/// of |lambda - e^{j w}| (for n = 0: |1 + k D|). Zero (to rounding) exactly when 1 + k L has a
/// zero at e^{jw}. Infinite when 1 + k D = 0 or the eigenvalue problem fails.
double GainMarginCertificate(const StateSpace& L, double k, double w);

/// Certificate of a phase margin: as GainMarginCertificate for the complex factor
/// c = e^{j alpha}: min |lambda - e^{jw}| over the eigenvalues of A - B c (1 + c D)^{-1} C.
double PhaseMarginCertificate(const StateSpace& L, double alpha_rad, double w);

}  // namespace sysid

#endif  // SYSID_MARGINS_H_
