#include "sysid/subspace.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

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
  switch (w) {
    case SubspaceWeighting::kN4sid:
      return "n4sid";
    case SubspaceWeighting::kMoesp:
      return "moesp";
    case SubspaceWeighting::kCva:
      return "cva";
  }
  return "?";
}

std::string SubspaceOptions::Validate() const {
  if (order < 0) return "order is " + std::to_string(order) + ", must be >= 1 (or 0 for auto)";
  if (horizon < 0) return "horizon is " + std::to_string(horizon) + ", must be >= 2";
  if (horizon > 0 && horizon < 2) return "horizon must be at least 2";
  if (order > 0 && horizon > 0 && horizon <= order) {
    return "horizon " + std::to_string(horizon) + " must exceed the order " +
           std::to_string(order) + " (give --horizon " + std::to_string(order + 1) +
           " or more)";
  }
  if (!(max_pole_radius > 0 && max_pole_radius <= 1)) return "max_pole_radius must be in (0, 1]";
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return "rank_tolerance must be in (0, 1)";
  return "";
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
          (max_order >= 1 ? " (give --order " + std::to_string(max_order) + " or less"
                          : " (none") +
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
    throw std::invalid_argument(
        "the record has " + std::to_string(N) + " samples; order " +
        std::to_string(options.order) + " with horizon " + std::to_string(i0) + " needs at least " +
        std::to_string(needed) + " (record longer data or give a smaller --order/--horizon)");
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

  // Gram matrix of [U; Y] (each 2i rows: past then future), scaled by 1/j; Guu is above.
  const MatrixXd Gyy = internal::HankelGram(y, y, 2 * i, j, true) * inv_j;
  const MatrixXd Guy = internal::HankelGram(u, y, 2 * i, j, false) * inv_j;

  // Reorder to z = [U_f; U_p; Y_p; Y_f] = [U_f; W_p; Y_f].
  const Index m4 = 4 * i;
  MatrixXd G(m4, m4);
  {
    MatrixXd full(m4, m4);
    full.topLeftCorner(2 * i, 2 * i) = Guu;
    full.topRightCorner(2 * i, 2 * i) = Guy;
    full.bottomLeftCorner(2 * i, 2 * i) = Guy.transpose();
    full.bottomRightCorner(2 * i, 2 * i) = Gyy;
    std::vector<Index> perm(m4);
    for (int r = 0; r < i; ++r) {
      perm[r] = i + r;              // U_f
      perm[i + r] = r;              // U_p
      perm[2 * i + r] = 2 * i + r;  // Y_p
      perm[3 * i + r] = 3 * i + r;  // Y_f
    }
    for (Index a = 0; a < m4; ++a)
      for (Index b = 0; b < m4; ++b) G(a, b) = full(perm[a], perm[b]);
  }

  // Condition on U_f: the Schur complement S = G_rest - G_rest,f G_ff^+ G_f,rest is the Gram
  // of [W_p; Y_f] Pi_{U_f^perp}; T (T^T T = G_rest,f G_ff^+ G_f,rest) gives L21, L31 of the LQ
  // factor. A full-rank input: T = L11^{-1} G_f,rest with the Cholesky factor L11; else the
  // pseudo-inverse on the significant eigenvectors of G_ff (T = Lambda_r^{-1/2} V_r^T G_f,rest).
  MatrixXd T;
  if (result.input_rank == 2 * i) {
    Eigen::LLT<MatrixXd> l11(G.topLeftCorner(i, i));
    if (l11.info() != Eigen::Success) {
      return Fail(&result, "Cholesky factorisation of the future-input covariance failed");
    }
    T = l11.matrixL().solve(G.topRightCorner(i, 3 * i));
  } else {
    Eigen::SelfAdjointEigenSolver<MatrixXd> eff(G.topLeftCorner(i, i));
    if (eff.info() != Eigen::Success) {
      return Fail(&result, "eigen-decomposition of the future-input covariance did not converge");
    }
    const double fmax = eff.eigenvalues().maxCoeff();
    std::vector<Index> kept;
    for (Index k = 0; k < i; ++k)
      if (eff.eigenvalues()(k) > options.rank_tolerance * fmax) kept.push_back(k);
    T.resize(static_cast<Index>(kept.size()), 3 * i);
    for (size_t k = 0; k < kept.size(); ++k) {
      T.row(static_cast<Index>(k)) = eff.eigenvectors().col(kept[k]).transpose() *
                                     G.topRightCorner(i, 3 * i) /
                                     std::sqrt(eff.eigenvalues()(kept[k]));
    }
  }
  const Index rf = T.rows();
  const MatrixXd S = G.bottomRightCorner(3 * i, 3 * i) - T.transpose() * T;
  const MatrixXd Sww = S.topLeftCorner(2 * i, 2 * i);
  const MatrixXd Syw = S.bottomLeftCorner(i, 2 * i);
  const MatrixXd Syy = S.bottomRightCorner(i, i);

  // Symmetric square root of S_ww restricted to its numerical range: L22 = V_r Lambda_r^{1/2};
  // then L32 = S_yw V_r Lambda_r^{-1/2}.
  Eigen::SelfAdjointEigenSolver<MatrixXd> eww(Sww);
  if (eww.info() != Eigen::Success) {
    return Fail(&result, "eigen-decomposition of the past-data covariance did not converge");
  }
  const double wmax = eww.eigenvalues().maxCoeff();
  std::vector<Index> keep;
  for (Index k = 0; k < 2 * i; ++k)
    if (eww.eigenvalues()(k) > options.rank_tolerance * wmax) keep.push_back(k);
  const Index r = static_cast<Index>(keep.size());
  MatrixXd Vr(2 * i, r);
  VectorXd inv_sqrt(r);
  for (Index k = 0; k < r; ++k) {
    Vr.col(k) = eww.eigenvectors().col(keep[k]);
    inv_sqrt(k) = 1.0 / std::sqrt(eww.eigenvalues()(keep[k]));
  }
  p->L32 = Syw * Vr * inv_sqrt.asDiagonal();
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
      Eigen::SelfAdjointEigenSolver<MatrixXd> eyy(Syy);
      if (eyy.info() != Eigen::Success) {
        return Fail(&result,
                    "eigen-decomposition of the future-output covariance did not converge");
      }
      const double ymax = eyy.eigenvalues().maxCoeff();
      VectorXd w(i), winv(i);
      for (Index k = 0; k < i; ++k) {
        const double lam = eyy.eigenvalues()(k);
        const bool ok = lam > options.rank_tolerance * ymax;
        w(k) = ok ? 1.0 / std::sqrt(lam) : 0.0;
        winv(k) = ok ? std::sqrt(lam) : 0.0;
      }
      const MatrixXd& E = eyy.eigenvectors();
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
        "): reflected inside (p -> 1/conj(p)) and B, D re-fitted; --allow-unstable keeps them");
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
  if (p.base.status != IdentifyStatus::kSuccess) return p.base;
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
  return result;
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
  if (p.base.status != IdentifyStatus::kSuccess) return {p.base};
  const double shared = SecondsSince(t0);
  std::vector<IdentifyResult> results;
  results.reserve(static_cast<size_t>(max_order - min_order + 1));
  for (int n = min_order; n <= max_order; ++n) {
    const auto t1 = std::chrono::steady_clock::now();
    results.push_back(ModelOfOrder(&p, n, fs, opt));
    results.back().seconds = shared + SecondsSince(t1);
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
