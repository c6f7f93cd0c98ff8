// Subspace identification of discrete-time SISO state-space models: N4SID, MOESP and CVA.
//
// Data u(k), y(k), k = 0..N-1. With horizon i (block rows of the past and of the future) the
// block-Hankel matrices U_p, U_f, Y_p, Y_f have j = N - 2i + 1 columns and W_p = [U_p; Y_p].
// The three methods differ only in the weights of the SVD of the oblique projection
//   O_i = Y_f /_{U_f} W_p,     W_1 O_i W_2 = U S V^T,     Gamma_i = W_1^{-1} U_1 S_1^{1/2}
// ([VanOverschee1996], Theorem 8 and Table 3.1 of Section 4.3; [Verhaegen1994] for MOESP):
//   N4SID: W_1 = I, W_2 = I;
//   MOESP: W_1 = I, W_2 = Pi_{U_f^perp};
//   CVA:   W_1 = (Y_f Pi_{U_f^perp} Y_f^T / j)^{-1/2}, W_2 = Pi_{U_f^perp}.
// The projections come from one of two factorisations of the data z = [U_f; W_p; Y_f]
// (SubspaceOptions::projection; IdentifyResult::projection says which ran):
//  - Gram (long records): the 4i x 4i Gram matrix z z^T, formed from sample cross-products in
//    O(N i) (internal/hankel_gram.h); the LQ factors of the textbook algorithms are replaced by
//    the equivalent conditional covariances (Schur complements) and symmetric square roots,
//    which also handle rank-deficient noise-free data. Forming z z^T squares the condition
//    number: a direction with a relative singular value s is known to about 1e-16 / s^2.
//  - LQ (short records): z = L Q, from the Householder QR of z^T accumulated over blocks of
//    columns (O(N (4i)^2) time, O((4i)^2) memory beyond a block), as SLICOT's IB01MD/IB01ND do;
//    every later step works on factors of L (SVDs, a re-triangularisation), so nothing is
//    squared: a direction is known to about 1e-16 / s. kAuto takes it when N (4i)^2 is at most
//    kLqAutoMaxWork.
// A and C come from the shift invariance of the extended observability matrix Gamma_i; B and D
// by least squares on the simulation error (input_matrices.h). By default the model is made
// stable by reflecting poles on or outside the unit circle (StabilizeByReflection) followed by a
// re-fit of B and D.
#ifndef SYSID_SUBSPACE_H_
#define SYSID_SUBSPACE_H_

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "sysid/state_space.h"
#include "sysid/summary.h"

namespace sysid {

enum class SubspaceWeighting { kN4sid, kMoesp, kCva };

/// "n4sid", "moesp", "cva".
const char* ToString(SubspaceWeighting w);

/// How the projections are computed (see the top of this header). kAuto: kLq when
/// N (4i)^2 <= kLqAutoMaxWork, else kGram.
enum class SubspaceProjection { kAuto, kGram, kLq };

/// "auto", "gram", "lq".
const char* ToString(SubspaceProjection p);

/// The largest N (4i)^2 (samples times the squared row count of the data matrix) for which
/// kAuto takes the LQ path: 20,000 samples at horizon 30 (orders up to 24), 5,200 at horizon
/// 60 (order 48). There the LQ factorisation takes at most about 0.1 s on one core of the
/// development machine, against a few ms for the Gram matrix (measured by
/// BM_IdentifyProjection in bench/identify_bench.cc; docs/identification.md, "Exact
/// projections on short records").
inline constexpr double kLqAutoMaxWork = 3.0e8;

/// The path kAuto takes for a record of `samples` samples at horizon i: kLq or kGram.
SubspaceProjection AutoProjection(long samples, int horizon);

struct SubspaceOptions {
  /// Model order n >= 1; 0 chooses the order at the largest gap of the singular values.
  int order = 0;
  /// Block rows i of past and future, > n. 0: the default max(n + 1, round(1.25 n), 30) (with
  /// order 0: 30), shortened to what a short record holds; 60 for order 48: with CVA it had the
  /// smallest median error in the study of bench/identify_study.cc, and 30 below order 24 had
  /// the best fits on the short lab-like records of scripts/gen_lab_records.py
  /// (docs/identification.md). Cost grows as O(N i).
  int horizon = 0;
  /// CVA by default: at order 48 it had the smallest median worst-case frequency-response error
  /// and needed the fewest pole reflections (docs/identification.md, bench/identify_study.cc).
  SubspaceWeighting weighting = SubspaceWeighting::kCva;
  /// Remove the means of u and y before identifying (the model then describes deviations).
  bool detrend = true;
  /// Estimate D (otherwise D = 0).
  bool estimate_d = true;
  /// Estimate the initial state with B and D (input_matrices.h) instead of a burn-in.
  bool estimate_x0 = true;
  /// Make the model stable (see StabilizeByReflection); off keeps unstable poles.
  bool stabilize = true;
  /// Largest pole radius accepted as stable when stabilising.
  double max_pole_radius = 1.0 - 1e-6;
  /// Relative tolerance of every rank decision, on variances: eigenvalues of the data's
  /// covariance (Gram) matrices, i.e. squared singular values of its Hankel matrices, below
  /// this fraction of the largest are treated as zero (1e-11: 3.2e-6 on amplitudes). Noise-
  /// free data; the insignificant directions of a band-limited input; an input of a few
  /// sinusoids (docs/identification.md).
  double rank_tolerance = 1e-11;
  /// Gram matrix or LQ factorisation (see the top of this header); kAuto by the record's size.
  SubspaceProjection projection = SubspaceProjection::kAuto;

