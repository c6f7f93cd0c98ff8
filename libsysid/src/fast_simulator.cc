// FastSimulator (sysid/fast_simulator.h): the forms and their thresholds are described there.
#include "sysid/fast_simulator.h"

#include <stdexcept>
#include <string>

#include "sysid/balancing.h"

namespace sysid {
namespace {

// Residues lose about log10(cond(T)) digits in the modal form; above this the Hessenberg form
// is used (the threshold of FrequencyEvaluator, for the same reason).
constexpr double kMaxModalCondition = 1e6;

// The modal form is accepted only when ||A T - T Lambda||_F <= kModalResidualTol ||A||_F ||T||_F.
// A backward-stable eigensolver leaves ~n eps; 1e-10 only rejects a failed decomposition.
constexpr double kModalResidualTol = 1e-10;

}  // namespace

FastSimulator::FastSimulator(const StateSpace& sys) : d_(sys.D) {
  sys.Validate();
  const Eigen::Index n = sys.order();
  if (n == 0) {
    modal_ = true;
    return;
  }
  // The modal form's eigenvectors come from the balanced realisation (sysid/balancing.h): the
  // same input-output map, with eigenvectors that a badly scaled A would spoil.
  if (!TryBlockDiagonal(sys)) {
    const StateSpace balanced = Balance(sys);
    scale_ = BalancingScale(sys.A, sys.B, sys.C);  // Balance's scaling: x = diag(scale_) x_bal
    if (!TryModal(balanced)) UseHessenberg(balanced);
  }
  z_ = Eigen::VectorXd::Zero(n);
  tmp_ = Eigen::VectorXd::Zero(n);
}

void FastSimulator::SetState(const Eigen::VectorXd& x) {
  if (x.size() != z_.size()) {
    throw std::invalid_argument("FastSimulator: the state has " + std::to_string(x.size()) +
                                " entries, the model has " + std::to_string(z_.size()) + " states");
  }
  if (x.size() == 0) return;
  if (!perm_.empty()) {
    for (size_t k = 0; k < perm_.size(); ++k) z_(static_cast<Eigen::Index>(k)) = x(perm_[k]);
    return;
  }
  const Eigen::VectorXd x_bal = x.cwiseQuotient(scale_);
  z_ = modal_ ? Eigen::VectorXd(modal_basis_.solve(x_bal))
              : Eigen::VectorXd(hessenberg_q_.transpose() * x_bal);
}

void FastSimulator::Advance(double u) {
  if (modal_) {
    double* z = z_.data();
    const double* b = b_.data();
    for (size_t r = 0; r < real_.size(); ++r) z[r] = real_[r] * z[r] + b[r] * u;
    const size_t off = real_.size();
    for (size_t j = 0; j < p11_.size(); ++j) {
      double* zz = z + off + 2 * j;
      const double* bb = b + off + 2 * j;
      const double z1 = zz[0], z2 = zz[1];
      zz[0] = p11_[j] * z1 + p12_[j] * z2 + bb[0] * u;
      zz[1] = p21_[j] * z1 + p22_[j] * z2 + bb[1] * u;
    }
    return;
  }
  // Upper Hessenberg: row i has entries from column i - 1 on.
  const Eigen::Index n = z_.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index j0 = i == 0 ? 0 : i - 1;
    tmp_(i) = H_.row(i).segment(j0, n - j0).dot(z_.segment(j0, n - j0).transpose()) + b_(i) * u;
  }
  z_.swap(tmp_);
}

Eigen::VectorXd FastSimulator::Run(const Eigen::VectorXd& u) {
  Eigen::VectorXd y(u.size());
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    y(k) = Output(u(k));
    Advance(u(k));
  }
  return y;
}

