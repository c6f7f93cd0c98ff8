#include "sysid/subspace.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "internal/enum_name.h"
#include "internal/hankel_gram.h"
#include "internal/modal_fit.h"
#include "sysid/data_scale.h"
#include "sysid/input_matrices.h"

namespace sysid {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// Minimum columns of the Hankel matrices per Gram row: j >= kColumnsPerRow * 4i, so that the
// 4i x 4i Gram matrix is a well-averaged estimate and not merely full rank.
constexpr Index kColumnsPerRow = 2;

// Shortest default horizon: lightly damped plants sampled well above their modes need a future
// that sees a good part of a period (docs/identification.md, "Default method and horizon").
constexpr int kMinDefaultHorizon = 30;

std::string Str(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Numerical rank of a Gram (covariance) matrix: eigenvalues above tol times the largest.
int NumericalRank(const MatrixXd& G, double tol, double* condition = nullptr) {
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(G, Eigen::EigenvaluesOnly);
  const VectorXd& lam = eig.eigenvalues();
  const Index m = lam.size();
  int rank = 0;
  for (Index k = 0; k < m; ++k)
    if (lam(k) > tol * lam(m - 1)) ++rank;
  if (condition) *condition = lam(0) > 0 ? lam(m - 1) / lam(0) : INFINITY;
  return rank;
}

}  // namespace

void UnscaleModel(double su, double sy, StateSpace* model, Eigen::VectorXd* x0) {
  // G = (s_y / s_u) G_s, split evenly between B and C so that a balanced realisation stays so;
  // the state is then sqrt(s_y s_u) times the scaled model's.
  const double g = sy / su, half = std::sqrt(g);
  model->B *= half;
  model->C *= half;
  model->D *= g;
  if (x0) *x0 *= std::sqrt(sy) * std::sqrt(su);
}

const char* ToString(SubspaceWeighting w) {
  static constexpr const char* kNames[] = {"n4sid", "moesp", "cva"};
  return internal::EnumName<SubspaceWeighting::kCva>(w, kNames, "?");
}

std::string SubspaceOptions::Validate() const {
  if (order < 0) return "order is " + std::to_string(order) + ", must be >= 1 (or 0 for auto)";
  if (horizon < 0) return "horizon is " + std::to_string(horizon) + ", must be >= 2";
  if (horizon > 0 && horizon < 2) return "horizon must be at least 2";
  if (order > 0 && horizon > 0 && horizon <= order) {
    return "horizon " + std::to_string(horizon) + " must exceed the order " +
           std::to_string(order) + " (give 'horizon' " + std::to_string(order + 1) + " or more)";
  }
  if (!(max_pole_radius > 0 && max_pole_radius <= 1)) return "max_pole_radius must be in (0, 1]";
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return "rank_tolerance must be in (0, 1)";
  if (projection != SubspaceProjection::kAuto && projection != SubspaceProjection::kGram &&
      projection != SubspaceProjection::kLq) {
    return "projection must be auto, gram or lq";
  }
  return "";
}

const char* ToString(SubspaceProjection p) {
  static constexpr const char* kNames[] = {"auto", "gram", "lq"};
  return internal::EnumName<SubspaceProjection::kLq>(p, kNames, "?");
}

SubspaceProjection AutoProjection(long samples, int horizon) {
  const double rows = 4.0 * horizon;
  return static_cast<double>(samples) * rows * rows <= kLqAutoMaxWork ? SubspaceProjection::kLq
                                                                     : SubspaceProjection::kGram;
}

int DefaultHorizon(int order) {
  if (order <= 0) return kMinDefaultHorizon;
  return std::max({order + 1, static_cast<int>(std::lround(1.25 * order)), kMinDefaultHorizon});
}

int DefaultHorizon(int order, long samples) {
  // The record must hold 2i - 1 + kColumnsPerRow 4i samples.
  const long longest = (samples + 1) / (2 + 4 * kColumnsPerRow);
  const int i = DefaultHorizon(order);
  if (i <= longest) return i;
  return std::max<int>(order + 1, static_cast<int>(std::max(2L, longest)));
}

int OrderFromLargestGap(const VectorXd& s, int max_order) {
  // Values below kZero * s_1 are rounding noise (noise-free data): the first of them ends the
  // search, and the gap into it counts as infinite.
  constexpr double kZero = 1e-11;
  int best = 1;
  double best_gap = -1;
  const int last = std::min<int>(max_order, static_cast<int>(s.size()) - 1);
  for (int k = 1; k <= last; ++k) {
    if (!(s(k - 1) > kZero * s(0))) break;
    const bool zero_next = !(s(k) > kZero * s(0));
    const double gap = zero_next ? INFINITY : std::log(s(k - 1) / s(k));
    if (gap > best_gap) {
      best_gap = gap;
      best = k;
    }
    if (zero_next) break;
  }
  return best;
}

namespace {

// Persistent excitation (docs/identification.md, "Persistent excitation"). The numerical rank r
// of the input's 2i-row Hankel matrix (its Gram Guu) below 2i means one of two things. A
// band-limited or coloured input (a sweep, filtered noise): the rank grows with the number of
// rows, every direction above the tolerance still carries information, and the projections
// simply leave out the others. An input with a line spectrum (a sum of about r/2 sinusoids):
// the rank stays r however many rows, and a model has 2n + 1 parameters (n without D) to be
// determined by r numbers, so order n needs r >= 2n + 1. The two are told apart by the rank at
// 4i rows. Throws when the order cannot be supported; otherwise one warning.
void CheckExcitation(const internal::AffineSignal& u, const MatrixXd& Guu,
                     const SubspaceOptions& options, IdentifyResult* result) {
  const int rows = static_cast<int>(Guu.rows());
  double condition = 0;
  const int r = NumericalRank(Guu, options.rank_tolerance, &condition);
  result->input_rank = r;
  result->input_pe_order = 0;
  if (r == rows) return;
  const Index cols4 = u.size - 2 * rows + 1;
  int r4 = rows;  // too short a record for 4i rows: take the rank as growing
  if (cols4 >= 2 * rows) {
    const MatrixXd G4 = internal::HankelGram(u, u, 2 * rows, cols4, true) *
                        (1.0 / static_cast<double>(cols4));
    r4 = NumericalRank(G4, options.rank_tolerance);
  }
  const std::string tol = "relative tolerance " + Str(options.rank_tolerance) +
                          " on its eigenvalues";
  const int n = options.order;
  if (r4 <= r + 1) {
    // Saturated: a line spectrum of about r / 2 sinusoids (or a constant).
    const int max_order = options.estimate_d ? (r - 1) / 2 : r / 2;
    result->input_pe_order = r;
    const std::string what =
        "its Hankel matrix has numerical rank " + std::to_string(r) + " at " +
        std::to_string(rows) + " rows and " + std::to_string(r4) + " at " +
        std::to_string(2 * rows) + " (" + tol + "), as a sum of " + std::to_string((r + 1) / 2) +
        " sinusoid(s) has; a model of order n has " + (options.estimate_d ? "2n + 1" : "2n") +
        " parameters, so the record supports order " + std::to_string(max_order) + " at most";
    if (std::max(n, 1) > max_order) {
      throw std::invalid_argument(
          "the input is not persistently exciting enough for order " +
          std::to_string(std::max(n, 1)) + ": " + what +
          (max_order >= 1 ? " (give 'order' " + std::to_string(max_order) + " or less" : " (none") +
          ", or excite more frequencies: white noise, a sweep, a multisine with more lines)");
    }
    result->warnings.push_back("the input is persistently exciting of order " +
                               std::to_string(r) + " only: " + what + "; identified on its " +
                               std::to_string(r) + " significant directions");
    return;
  }
  const int full = r / 2;
  result->warnings.push_back(
      "the input's " + std::to_string(rows) + "-row Hankel matrix has numerical rank " +
      std::to_string(r) + " (" + std::to_string(r4) + " at " + std::to_string(2 * rows) +
      " rows; " + tol + ", condition " + Str(condition) +
      "): a band-limited or coloured input, full rank up to horizon " + std::to_string(full) +
      " (order " + std::to_string(std::max(full - 1, 0)) + "); identified at horizon " +
      std::to_string(rows / 2) + " on its " + std::to_string(r) + " significant directions");
}

// What every weighting needs from the data z = [U_f; W_p; Y_f] (blocks of i, 2i and i rows; all
// scaled by 1/j), in the LQ notation z = L Q of [VanOverschee1996], Section 4.3 (L21, L31: the
// parts of W_p and Y_f along U_f; L22, L32: along W_p Pi_{U_f^perp}):
//  - T (rf x 3i) with T^T T = [L21; L31] [L21; L31]^T, the part of [W_p; Y_f] along U_f (rf:
//    the numerical rank of U_f); T.leftCols(2i)^T is L21 in those coordinates;
//  - the significant directions of L22 L22^T = S_ww (variances above rank_tolerance times the
//    largest): their left vectors Vr (2i x r) and 1 / (their singular values), inv_sqrt;
//  - L32 in the same coordinates (i x r): L32 L22^+ = L32 diag(inv_sqrt) Vr^T;
//  - for CVA, the eigenvectors Eyy and eigenvalues lam_yy of S_yy = L32 L32^T + L33 L33^T.
struct ProjectionFactors {
  MatrixXd T, Vr, L32, Eyy;
  VectorXd inv_sqrt, lam_yy;
  std::string error;  ///< non-empty: the numerical failure
};

// The significant columns of a symmetric square root: from eigenvalues `lam` and vectors `V` of
// S_ww (Gram path) or from the singular values and vectors of L22 (LQ path, lam = sigma^2).
void KeepSignificant(const VectorXd& lam, const MatrixXd& left, const MatrixXd& l32_basis,
                     const MatrixXd& syw_or_l32, bool from_gram, double tol,
                     ProjectionFactors* f) {
  const double wmax = lam.maxCoeff();
  std::vector<Index> keep;
  for (Index k = 0; k < lam.size(); ++k)
    if (lam(k) > tol * wmax) keep.push_back(k);
  const Index r = static_cast<Index>(keep.size());
  f->Vr.resize(left.rows(), r);
  f->inv_sqrt.resize(r);
  MatrixXd basis(l32_basis.rows(), r);
  for (Index k = 0; k < r; ++k) {
    f->Vr.col(k) = left.col(keep[k]);
    f->inv_sqrt(k) = 1.0 / std::sqrt(lam(keep[k]));
    basis.col(k) = l32_basis.col(keep[k]);
  }
  // Gram: L32 = S_yw V_r Lambda_r^{-1/2}. LQ: L32 V_w,r (V_w: right singular vectors of L22).
  f->L32 = from_gram ? MatrixXd(syw_or_l32 * f->Vr * f->inv_sqrt.asDiagonal())
                     : MatrixXd(syw_or_l32 * basis);
}

// Gram path: G is the Gram matrix of z (scaled by 1/j). A full-rank input: T = L11^{-1} G_f,rest
// with the Cholesky factor L11 of G_ff; else the pseudo-inverse on the significant eigenvectors
// of G_ff (T = Lambda_r^{-1/2} V_r^T G_f,rest). Then the Schur complement
// S = G_rest - T^T T = [L22 0; L32 L33] [L22 0; L32 L33]^T and symmetric square roots.
ProjectionFactors FactorsFromGram(const MatrixXd& G, int i, bool full_rank_input, bool cva,
                                  double tol) {
  ProjectionFactors f;
  MatrixXd& T = f.T;
  if (full_rank_input) {
    Eigen::LLT<MatrixXd> l11(G.topLeftCorner(i, i));
    if (l11.info() != Eigen::Success) {
      f.error = "Cholesky factorisation of the future-input covariance failed";
      return f;
    }
    T = l11.matrixL().solve(G.topRightCorner(i, 3 * i));
  } else {
    const MatrixXd Gff = G.topLeftCorner(i, i);  // a MatrixXd: the extern instantiation
    Eigen::SelfAdjointEigenSolver<MatrixXd> eff(Gff);
    if (eff.info() != Eigen::Success) {
      f.error = "eigen-decomposition of the future-input covariance did not converge";
      return f;
    }
    const double fmax = eff.eigenvalues().maxCoeff();
    std::vector<Index> kept;
    for (Index k = 0; k < i; ++k)
      if (eff.eigenvalues()(k) > tol * fmax) kept.push_back(k);
    T.resize(static_cast<Index>(kept.size()), 3 * i);
    for (size_t k = 0; k < kept.size(); ++k) {
      T.row(static_cast<Index>(k)) = eff.eigenvectors().col(kept[k]).transpose() *
                                     G.topRightCorner(i, 3 * i) /
                                     std::sqrt(eff.eigenvalues()(kept[k]));
    }
  }
  const MatrixXd S = G.bottomRightCorner(3 * i, 3 * i) - T.transpose() * T;
  const MatrixXd Sww = S.topLeftCorner(2 * i, 2 * i);
  const MatrixXd Syw = S.bottomLeftCorner(i, 2 * i);
  // Symmetric square root of S_ww restricted to its numerical range: L22 = V_r Lambda_r^{1/2};
  // then L32 = S_yw V_r Lambda_r^{-1/2}.
  Eigen::SelfAdjointEigenSolver<MatrixXd> eww(Sww);
  if (eww.info() != Eigen::Success) {
    f.error = "eigen-decomposition of the past-data covariance did not converge";
    return f;
  }
  KeepSignificant(eww.eigenvalues(), eww.eigenvectors(), eww.eigenvectors(), Syw, true, tol, &f);
  if (cva) {
    const MatrixXd Syy = S.bottomRightCorner(i, i);
    Eigen::SelfAdjointEigenSolver<MatrixXd> eyy(Syy);
    if (eyy.info() != Eigen::Success) {
      f.error = "eigen-decomposition of the future-output covariance did not converge";
      return f;
    }
    f.Eyy = eyy.eigenvectors();
    f.lam_yy = eyy.eigenvalues();
  }
  return f;
}

// The upper-triangular R of the Householder QR of [top; rows], m columns (top: m x m or empty).
MatrixXd TriangularFactor(Eigen::HouseholderQR<MatrixXd>* qr, const MatrixXd& stacked) {
  qr->compute(stacked);
  const Index m = stacked.cols();
  MatrixXd R = MatrixXd::Zero(m, m);
  const Index rows = std::min(stacked.rows(), m);
  R.topRows(rows) = qr->matrixQR().topRows(rows).triangularView<Eigen::Upper>();
  return R;
}

// LQ path: L of z = L Q (scaled by 1/sqrt(j)), from the QR z^T = Q^T L^T accumulated over blocks
// of kLqBlock columns of z (TSQR: R_new = R of [R_old; next block of z^T]), so that the memory
// stays O(kLqBlock 4i) whatever N. Then everything from factors of L, never from L L^T:
//  - U_f's numerical rank from the SVD L11 = U1 S1 V1^T; full: T = [L21; L31]^T. Rank r < i: the
//    row space of U_f is V1_r in Q's coordinates, T = V1_r^T [L21; L31]^T, and the rest of the
//    first i coordinates, [L21; L31] V1_n, belongs to the complement: [L21; L31] V1_n and the
//    lower-right 3i x 3i block of L are re-triangularised by one more QR.
//  - L22 = U_w S_w V_w^T (SVD): Vr = U_w,r, inv_sqrt = 1 / S_w,r, L32 V_w,r.
//  - CVA: the SVD of the block row [L32 L33] gives S_yy's eigenvectors and (squared) values.
constexpr Index kLqBlock = 4096;

ProjectionFactors FactorsFromLq(const VectorXd& u, const VectorXd& y, int i, Index j, bool cva,
                                double tol) {
  ProjectionFactors f;
  const Index m = 4 * i;
  const Index block = std::max<Index>(kLqBlock, 2 * m);
  Eigen::HouseholderQR<MatrixXd> qr;
  MatrixXd R, W;
  for (Index k0 = 0; k0 < j; k0 += block) {
    const Index b = std::min(block, j - k0);
    const Index top = k0 == 0 ? 0 : m;
    W.resize(top + b, m);
    if (top) W.topRows(m) = R;
    for (int r = 0; r < i; ++r) {
      W.col(r).tail(b) = u.segment(k0 + i + r, b);          // U_f
      W.col(i + r).tail(b) = u.segment(k0 + r, b);          // U_p
      W.col(2 * i + r).tail(b) = y.segment(k0 + r, b);      // Y_p
      W.col(3 * i + r).tail(b) = y.segment(k0 + i + r, b);  // Y_f
    }
    R = TriangularFactor(&qr, W);
  }
  const MatrixXd L = R.transpose() * (1.0 / std::sqrt(static_cast<double>(j)));
  const MatrixXd X = L.bottomLeftCorner(3 * i, i);  // [L21; L31]

  Eigen::BDCSVD<MatrixXd> s11(L.topLeftCorner(i, i), Eigen::ComputeThinU | Eigen::ComputeThinV);
  if (s11.info() != Eigen::Success) {
    f.error = "SVD of the future-input factor did not converge";
    return f;
  }
  const VectorXd& sig1 = s11.singularValues();  // descending
  Index r1 = 0;
  while (r1 < i && sig1(r1) * sig1(r1) > tol * sig1(0) * sig1(0)) ++r1;
  MatrixXd Lr;  // [L22 0; L32 L33], 3i x 3i lower triangular
  if (r1 == i) {
    f.T = X.transpose();
    Lr = L.bottomRightCorner(3 * i, 3 * i);
  } else {
    const MatrixXd& V1 = s11.matrixV();
    f.T = V1.leftCols(r1).transpose() * X.transpose();
    MatrixXd P(4 * i - r1, 3 * i);  // [X V1_n, L_rest]^T
    P.topRows(i - r1) = (X * V1.rightCols(i - r1)).transpose();
    P.bottomRows(3 * i) = L.bottomRightCorner(3 * i, 3 * i).transpose();
    Lr = TriangularFactor(&qr, P).transpose();
  }

  Eigen::BDCSVD<MatrixXd> s22(Lr.topLeftCorner(2 * i, 2 * i),
                              Eigen::ComputeThinU | Eigen::ComputeThinV);
  if (s22.info() != Eigen::Success) {
    f.error = "SVD of the past-data factor did not converge";
    return f;
  }
  KeepSignificant(s22.singularValues().cwiseAbs2(), s22.matrixU(), s22.matrixV(),
                  Lr.bottomLeftCorner(i, 2 * i), false, tol, &f);
  if (cva) {
    Eigen::BDCSVD<MatrixXd> syy(Lr.bottomRows(i), Eigen::ComputeThinU);
    if (syy.info() != Eigen::Success) {
      f.error = "SVD of the future-output factor did not converge";
      return f;
    }
    f.Eyy = syy.matrixU();
    f.lam_yy = syy.singularValues().cwiseAbs2();
  }
  return f;
}

}  // namespace

namespace {

// Everything the identification computes before it chooses the order: the checked, scaled and
// detrended record, the excitation analysis and the SVD of the weighted projection. One of
// these serves every order of a scan (IdentifySubspaceOrders).
struct Projection {
  IdentifyResult base;  // status, warnings of the record, horizon, ranks, singular values
  // u / s_u and y / s_y, means removed when detrending: views of the caller's vectors, which
  // must outlive the projection (no copies of the record: internal/affine_signal.h).
  internal::AffineSignal u, y;
  double su = 1, sy = 1;
  int i = 0;
  MatrixXd U;        // left singular vectors of the weighted projection
  MatrixXd W1inv;    // W_1^{-1} (empty: identity)
  MatrixXd L32;      // MOESP's matrix, for CVA's fallback on noise-free data
  MatrixXd U_moesp;  // its SVD, computed when first needed
  VectorXd s_moesp;
};

void Fail(IdentifyResult* r, const std::string& message) {
  r->status = IdentifyStatus::kNumericalFailure;
  r->message = message;
}

// The record's checks, the Gram matrix, the conditional covariances and the SVD; on a
// numerical failure p->base carries the status. `options.order` is the largest order that will
// be asked for (it sets the default horizon and the excitation check).
void Project(const VectorXd& u_in, const VectorXd& y_in, const SubspaceOptions& options,
             Projection* p) {
  if (u_in.size() != y_in.size()) {
    throw std::invalid_argument("IdentifySubspace: u has " + std::to_string(u_in.size()) +
                                " samples and y " + std::to_string(y_in.size()));
  }
  if (!u_in.allFinite() || !y_in.allFinite()) {
    throw std::invalid_argument("IdentifySubspace: u and y must be finite");
  }
  const Index N = u_in.size();
  const int i0 =
      options.horizon > 0 ? options.horizon : DefaultHorizon(options.order, u_in.size());
  if (options.order > 0 && i0 <= options.order) {
    throw std::invalid_argument("horizon " + std::to_string(i0) + " must exceed the order " +
                                std::to_string(options.order));
  }
  const Index needed = 2 * i0 - 1 + kColumnsPerRow * 4 * i0;
  if (N < needed) {
    throw std::invalid_argument("the record has " + std::to_string(N) + " samples; order " +
                                std::to_string(options.order) + " with horizon " +
                                std::to_string(i0) + " needs at least " + std::to_string(needed) +
                                " (record longer data or give a smaller 'order'/'horizon')");
  }

  CheckDynamicRange(u_in, "u");
  CheckDynamicRange(y_in, "y");
  // Identify on u / s_u and y / s_y (powers of two: exact), whatever the record's scale; the
  // model is scaled back at the end (data_scale.h).
  p->su = PowerOfTwoScale(u_in);
  p->sy = PowerOfTwoScale(y_in);
  p->u = internal::AffineSignal::Scaled(u_in, p->su, options.detrend);
  p->y = internal::AffineSignal::Scaled(y_in, p->sy, options.detrend);
  const internal::AffineSignal& u = p->u;
  const internal::AffineSignal& y = p->y;
  double u_scale = 0, u_squares = 0;
  for (Index k = 0; k < N; ++k) {
    const double v = u(k);
    u_scale = std::max(u_scale, std::abs(v));
    u_squares += v * v;
  }
  if (!(u_scale > 0) || u_squares <= 1e-24 * static_cast<double>(N) * u_scale * u_scale) {
    throw std::invalid_argument(
        "the input is constant: it is not persistently exciting (record the response to white "
        "noise or another broadband input)");
  }

  IdentifyResult& result = p->base;
  const int i = i0;
  p->i = i;
  const Index j = N - 2 * i + 1;
  const double inv_j = 1.0 / static_cast<double>(j);
  const MatrixXd Guu = internal::HankelGram(u, u, 2 * i, j, true) * inv_j;
  CheckExcitation(u, Guu, options, &result);
  result.horizon = i;
  result.samples = N;

  result.projection = options.projection == SubspaceProjection::kAuto
                          ? AutoProjection(static_cast<long>(N), i)
                          : options.projection;
  const bool cva = options.weighting == SubspaceWeighting::kCva;
  ProjectionFactors pf;
  if (result.projection == SubspaceProjection::kLq) {
    // The LQ path is for short records (AutoProjection): it reads the scaled record as vectors.
    VectorXd uv(N), yv(N);
    u.CopyTo(0, N, uv.data());
    y.CopyTo(0, N, yv.data());
    pf = FactorsFromLq(uv, yv, i, j, cva, options.rank_tolerance);
  } else {
    // Gram matrix of [U; Y] (each 2i rows: past then future), scaled by 1/j; Guu is above.
    const MatrixXd Gyy = internal::HankelGram(y, y, 2 * i, j, true) * inv_j;
    const MatrixXd Guy = internal::HankelGram(u, y, 2 * i, j, false) * inv_j;

    // Reorder to z = [U_f; U_p; Y_p; Y_f] = [U_f; W_p; Y_f].
    const Index m4 = 4 * i;
    // G(a, b) = full(perm(a), perm(b)) for full = [Guu, Guy; Guy^T, Gyy], with perm swapping
    // U_f and U_p; written block by block from Guu, Guy, Gyy (no copy of full), column by
    // column (all the matrices are column-major).
    MatrixXd G(m4, m4);
    {
      const Index h = 2 * i;
      std::vector<Index> perm(h);
      for (int r = 0; r < i; ++r) {
        perm[r] = i + r;  // U_f
        perm[i + r] = r;  // U_p
      }
      for (Index b = 0; b < h; ++b) {
        for (Index a = 0; a < h; ++a) G(a, b) = Guu(perm[a], perm[b]);
        for (Index a = 0; a < h; ++a) G(h + a, b) = Guy(perm[b], a);  // Guy^T
      }
      for (Index b = 0; b < h; ++b) {
        for (Index a = 0; a < h; ++a) G(a, h + b) = Guy(perm[a], b);
        G.col(h + b).tail(h) = Gyy.col(b);
      }
    }
    pf = FactorsFromGram(G, i, result.input_rank == 2 * i, cva, options.rank_tolerance);
  }
  if (!pf.error.empty()) return Fail(&result, pf.error);
  const MatrixXd& T = pf.T;
  const Index rf = T.rows();
  const MatrixXd& Vr = pf.Vr;
  const VectorXd& inv_sqrt = pf.inv_sqrt;
  const Index r = Vr.cols();
  p->L32 = pf.L32;
  const MatrixXd& L32 = p->L32;

  // The weighted matrix whose SVD gives Gamma_i; W1inv is W_1^{-1} (empty: identity).
  MatrixXd M;
  p->W1inv.resize(0, 0);
  switch (options.weighting) {
    case SubspaceWeighting::kMoesp:
      M = L32;
      break;
    case SubspaceWeighting::kN4sid: {
      // O_i = L32 L22^+ W_p = L32 L22^+ L21 Q1 + L32 Q2: the SVD of [L32 L22^+ L21, L32].
      const MatrixXd L21 = T.leftCols(2 * i).transpose();  // (2i x rf)
      M.resize(i, rf + r);
      M.leftCols(rf) = L32 * inv_sqrt.asDiagonal() * Vr.transpose() * L21;
      M.rightCols(r) = L32;
      break;
    }
    case SubspaceWeighting::kCva: {
      if (pf.Eyy.cols() != i) {
        return Fail(&result,
                    "eigen-decomposition of the future-output covariance did not converge");
      }
      const double ymax = pf.lam_yy.maxCoeff();
      VectorXd w(i), winv(i);
      for (Index k = 0; k < i; ++k) {
        const double lam = pf.lam_yy(k);
        const bool ok = lam > options.rank_tolerance * ymax;
        w(k) = ok ? 1.0 / std::sqrt(lam) : 0.0;
        winv(k) = ok ? std::sqrt(lam) : 0.0;
      }
      const MatrixXd& E = pf.Eyy;
      M = E * w.asDiagonal() * (E.transpose() * L32);
      p->W1inv = E * winv.asDiagonal() * E.transpose();
      break;
    }
  }
  Eigen::BDCSVD<MatrixXd> svd(M, Eigen::ComputeThinU);
  if (svd.info() != Eigen::Success) {
    return Fail(&result, "SVD of the weighted projection did not converge");
  }
  result.singular_values = svd.singularValues();
  p->U = svd.matrixU();
}

// The model of order n from a projection: Gamma_i, A and C by shift invariance, B, D (and x0)
// by least squares, stabilised when asked. Starts from a copy of p->base.
IdentifyResult ModelOfOrder(Projection* p, int n, double fs, const SubspaceOptions& options) {
  IdentifyResult result = p->base;
  result.order = n;
  const int i = p->i;
  const MatrixXd* U = &p->U;
  const MatrixXd* W1inv = &p->W1inv;
  // CVA's singular values are canonical correlations (at most 1); on (nearly) noise-free data
  // every deterministic direction has correlation 1, and a cut that drops one of them picks an
  // arbitrary subspace. MOESP's values carry the energy that orders those directions.
  // (Noise-free data give 1 - 1e-8 and closer; at 30 dB SNR the value at the cut of an order-48
  // model is about 0.017.)
  constexpr double kDeterministic = 1e-6;
  const MatrixXd identity;  // empty: W_1 = I
  if (options.weighting == SubspaceWeighting::kCva && n < result.singular_values.size() &&
      result.singular_values(n) >= 1.0 - kDeterministic) {
    if (p->U_moesp.size() == 0) {
      Eigen::BDCSVD<MatrixXd> svd(p->L32, Eigen::ComputeThinU);
      if (svd.info() != Eigen::Success) {
        Fail(&result, "SVD of the weighted projection did not converge");
        return result;
      }
      p->U_moesp = svd.matrixU();
      p->s_moesp = svd.singularValues();
    }
    U = &p->U_moesp;
    W1inv = &identity;
    result.warnings.push_back(
        "CVA canonical correlation " + std::to_string(n + 1) + " is 1 to within 1e-6 (noise-free "
        "data?), so order " + std::to_string(n) + " drops a deterministic direction: used MOESP "
        "weighting instead");
    result.singular_values = p->s_moesp;
  }
  const VectorXd& s = result.singular_values;
  if (!(s(n - 1) > options.rank_tolerance * s(0))) {
    int rank = 0;
    while (rank < s.size() && s(rank) > options.rank_tolerance * s(0)) ++rank;
    result.warnings.push_back("order " + std::to_string(n) + " exceeds the numerical rank " +
                              std::to_string(rank) +
                              " of the data: the extra states are not determined by it");
  }

  // Extended observability matrix and the shift-invariance least squares for A.
  MatrixXd Gamma = U->leftCols(n) * s.head(n).cwiseSqrt().asDiagonal();
  if (W1inv->size()) Gamma = *W1inv * Gamma;
  Eigen::RowVectorXd C = Gamma.row(0);
  MatrixXd A = Gamma.topRows(i - 1).completeOrthogonalDecomposition().solve(Gamma.bottomRows(i - 1));
  if (!A.allFinite()) {
    Fail(&result, "the state matrix from the observability matrix is not finite");
    return result;
  }

  Eigen::VectorXcd poles = Eigen::EigenSolver<MatrixXd>(A, false).eigenvalues();
  result.max_pole_radius_before = poles.cwiseAbs().maxCoeff();
  const bool unstable = result.max_pole_radius_before >= options.max_pole_radius;
  InputMatricesOptions bd;
  bd.estimate_d = options.estimate_d;
  bd.estimate_x0 = options.estimate_x0;
  // Distinct poles (always, in practice, for noisy data): B, D by the O(n)-per-sample modal
  // fit. Nearly coincident poles (a Jordan block the modal form cannot hold): the general fit
  // in real Schur coordinates, O(n^2) per sample.
  constexpr double kMinSeparation = 1e-6;
  if (MinimumPoleSeparation(poles) > kMinSeparation) {
    if (options.stabilize && unstable) {
      result.reflected_poles = ReflectPoles(poles, options.max_pole_radius);
    }
    const ModalFitResult fit = internal::FitWithFixedPoles(poles, p->u, p->y, bd);
    result.rms_residual = fit.rms_residual;
    result.model = fit.model;
    result.x0 = fit.x0;
  } else {
    if (options.stabilize && unstable) {
      const StabilizeResult st = StabilizeByReflection(A, options.max_pole_radius);
      A = st.A;
      C = C * st.U;
      result.reflected_poles = st.reflected;
    }
    // (Rare: nearly coincident poles. This path copies the record.)
    VectorXd uc(p->u.size), yc(p->y.size);
    p->u.CopyTo(0, p->u.size, uc.data());
    p->y.CopyTo(0, p->y.size, yc.data());
    const InputMatricesResult fit = EstimateInputMatrices(A, C, uc, yc, bd);
    result.rms_residual = fit.rms_residual;
    result.model.A = std::move(A);
    result.model.B = fit.B;
    result.model.C = std::move(C);
    result.model.D = fit.D;
    result.x0 = fit.x0;
  }
  result.model.sample_rate_hz = fs;
  UnscaleModel(p->su, p->sy, &result.model, &result.x0);
  result.rms_residual *= p->sy;
  if (result.reflected_poles > 0) {
    result.stabilized = true;
    result.warnings.push_back(
        "the estimate had " + std::to_string(result.reflected_poles) + " pole(s) on or outside " +
        "the unit circle (largest radius " + Str(result.max_pole_radius_before) +
        "): reflected inside (p -> 1/conj(p)) and B, D re-fitted; 'stabilize' off keeps them");
  }
  if (!result.model.B.allFinite() || !result.model.C.allFinite() ||
      !std::isfinite(result.model.D)) {
    Fail(&result, "the least-squares fit of B and D is not finite");
  }
  return result;
}

void CheckSampleRate(double fs) {
  if (!(fs > 0) || !std::isfinite(fs)) {
    throw std::invalid_argument("IdentifySubspace: sample rate must be positive");
  }
}

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The common summary of a result (sysid/summary.h) from its status, message, warnings, seconds.
IdentifyResult Summarized(IdentifyResult r) {
  r.summary = MakeSummary(
      r.status == IdentifyStatus::kSuccess ? SummaryStatus::kOk : SummaryStatus::kFailed, r.message,
      r.warnings, r.seconds);
  return r;
}

}  // namespace

IdentifyResult IdentifySubspace(const VectorXd& u_in, const VectorXd& y_in, double fs,
                                const SubspaceOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string err = options.Validate(); !err.empty()) {
    throw std::invalid_argument("IdentifySubspace: " + err);
  }
  CheckSampleRate(fs);
  Projection p;
  Project(u_in, y_in, options, &p);
  if (p.base.status != IdentifyStatus::kSuccess) return Summarized(p.base);
  // --order auto searches the orders the input supports (all below i, for an input whose
  // Hankel matrix does not saturate).
  const int i = p.i;
  const int pe = p.base.input_pe_order;
  const int max_auto =
      pe > 0 ? std::max(1, std::min(i - 1, options.estimate_d ? (pe - 1) / 2 : pe / 2)) : i - 1;
  const int n =
      options.order > 0 ? options.order : OrderFromLargestGap(p.base.singular_values, max_auto);
  IdentifyResult result = ModelOfOrder(&p, n, fs, options);
  if (result.status == IdentifyStatus::kSuccess) result.seconds = SecondsSince(t0);
  return Summarized(std::move(result));
}

