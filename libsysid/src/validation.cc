#include "sysid/validation.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "internal/affine_signal.h"
#include "internal/lagged_products.h"
#include "internal/modal_simulation.h"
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

namespace {

// x(k+1) = A x(k) + B u(k), y(k) = C x(k) + D u(k), a chunk at a time with the state kept, so
// that a record is simulated without an output vector of its length. The real modal form the
// identification returns (A block diagonal with 1 x 1 and 2 x 2 blocks) goes to the vectorised
// ModalSimulator (internal/modal_simulation.h: the same states, the output's sum over states
// in four lanes). Another tridiagonal A costs O(n) per sample: the state is kept with a zero on
// either side so that the loop has no branches.
class ChunkSimulator {
 public:
  explicit ChunkSimulator(const StateSpace& sys)
      : n_(sys.order()), sys_(sys), x_(Eigen::VectorXd::Zero(n_ + 2)), next_(x_) {
    if (n_ > 0 && internal::ModalSimulator::Applies(sys.A)) {
      modal_.emplace(sys.A, sys.B, sys.C, sys.D);
      return;
    }
    tridiagonal_ = true;
    for (Eigen::Index r = 0; r < n_ && tridiagonal_; ++r)
      for (Eigen::Index c = 0; c < n_ && tridiagonal_; ++c)
        if (std::abs(r - c) > 1 && sys.A(r, c) != 0.0) tridiagonal_ = false;
    diag_ = sys.A.diagonal();
    upper_ = Eigen::VectorXd::Zero(n_);
    lower_ = Eigen::VectorXd::Zero(n_);
    for (Eigen::Index r = 0; r + 1 < n_; ++r) {
      upper_(r) = sys.A(r, r + 1);
      lower_(r + 1) = sys.A(r + 1, r);
    }
  }

  void Run(const double* u, double* y, Eigen::Index len) {
    const double D = sys_.D;
    if (n_ == 0) {
      for (Eigen::Index k = 0; k < len; ++k) y[k] = D * u[k];
      return;
    }
    if (modal_) {
      modal_->Run(u, y, len);
      return;
    }
    const double* c = sys_.C.data();
    const double* b = sys_.B.data();
    if (tridiagonal_) {
      const double* d = diag_.data();
      const double* up = upper_.data();
      const double* lo = lower_.data();
      for (Eigen::Index k = 0; k < len; ++k) {
        const double* __restrict x = x_.data() + 1;  // x[-1] = x[n] = 0
        double* __restrict xn = next_.data() + 1;
        const double uk = u[k];
        double acc = 0.0;
        for (Eigen::Index r = 0; r < n_; ++r) acc += c[r] * x[r];
        y[k] = acc + D * uk;
        for (Eigen::Index r = 0; r < n_; ++r) {
          xn[r] = d[r] * x[r] + b[r] * uk + up[r] * x[r + 1] + lo[r] * x[r - 1];
        }
        x_.swap(next_);
      }
      return;
    }
    auto x = x_.segment(1, n_);
    auto xn = next_.segment(1, n_);
    for (Eigen::Index k = 0; k < len; ++k) {
      y[k] = sys_.C.dot(x) + D * u[k];
      xn.noalias() = sys_.A * x;
      xn += sys_.B * u[k];
      x.swap(xn);
    }
  }

