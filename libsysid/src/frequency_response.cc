#include "sysid/frequency_response.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "sysid/balancing.h"

namespace sysid {

namespace {
// Residues lose about log10(cond(V)) digits; above this the Hessenberg path is used.
constexpr double kMaxModalCondition = 1e6;
}  // namespace

FrequencyEvaluator::FrequencyEvaluator(const StateSpace& model)
    : fs_(model.sample_rate_hz), d_(model.D) {
  // Both forms are built from the balanced realisation (balancing.h): the same G(z), with
  // eigenvectors and Hessenberg factors whose errors are relative to the model's own scale.
  const StateSpace sys = Balance(model);  // validates
  const Eigen::Index n = sys.order();
  if (n == 0) {
    modal_ = true;
    return;
  }
  Eigen::EigenSolver<Eigen::MatrixXd> eig(sys.A, true);
  if (eig.info() == Eigen::Success) {
    const Eigen::MatrixXcd V = eig.eigenvectors();
    // The LU's reciprocal condition estimate (1-norm) costs O(n^2) beyond the factorisation,
    // where an SVD of V took most of the set-up time.
    Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
    const double rcond = lu.rcond();
    const double cond = rcond > 0 ? 1.0 / rcond : INFINITY;
    if (cond <= kMaxModalCondition) {
      const Eigen::VectorXcd vb = lu.solve(sys.B.cast<std::complex<double>>());
      const Eigen::RowVectorXcd cv = sys.C.cast<std::complex<double>>() * V;
      poles_ = eig.eigenvalues();
      residues_ = cv.transpose().cwiseProduct(vb);
      modal_ = residues_.allFinite();
    }
  }
  if (!modal_) {
    Eigen::HessenbergDecomposition<Eigen::MatrixXd> hess(sys.A);
    const Eigen::MatrixXd Q = hess.matrixQ();
    H_ = hess.matrixH();
    b_ = Q.transpose() * sys.B;
    c_ = sys.C * Q;
  }
}

std::complex<double> FrequencyEvaluator::AtZ(std::complex<double> z) const {
  return AtZ(z, nullptr);
}

std::complex<double> FrequencyEvaluator::AtZ(std::complex<double> z, double* rounding) const {
  using C = std::complex<double>;
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  if (modal_) {
    C g = d_;
    double sum = std::abs(d_);
    for (Eigen::Index l = 0; l < poles_.size(); ++l) {
      const C term = residues_(l) / (z - poles_(l));
      g += term;
      if (rounding) sum += std::abs(term);
    }
    if (rounding) *rounding = kEps * sum;
    return g;
  }
  // Solve (zI - H) x = b, H upper Hessenberg: eliminate the subdiagonal top-down with partial
  // pivoting between neighbouring rows, then back-substitute. O(n^2).
  const Eigen::Index n = H_.rows();
  Eigen::MatrixXcd M = -H_.cast<C>();
  M.diagonal().array() += z;
  Eigen::VectorXcd x = b_.cast<C>();
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    if (std::abs(M(k + 1, k)) > std::abs(M(k, k))) {
      M.row(k).tail(n - k).swap(M.row(k + 1).tail(n - k));
      std::swap(x(k), x(k + 1));
    }
    if (M(k, k) == C(0)) continue;
    const C f = M(k + 1, k) / M(k, k);
    M.row(k + 1).tail(n - k) -= f * M.row(k).tail(n - k);
    x(k + 1) -= f * x(k);
  }
  for (Eigen::Index k = n - 1; k >= 0; --k) {
    C acc = x(k);
    for (Eigen::Index j = k + 1; j < n; ++j) acc -= M(k, j) * x(j);
    x(k) = acc / M(k, k);
  }
  if (rounding) {
    // First-order bound of the solve's backward error: the computed x solves (zI - H + dH) x = b
    // with ||dH||_inf <= n eps ||H||_inf (no growth: partial pivoting between neighbouring
    // rows), so G moves by |y dH x| <= n eps ||H||_inf ||x||_inf ||y||_1, y = c (zI - H)^{-1}
    // (a second, transposed solve; only asked for at a few points). The sum of |c_i x_i| alone
    // underestimates it where a zero of G is built into the realisation (a (z + 1)^2 factor:
    // each term is then already small, but not to the last bit).
    Eigen::MatrixXcd Z = -H_.cast<C>();
    Z.diagonal().array() += z;
    const Eigen::RowVectorXcd y =
        Z.transpose().partialPivLu().solve(c_.transpose().cast<C>()).transpose();
    const double bound = static_cast<double>(n) * H_.lpNorm<Eigen::Infinity>() *
                         x.lpNorm<Eigen::Infinity>() * y.lpNorm<1>();
    double sum = 0;
    for (Eigen::Index i = 0; i < n; ++i) sum += std::abs(c_(i) * x(i));
    *rounding = kEps * (std::abs(d_) + std::max(sum, bound));
  }
  return (c_.cast<C>() * x)(0) + d_;
}

std::complex<double> FrequencyEvaluator::AtHz(double hz) const {
  return AtZ(std::polar(1.0, 2.0 * M_PI * hz / fs_));
}

Eigen::VectorXcd FrequencyEvaluator::AtHz(const std::vector<double>& hz) const {
  Eigen::VectorXcd g(static_cast<Eigen::Index>(hz.size()));
  for (size_t k = 0; k < hz.size(); ++k) g(static_cast<Eigen::Index>(k)) = AtHz(hz[k]);
  return g;
}

std::vector<double> LogGrid(double from_hz, double to_hz, int points) {
  if (!(from_hz > 0) || !(to_hz > from_hz) || points < 2) {
    throw std::invalid_argument("LogGrid: need 0 < from < to and at least 2 points");
  }
  std::vector<double> f(static_cast<size_t>(points));
  const double ratio = std::log(to_hz / from_hz);
  for (int k = 0; k < points; ++k) f[k] = from_hz * std::exp(ratio * k / (points - 1));
  f.back() = to_hz;
  return f;
}

}  // namespace sysid