std::vector<IdentifyResult> IdentifySubspaceOrders(const VectorXd& u, const VectorXd& y, double fs,
                                                   const SubspaceOptions& options, int min_order,
                                                   int max_order) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(min_order >= 1 && min_order <= max_order)) {
    throw std::invalid_argument("IdentifySubspaceOrders: the orders " + std::to_string(min_order) +
                                ".." + std::to_string(max_order) +
                                " are not a range 1 <= min <= max");
  }
  SubspaceOptions opt = options;
  opt.order = max_order;
  if (const std::string err = opt.Validate(); !err.empty()) {
    throw std::invalid_argument("IdentifySubspaceOrders: " + err);
  }
  CheckSampleRate(fs);
  Projection p;
  Project(u, y, opt, &p);
  if (p.base.status != IdentifyStatus::kSuccess) return {Summarized(p.base)};
  const double shared = SecondsSince(t0);
  std::vector<IdentifyResult> results;
  results.reserve(static_cast<size_t>(max_order - min_order + 1));
  for (int n = min_order; n <= max_order; ++n) {
    const auto t1 = std::chrono::steady_clock::now();
    results.push_back(ModelOfOrder(&p, n, fs, opt));
    results.back().seconds = shared + SecondsSince(t1);
    results.back() = Summarized(std::move(results.back()));
  }
  return results;
}

double MinimumDescriptionLength(double rss, long samples, int parameters) {
  if (samples < 1 || parameters < 0 || !(rss >= 0)) {
    throw std::invalid_argument(
        "MinimumDescriptionLength: needs rss >= 0, samples >= 1 and "
        "parameters >= 0");
  }
  const double N = static_cast<double>(samples);
  if (rss == 0) return -INFINITY;
  return N * std::log(rss / N) + parameters * std::log(N);
}

int FittedParameters(int order, const SubspaceOptions& options) {
  return 2 * order + (options.estimate_d ? 1 : 0) + (options.estimate_x0 ? order : 0);
}

}  // namespace sysid
