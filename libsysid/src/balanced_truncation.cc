#include "sysid/balanced_truncation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <utility>

#include "internal/number_format.h"

namespace sysid {
namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

std::string Str(double v) { return internal::FormatG(v, 6); }

// Reorders the complex Schur form A = U T U^H so that the eigenvalues with `first(lambda)` come
// first, by swapping adjacent diagonal entries with Givens rotations (as LAPACK's ztrexc).
// Returns how many were moved to the front.
template <typename Pred>
Index ReorderSchur(MatrixXcd& T, MatrixXcd& U, Pred first) {
  const Index n = T.rows();
  Index placed = 0;
  for (Index k = 0; k < n; ++k) {
    if (!first(T(k, k))) continue;
    for (Index j = k; j > placed; --j) {
      // Swap T(j-1, j-1) and T(j, j): q1 = eigenvector of T(j, j) in the 2 x 2 block.
      const cd a = T(j - 1, j - 1), b = T(j - 1, j), d = T(j, j);
      cd c = b, s = d - a;
      const double norm = std::sqrt(std::norm(c) + std::norm(s));
      if (norm == 0.0) continue;  // equal eigenvalues, already in place
      c /= norm;
      s /= norm;
      Eigen::Matrix2cd Q;
      Q << c, -std::conj(s), s, std::conj(c);
      T.middleRows(j - 1, 2) = Q.adjoint() * T.middleRows(j - 1, 2);
      T.middleCols(j - 1, 2) = T.middleCols(j - 1, 2) * Q;
      U.middleCols(j - 1, 2) = U.middleCols(j - 1, 2) * Q;
      T(j, j - 1) = 0.0;
    }
    ++placed;
  }
  return placed;
}

// Real orthonormal basis of a conjugation-closed complex subspace spanned by the columns of W.
MatrixXd RealBasis(const MatrixXcd& W) {
  const Index n = W.rows(), k = W.cols();
  if (k == 0) return MatrixXd(n, 0);  // an empty part (no stable pole): no SVD of n x 0
  MatrixXd M(n, 2 * k);
  M << W.real(), W.imag();
  Eigen::JacobiSVD<MatrixXd> svd(M, Eigen::ComputeThinU);
  return svd.matrixU().leftCols(k);
}

// Butterworth 2nd-order section (bilinear transform with prewarping) with quality factor q:
// low-pass or high-pass, as a 2-state StateSpace.
StateSpace ButterworthSection(double fc, double fs, double q, bool high) {
  const double k = std::tan(M_PI * fc / fs);
  const double norm = 1.0 / (1.0 + k / q + k * k);
  double b0, b1, b2;
  if (high) {
    b0 = norm;
    b1 = -2.0 * norm;
    b2 = norm;
  } else {
    b0 = k * k * norm;
    b1 = 2.0 * b0;
    b2 = b0;
  }
  const double a1 = 2.0 * (k * k - 1.0) * norm, a2 = (1.0 - k / q + k * k) * norm;
  // Observable canonical form of (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
  StateSpace s;
  s.sample_rate_hz = fs;
  s.A.resize(2, 2);
  s.A << -a1, 1.0, -a2, 0.0;
  s.B.resize(2);
  s.B << b1 - a1 * b0, b2 - a2 * b0;
  s.C.resize(2);
  s.C << 1.0, 0.0;
  s.D = b0;
  return s;
}

}  // namespace

namespace {

// The squared Smith iteration for a factor L of P = sum_k A^k B B^T (A^k)^T, one doubling at a
// time: with Ak = A^(2^j), P_(j+1) = P_j + Ak P_j Ak^T, so [L, Ak L] is a factor of P_(j+1),
// compressed back to n x min(n, cols) columns by a QR factorisation: [L Ak L]^T = Q R, L = R^T.
// Stops when the next doubling adds less than kTol of the factor (in Frobenius norm): far below
// double precision of P = L L^T.
constexpr double kGramianTol = 1e-20;
constexpr int kMaxDoublings = 64;  // rho^(2^64) underflows for any rho < 1 - 1e-18

class GramianFactorIteration {
 public:
  // transposed: the iteration runs on Ak^T (the observability Gramian of (A, C) is the
  // controllability Gramian of (A^T, C^T), and (A^T)^(2^j) = (A^(2^j))^T).
  GramianFactorIteration(MatrixXd B, bool transposed) : L_(std::move(B)), transposed_(transposed) {}

