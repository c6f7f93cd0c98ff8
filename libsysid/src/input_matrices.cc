#include "sysid/input_matrices.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <complex>
#include <string>
#include <vector>

namespace sysid {
namespace {

// Solves the normal equations G x = g after scaling to unit diagonal, by a symmetric eigen-
// decomposition with eigenvalues below kRcond * max dropped (minimum-norm solution). The
// scaled Gram of an identified model's regressors can be ill-conditioned (nearby poles give
// nearly collinear regressors); dropping directions under 1e-13 keeps the fitted response,
// which depends only on the well-determined directions, accurate.
Eigen::VectorXd SolveNormalEquations(const Eigen::MatrixXd& G, const Eigen::VectorXd& g,
                                     double* condition) {
  constexpr double kRcond = 1e-13;
  const Eigen::Index m = G.rows();
  Eigen::VectorXd s(m);
  for (Eigen::Index i = 0; i < m; ++i) s(i) = G(i, i) > 0 ? 1.0 / std::sqrt(G(i, i)) : 0.0;
  const Eigen::MatrixXd Gs = s.asDiagonal() * G * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Gs);
  const Eigen::VectorXd lam = eig.eigenvalues();
  const double lmax = lam.cwiseAbs().maxCoeff();
  Eigen::VectorXd rhs = eig.eigenvectors().transpose() * (s.asDiagonal() * g);
  double lmin = lmax;
  for (Eigen::Index i = 0; i < m; ++i) {
    if (lam(i) > kRcond * lmax) {
      rhs(i) /= lam(i);
      lmin = std::min(lmin, lam(i));
    } else {
      rhs(i) = 0.0;
    }
  }
  if (condition) *condition = lmax > 0 ? lmax / lmin : INFINITY;
  return s.asDiagonal() * (eig.eigenvectors() * rhs);
}

}  // namespace

InputMatricesResult EstimateInputMatrices(const Eigen::MatrixXd& A, const Eigen::RowVectorXd& C,
                                          const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                                          const InputMatricesOptions& options) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || C.size() != n) {
    throw std::invalid_argument("EstimateInputMatrices: A must be n x n and C 1 x n");
  }
  if (u.size() != y.size()) {
    throw std::invalid_argument("EstimateInputMatrices: u has " + std::to_string(u.size()) +
                                " samples, y " + std::to_string(y.size()));
  }
  const Eigen::Index N = u.size();
  long burn = options.burn_in;
  if (burn < 0) {
    double rho = 0.0;
    if (n > 0) rho = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
    const double decay = (rho > 0 && rho < 1) ? std::log(1e-6) / std::log(rho) : 0.0;
    burn = static_cast<long>(std::min<double>(std::ceil(decay), 0.05 * static_cast<double>(N)));
    if (rho >= 1) burn = static_cast<long>(0.05 * static_cast<double>(N));
  }
  const Eigen::Index m = n + (options.estimate_d ? 1 : 0);
  if (N - burn < m + 2) {
    throw std::invalid_argument("EstimateInputMatrices: " + std::to_string(N) +
                                " samples are too few to fit " + std::to_string(m) +
                                " parameters after a burn-in of " + std::to_string(burn));
  }

  // Accumulate the normal equations chunk by chunk: G = Phi^T Phi, g = Phi^T y.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m);
  double yy = 0.0;
  const long chunk = std::max<long>(64, options.chunk_rows);
  Eigen::MatrixXd Phi(chunk, m);
  // phi(k+1) = phi(k) A + u(k) C, kept as a column: phi^T <- A^T phi^T + C^T u.
  const Eigen::MatrixXd At = A.transpose();
  Eigen::VectorXd phic = Eigen::VectorXd::Zero(n), nextc(n);
  const Eigen::VectorXd Ct = C.transpose();
  long rows = 0;
  Eigen::VectorXd ychunk(chunk);
  auto flush = [&]() {
    if (rows == 0) return;
    auto P = Phi.topRows(rows);
    G.selfadjointView<Eigen::Lower>().rankUpdate(P.transpose());
    g.noalias() += P.transpose() * ychunk.head(rows);
    rows = 0;
  };
  for (Eigen::Index k = 0; k < N; ++k) {
    if (k >= burn) {
      Phi.row(rows).head(n) = phic.transpose();
      if (options.estimate_d) Phi(rows, n) = u(k);
      ychunk(rows) = y(k);
      yy += y(k) * y(k);
      if (++rows == chunk) flush();
    }
    nextc.noalias() = At * phic;
    nextc += Ct * u(k);
    phic.swap(nextc);
  }
  flush();
  G.triangularView<Eigen::StrictlyUpper>() = G.transpose();

  InputMatricesResult r;
  const Eigen::VectorXd theta = SolveNormalEquations(G, g, &r.condition);
  r.B = theta.head(n);
  r.D = options.estimate_d ? theta(n) : 0.0;
  r.burn_in = burn;
  r.samples_used = N - burn;
  // Residual sum of squares from the normal equations: y'y - 2 theta'g + theta'G theta.
  const double rss = std::max(0.0, yy - 2.0 * theta.dot(g) + theta.dot(G * theta));
  r.rms_residual = std::sqrt(rss / static_cast<double>(r.samples_used));
  return r;
}

