#include "internal/modal_predictor.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>

namespace sysid::internal {
namespace {

// The x0 columns of an output-error Jacobian are C A^k: after they have decayed below this
// fraction of their start they are left out of J^T J (the same floor as the initial-state fits
// of input_matrices.cc and validation.cc).
constexpr double kX0Floor = 1e-13;
// Rows of the Jacobian formed at a time (memory kRows x p doubles).
constexpr int kRows = 256;

}  // namespace

std::string ModalPredictor::Build(const StateSpace& sys, double max_condition) {
  const int n = sys.order();
  n_ = n;
  blocks_.clear();
  noise_model_ = false;
  theta_ = Eigen::VectorXd::Zero(3 * n + 1);
  theta_(2 * n) = sys.D;
  if (n == 0) return "";
  Eigen::EigenSolver<Eigen::MatrixXd> es(sys.A, true);
  if (es.info() != Eigen::Success) return "the eigenvalues of A did not converge";
  const Eigen::VectorXcd lam = es.eigenvalues();
  const Eigen::MatrixXcd V = es.eigenvectors();
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
  const Eigen::MatrixXcd W = lu.inverse();
  // Frobenius-norm condition of the eigenvectors (each of unit norm): n for an orthogonal set.
  const double cond = V.norm() * W.norm();
  if (!(cond <= max_condition)) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the poles nearly coincide: the modal form's eigenvector matrix has condition "
                  "%.3g (above %.3g)",
                  cond, max_condition);
    return buf;
  }
  const Eigen::RowVectorXcd Cv = sys.C.cast<std::complex<double>>() * V;
  const Eigen::VectorXcd wB = W * sys.B.cast<std::complex<double>>();
  std::vector<int> real, pair;
  int below = 0;
  for (int l = 0; l < n; ++l) {
    const double im = lam(l).imag();
    if (std::abs(im) <= 1e-12 * std::abs(lam(l)))
      real.push_back(l);
    else if (im > 0)
      pair.push_back(l);
    else
      ++below;
  }
  if (below != static_cast<int>(pair.size())) return "the poles are not in conjugate pairs";
  double gscale = 0;
  for (int l = 0; l < n; ++l) gscale = std::max(gscale, std::sqrt(std::abs(Cv(l) * wB(l))));
  if (!(gscale > 0)) gscale = 1.0;
  auto gain = [&](double magnitude) { return std::max(std::sqrt(magnitude), 1e-8 * gscale); };
  int state = 0, param = 0;
  // Pairs first, then real poles (any order works; this one is deterministic).
  for (int l : pair) {
    const std::complex<double> r = Cv(l) * wB(l);
    const double g = gain(2 * std::abs(r));
    const std::complex<double> beta = 2.0 * r / g;  // g Re[beta / (z - p)] ... = r/(z-p) + c.c.
    blocks_.push_back({true, state, param, g});
    theta_.segment(param, 4) << lam(l).real(), lam(l).imag(), beta.real(), beta.imag();
    state += 2;
    param += 4;
  }
  for (int l : real) {
    const double r = (Cv(l) * wB(l)).real();
    const double g = gain(std::abs(r));
    blocks_.push_back({false, state, param, g});
    theta_.segment(param, 2) << lam(l).real(), r / g;
    state += 1;
    param += 2;
  }
  return "";
}

void ModalPredictor::SetNoiseModel(bool on) {
  if (on == noise_model_) return;
  const int n = n_;
  Eigen::VectorXd t(on ? 4 * n + 1 : 3 * n + 1);
  t.head(2 * n + 1) = theta_.head(2 * n + 1);
  if (on) t.segment(2 * n + 1, n).setZero();
  t.tail(n) = theta_.tail(n);
  theta_ = t;
  noise_model_ = on;
}