 private:
  Eigen::Index n_;
  const StateSpace& sys_;
  std::optional<internal::ModalSimulator> modal_;
  bool tridiagonal_ = false;
  Eigen::VectorXd x_, next_;  // the state with a zero on either side
  Eigen::VectorXd diag_, upper_, lower_;
};

// The initial state's right side h = sum_{k < K} (A^T)^k C^T e(k), accumulated forwards with
// g = (A^T)^k C^T. For a block-diagonal A of 1 x 1 and 2 x 2 blocks (the real modal form the
// identification returns) each block's part of g evolves alone, O(1) per block and sample,
// and stops once that block's own mode is below 1e-13 of its start (the window K uses for the
// slowest mode): on a long record only the slow modes are still followed. Otherwise O(n^2).
class InitialStateRightSide {
 public:
  InitialStateRightSide(const StateSpace& sys, Eigen::Index K)
      : n_(sys.order()), K_(K), A_(sys.A), g_(sys.C.transpose()), h_(Eigen::VectorXd::Zero(n_)) {
    bool blocks = true;
    for (Eigen::Index r = 0; r < n_ && blocks;) {
      const bool pair = r + 1 < n_ && (A_(r + 1, r) != 0.0 || A_(r, r + 1) != 0.0);
      const Eigen::Index size = pair ? 2 : 1;
      for (Eigen::Index a = r; a < r + size; ++a)
        for (Eigen::Index c = 0; c < n_; ++c)
          if ((c < r || c >= r + size) && A_(a, c) != 0.0) blocks = false;
      double radius = std::abs(A_(r, r));
      if (pair) {  // the spectral radius of the 2 x 2 block
        const double half = 0.5 * (A_(r, r) + A_(r + 1, r + 1));
        const double det = A_(r, r) * A_(r + 1, r + 1) - A_(r, r + 1) * A_(r + 1, r);
        const double disc = half * half - det;
        radius = disc < 0
                     ? std::sqrt(det)
                     : std::max(std::abs(half + std::sqrt(disc)), std::abs(half - std::sqrt(disc)));
      }
      Eigen::Index window = K;
      if (radius < 1) {
        const double decay = radius > 0 ? std::ceil(std::log(1e-13) / std::log(radius)) + n_ : n_;
        window = std::min<Eigen::Index>(K, static_cast<Eigen::Index>(decay));
      }
      blocks_.push_back({r, size, window});
      r += size;
    }
    block_diagonal_ = blocks;
    std::stable_sort(blocks_.begin(), blocks_.end(),
                     [](const Block& a, const Block& b) { return a.window > b.window; });
    if (!block_diagonal_) return;
    // Each kind of block in arrays of its own, in the order above (the longest window first).
    for (const Block& b : blocks_) {
      const Eigen::Index a = b.at;
      if (b.size == 1) {
        singles_.at.push_back(a);
        singles_.window.push_back(b.window);
        singles_.d.push_back(A_(a, a));
        singles_.g.push_back(g_(a));
      } else {
        pairs_.at.push_back(a);
        pairs_.window.push_back(b.window);
        pairs_.a00.push_back(A_(a, a));
        pairs_.a01.push_back(A_(a, a + 1));
        pairs_.a10.push_back(A_(a + 1, a));
        pairs_.a11.push_back(A_(a + 1, a + 1));
        pairs_.g0.push_back(g_(a));
        pairs_.g1.push_back(g_(a + 1));
      }
    }
    singles_.h.assign(singles_.g.size(), 0.0);
    pairs_.h0.assign(pairs_.g0.size(), 0.0);
    pairs_.h1.assign(pairs_.g0.size(), 0.0);
    live_singles_ = singles_.g.size();
    live_pairs_ = pairs_.g0.size();
  }