  // One doubling with Ak = A^(2^j). Returns false once converged (or when Ak L is not finite,
  // converged() false then: the model is not stable).
  bool Step(const MatrixXd& Ak) {
    if (done_) return false;
    MatrixXd M;
    // After the first compression L = R^T is lower triangular; once square, only its lower
    // triangle is multiplied (half the flops of the product).
    if (lower_ && L_.rows() == L_.cols()) {
      M = transposed_ ? MatrixXd(Ak.transpose() * L_.triangularView<Eigen::Lower>())
                      : MatrixXd(Ak * L_.triangularView<Eigen::Lower>());
    } else {
      M = transposed_ ? MatrixXd(Ak.transpose() * L_) : MatrixXd(Ak * L_);
    }
    const double ln = L_.norm(), mn = M.norm();
    if (!std::isfinite(mn)) {
      done_ = true;
      return false;
    }
    if (mn <= kGramianTol * ln || ln == 0.0) {
      done_ = converged_ = true;
      return false;
    }
    const Index n = L_.rows();
    MatrixXd S(L_.cols() + M.cols(), n);
    S << L_.transpose(), M.transpose();
    Eigen::HouseholderQR<MatrixXd> qr(S);
    const Index k = std::min<Index>(S.rows(), n);
    L_ = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>().toDenseMatrix().transpose();
    lower_ = true;
    return true;
  }
  bool converged() const { return converged_; }
  bool failed() const { return done_ && !converged_; }
  const MatrixXd& factor() const { return L_; }

 private:
  MatrixXd L_;
  bool transposed_;
  bool lower_ = false;
  bool done_ = false;
  bool converged_ = false;
};

[[noreturn]] void ThrowNoGramian() {
  throw std::invalid_argument(
      "the Gramian does not exist: the model has poles on or outside the unit circle (reduce "
      "keeps those exactly; see ReduceModel)");
}

}  // namespace

MatrixXd ControllabilityGramianFactor(const MatrixXd& A, const MatrixXd& B) {
  const Index n = A.rows();
  if (A.cols() != n || B.rows() != n) {
    throw std::invalid_argument("ControllabilityGramianFactor: A must be n x n and B n x m");
  }
  if (n == 0) return MatrixXd(0, 0);
  GramianFactorIteration it(B, false);
  MatrixXd Ak = A;
  for (int j = 0; j < kMaxDoublings && it.Step(Ak); ++j) Ak = Ak * Ak;
  if (!it.converged()) ThrowNoGramian();
  return it.factor();
}

VectorXd HankelSingularValues(const StateSpace& sys) {
  // Both Gramian factors in one loop: the powers A^(2^j) are shared (a third of the work of
  // two separate iterations).
  const Index n = sys.order();
  if (n == 0) return VectorXd::Zero(0);
  GramianFactorIteration p(MatrixXd(sys.B), false), q(MatrixXd(sys.C.transpose()), true);
  MatrixXd Ak = sys.A;
  for (int j = 0; j < kMaxDoublings; ++j) {
    const bool more_p = p.Step(Ak), more_q = q.Step(Ak);
    if ((!more_p && !more_q) || p.failed() || q.failed()) break;
    Ak = Ak * Ak;
  }
  if (!p.converged() || !q.converged()) ThrowNoGramian();
  const MatrixXd& Lp = p.factor();
  const MatrixXd& Lq = q.factor();
  if (Lp.cols() == 0 || Lq.cols() == 0) return VectorXd::Zero(n);
  Eigen::JacobiSVD<MatrixXd> svd(Lq.transpose() * Lp);
  VectorXd s = VectorXd::Zero(n);
  s.head(svd.singularValues().size()) = svd.singularValues();
  return s;
}

AdditiveSplit SplitStableUnstable(const StateSpace& sys, double radius) {
  const Index n = sys.order();
  Eigen::ComplexSchur<MatrixXd> schur(sys.A);
  MatrixXcd T = schur.matrixT(), U = schur.matrixU();
  MatrixXcd T2 = T, U2 = U;
  auto stable = [radius](cd p) { return std::abs(p) < radius; };
  auto unstable = [radius](cd p) { return std::abs(p) >= radius; };
  const Index ns = ReorderSchur(T, U, stable);
  const Index nu = ReorderSchur(T2, U2, unstable);
  AdditiveSplit out;
  out.stable.sample_rate_hz = out.unstable.sample_rate_hz = sys.sample_rate_hz;
  if (nu == 0) {
    out.stable = sys;
    out.unstable.A.resize(0, 0);
    out.unstable.B.resize(0);
    out.unstable.C.resize(0);
    out.unstable.D = 0.0;
    return out;
  }
  MatrixXd W(n, n);
  W << RealBasis(U.leftCols(ns)), RealBasis(U2.leftCols(nu));
  Eigen::PartialPivLU<MatrixXd> lu(W);
  const MatrixXd At = lu.solve(sys.A * W);
  const VectorXd Bt = lu.solve(sys.B);
  const Eigen::RowVectorXd Ct = sys.C * W;
  out.stable.A = At.topLeftCorner(ns, ns);
  out.stable.B = Bt.head(ns);
  out.stable.C = Ct.head(ns);
  out.stable.D = sys.D;
  out.unstable.A = At.bottomRightCorner(nu, nu);
  out.unstable.B = Bt.tail(nu);
  out.unstable.C = Ct.tail(nu);
  out.unstable.D = 0.0;
  return out;
}

