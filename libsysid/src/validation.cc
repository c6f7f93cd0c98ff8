#include "sysid/validation.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "internal/normal_equations.h"
#include "sysid/data_scale.h"

namespace sysid {

double FitPercent(const Eigen::VectorXd& y, const Eigen::VectorXd& y_hat) {
  if (y.size() != y_hat.size() || y.size() == 0) {
    throw std::invalid_argument("FitPercent: y and y_hat must have the same, non-zero length");
  }
  // On y / s (a power of two), so that the sums of squares cannot overflow (data_scale.h).
  const double s = PowerOfTwoScale(y);
  const Eigen::VectorXd ys = y / s;
  const double den = (ys.array() - ys.mean()).matrix().norm();
  if (!(den > 0)) return y == y_hat ? 100.0 : -INFINITY;
  return 100.0 * (1.0 - (ys - y_hat / s).norm() / den);
}

const char* ToString(FitBasis b) {
  return b == FitBasis::kInitialState ? "x0" : "zero_state";
}

double NormalQuantileTwoSided(double confidence) {
  if (!(confidence > 0 && confidence < 1)) {
    throw std::invalid_argument("confidence must be in (0, 1)");
  }
  // Solve erf(z / sqrt 2) = confidence by Newton's method (erf is monotone; converges from 1).
  double z = 1.0;
  for (int it = 0; it < 60; ++it) {
    const double f = std::erf(z / std::sqrt(2.0)) - confidence;
    const double df = std::sqrt(2.0 / M_PI) * std::exp(-0.5 * z * z);
    const double step = f / df;
    z -= step;
    if (std::abs(step) < 1e-15) break;
  }
  return z;
}

namespace {
// The band half-width for m lags at family-wise `confidence`: each lag two-sided at
// 1 - (1 - confidence) / m, over sqrt(N) (the standard deviation of a white sequence's
// normalised correlation estimate).
double BonferroniBound(double confidence, int m, Eigen::Index N) {
  if (!(confidence > 0 && confidence < 1)) {
    throw std::invalid_argument("confidence must be in (0, 1)");
  }
  return NormalQuantileTwoSided(1.0 - (1.0 - confidence) / m) / std::sqrt(static_cast<double>(N));
}
}  // namespace

CorrelationTest WhitenessTest(const Eigen::VectorXd& e, int max_lag, double confidence) {
  const Eigen::Index N = e.size();
  if (max_lag < 1 || N <= max_lag) {
    throw std::invalid_argument("WhitenessTest: need more than " + std::to_string(max_lag) +
                                " samples");
  }
  const Eigen::VectorXd x = e.array() - e.mean();
  const double r0 = x.squaredNorm();
  CorrelationTest t;
  t.bound = BonferroniBound(confidence, max_lag, N);
  t.false_alarm_rate = 1.0 - confidence;
  for (int tau = 1; tau <= max_lag; ++tau) {
    const double r = r0 > 0 ? x.head(N - tau).dot(x.tail(N - tau)) / r0 : 0.0;
    t.lags.push_back(tau);
    t.correlation.push_back(r);
    t.max_abs = std::max(t.max_abs, std::abs(r));
    if (std::abs(r) > t.bound) ++t.outside;
  }
  return t;
}

CorrelationTest InputCorrelationTest(const Eigen::VectorXd& e, const Eigen::VectorXd& u,
                                     int max_lag, double confidence) {
  const Eigen::Index N = e.size();
  if (u.size() != N || max_lag < 0 || N <= max_lag) {
    throw std::invalid_argument("InputCorrelationTest: e and u must have the same length > lags");
  }
  const Eigen::VectorXd x = e.array() - e.mean();
  const Eigen::VectorXd v = u.array() - u.mean();
  const double norm = std::sqrt(x.squaredNorm() * v.squaredNorm());
  CorrelationTest t;
  t.bound = BonferroniBound(confidence, 2 * max_lag + 1, N);
  t.false_alarm_rate = 1.0 - confidence;
  for (int tau = -max_lag; tau <= max_lag; ++tau) {
    // sum_k e(k) u(k - tau)
    const Eigen::Index len = N - std::abs(tau);
    const double s = tau >= 0 ? x.tail(len).dot(v.head(len)) : x.head(len).dot(v.tail(len));
    const double r = norm > 0 ? s / norm : 0.0;
    t.lags.push_back(tau);
    t.correlation.push_back(r);
    t.max_abs = std::max(t.max_abs, std::abs(r));
    if (std::abs(r) > t.bound) ++t.outside;
  }
  return t;
}

Eigen::VectorXd LeastSquaresInitialState(const StateSpace& model, const Eigen::VectorXd& e,
                                         Eigen::VectorXd* free_response) {
  const Eigen::Index n = model.order(), N = e.size();
  if (n == 0 || N == 0) {
    if (free_response) *free_response = Eigen::VectorXd::Zero(N);
    return Eigen::VectorXd::Zero(n);
  }
  const Eigen::MatrixXd& A = model.A;
  // Samples that matter: while the slowest mode is above 1e-13 of its start (all of them for a
  // pole on or outside the circle).
  const double rho = model.MaxPoleRadius();
  Eigen::Index K = N;
  if (rho < 1) {
    const double decay = rho > 0 ? std::ceil(std::log(1e-13) / std::log(rho)) + n : n;
    K = std::min<Eigen::Index>(N, static_cast<Eigen::Index>(decay));
  }
  // Gram: S(K) = sum_{k < K} (A^T)^k Q A^k, Q = C^T C, by binary doubling:
  // S(2m) = S(m) + (A^m)^T S(m) A^m, S(m + 1) = Q + A^T S(m) A.
  const Eigen::MatrixXd Q = model.C.transpose() * model.C;
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(n, n), P = Eigen::MatrixXd::Identity(n, n);
  int top = 0;
  while ((Eigen::Index(1) << (top + 1)) <= K) ++top;
  for (int bit = top; bit >= 0; --bit) {
    S += P.transpose() * S * P;
    P = P * P;
    if ((K >> bit) & 1) {
      S = Q + A.transpose() * S * A;
      P = P * A;
    }
  }
  // Right side g = sum_{k < K} (A^T)^k C^T e(k), by h <- A^T h + C^T e(k) from k = K - 1 down;
  // O(n) per sample for a tridiagonal A (the modal form identification returns), as Simulate.
  const Eigen::VectorXd Ct = model.C.transpose();
  Eigen::VectorXd h = Eigen::VectorXd::Zero(n), next(n);
  bool tridiagonal = true;
  for (Eigen::Index r = 0; r < n && tridiagonal; ++r)
    for (Eigen::Index c = 0; c < n && tridiagonal; ++c)
      if (std::abs(r - c) > 1 && A(r, c) != 0.0) tridiagonal = false;
  if (tridiagonal) {
    // (A^T h)(r) = A(r, r) h(r) + A(r - 1, r) h(r - 1) + A(r + 1, r) h(r + 1).
    const Eigen::VectorXd diag = A.diagonal();
    Eigen::VectorXd above = Eigen::VectorXd::Zero(n), below = Eigen::VectorXd::Zero(n);
    for (Eigen::Index r = 0; r + 1 < n; ++r) {
      above(r + 1) = A(r, r + 1);  // multiplies h(r) in row r + 1
      below(r) = A(r + 1, r);      // multiplies h(r + 1) in row r
    }
    for (Eigen::Index k = K - 1; k >= 0; --k) {
      const double ek = e(k);
      for (Eigen::Index r = 0; r < n; ++r) {
        double v = diag(r) * h(r) + Ct(r) * ek;
        if (r > 0) v += above(r) * h(r - 1);
        if (r + 1 < n) v += below(r) * h(r + 1);
        next(r) = v;
      }
      h.swap(next);
    }
  } else {
    const Eigen::MatrixXd At = A.transpose();
    for (Eigen::Index k = K - 1; k >= 0; --k) {
      next.noalias() = At * h;
      next += Ct * e(k);
      h.swap(next);
    }
  }
  const Eigen::VectorXd x0 = internal::SolveNormalEquations(S, h);
  if (free_response) {
    StateSpace free = model;
    free.B.setZero();
    free.D = 0.0;
    *free_response = Simulate(free, Eigen::VectorXd::Zero(N), x0);
  }
  return x0;
}

ValidationReport ValidateModel(const StateSpace& model, const Eigen::VectorXd& u_in,
                               const Eigen::VectorXd& y_in, bool detrend, int max_lag,
                               FitBasis basis) {
  if (u_in.size() != y_in.size()) {
    throw std::invalid_argument("ValidateModel: u and y must have the same length");
  }
  // Everything on u / s_u and y / s_y (exact powers of two) with the model scaled to match, so
  // that no record's scale overflows a sum of squares (data_scale.h).
  CheckDynamicRange(u_in, "u");
  CheckDynamicRange(y_in, "y");
  const double su = PowerOfTwoScale(u_in), sy = PowerOfTwoScale(y_in);
  Eigen::VectorXd u = u_in / su, y = y_in / sy;
  if (detrend) {
    u.array() -= u.mean();
    y.array() -= y.mean();
  }
  StateSpace scaled = model;
  scaled.B *= su;
  scaled.C /= sy;
  scaled.D = model.D * su / sy;
  const Eigen::VectorXd y_hat = Simulate(scaled, u);
  Eigen::VectorXd e = y - y_hat;
  ValidationReport r;
  r.basis = basis;
  r.samples = y.size();
  r.fit_percent = FitPercent(y, y_hat);
  {
    Eigen::VectorXd free;
    // The scaled model (B s_u, C / s_y on u / s_u) has the same state as the model.
    r.x0 = LeastSquaresInitialState(scaled, e, &free);
    r.fit_percent_x0 = FitPercent(y, y_hat + free);
    if (basis == FitBasis::kInitialState) e -= free;
  }
  r.rms_error = sy * std::sqrt(e.squaredNorm() / static_cast<double>(e.size()));
  r.whiteness = WhitenessTest(e, max_lag);
  r.input_correlation = InputCorrelationTest(e, u, max_lag);
  return r;
}

}  // namespace sysid