namespace {

// Representatives of a conjugation-closed pole set: real poles and those with Im > 0.
struct PoleSet {
  std::vector<double> real;
  std::vector<std::complex<double>> pairs;
};

PoleSet GroupPoles(const Eigen::VectorXcd& poles) {
  PoleSet set;
  int negative = 0;
  for (Eigen::Index k = 0; k < poles.size(); ++k) {
    const std::complex<double> p = poles(k);
    if (std::abs(p.imag()) <= 1e-12 * std::abs(p)) {
      set.real.push_back(p.real());
    } else if (p.imag() > 0) {
      set.pairs.push_back(p);
    } else {
      ++negative;
    }
  }
  if (negative != static_cast<int>(set.pairs.size())) {
    throw std::invalid_argument("FitWithFixedPoles: the poles are not closed under conjugation");
  }
  return set;
}

long DefaultBurnIn(double rho, Eigen::Index N) {
  const double cap = 0.05 * static_cast<double>(N);
  if (!(rho > 0)) return 0;
  if (rho >= 1) return static_cast<long>(cap);
  return static_cast<long>(std::min<double>(std::ceil(std::log(1e-6) / std::log(rho)), cap));
}

}  // namespace

double MinimumPoleSeparation(const Eigen::VectorXcd& poles) {
  double scale = 1e-300, best = INFINITY;
  for (Eigen::Index k = 0; k < poles.size(); ++k) scale = std::max(scale, std::abs(poles(k)));
  for (Eigen::Index a = 0; a < poles.size(); ++a) {
    for (Eigen::Index b = a + 1; b < poles.size(); ++b) {
      const bool conjugates = std::abs(poles(a).imag()) > 0 &&
                              std::abs(poles(a) - std::conj(poles(b))) <= 1e-14 * scale;
      if (!conjugates) best = std::min(best, std::abs(poles(a) - poles(b)));
    }
  }
  return best / scale;
}

int ReflectPoles(Eigen::VectorXcd& poles, double max_radius) {
  int moved = 0;
  for (Eigen::Index k = 0; k < poles.size(); ++k) {
    const double r = std::abs(poles(k));
    if (r < max_radius) continue;
    ++moved;
    std::complex<double> p = r > 0 ? poles(k) / (r * r) : poles(k);
    if (std::abs(p) > max_radius) p *= max_radius / std::abs(p);
    poles(k) = p;
  }
  return moved;
}

