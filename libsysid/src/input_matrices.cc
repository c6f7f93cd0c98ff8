#include "sysid/input_matrices.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include "internal/modal_fit.h"
#include "internal/modal_gram.h"
#include "internal/normal_equations.h"

namespace sysid {
namespace {

// The initial state's regressors C A^k (or p^k per mode) enter the fit while they are above
// this fraction of their start; later they are below rounding of the other regressors.
constexpr double kX0Floor = 1e-13;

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
  if (burn < 0 && options.estimate_x0) burn = 0;
  if (burn < 0) {
    double rho = 0.0;
    if (n > 0)
      rho = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
    const double decay = (rho > 0 && rho < 1) ? std::log(1e-6) / std::log(rho) : 0.0;
    burn = static_cast<long>(std::min<double>(std::ceil(decay), 0.05 * static_cast<double>(N)));
    if (rho >= 1) burn = static_cast<long>(0.05 * static_cast<double>(N));
  }
  const Eigen::Index mb = n + (options.estimate_d ? 1 : 0);  // B, D
  const Eigen::Index nx = options.estimate_x0 ? n : 0;
  const Eigen::Index m = mb + nx;
  // The x0 regressors C A^k are kept while the slowest mode is above kX0Floor of its start.
  long x0_window = 0;
  if (nx > 0) {
    const double rho =
        Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
    x0_window = rho < 1 ? static_cast<long>(std::min<double>(
                              std::ceil(std::log(kX0Floor) / std::log(std::max(rho, 1e-300))) + n,
                              static_cast<double>(N)))
                        : static_cast<long>(N);
  }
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
  // psi(k)^T = (C A^k)^T, the x0 regressors.
  Eigen::VectorXd psi = Ct, nextpsi(n);
  long rows = 0;
  bool with_x0 = nx > 0;  // inside the x0 window (whole chunks)
  Eigen::VectorXd ychunk(chunk);
  auto flush = [&]() {
    if (rows == 0) return;
    const Eigen::Index cols = with_x0 ? m : mb;
    auto P = Phi.topLeftCorner(rows, cols);
    G.topLeftCorner(cols, cols).selfadjointView<Eigen::Lower>().rankUpdate(P.transpose());
    g.head(cols).noalias() += P.transpose() * ychunk.head(rows);
    rows = 0;
  };
  for (Eigen::Index k = 0; k < N; ++k) {
    if (k >= burn) {
      Phi.row(rows).head(n) = phic.transpose();
      if (options.estimate_d) Phi(rows, n) = u(k);
      if (with_x0) Phi.row(rows).segment(mb, nx) = psi.transpose();
      ychunk(rows) = y(k);
      yy += y(k) * y(k);
      if (++rows == chunk) {
        flush();
        if (k + 1 >= x0_window) with_x0 = false;
      }
    }
    nextc.noalias() = At * phic;
    nextc += Ct * u(k);
    phic.swap(nextc);
    if (with_x0) {
      nextpsi.noalias() = At * psi;
      psi.swap(nextpsi);
    }
  }
  flush();
  G.triangularView<Eigen::StrictlyUpper>() = G.transpose();