  // Adds the samples k0 .. k0 + len - 1 of the residual e.
  void Add(Eigen::Index k0, const double* e, Eigen::Index len) {
    if (n_ == 0) return;
    if (!block_diagonal_) {
      Eigen::VectorXd next(n_);
      for (Eigen::Index k = 0; k < len && k0 + k < K_; ++k) {
        h_ += e[k] * g_;
        next.noalias() = A_.transpose() * g_;
        g_.swap(next);
      }
      return;
    }
    // Each block's part of g and h, as a plain loop over the live blocks of each kind (the
    // compiler vectorises it: each block's operations are its own, so the values are those
    // of one block at a time).
    double* __restrict g = singles_.g.data();
    double* __restrict h = singles_.h.data();
    const double* __restrict d = singles_.d.data();
    double* __restrict g0 = pairs_.g0.data();
    double* __restrict g1 = pairs_.g1.data();
    double* __restrict h0 = pairs_.h0.data();
    double* __restrict h1 = pairs_.h1.data();
    const double* __restrict a00 = pairs_.a00.data();
    const double* __restrict a01 = pairs_.a01.data();
    const double* __restrict a10 = pairs_.a10.data();
    const double* __restrict a11 = pairs_.a11.data();
    for (Eigen::Index k = 0; k < len; ++k) {
      while (live_singles_ > 0 && singles_.window[live_singles_ - 1] <= k0 + k) --live_singles_;
      while (live_pairs_ > 0 && pairs_.window[live_pairs_ - 1] <= k0 + k) --live_pairs_;
      if (live_singles_ == 0 && live_pairs_ == 0) return;
      const double ek = e[k];
      for (size_t q = 0; q < live_singles_; ++q) {
        h[q] += g[q] * ek;
        g[q] *= d[q];
      }
      for (size_t q = 0; q < live_pairs_; ++q) {
        h0[q] += g0[q] * ek;
        h1[q] += g1[q] * ek;
        // (A^T g) on the block: A^T = [[A00, A10], [A01, A11]].
        const double next0 = a00[q] * g0[q] + a10[q] * g1[q];
        g1[q] = a01[q] * g0[q] + a11[q] * g1[q];
        g0[q] = next0;
      }
    }
  }

  Eigen::VectorXd h() const {
    if (!block_diagonal_) return h_;
    Eigen::VectorXd h(n_);
    for (size_t q = 0; q < singles_.at.size(); ++q) h(singles_.at[q]) = singles_.h[q];
    for (size_t q = 0; q < pairs_.at.size(); ++q) {
      h(pairs_.at[q]) = pairs_.h0[q];
      h(pairs_.at[q] + 1) = pairs_.h1[q];
    }
    return h;
  }

 private:
  struct Block {
    Eigen::Index at;
    Eigen::Index size;
    Eigen::Index window;  // samples while the block's mode is above 1e-13 of its start
  };
  Eigen::Index n_, K_;
  const Eigen::MatrixXd& A_;
  Eigen::VectorXd g_, h_;
  bool block_diagonal_ = false;
  std::vector<Block> blocks_;
  struct Singles {  // 1 x 1 blocks: A(a, a) = d
    std::vector<Eigen::Index> at, window;
    std::vector<double> d, g, h;
  } singles_;
  struct Pairs {  // 2 x 2 blocks [[a00, a01], [a10, a11]] at rows a, a + 1
    std::vector<Eigen::Index> at, window;
    std::vector<double> a00, a01, a10, a11, g0, g1, h0, h1;
  } pairs_;
  size_t live_singles_ = 0, live_pairs_ = 0;  // blocks still followed: the first ones
};

// Samples whose free response matters for the initial state: while the slowest mode is above
// 1e-13 of its start (all of them for a pole on or outside the circle).
Eigen::Index InitialStateWindow(const StateSpace& model, Eigen::Index N) {
  const Eigen::Index n = model.order();
  const double rho = model.MaxPoleRadius();
  if (!(rho < 1)) return N;
  const double decay = rho > 0 ? std::ceil(std::log(1e-13) / std::log(rho)) + n : n;
  return std::min<Eigen::Index>(N, static_cast<Eigen::Index>(decay));
}

// S(K) = sum_{k < K} (A^T)^k C^T C A^k by binary doubling:
// S(2m) = S(m) + (A^m)^T S(m) A^m, S(m + 1) = Q + A^T S(m) A.
Eigen::MatrixXd FreeResponseGram(const StateSpace& model, Eigen::Index K) {
  const Eigen::Index n = model.order();
  const Eigen::MatrixXd& A = model.A;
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
  return S;
}

// A correlation test from its normalised values (as WhitenessTest and InputCorrelationTest).
CorrelationTest MakeTest(int first_lag, const std::vector<double>& r, double confidence,
                         Eigen::Index N) {
  CorrelationTest t;
  t.bound = BonferroniBound(confidence, static_cast<int>(r.size()), N);
  t.false_alarm_rate = 1.0 - confidence;
  for (size_t k = 0; k < r.size(); ++k) {
    t.lags.push_back(first_lag + static_cast<int>(k));
    t.correlation.push_back(r[k]);
    t.max_abs = std::max(t.max_abs, std::abs(r[k]));
    if (std::abs(r[k]) > t.bound) ++t.outside;
  }
  return t;
}

}  // namespace