ModalFitResult FitWithFixedPoles(const Eigen::VectorXcd& poles, const Eigen::VectorXd& u,
                                 const Eigen::VectorXd& y, const InputMatricesOptions& options) {
  if (u.size() != y.size()) {
    throw std::invalid_argument("FitWithFixedPoles: u has " + std::to_string(u.size()) +
                                " samples, y " + std::to_string(y.size()));
  }
  const PoleSet set = GroupPoles(poles);
  const Eigen::Index nr = static_cast<Eigen::Index>(set.real.size());
  const Eigen::Index nc = static_cast<Eigen::Index>(set.pairs.size());
  const Eigen::Index n = nr + 2 * nc;
  const Eigen::Index N = u.size();
  double rho = 0;
  for (Eigen::Index k = 0; k < poles.size(); ++k) rho = std::max(rho, std::abs(poles(k)));
  const long burn = options.burn_in >= 0 ? options.burn_in : DefaultBurnIn(rho, N);
  const Eigen::Index m = n + (options.estimate_d ? 1 : 0);
  if (N - burn < m + 2) {
    throw std::invalid_argument("FitWithFixedPoles: " + std::to_string(N) +
                                " samples are too few to fit " + std::to_string(m) +
                                " parameters after a burn-in of " + std::to_string(burn));
  }
  // Regressor state: w_l(k+1) = p_l w_l(k) + u(k); columns: real poles, then (Re w, Im w) of
  // each pair.
  Eigen::VectorXd wr = Eigen::VectorXd::Zero(nr);
  Eigen::VectorXd ar(nr);
  for (Eigen::Index l = 0; l < nr; ++l) ar(l) = set.real[l];
  Eigen::VectorXd cre = Eigen::VectorXd::Zero(nc), cim = Eigen::VectorXd::Zero(nc);
  Eigen::VectorXd pre(nc), pim(nc);
  for (Eigen::Index l = 0; l < nc; ++l) {
    pre(l) = set.pairs[l].real();
    pim(l) = set.pairs[l].imag();
  }
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m);
  double yy = 0.0;
  const long chunk = std::max<long>(64, options.chunk_rows);
  // Regressors stored transposed (one contiguous column per sample), G += PhiT PhiT^T.
  Eigen::MatrixXd PhiT(m, chunk);
  Eigen::VectorXd ychunk(chunk);
  long rows = 0;
  auto flush = [&]() {
    if (rows == 0) return;
    auto P = PhiT.leftCols(rows);
    G.selfadjointView<Eigen::Lower>().rankUpdate(P);
    g.noalias() += P * ychunk.head(rows);
    rows = 0;
  };
  // Plain loops over raw arrays: this runs N times and must not allocate.
  double* w = wr.data();
  const double* a_r = ar.data();
  double* c_re = cre.data();
  double* c_im = cim.data();
  const double* p_re = pre.data();
  const double* p_im = pim.data();
  for (Eigen::Index k = 0; k < N; ++k) {
    const double uk = u(k);
    if (k >= burn) {
      double* out = PhiT.col(rows).data();
      for (Eigen::Index l = 0; l < nr; ++l) out[l] = w[l];
      for (Eigen::Index l = 0; l < nc; ++l) {
        out[nr + 2 * l] = c_re[l];
        out[nr + 2 * l + 1] = c_im[l];
      }
      if (options.estimate_d) out[n] = uk;
      ychunk(rows) = y(k);
      yy += y(k) * y(k);
      if (++rows == chunk) flush();
    }
    for (Eigen::Index l = 0; l < nr; ++l) w[l] = a_r[l] * w[l] + uk;
    for (Eigen::Index l = 0; l < nc; ++l) {
      const double re = p_re[l] * c_re[l] - p_im[l] * c_im[l] + uk;
      c_im[l] = p_im[l] * c_re[l] + p_re[l] * c_im[l];
      c_re[l] = re;
    }
  }
  flush();
  G.triangularView<Eigen::StrictlyUpper>() = G.transpose();

  ModalFitResult r;
  const Eigen::VectorXd theta = SolveNormalEquations(G, g, &r.condition);
  const double rss = std::max(0.0, yy - 2.0 * theta.dot(g) + theta.dot(G * theta));
  r.burn_in = burn;
  r.samples_used = N - burn;
  r.rms_residual = std::sqrt(rss / static_cast<double>(r.samples_used));

  // Real modal realisation, each block scaled so that |B_blk| = |C_blk|.
  StateSpace& s = r.model;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::VectorXd::Zero(n);
  s.C = Eigen::RowVectorXd::Zero(n);
  s.D = options.estimate_d ? theta(n) : 0.0;
  for (Eigen::Index l = 0; l < nr; ++l) {
    const double c = theta(l);
    const double scale = std::sqrt(std::abs(c));  // x -> scale x: B = scale, C = c / scale
    s.A(l, l) = ar(l);
    s.B(l) = scale > 0 ? scale : 1.0;
    s.C(l) = scale > 0 ? c / scale : 0.0;
  }
  for (Eigen::Index l = 0; l < nc; ++l) {
    const Eigen::Index i = nr + 2 * l;
    s.A(i, i) = pre(l);
    s.A(i, i + 1) = -pim(l);
    s.A(i + 1, i) = pim(l);
    s.A(i + 1, i + 1) = pre(l);
    const double c1 = theta(i), c2 = theta(i + 1);
    const double scale = std::sqrt(std::hypot(c1, c2));
    // The block commutes with rotations too, but a scalar scaling is enough here.
    s.B(i) = scale > 0 ? scale : 1.0;
    s.C(i) = scale > 0 ? c1 / scale : 0.0;
    s.C(i + 1) = scale > 0 ? c2 / scale : 0.0;
  }
  return r;
}

StabilizeResult StabilizeByReflection(const Eigen::MatrixXd& A, double max_radius) {
  if (!(max_radius > 0 && max_radius <= 1)) {
    throw std::invalid_argument("StabilizeByReflection: max_radius must be in (0, 1]");
  }
  StabilizeResult r;
  const Eigen::Index n = A.rows();
  if (n == 0) {
    r.A = A;
    r.U = A;
    return r;
  }
  Eigen::RealSchur<Eigen::MatrixXd> schur(A);
  r.A = schur.matrixT();
  r.U = schur.matrixU();
  for (Eigen::Index i = 0; i < n;) {
    const bool pair = i + 1 < n && r.A(i + 1, i) != 0.0;
    const Eigen::Index size = pair ? 2 : 1;
    auto block = r.A.block(i, i, size, size);
    const double radius =
        pair ? std::sqrt(std::abs(block.determinant())) : std::abs(block(0, 0));
    r.max_radius_before = std::max(r.max_radius_before, radius);
    double after = radius;
    if (radius >= max_radius) {
      r.reflected += static_cast<int>(size);
      if (radius > 0) {
        double scale = 1.0 / (radius * radius);  // p -> p / |p|^2 = 1 / conj(p)
        after = radius * scale;
        if (after > max_radius) {
          scale *= max_radius / after;
          after = max_radius;
        }
        // Scaling the diagonal block scales its eigenvalues; the off-diagonal coupling is kept,
        // so the other eigenvalues of the quasi-triangular matrix are unchanged.
        block *= scale;
      }
    }
    r.max_radius_after = std::max(r.max_radius_after, after);
    i += size;
  }
  return r;
}

}  // namespace sysid