// Messages name the option fields in quotes ('order', 'band' for band_lo_hz:band_hi_hz), never a
// program's flags: flapkit maps the names to its flags (apps/flapkit/common.cc, FlagText).
std::string ReduceOptions::Validate() const {
  if (order < 1) return "'order' is " + std::to_string(order) + ", must be at least 1";
  const bool band = band_lo_hz != 0.0 || band_hi_hz != 0.0;
  if (band && (!(band_lo_hz > 0.0) || !(band_hi_hz > band_lo_hz))) {
    return "'band' " + Str(band_lo_hz) + ":" + Str(band_hi_hz) +
           " must satisfy 0 < LO < HI (in Hz)";
  }
  if (!(stability_radius > 0.0)) return "'stability_radius' must be positive";
  return "";
}

StateSpace BandPassFilter(double lo_hz, double hi_hz, double fs) {
  // 4th-order Butterworth = two sections with q = 1 / (2 cos(pi/8)) and 1 / (2 cos(3 pi/8)).
  const double q1 = 1.0 / (2.0 * std::cos(M_PI / 8.0)), q2 = 1.0 / (2.0 * std::cos(3 * M_PI / 8.0));
  StateSpace w = ButterworthSection(lo_hz, fs, q1, true);
  w = Series(w, ButterworthSection(lo_hz, fs, q2, true));
  w = Series(w, ButterworthSection(hi_hz, fs, q1, false));
  w = Series(w, ButterworthSection(hi_hz, fs, q2, false));
  return w;
}

namespace {

ReduceResult ReduceModelSteps(const StateSpace& sys, const ReduceOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string err = options.Validate(); !err.empty()) throw std::invalid_argument(err);
  sys.Validate();
  const bool weighted = options.band_lo_hz != 0.0 || options.band_hi_hz != 0.0;
  if (weighted && !(options.band_hi_hz < 0.5 * sys.sample_rate_hz)) {
    throw std::invalid_argument("'band' upper edge " + Str(options.band_hi_hz) +
                                " Hz must be below the Nyquist frequency " +
                                Str(0.5 * sys.sample_rate_hz) + " Hz");
  }
  const int n = sys.order();
  if (options.order >= n) {
    throw std::invalid_argument("'order' " + std::to_string(options.order) +
                                " must be below the model's " + std::to_string(n) + " states");
  }
  ReduceResult result;
  // The Schur reordering of the split is only needed when some pole is outside.
  AdditiveSplit split;
  if (sys.MaxPoleRadius() < options.stability_radius) {
    split.stable = sys;
    split.unstable.sample_rate_hz = sys.sample_rate_hz;
    split.unstable.A.resize(0, 0);
    split.unstable.B.resize(0);
    split.unstable.C.resize(0);
  } else {
    split = SplitStableUnstable(sys, options.stability_radius);
  }
  const int nu = split.unstable.order();
  result.unstable_states = nu;
  if (nu > 0) {
    if (nu == n) {
      throw std::invalid_argument(
          "'order' " + std::to_string(options.order) + " is below the " + std::to_string(nu) +
          " states of the model's unstable part: every pole is on or outside the unit circle, "
          "and reduce keeps those exactly, so this model cannot be reduced");
    }
    if (options.order < nu) {
      throw std::invalid_argument(
          "'order' " + std::to_string(options.order) + " is below the " + std::to_string(nu) +
          " states of the model's unstable part, which reduce keeps exactly (give 'order' " +
          std::to_string(nu) + " or more)");
    }
    result.warnings.push_back(std::to_string(nu) + " pole(s) on or outside the unit circle " +
                              "kept exactly; the stable part was reduced");
  }
  const StateSpace& G = split.stable;
  const int r = options.order - nu;
  const int ns = G.order();
  if (r == ns) {  // nothing to reduce in the stable part
    result.model = sys;
    result.hankel_singular_values = HankelSingularValues(G);
    return result;
  }