  InputMatricesResult r;
  const Eigen::VectorXd theta = internal::SolveNormalEquations(G, g, &r.condition);
  r.B = theta.head(n);
  r.D = options.estimate_d ? theta(n) : 0.0;
  r.x0 = nx > 0 ? Eigen::VectorXd(theta.segment(mb, nx)) : Eigen::VectorXd::Zero(n);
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

// Either kind of signal FitWithFixedPolesOn takes, as internal/modal_gram.h reads it.
internal::AffineSignal AsAffine(const Eigen::VectorXd& v) { return internal::AffineSignal::Of(v); }
const internal::AffineSignal& AsAffine(const internal::AffineSignal& a) { return a; }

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

namespace {

// FitWithFixedPoles on any signals with u(k), y(k) (plain vectors, or the identification's
// scaled and detrended view of the record: internal/affine_signal.h), N samples each.
template <class Signal>
ModalFitResult FitWithFixedPolesOn(const Eigen::VectorXcd& poles, const Signal& u, const Signal& y,
                                   Eigen::Index N, const InputMatricesOptions& options) {
  const PoleSet set = GroupPoles(poles);
  const Eigen::Index nr = static_cast<Eigen::Index>(set.real.size());
  const Eigen::Index nc = static_cast<Eigen::Index>(set.pairs.size());
  const Eigen::Index n = nr + 2 * nc;
  double rho = 0;
  for (Eigen::Index k = 0; k < poles.size(); ++k) rho = std::max(rho, std::abs(poles(k)));
  const long burn = options.burn_in >= 0  ? options.burn_in
                    : options.estimate_x0 ? 0
                                          : DefaultBurnIn(rho, N);
  const Eigen::Index mb = n + (options.estimate_d ? 1 : 0);  // residues, D
  // The initial state's regressors: p^k for a real pole, (Re p^k, Im p^k) for a pair; one
  // "x0 mode" per real pole or pair, longest-lived first, so that the live ones (above
  // kX0Floor of their start) are a prefix: after the slow modes' window only B and D remain.
  struct X0Mode {
    bool pair;
    Eigen::Index index;  // into the real poles or the pairs
    long window;         // samples with |p|^k > kX0Floor
  };
  std::vector<X0Mode> x0_modes;
  if (options.estimate_x0) {
    auto window = [&](double r) {
      if (!(r > 0)) return 1L;
      if (r >= 1) return static_cast<long>(N);
      return static_cast<long>(std::min<double>(std::ceil(std::log(kX0Floor) / std::log(r)) + 1,
                                                static_cast<double>(N)));
    };
    for (Eigen::Index l = 0; l < nr; ++l)
      x0_modes.push_back({false, l, window(std::abs(set.real[l]))});
    for (Eigen::Index l = 0; l < nc; ++l)
      x0_modes.push_back({true, l, window(std::abs(set.pairs[l]))});
    std::stable_sort(x0_modes.begin(), x0_modes.end(),
                     [](const X0Mode& a, const X0Mode& b) { return a.window > b.window; });
  }
  // x0 column offsets (after the B/D columns) of each x0 mode, and the columns in use when the
  // first `live` modes are live.
  std::vector<Eigen::Index> x0_cols(x0_modes.size() + 1, 0);
  for (size_t q = 0; q < x0_modes.size(); ++q)
    x0_cols[q + 1] = x0_cols[q] + (x0_modes[q].pair ? 2 : 1);
  const Eigen::Index nx = x0_cols.back();
  const Eigen::Index m = mb + nx;
  if (N - burn < m + 2) {
    throw std::invalid_argument("FitWithFixedPoles: " + std::to_string(N) +
                                " samples are too few to fit " + std::to_string(m) +
                                " parameters after a burn-in of " + std::to_string(burn));
  }
  Eigen::VectorXd ar(nr);
  for (Eigen::Index l = 0; l < nr; ++l) ar(l) = set.real[l];
  Eigen::VectorXd pre(nc), pim(nc);
  for (Eigen::Index l = 0; l < nc; ++l) {
    pre(l) = set.pairs[l].real();
    pim(l) = set.pairs[l].imag();
  }
  const long chunk = std::max<long>(64, options.chunk_rows);
  Eigen::MatrixXd G;
  Eigen::VectorXd g;
  double yy = 0.0;
  ModalFitResult r;
  if (options.closed_form) {
    // The same regressors, described for internal/modal_gram.h: the x0 regressors end where the
    // per-sample loop below drops them (after the first whole chunk reaching their window).
    internal::ModalGramSpec spec;
    for (Eigen::Index l = 0; l < nr; ++l) spec.modes.push_back({set.real[l], 0.0, false, l});
    for (Eigen::Index l = 0; l < nc; ++l) {
      spec.modes.push_back({set.pairs[l].real(), set.pairs[l].imag(), true, nr + 2 * l});
    }
    for (size_t q = 0; q < x0_modes.size(); ++q) {
      const long chunks = std::max<long>(1, (x0_modes[q].window - burn + chunk - 1) / chunk);
      const long end = std::min<long>(burn + chunks * chunk, static_cast<long>(N));
      spec.x0.push_back(
          {x0_modes[q].pair ? nr + x0_modes[q].index : x0_modes[q].index, mb + x0_cols[q], end});
    }
    spec.d_col = options.estimate_d ? n : -1;
    spec.columns = m;
    spec.begin = burn;
    internal::ModalNormalEquations ne =
        internal::ModalNormalEquationsClosedForm(spec, AsAffine(u), AsAffine(y));
    r.closed_form = ne.ok;
    if (ne.ok) {
      G = std::move(ne.G);
      g = std::move(ne.g);
      yy = ne.yy;
      r.closed_form_bound = ne.worst_bound;
      r.closed_form_summed = ne.summed;
    }
  }
  if (!r.closed_form) {
    // Regressor state: w_l(k+1) = p_l w_l(k) + u(k); columns: real poles, then (Re w, Im w) of
    // each pair.
    Eigen::VectorXd wr = Eigen::VectorXd::Zero(nr);
    Eigen::VectorXd cre = Eigen::VectorXd::Zero(nc), cim = Eigen::VectorXd::Zero(nc);
    G = Eigen::MatrixXd::Zero(m, m);
    g = Eigen::VectorXd::Zero(m);
    // Regressors stored transposed (one contiguous column per sample), G += PhiT PhiT^T.
    Eigen::MatrixXd PhiT(m, chunk);
    Eigen::VectorXd ychunk(chunk);
    long rows = 0;
    size_t live = x0_modes.size();  // x0 modes whose window covers the current chunk
    auto flush = [&]() {
      if (rows == 0) return;
      const Eigen::Index cols = mb + x0_cols[live];
      auto P = PhiT.topLeftCorner(cols, rows);
      G.topLeftCorner(cols, cols).selfadjointView<Eigen::Lower>().rankUpdate(P);
      g.head(cols).noalias() += P * ychunk.head(rows);
      rows = 0;
    };
    // The x0 regressors' state: q = p^k (real), (qre, qim) = p^k (pairs), in x0-mode order.
    Eigen::VectorXd q0(x0_modes.size()), q1(x0_modes.size());
    for (size_t q = 0; q < x0_modes.size(); ++q) {
      q0(static_cast<Eigen::Index>(q)) = 1.0;
      q1(static_cast<Eigen::Index>(q)) = 0.0;
    }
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
        for (size_t q = 0; q < live; ++q) {
          double* x = out + mb + x0_cols[q];
          x[0] = q0(static_cast<Eigen::Index>(q));
          if (x0_modes[q].pair) x[1] = q1(static_cast<Eigen::Index>(q));
        }
        ychunk(rows) = y(k);
        yy += y(k) * y(k);
        if (++rows == chunk) {
          flush();
          while (live > 0 && x0_modes[live - 1].window <= k + 1) --live;
        }
      }
      for (size_t q = 0; q < live; ++q) {
        const Eigen::Index e = static_cast<Eigen::Index>(q);
        const X0Mode& xm = x0_modes[q];
        if (xm.pair) {
          const double re = pre(xm.index) * q0(e) - pim(xm.index) * q1(e);
          q1(e) = pim(xm.index) * q0(e) + pre(xm.index) * q1(e);
          q0(e) = re;
        } else {
          q0(e) *= ar(xm.index);
        }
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
  }

  const Eigen::VectorXd theta = internal::SolveNormalEquations(G, g, &r.condition);
  const double rss = std::max(0.0, yy - 2.0 * theta.dot(g) + theta.dot(G * theta));
  r.burn_in = burn;
  r.samples_used = N - burn;
  r.rms_residual = std::sqrt(rss / static_cast<double>(r.samples_used));

  // Real modal realisation, each block scaled so that |B_blk| = |C_blk|; x0 in its coordinates.
  StateSpace& s = r.model;
  r.x0 = Eigen::VectorXd::Zero(n);
  std::vector<double> alpha(static_cast<size_t>(n), 0.0), beta(static_cast<size_t>(n), 0.0);
  for (size_t q = 0; q < x0_modes.size(); ++q) {
    const Eigen::Index at = mb + x0_cols[q];
    const Eigen::Index first = x0_modes[q].pair ? nr + 2 * x0_modes[q].index : x0_modes[q].index;
    alpha[static_cast<size_t>(first)] = theta(at);
    if (x0_modes[q].pair) beta[static_cast<size_t>(first)] = theta(at + 1);
  }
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
    // Free response C x0 p^k = alpha p^k.
    if (s.C(l) != 0.0) r.x0(l) = alpha[static_cast<size_t>(l)] / s.C(l);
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
    // Free response C A^k x0 = rho^k (cos(k th) (C1 x1 + C2 x2) + sin(k th) (C2 x1 - C1 x2)) =
    // alpha Re p^k + beta Im p^k: x = [[C1, C2], [C2, -C1]] [alpha; beta] / |C|^2.
    const double a = alpha[static_cast<size_t>(i)], b = beta[static_cast<size_t>(i)];
    const double d1 = s.C(i), d2 = s.C(i + 1), cc = d1 * d1 + d2 * d2;
    if (cc > 0) {
      r.x0(i) = (d1 * a + d2 * b) / cc;
      r.x0(i + 1) = (d2 * a - d1 * b) / cc;
    }
  }
  return r;
}

}  // namespace

ModalFitResult FitWithFixedPoles(const Eigen::VectorXcd& poles, const Eigen::VectorXd& u,
                                 const Eigen::VectorXd& y, const InputMatricesOptions& options) {
  if (u.size() != y.size()) {
    throw std::invalid_argument("FitWithFixedPoles: u has " + std::to_string(u.size()) +
                                " samples, y " + std::to_string(y.size()));
  }
  return FitWithFixedPolesOn(poles, u, y, u.size(), options);
}

namespace internal {
ModalFitResult FitWithFixedPoles(const Eigen::VectorXcd& poles, const AffineSignal& u,
                                 const AffineSignal& y, const InputMatricesOptions& options) {
  if (u.size != y.size) {
    throw std::invalid_argument("FitWithFixedPoles: u has " + std::to_string(u.size) +
                                " samples, y " + std::to_string(y.size));
  }
  return FitWithFixedPolesOn(poles, u, y, u.size, options);
}
}  // namespace internal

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
    const double radius = pair ? std::sqrt(std::abs(block.determinant())) : std::abs(block(0, 0));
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