Eigen::VectorXd LeastSquaresInitialState(const StateSpace& model, const Eigen::VectorXd& e,
                                         Eigen::VectorXd* free_response) {
  const Eigen::Index n = model.order(), N = e.size();
  if (n == 0 || N == 0) {
    if (free_response) *free_response = Eigen::VectorXd::Zero(N);
    return Eigen::VectorXd::Zero(n);
  }
  const Eigen::MatrixXd& A = model.A;
  const Eigen::Index K = InitialStateWindow(model, N);
  const Eigen::MatrixXd S = FreeResponseGram(model, K);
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

namespace {

// FitBasis::kInitialState: the residual is that of the simulation from the least-squares
// initial state, which is known only after a pass over the record, so the record's residual is
// kept (an unstable model's record is short: its simulation overflows within ~1e5 samples).
ValidationReport ValidateFromInitialState(const StateSpace& model, const Eigen::VectorXd& u_in,
                                          const Eigen::VectorXd& y_in, bool detrend,
                                          int max_lag) {
  const double su = PowerOfTwoScale(u_in), sy = PowerOfTwoScale(y_in);
  const Eigen::VectorXd u = ScaledSignal(u_in, su, detrend);
  const Eigen::VectorXd y = ScaledSignal(y_in, sy, detrend);
  const StateSpace scaled = ScaledModel(model, su, sy);
  const Eigen::VectorXd y_hat = Simulate(scaled, u);
  Eigen::VectorXd e = y - y_hat;
  ValidationReport r;
  r.basis = FitBasis::kInitialState;
  r.samples = y.size();
  r.fit_percent = FitPercent(y, y_hat);
  {
    Eigen::VectorXd free;
    // The scaled model (B s_u, C / s_y on u / s_u) has the same state as the model.
    r.x0 = LeastSquaresInitialState(scaled, e, &free);
    r.fit_percent_x0 = FitPercent(y, y_hat + free);
    e -= free;
  }
  r.rms_error = sy * std::sqrt(e.squaredNorm() / static_cast<double>(e.size()));
  r.whiteness = WhitenessTest(e, max_lag);
  r.input_correlation = InputCorrelationTest(e, u, max_lag);
  return r;
}

}  // namespace

ValidationReport ValidateModel(const StateSpace& model, const Eigen::VectorXd& u_in,
                               const Eigen::VectorXd& y_in, bool detrend, int max_lag,
                               FitBasis basis) {
  if (u_in.size() != y_in.size()) {
    throw std::invalid_argument("ValidateModel: u and y must have the same length");
  }
  const Eigen::Index N = y_in.size();
  if (N == 0) {
    throw std::invalid_argument("FitPercent: y and y_hat must have the same, non-zero length");
  }
  if (max_lag < 1 || N <= max_lag) {
    throw std::invalid_argument("WhitenessTest: need more than " + std::to_string(max_lag) +
                                " samples");
  }
  // Everything on u / s_u and y / s_y (exact powers of two) with the model scaled to match, so
  // that no record's scale overflows a sum of squares (data_scale.h).
  CheckDynamicRange(u_in, "u");
  CheckDynamicRange(y_in, "y");
  if (basis == FitBasis::kInitialState) {
    return ValidateFromInitialState(model, u_in, y_in, detrend, max_lag);
  }
  const double su = PowerOfTwoScale(u_in), sy = PowerOfTwoScale(y_in);
  const internal::AffineSignal u = internal::AffineSignal::Scaled(u_in, su, detrend);
  const internal::AffineSignal y = internal::AffineSignal::Scaled(y_in, sy, detrend);
  const StateSpace scaled = ScaledModel(model, su, sy);
  const Eigen::Index n = model.order();

  // One pass over the record in chunks, nothing of its length stored (docs/identification.md,
  // "Speed and memory"): the simulation y_hat, the residual e = y - y_hat, and the sums the
  // fits and the tests need. The tests centre e on its mean, which is known only at the end:
  // they accumulate d = e - c with c the mean of the first chunk ("shifted data", [Chan1983]),
  // and the lagged sums of x = d - delta, delta = mean(e) - c, follow exactly from those of d
  // and the first and last max_lag values of d:
  //   sum_{k >= t} x_k x_{k-t} = sum d_k d_{k-t} - delta (sum_{k >= t} d_k + sum_{k < N-t} d_k)
  //                              + (N - t) delta^2,
  // with no cancellation as long as |delta| is small against the spread of e (c is a mean
  // over 4,096 samples). The initial state's right side h = sum_{k < K} (A^T)^k C^T e(k) is
  // accumulated forwards, and the fit from it follows from the normal equations:
  //   ||e - f||^2 = ||e||^2 - 2 x0^T h + x0^T S x0,  f(k) = C A^k x0,
  // which agrees with the explicit free response to about 1e-15 ||e||^2 (fit_percent_x0 to
  // 1e-6 percentage points at worst).
  double umean = 0, ymean = 0;
  for (Eigen::Index k = 0; k < N; ++k) {
    umean += u(k);
    ymean += y(k);
  }
  umean /= static_cast<double>(N);
  ymean /= static_cast<double>(N);
  const int L = max_lag;
  constexpr Eigen::Index kChunk = 4096;
  // d and v = u - mean(u) with the L values before the chunk in front (zeros before the start).
  std::vector<double> dbuf(static_cast<size_t>(L + kChunk), 0.0),
      vbuf(static_cast<size_t>(L + kChunk), 0.0);
  std::vector<double> ub(kChunk), yb(kChunk), yhat(kChunk);
  // The lagged sums, lag t at index L - t (the order of internal::LaggedProducts' lags):
  std::vector<double> rdd(static_cast<size_t>(L + 1), 0.0);  // sum d_k d_{k-t}, t = 1..L
  std::vector<double> rdv(static_cast<size_t>(L + 1), 0.0);  // sum d_k v_{k-t}, t = 0..L
  std::vector<double> rvd(static_cast<size_t>(L + 1), 0.0);  // sum d_{k-m} v_k, m = 1..L
  std::vector<double> dhead(static_cast<size_t>(L), 0.0), vhead(static_cast<size_t>(L), 0.0);
  double ee = 0, yy = 0, dsum = 0, dd = 0, vsum = 0, vv = 0, shift = 0;
  const Eigen::Index K = InitialStateWindow(scaled, N);
  InitialStateRightSide x0_rhs(scaled, K);
  std::vector<double> eb(kChunk);
  ChunkSimulator sim(scaled);
  for (Eigen::Index k0 = 0; k0 < N; k0 += kChunk) {
    const Eigen::Index len = std::min(kChunk, N - k0);
    u.CopyTo(k0, len, ub.data());
    y.CopyTo(k0, len, yb.data());
    sim.Run(ub.data(), yhat.data(), len);
    double* d = dbuf.data() + L;
    double* v = vbuf.data() + L;
    if (k0 == 0) {
      for (Eigen::Index k = 0; k < len; ++k) shift += yb[k] - yhat[k];
      shift /= static_cast<double>(len);
    }
    for (Eigen::Index k = 0; k < len; ++k) {
      const double e = yb[k] - yhat[k];
      eb[k] = e;
      ee += e * e;
      const double dy = yb[k] - ymean;
      yy += dy * dy;
      d[k] = e - shift;
      v[k] = ub[k] - umean;
      dsum += d[k];
      dd += d[k] * d[k];
      vsum += v[k];
      vv += v[k] * v[k];
    }
    if (k0 == 0) {
      for (Eigen::Index k = 0; k < std::min<Eigen::Index>(L, len); ++k) {
        dhead[static_cast<size_t>(k)] = d[k];
        vhead[static_cast<size_t>(k)] = v[k];
      }
    }
    // Lagged products over the chunk; the zeros before the record's start add nothing. By the
    // register-blocked kernel (internal/lagged_products.h): out[b] += sum_k x_k w_{k+b}, with
    // w = d - L or v - L the buffer's start, is lag t = L - b.
    internal::LaggedProducts(d, d - L, len, L, rdd.data());
    internal::LaggedProducts(v, d - L, len, L, rvd.data());
    internal::LaggedProducts(d, v - L, len, L + 1, rdv.data());
    // The initial state's right side, while the free response matters.
    if (k0 < K) x0_rhs.Add(k0, eb.data(), len);
    // The last L values move to the front for the next chunk.
    if (len >= L) {
      std::copy(d + len - L, d + len, dbuf.data());
      std::copy(v + len - L, v + len, vbuf.data());
    } else {
      std::copy(dbuf.begin() + len, dbuf.begin() + len + L, dbuf.begin());
      std::copy(vbuf.begin() + len, vbuf.begin() + len + L, vbuf.begin());
    }
  }
  // dbuf and vbuf now start with the record's last L values (zeros before its start).
  const double* dtail = dbuf.data();  // dtail[L - 1] is d_{N-1}
  const double* vtail = vbuf.data();
  const double Nd = static_cast<double>(N);
  const double delta = dsum / Nd;
  const double xx = std::max(0.0, dd - Nd * delta * delta);  // sum (e - mean e)^2

  ValidationReport r;
  r.samples = N;
  const double den = std::sqrt(yy);
  auto fit = [&](double err2) {
    if (!(den > 0)) return err2 == 0 ? 100.0 : -INFINITY;
    return 100.0 * (1.0 - std::sqrt(std::max(0.0, err2)) / den);
  };
  r.fit_percent = fit(ee);
  // Initial state: the normal equations S(K) x0 = h (minimum norm for unobservable
  // directions), as LeastSquaresInitialState solves them.
  if (n > 0) {
    const Eigen::MatrixXd S = FreeResponseGram(scaled, K);
    const Eigen::VectorXd h = x0_rhs.h();
    r.x0 = internal::SolveNormalEquations(S, h);
    r.fit_percent_x0 = fit(ee - 2.0 * r.x0.dot(h) + r.x0.dot(S * r.x0));
  } else {
    r.x0 = Eigen::VectorXd::Zero(0);
    r.fit_percent_x0 = r.fit_percent;
  }
  r.rms_error = sy * std::sqrt(ee / Nd);

  std::vector<double> white(static_cast<size_t>(L)), cross(static_cast<size_t>(2 * L + 1));
  double head = 0, tail = 0;  // sum of d over the first and the last t samples
  for (int t = 1; t <= L; ++t) {
    head += dhead[static_cast<size_t>(t - 1)];
    tail += dtail[L - t];
    const double s = rdd[static_cast<size_t>(L - t)] - delta * ((dsum - head) + (dsum - tail)) +
                     static_cast<double>(N - t) * delta * delta;
    white[static_cast<size_t>(t - 1)] = xx > 0 ? s / xx : 0.0;
  }
  const double norm = std::sqrt(xx * vv);
  double vh = 0, vt = 0;  // sum of v over the first and the last t samples
  for (int t = 0; t <= L; ++t) {
    if (t > 0) {
      vh += vhead[static_cast<size_t>(t - 1)];
      vt += vtail[L - t];
    }
    // t >= 0: sum_{k >= t} x_k v_{k-t} = rdv - delta sum_{j < N-t} v_j.
    const double pos = rdv[static_cast<size_t>(L - t)] - delta * (vsum - vt);
    cross[static_cast<size_t>(L + t)] = norm > 0 ? pos / norm : 0.0;
    if (t > 0) {
      // -t: sum_{k >= t} x_{k-t} v_k = rvd - delta sum_{k >= t} v_k.
      const double neg = rvd[static_cast<size_t>(L - t)] - delta * (vsum - vh);
      cross[static_cast<size_t>(L - t)] = norm > 0 ? neg / norm : 0.0;
    }
  }
  r.whiteness = MakeTest(1, white, 0.99, N);
  r.input_correlation = MakeTest(-L, cross, 0.99, N);
  return r;
}

}  // namespace sysid