// A that is already block diagonal with 1 x 1 and 2 x 2 blocks (Q of eq. (25) of
// [PerezArancibia2011], modal models) is used as it is, up to a permutation of the states.
bool FastSimulator::TryBlockDiagonal(const StateSpace& sys) {
  const Eigen::MatrixXd& A = sys.A;
  const Eigen::Index n = A.rows();
  std::vector<Eigen::Index> singles, pairs;
  Eigen::MatrixXd blocks = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n;) {
    if (i + 1 < n && (A(i, i + 1) != 0.0 || A(i + 1, i) != 0.0)) {
      pairs.push_back(i);
      blocks.block(i, i, 2, 2) = A.block(i, i, 2, 2);
      i += 2;
    } else {
      singles.push_back(i);
      blocks(i, i) = A(i, i);
      i += 1;
    }
  }
  if (!(A - blocks).isZero(0.0)) return false;
  modal_ = true;
  b_.resize(n);
  c_.resize(n);
  Eigen::Index at = 0;
  for (const Eigen::Index i : singles) {
    real_.push_back(A(i, i));
    perm_.push_back(i);
    b_(at) = sys.B(i);
    c_(at++) = sys.C(i);
  }
  for (const Eigen::Index i : pairs) {
    p11_.push_back(A(i, i));
    p12_.push_back(A(i, i + 1));
    p21_.push_back(A(i + 1, i));
    p22_.push_back(A(i + 1, i + 1));
    perm_.push_back(i);
    perm_.push_back(i + 1);
    b_.segment(at, 2) = sys.B.segment(i, 2);
    c_.segment(at, 2) = sys.C.segment(i, 2);
    at += 2;
  }
  return true;
}

// The real modal form x = T z: for a real pole p, a column v (A v = p v); for a pair
// p = a + j b with A (v_r + j v_i) = p (v_r + j v_i), the columns v_r, v_i, on which A acts as
// [[a, b], [-b, a]] (A v_r = a v_r - b v_i, A v_i = b v_r + a v_i).
bool FastSimulator::TryModal(const StateSpace& sys) {
  const Eigen::MatrixXd& A = sys.A;
  const Eigen::Index n = A.rows();
  Eigen::EigenSolver<Eigen::MatrixXd> eig(A, true);
  if (eig.info() != Eigen::Success) return false;
  const Eigen::VectorXcd p = eig.eigenvalues();
  const Eigen::MatrixXcd V = eig.eigenvectors();
  Eigen::MatrixXd T(n, n), Lambda = Eigen::MatrixXd::Zero(n, n);
  std::vector<double> real, a, b;
  Eigen::Index col = 0;
  for (Eigen::Index l = 0; l < n; ++l) {
    if (p(l).imag() == 0.0) {
      T.col(col) = V.col(l).real();
      Lambda(col, col) = p(l).real();
      real.push_back(p(l).real());
      ++col;
    }
  }
  for (Eigen::Index l = 0; l < n; ++l) {
    if (p(l).imag() > 0.0) {
      if (col + 2 > n) return false;
      T.col(col) = V.col(l).real();
      T.col(col + 1) = V.col(l).imag();
      Lambda.block(col, col, 2, 2) << p(l).real(), p(l).imag(), -p(l).imag(), p(l).real();
      a.push_back(p(l).real());
      b.push_back(p(l).imag());
      col += 2;
    }
  }
  if (col != n) return false;  // conjugates not paired: leave it to the Hessenberg form
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(T);
  const double rcond = lu.rcond();
  if (!(rcond > 0.0) || 1.0 / rcond > kMaxModalCondition) return false;
  const double residual = (A * T - T * Lambda).norm();
  if (!(residual <= kModalResidualTol * A.norm() * T.norm())) return false;
  const Eigen::VectorXd bt = lu.solve(sys.B);
  const Eigen::RowVectorXd ct = sys.C * T;
  if (!bt.allFinite() || !ct.allFinite()) return false;
  modal_ = true;
  real_ = real;
  for (size_t j = 0; j < a.size(); ++j) {
    p11_.push_back(a[j]);
    p12_.push_back(b[j]);
    p21_.push_back(-b[j]);
    p22_.push_back(a[j]);
  }
  b_ = bt;
  c_ = ct;
  modal_basis_ = std::move(lu);
  return true;
}

void FastSimulator::UseHessenberg(const StateSpace& sys) {
  Eigen::HessenbergDecomposition<Eigen::MatrixXd> hess(sys.A);
  hessenberg_q_ = hess.matrixQ();
  H_ = hess.matrixH();
  b_ = hessenberg_q_.transpose() * sys.B;
  c_ = sys.C * hessenberg_q_;
  modal_ = false;
}

}  // namespace sysid