StateSpace ModalPredictor::Model(const Eigen::VectorXd& theta, double fs) const {
  const int n = n_;
  StateSpace m;
  m.A = Eigen::MatrixXd::Zero(n, n);
  m.B = Eigen::VectorXd::Zero(n);
  m.C = Eigen::RowVectorXd::Zero(n);
  m.D = theta(2 * n);
  m.sample_rate_hz = fs;
  for (const Block& b : blocks_) {
    const int s = b.state;
    if (b.pair) {
      const double a = theta(b.param), w = theta(b.param + 1);
      m.A(s, s) = a;
      m.A(s, s + 1) = -w;
      m.A(s + 1, s) = w;
      m.A(s + 1, s + 1) = a;
      m.B(s) = theta(b.param + 2);
      m.B(s + 1) = theta(b.param + 3);
      m.C(s) = b.g;
    } else {
      m.A(s, s) = theta(b.param);
      m.B(s) = theta(b.param + 1);
      m.C(s) = b.g;
    }
  }
  return m;
}

Eigen::VectorXd ModalPredictor::Gain(const Eigen::VectorXd& theta) const {
  if (!noise_model_) return Eigen::VectorXd::Zero(n_);
  return theta.segment(2 * n_ + 1, n_);
}

double ModalPredictor::MaxPoleRadius(const Eigen::VectorXd& theta) const {
  double rho = 0;
  for (const Block& b : blocks_) {
    rho = std::max(
        rho, b.pair ? std::hypot(theta(b.param), theta(b.param + 1)) : std::abs(theta(b.param)));
  }
  return rho;
}