  /// Empty when valid, else what is wrong.
  std::string Validate() const;
};

enum class IdentifyStatus { kSuccess, kNumericalFailure };

struct IdentifyResult {
  IdentifyStatus status = IdentifyStatus::kSuccess;
  std::string message;                ///< what failed, when status is not kSuccess
  std::vector<std::string> warnings;  ///< e.g. the stabilisation that was applied
  StateSpace model;
  Eigen::VectorXd x0;                 ///< initial state of the record (model coordinates)
  Eigen::VectorXd singular_values;    ///< of the weighted projection (i values)
  int order = 0;
  int horizon = 0;
  long samples = 0;
  /// The path that ran: kGram or kLq (never kAuto).
  SubspaceProjection projection = SubspaceProjection::kGram;
  int input_rank = 0;                 ///< numerical rank of the input's 2i-row Hankel matrix
  /// The rank at which the input's Hankel matrix saturates (a line spectrum: its PE order),
  /// 0 when it has full rank or its rank grows with the rows (band-limited, coloured).
  int input_pe_order = 0;
  bool stabilized = false;            ///< poles were reflected
  int reflected_poles = 0;
  double max_pole_radius_before = 0;  ///< of the raw estimate
  double rms_residual = 0;            ///< simulation error on the identification data
  double seconds = 0;                 ///< wall time of the identification itself
  /// The common summary (sysid/summary.h), filled from the fields above: kOk, or kFailed (status
  /// kNumericalFailure).
  Summary summary;
};

/// The model identified on u / su, y / sy, made the model of u, y: G = (sy / su) G_s (B and C
/// each scaled by sqrt(sy / su), D by sy / su); an initial state x0 (optional) by sqrt(sy su).
void UnscaleModel(double su, double sy, StateSpace* model, Eigen::VectorXd* x0 = nullptr);

/// Default horizon for an order (see SubspaceOptions::horizon).
int DefaultHorizon(int order);

/// The default horizon for a record of `samples` samples: DefaultHorizon(order), shortened (not
/// below order + 1) when the record cannot hold it.
int DefaultHorizon(int order, long samples);

/// Order at the largest gap log(s_k / s_{k+1}), k = 1..max_order.
int OrderFromLargestGap(const Eigen::VectorXd& singular_values, int max_order);

/// Identifies a model from u, y sampled at fs. Throws std::invalid_argument for invalid options
/// or data that cannot identify the requested model (too short, an input whose PE order cannot
/// support the order at any horizon, non-finite samples); numerical failures are reported in
/// the status. A band-limited input's insignificant directions are dropped (with a warning).
IdentifyResult IdentifySubspace(const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                                double sample_rate_hz, const SubspaceOptions& options);

/// An order scan: the models of every order min_order..max_order from one projection and one
/// SVD, those of the largest order (its default horizon DefaultHorizon(max_order, N), or
/// options.horizon, which must exceed max_order); per order only the shift-invariance solve
/// for A and C (O(i n^2)) and the least-squares fit of B, D and x0 (O(N n)) are done. Element
/// k is the model of order min_order + k and equals IdentifySubspace with that order and the
/// scan's horizon. options.order is ignored. Throws as IdentifySubspace does (for max_order),
/// and for a range that is not 1 <= min_order <= max_order. A numerical failure of the shared
/// decomposition returns one element with that status; an order whose own fit fails has its
/// status set and the others are still returned.
std::vector<IdentifyResult> IdentifySubspaceOrders(const Eigen::VectorXd& u,
                                                   const Eigen::VectorXd& y, double sample_rate_hz,
                                                   const SubspaceOptions& options, int min_order,
                                                   int max_order);

/// Rissanen's minimum description length of a model fitted by least squares,
///   MDL = N ln(V) + d ln(N),  V = RSS / N,
/// with RSS the residual sum of squares on the N fitted samples and d the number of fitted
/// parameters ([Rissanen1978]; the same as the Bayesian information criterion up to a
/// constant). For a subspace model of order n: d = 2n (the transfer function's poles and
/// residues) + 1 when D is estimated + n when the initial state is estimated. Smaller is
/// better. -infinity for RSS = 0.
double MinimumDescriptionLength(double rss, long samples, int parameters);

/// d of MinimumDescriptionLength for a subspace model of order n fitted with `options`.
int FittedParameters(int order, const SubspaceOptions& options);

}  // namespace sysid

#endif  // SYSID_SUBSPACE_H_