  const bool band = options.band_lo_hz != 0.0 || options.band_hi_hz != 0.0;
  MatrixXd Lp;
  if (band) {
    // Controllability Gramian of G driven through the band-pass W: the leading block of the
    // Gramian of the series W -> G (states of G first, so reorder: Series puts W's first).
    const StateSpace W = BandPassFilter(options.band_lo_hz, options.band_hi_hz, sys.sample_rate_hz);
    const StateSpace GW = Series(W, G);  // states: W (4), then G (ns)
    const MatrixXd Laug = ControllabilityGramianFactor(GW.A, GW.B);
    Lp = Laug.bottomRows(ns);
  } else {
    Lp = ControllabilityGramianFactor(G.A, G.B);
  }
  const MatrixXd Lq = ControllabilityGramianFactor(G.A.transpose(), G.C.transpose());
  Eigen::BDCSVD<MatrixXd> svd(Lq.transpose() * Lp, Eigen::ComputeFullU | Eigen::ComputeFullV);
  VectorXd hsv = VectorXd::Zero(ns);
  hsv.head(svd.singularValues().size()) = svd.singularValues();
  result.hankel_singular_values = hsv;
  if (r > 0 && !(hsv(r - 1) > 1e-14 * hsv(0))) {
    result.status = ReduceStatus::kNumericalFailure;
    result.message = "Hankel singular value " + std::to_string(r) + " is " + Str(hsv(r - 1)) +
                     ", numerically zero: the model's minimal order is below " +
                     std::to_string(options.order) + " (give a smaller 'order')";
    return result;
  }
  result.error_bound = band ? std::nan("") : 2.0 * hsv.tail(ns - r).sum();

  StateSpace red;
  red.sample_rate_hz = sys.sample_rate_hz;
  if (r > 0) {
    const MatrixXd U1 = svd.matrixU().leftCols(Lq.cols()).leftCols(r);
    const MatrixXd V1 = svd.matrixV().leftCols(Lp.cols()).leftCols(r);
    const VectorXd s_inv_sqrt = hsv.head(r).cwiseSqrt().cwiseInverse();
    const MatrixXd Tl = s_inv_sqrt.asDiagonal() * U1.transpose() * Lq.transpose();  // r x ns
    const MatrixXd Tr = Lp * V1 * s_inv_sqrt.asDiagonal();                         // ns x r
    if (options.method == ReductionMethod::kBalanced) {
      red.A = Tl * G.A * Tr;
      red.B = Tl * G.B;
      red.C = G.C * Tr;
      red.D = G.D;
    } else {
      // Singular perturbation: complete Tr to a similarity T = [Tr, N] with N spanning the null
      // space of Tl (T^{-1} then starts with the rows of Tl); the result does not depend on the
      // basis of the discarded states.
      Eigen::FullPivLU<MatrixXd> tl_lu(Tl);
      const MatrixXd N = tl_lu.kernel();
      MatrixXd T(ns, ns);
      T << Tr, N;
      Eigen::PartialPivLU<MatrixXd> tlu(T);
      const MatrixXd At = tlu.solve(G.A * T);
      const VectorXd Bt = tlu.solve(G.B);
      const Eigen::RowVectorXd Ct = G.C * T;
      const Index m = ns - r;
      const MatrixXd A11 = At.topLeftCorner(r, r), A12 = At.topRightCorner(r, m);
      const MatrixXd A21 = At.bottomLeftCorner(m, r), A22 = At.bottomRightCorner(m, m);
      Eigen::PartialPivLU<MatrixXd> lu(MatrixXd::Identity(m, m) - A22);
      const MatrixXd X = lu.solve(A21);             // (I - A22)^{-1} A21
      const VectorXd y = lu.solve(Bt.tail(m));      // (I - A22)^{-1} B2
      red.A = A11 + A12 * X;
      red.B = Bt.head(r) + A12 * y;
      red.C = Ct.head(r) + Ct.tail(m) * X;
      red.D = G.D + Ct.tail(m).dot(y);
    }
  } else {
    red.A.resize(0, 0);
    red.B.resize(0);
    red.C.resize(0);
    red.D = options.method == ReductionMethod::kMatchDc ? G.DcGain() : G.D;
  }
  result.model = nu > 0 ? Parallel(red, split.unstable) : red;
  result.model.sample_rate_hz = sys.sample_rate_hz;
  if (!result.model.A.allFinite() || !result.model.B.allFinite() || !result.model.C.allFinite()) {
    result.status = ReduceStatus::kNumericalFailure;
    result.message = "the reduced model is not finite";
    return result;
  }
  if (band && red.order() > 0 && red.MaxPoleRadius() >= 1.0) {
    result.warnings.push_back("the band-weighted reduced model is not stable");
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace

ReduceResult ReduceModel(const StateSpace& sys, const ReduceOptions& options) {
  ReduceResult r = ReduceModelSteps(sys, options);
  r.summary =
      MakeSummary(r.status == ReduceStatus::kSuccess ? SummaryStatus::kOk : SummaryStatus::kFailed,
                  r.message, r.warnings, r.seconds);
  return r;
}

}  // namespace sysid