double ModalPredictor::PredictorRadius(const Eigen::VectorXd& theta) const {
  if (!noise_model_ || n_ == 0) return MaxPoleRadius(theta);
  const StateSpace m = Model(theta, 1.0);
  const Eigen::MatrixXd AK = m.A - Gain(theta) * m.C;
  Eigen::EigenSolver<Eigen::MatrixXd> es(AK, false);
  if (es.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

double ModalPredictor::Evaluate(const Eigen::VectorXd& theta, const Eigen::VectorXd& u,
                                const Eigen::VectorXd& y, Eigen::MatrixXd* JtJ,
                                Eigen::VectorXd* Jte, Eigen::VectorXd* e_out,
                                Eigen::MatrixXd* J_out) const {
  using Complex = std::complex<double>;
  const Eigen::Index N = u.size();
  const int n = n_, P = parameters(), x0o = x0_offset(), kD = 2 * n, kK = 2 * n + 1;
  const bool normal = JtJ != nullptr && Jte != nullptr;
  const bool jac = normal || J_out != nullptr;
  const bool noise = noise_model_;
  const double D = theta(kD);
  const Eigen::VectorXd kappa = Gain(theta);
  const int nb = static_cast<int>(blocks_.size());
  // Per block, complex numbers (a real pole's have zero imaginary parts): pole p, beta, kappa;
  // the predictor's state z, the sensitivities' states s (driven by z), w (by u), o (by e) and
  // p^k.
  std::vector<Complex> p(nb), beta(nb), kap(nb), z(nb), s(nb), w(nb), o(nb), pk(nb, 1.0);
  std::vector<double> g(nb);
  for (int i = 0; i < nb; ++i) {
    const Block& b = blocks_[i];
    g[i] = b.g;
    if (b.pair) {
      p[i] = Complex(theta(b.param), theta(b.param + 1));
      beta[i] = Complex(theta(b.param + 2), theta(b.param + 3));
      kap[i] = Complex(kappa(b.state), kappa(b.state + 1));
      z[i] = Complex(theta(x0o + b.state), theta(x0o + b.state + 1));
    } else {
      p[i] = theta(b.param);
      beta[i] = theta(b.param + 1);
      kap[i] = kappa(b.state);
      z[i] = theta(x0o + b.state);
    }
  }
  // Output error: the x0 columns are dropped from J^T J once p^k is below kX0Floor.
  Eigen::Index x0_window = N;
  if (!noise && jac) {
    const double rho = MaxPoleRadius(theta);
    if (rho < 1) {
      const double k = std::ceil(std::log(kX0Floor) / std::log(std::max(rho, 1e-300))) + n;
      x0_window = std::min<Eigen::Index>(N, static_cast<Eigen::Index>(k));
    }
  }
  // H^{-1}'s state per column (noise model only): complex per block, column by column.
  std::vector<Complex> dfil(noise && jac ? static_cast<size_t>(nb) * P : 0, 0.0);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows;
  Eigen::VectorXd eb;
  Eigen::MatrixXd G;
  Eigen::VectorXd gvec;
  if (normal) {
    rows.setZero(kRows, P);
    eb.setZero(kRows);
    G.setZero(P, P);
    gvec.setZero(P);
  }
  if (e_out) e_out->resize(N);
  if (J_out) J_out->setZero(N, P);
  std::vector<double> v(jac ? P : 0, 0.0);
  int filled = 0;
  bool rows_need_x0 = false;
  auto flush = [&]() {
    if (filled == 0) return;
    const int cols = rows_need_x0 ? P : x0o;
    G.topLeftCorner(cols, cols)
        .selfadjointView<Eigen::Lower>()
        .rankUpdate(rows.topLeftCorner(filled, cols).transpose());
    gvec.head(cols).noalias() += rows.topLeftCorner(filled, cols).transpose() * eb.head(filled);
    filled = 0;
    rows_need_x0 = false;
  };
  double sse = 0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const double uk = u(k);
    double yhat = D * uk;
    for (int i = 0; i < nb; ++i) yhat += g[i] * z[i].real();
    const double ek = y(k) - yhat;
    sse += ek * ek;
    if (!std::isfinite(sse)) return std::numeric_limits<double>::infinity();
    if (e_out) (*e_out)(k) = ek;
    if (jac) {
      // v: the unfiltered sensitivities (see the header).
      for (int i = 0; i < nb; ++i) {
        const Block& b = blocks_[i];
        const double gi = g[i];
        if (b.pair) {
          v[b.param] = -gi * s[i].real();
          v[b.param + 1] = gi * s[i].imag();
          v[b.param + 2] = -gi * w[i].real();
          v[b.param + 3] = gi * w[i].imag();
          if (noise) {
            v[kK + b.state] = -gi * o[i].real();
            v[kK + b.state + 1] = gi * o[i].imag();
          }
          const bool live = k < x0_window;
          v[x0o + b.state] = live ? -gi * pk[i].real() : 0.0;
          v[x0o + b.state + 1] = live ? gi * pk[i].imag() : 0.0;
        } else {
          v[b.param] = -gi * s[i].real();
          v[b.param + 1] = -gi * w[i].real();
          if (noise) v[kK + b.state] = -gi * o[i].real();
          v[x0o + b.state] = k < x0_window ? -gi * pk[i].real() : 0.0;
        }
      }
      v[kD] = -uk;
      if (noise) {
        // f = H^{-1} v column by column: f = v - C d, d <- A d + K f.
        for (int c = 0; c < P; ++c) {
          Complex* d = &dfil[static_cast<size_t>(c) * nb];
          double cd = 0;
          for (int i = 0; i < nb; ++i) cd += g[i] * d[i].real();
          const double f = v[c] - cd;
          for (int i = 0; i < nb; ++i) d[i] = p[i] * d[i] + kap[i] * f;
          v[c] = f;
        }
      }
      if (normal) {
        for (int c = 0; c < P; ++c) rows(filled, c) = v[c];
        eb(filled) = ek;
        if (k < x0_window) rows_need_x0 = true;
        if (++filled == kRows) flush();
      }
      if (J_out) {
        for (int c = 0; c < P; ++c) (*J_out)(k, c) = v[c];
      }
      for (int i = 0; i < nb; ++i) {
        s[i] = p[i] * s[i] + z[i];
        w[i] = p[i] * w[i] + uk;
        if (noise) o[i] = p[i] * o[i] + ek;
        pk[i] *= p[i];
      }
    }
    for (int i = 0; i < nb; ++i) z[i] = p[i] * z[i] + beta[i] * uk + kap[i] * ek;
  }
  if (normal) {
    flush();
    *JtJ = G.selfadjointView<Eigen::Lower>();
    *Jte = gvec;
    if (!JtJ->allFinite() || !Jte->allFinite()) return std::numeric_limits<double>::infinity();
  }
  return sse;
}

}  // namespace sysid::internal
