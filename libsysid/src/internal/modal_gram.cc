#include "internal/modal_gram.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <limits>
#include <utility>

namespace sysid::internal {
namespace {

using Complex = std::complex<double>;

constexpr double kEps = std::numeric_limits<double>::epsilon();
// An entry's numerator is the sum of at most five terms, each a product of two rounded factors
// (one of them a compensated sum): its rounding error is below about 8 eps times the sum of the
// terms' magnitudes; 16 leaves a factor of two.
constexpr double kBoundFactor = 16.0;
// Samples copied (scaled and shifted) from the record at a time.
constexpr Eigen::Index kChunk = 4096;

// s + t = a + b exactly (Knuth's TwoSum).
void TwoSum(double a, double b, double* s, double* t) {
  *s = a + b;
  const double bb = *s - a;
  *t = (a - (*s - bb)) + (b - bb);
}

// p + e = a * b exactly (Dekker's product without FMA, so the same on every x86-64).
void TwoProduct(double a, double b, double* p, double* e) {
  constexpr double kSplit = 134217729.0;  // 2^27 + 1
  auto split = [](double x, double* hi, double* lo) {
    const double c = kSplit * x;
    *hi = c - (c - x);
    *lo = x - *hi;
  };
  double ah, al, bh, bl;
  split(a, &ah, &al);
  split(b, &bh, &bl);
  *p = a * b;
  *e = ((ah * bh - *p) + ah * bl + al * bh) + al * bl;
}

// The sum of `n` terms with an error of about eps times the result (a cascade of TwoSums).
double AccurateSum(const double* terms, int n) {
  double s = 0, c = 0;
  for (int k = 0; k < n; ++k) {
    double e;
    TwoSum(s, terms[k], &s, &e);
    c += e;
  }
  return s + c;
}

// 1 - a b to about eps relative: the cancellation where a b is near 1 is what the Stein
// equations divide by.
Complex OneMinusProduct(Complex a, Complex b) {
  double p1, e1, p2, e2, p3, e3, p4, e4;
  TwoProduct(a.real(), b.real(), &p1, &e1);
  TwoProduct(a.imag(), b.imag(), &p2, &e2);
  TwoProduct(a.real(), b.imag(), &p3, &e3);
  TwoProduct(a.imag(), b.real(), &p4, &e4);
  const double re[] = {1.0, -p1, p2, -e1, e2};
  const double im[] = {-p3, -p4, -e3, -e4};
  return {AccurateSum(re, 5), AccurateSum(im, 4)};
}

// Sum over k = s .. L-1 of X(k) Y(k), where X(k+1) = alpha X(k) + bx u(k) and Y(k+1) =
// gamma Y(k) + by u(k) (bx, by in {0, 1}), from
//   (1 - alpha gamma) sum X Y = alpha by sum X u + gamma bx sum Y u + bx by sum u^2
//                               + X(s) Y(s) - X(L) Y(L),
// with `xu` = by sum X u, `yu` = bx sum Y u and `uu` = bx by sum u^2 over the same samples.
struct Entry {
  Complex value;
  double bound = 0;  // of the rounding error of `value`
};

Entry SteinSum(Complex alpha, Complex gamma, Complex xu, Complex yu, double uu, Complex xs,
               Complex ys, Complex xl, Complex yl) {
  const Complex t[] = {alpha * xu, gamma * yu, Complex(uu, 0.0), xs * ys, -(xl * yl)};
  Complex num = 0;
  double size = 0;
  for (const Complex& term : t) {
    num += term;
    size += std::abs(term);
  }
  const Complex den = OneMinusProduct(alpha, gamma);
  const double d = std::abs(den);
  return {num / den, kBoundFactor * kEps * size / d};
}

// z^m by repeated squaring.
Complex Power(Complex z, long m) {
  Complex r = 1.0;
  while (m > 0) {
    if (m & 1) r *= z;
    z *= z;
    m >>= 1;
  }
  return r;
}

// sum_{k=0}^{m-1} z^k and z^m by halving (S(2j) = S(j) (1 + z^j), S(j+1) = 1 + z S(j)): an
// error of about log2(m) eps of sum |z|^k, also where z is near 1 and (1 - z^m) / (1 - z)
// cancels.
std::pair<Complex, Complex> GeometricSum(Complex z, long m) {
  if (m <= 0) return {0.0, 1.0};
  if (m % 2 == 1) {
    const auto [sum, power] = GeometricSum(z, m - 1);
    return {1.0 + z * sum, z * power};
  }
  const auto [sum, power] = GeometricSum(z, m / 2);
  return {sum * (1.0 + power), power * power};
}

// Adds the real entries of sum X Y (S) and sum X conj(Y) (H) for the regressors X at column cx
// (Re X, and Im X at cx + 1 when px) and Y at cy into G, both triangles.
void PutProducts(Eigen::MatrixXd& G, Eigen::Index cx, bool px, Eigen::Index cy, bool py, Complex S,
                 Complex H) {
  auto put = [&G](Eigen::Index r, Eigen::Index c, double v) {
    G(r, c) = v;
    G(c, r) = v;
  };
  put(cx, cy, 0.5 * (S.real() + H.real()));                        // sum Re X Re Y
  if (py) put(cx, cy + 1, 0.5 * (S.imag() - H.imag()));            // sum Re X Im Y
  if (px) put(cx + 1, cy, 0.5 * (S.imag() + H.imag()));            // sum Im X Re Y
  if (px && py) put(cx + 1, cy + 1, 0.5 * (H.real() - S.real()));  // sum Im X Im Y
}

// s += x, compensated (Kahan); the sum is s - c. T: double or a vector of doubles.
template <class T>
__attribute__((always_inline)) inline void Compensated(const T& x, T* s, T* c) {
  const T y = x - *c;
  const T t = *s + y;
  *c = (t - *s) - y;
  *s = t;
}

// The one pass's state: the input regressors w, their compensated sums R = sum w u (c: the
// compensations) and g = sum w y; the initial state's regressors q = p^k, V = sum q u (and
// compensations), h = sum q y; U2 = sum u^2 (compensated), uy, yy. Split into real and
// imaginary parts, arrays over the modes, so that the per-sample loops vectorise over them.
struct Accumulators {
  explicit Accumulators(const ModalGramSpec& spec) {
    const Eigen::Index M = static_cast<Eigen::Index>(spec.modes.size());
    const Eigen::Index X = static_cast<Eigen::Index>(spec.x0.size());
    pr.resize(M);
    pi.resize(M);
    for (Eigen::Index a = 0; a < M; ++a) {
      pr(a) = spec.modes[static_cast<size_t>(a)].re;
      pi(a) = spec.modes[static_cast<size_t>(a)].im;
    }
    wr = wi = Rr = Ri = cRr = cRi = gr = gi = Eigen::ArrayXd::Zero(M);
    qpr.resize(X);
    qpi.resize(X);
    for (Eigen::Index q = 0; q < X; ++q) {
      qpr(q) = pr(spec.x0[static_cast<size_t>(q)].mode);
      qpi(q) = pi(spec.x0[static_cast<size_t>(q)].mode);
    }
    qr = Eigen::ArrayXd::Ones(X);
    qi = Vr = Vi = cVr = cVi = hr = hi = Eigen::ArrayXd::Zero(X);
  }
  Eigen::ArrayXd pr, pi, wr, wi, Rr, Ri, cRr, cRi, gr, gi;
  Eigen::ArrayXd qpr, qpi, qr, qi, Vr, Vi, cVr, cVi, hr, hi;
  double U2 = 0, cU2 = 0, uy = 0, yy = 0;
};

// `len` samples of the burn-in: the regressors run, nothing is summed.
void RunBurnIn(Accumulators& acc, Eigen::Index live, const double* u, Eigen::Index len) {
  const Eigen::Index M = acc.pr.size();
  double* __restrict w_r = acc.wr.data();
  double* __restrict w_i = acc.wi.data();
  const double* __restrict p_r = acc.pr.data();
  const double* __restrict p_i = acc.pi.data();
  double* __restrict q_r = acc.qr.data();
  double* __restrict q_i = acc.qi.data();
  const double* __restrict x_r = acc.qpr.data();
  const double* __restrict x_i = acc.qpi.data();
  for (Eigen::Index j = 0; j < len; ++j) {
    const double uk = u[j];
    for (Eigen::Index a = 0; a < M; ++a) {
      const double xr = w_r[a], xi = w_i[a];
      w_r[a] = p_r[a] * xr - p_i[a] * xi + uk;
      w_i[a] = p_i[a] * xr + p_r[a] * xi;
    }
    for (Eigen::Index q = 0; q < live; ++q) {
      const double xr = q_r[q], xi = q_i[q];
      q_r[q] = x_r[q] * xr - x_i[q] * xi;
      q_i[q] = x_i[q] * xr + x_r[q] * xi;
    }
  }
}

// Values of T (double, or a GCC/Clang vector of 2 or 4 doubles) at p and into p.
// (By reference: a 32-byte vector passed or returned by value would change the ABI between the
// SSE2 and AVX2 functions.)
template <class T>
__attribute__((always_inline)) inline T& Load(T& v, const double* p) {
  std::memcpy(&v, p, sizeof v);
  return v;
}
template <class T>
__attribute__((always_inline)) inline void Store(double* p, const T& v) {
  std::memcpy(p, &v, sizeof v);
}

// One fitted sample's sums and step for the modes a .. a + lanes - 1 (lanes = sizeof(T) / 8):
// R += w u and V += q u compensated, g += w y, h += q y, w <- p w + u, q <- p q.
template <class T>
__attribute__((always_inline)) inline void StepRegressors(const T& uk, const T& yk,
                                                          const double* p_r, const double* p_i,
                                                          double* w_r, double* w_i, double* R_r,
                                                          double* R_i, double* c_r, double* c_i,
                                                          double* g_r, double* g_i, bool driven) {
  T xr, xi, pr, pi, s, c, g;
  Load(xr, w_r);
  Load(xi, w_i);
  Load(pr, p_r);
  Load(pi, p_i);
  Compensated(xr * uk, &Load(s, R_r), &Load(c, c_r));
  Store(R_r, s);
  Store(c_r, c);
  Compensated(xi * uk, &Load(s, R_i), &Load(c, c_i));
  Store(R_i, s);
  Store(c_i, c);
  Store(g_r, Load(g, g_r) + xr * yk);
  Store(g_i, Load(g, g_i) + xi * yk);
  if (driven) {
    Store(w_r, pr * xr - pi * xi + uk);
  } else {
    Store(w_r, pr * xr - pi * xi);
  }
  Store(w_i, pi * xr + pr * xi);
}

// `len` fitted samples with the first `live` initial-state regressors running: each sample's
// sums, then the step to the next sample, V (a vector of W doubles) for W modes at a time and
// the rest one by one. Every operation is elementwise over the modes in the order written, so
// that the SSE2 (W = 2), AVX2 (W = 4, internal/simd.h) and plain (W = 1) instances give the same
// results (the file is compiled without FMA contraction).
template <class V, int W>
__attribute__((always_inline)) inline void RunFittedLanes(Accumulators& acc, Eigen::Index live,
                                                          const double* u, const double* y,
                                                          Eigen::Index len) {
  const Eigen::Index M = acc.pr.size();
  const Eigen::Index MW = M - M % W, LW = live - live % W;
  double U2 = acc.U2, cU2 = acc.cU2, uy = acc.uy, yy = acc.yy;
  for (Eigen::Index j = 0; j < len; ++j) {
    const double uk = u[j], yk = y[j];
    const V U = V{} + uk, Y = V{} + yk;
    for (Eigen::Index a = 0; a < MW; a += W) {
      StepRegressors<V>(U, Y, &acc.pr[a], &acc.pi[a], &acc.wr[a], &acc.wi[a], &acc.Rr[a],
                        &acc.Ri[a], &acc.cRr[a], &acc.cRi[a], &acc.gr[a], &acc.gi[a], true);
    }
    for (Eigen::Index a = MW; a < M; ++a) {
      StepRegressors<double>(uk, yk, &acc.pr[a], &acc.pi[a], &acc.wr[a], &acc.wi[a], &acc.Rr[a],
                             &acc.Ri[a], &acc.cRr[a], &acc.cRi[a], &acc.gr[a], &acc.gi[a], true);
    }
    for (Eigen::Index q = 0; q < LW; q += W) {
      StepRegressors<V>(U, Y, &acc.qpr[q], &acc.qpi[q], &acc.qr[q], &acc.qi[q], &acc.Vr[q],
                        &acc.Vi[q], &acc.cVr[q], &acc.cVi[q], &acc.hr[q], &acc.hi[q], false);
    }
    for (Eigen::Index q = LW; q < live; ++q) {
      StepRegressors<double>(uk, yk, &acc.qpr[q], &acc.qpi[q], &acc.qr[q], &acc.qi[q], &acc.Vr[q],
                             &acc.Vi[q], &acc.cVr[q], &acc.cVi[q], &acc.hr[q], &acc.hi[q], false);
    }
    Compensated(uk * uk, &U2, &cU2);
    uy += uk * yk;
    yy += yk * yk;
  }
  acc.U2 = U2;
  acc.cU2 = cU2;
  acc.uy = uy;
  acc.yy = yy;
}

typedef double Double2 __attribute__((vector_size(16)));
typedef double Double4 __attribute__((vector_size(32)));

void RunFittedSse2(Accumulators& acc, Eigen::Index live, const double* u, const double* y,
                   Eigen::Index len) {
  RunFittedLanes<Double2, 2>(acc, live, u, y, len);
}

#ifdef SYSID_SIMD_X86
__attribute__((target("avx2"))) void RunFittedAvx2(Accumulators& acc, Eigen::Index live,
                                                   const double* u, const double* y,
                                                   Eigen::Index len) {
  RunFittedLanes<Double4, 4>(acc, live, u, y, len);
}
#endif

using RunFittedKernel = void (*)(Accumulators&, Eigen::Index, const double*, const double*,
                                 Eigen::Index);

RunFittedKernel FittedKernel(SimdVariant variant) {
#ifdef SYSID_SIMD_X86
  if (variant == SimdVariant::kAvx2) return &RunFittedAvx2;
#endif
  (void)variant;
  return &RunFittedSse2;
}

// An entry pair (S = sum x y, H = sum x conj(y)) of the products of w_a with w_b (q < 0) or
// with the initial-state regressor q (b < 0), and where it goes in G.
struct Product {
  Eigen::Index a, b, q;
  Eigen::Index cx;
  bool px;
  Eigen::Index cy;
  bool py;
  Complex S = 0.0, H = 0.0;
};

// The products' sums formed sample by sample, as their definition reads (the regressors run
// from rest at sample 0; the sums over k = begin .. N-1), each summed per chunk and the chunks'
// sums added: a second pass over the record for the entries whose closed form is not accurate
// enough.
void SumProducts(const ModalGramSpec& spec, const AffineSignal& u, std::vector<Product>* list) {
  const Eigen::Index N = u.size, M = static_cast<Eigen::Index>(spec.modes.size());
  const Eigen::Index X = static_cast<Eigen::Index>(spec.x0.size());
  std::vector<double> wr(static_cast<size_t>(M), 0.0), wi(wr.size(), 0.0);
  std::vector<double> qr(static_cast<size_t>(X), 1.0), qi(qr.size(), 0.0);
  const size_t P = list->size();
  std::vector<double> sr(P, 0.0), si(P, 0.0), hr(P, 0.0), hi(P, 0.0);
  std::vector<double> ub(static_cast<size_t>(kChunk));
  for (Eigen::Index k0 = 0; k0 < N; k0 += kChunk) {
    const Eigen::Index len = std::min(kChunk, N - k0);
    u.CopyTo(k0, len, ub.data());
    for (Eigen::Index j = 0; j < len; ++j) {
      const Eigen::Index k = k0 + j;
      if (k >= spec.begin) {
        for (size_t e = 0; e < P; ++e) {
          const Product& p = (*list)[e];
          const double xr = wr[static_cast<size_t>(p.a)], xi = wi[static_cast<size_t>(p.a)];
          double yr = 0, yi = 0;
          if (p.q < 0) {
            yr = wr[static_cast<size_t>(p.b)];
            yi = wi[static_cast<size_t>(p.b)];
          } else if (k < spec.x0[static_cast<size_t>(p.q)].end) {
            yr = qr[static_cast<size_t>(p.q)];
            yi = qi[static_cast<size_t>(p.q)];
          }
          sr[e] += xr * yr - xi * yi;
          si[e] += xr * yi + xi * yr;
          hr[e] += xr * yr + xi * yi;
          hi[e] += xi * yr - xr * yi;
        }
      }
      const double uk = ub[static_cast<size_t>(j)];
      for (Eigen::Index a = 0; a < M; ++a) {
        const ModalGramSpec::Mode& md = spec.modes[static_cast<size_t>(a)];
        const double xr = wr[static_cast<size_t>(a)], xi = wi[static_cast<size_t>(a)];
        wr[static_cast<size_t>(a)] = md.re * xr - md.im * xi + uk;
        wi[static_cast<size_t>(a)] = md.im * xr + md.re * xi;
      }
      for (Eigen::Index q = 0; q < X; ++q) {
        const ModalGramSpec::Mode& md =
            spec.modes[static_cast<size_t>(spec.x0[static_cast<size_t>(q)].mode)];
        const double xr = qr[static_cast<size_t>(q)], xi = qi[static_cast<size_t>(q)];
        qr[static_cast<size_t>(q)] = md.re * xr - md.im * xi;
        qi[static_cast<size_t>(q)] = md.im * xr + md.re * xi;
      }
    }
    for (size_t e = 0; e < P; ++e) {
      (*list)[e].S += Complex(sr[e], si[e]);
      (*list)[e].H += Complex(hr[e], hi[e]);
      sr[e] = si[e] = hr[e] = hi[e] = 0.0;
    }
  }
}

}  // namespace

ModalNormalEquations ModalNormalEquationsClosedForm(const ModalGramSpec& spec,
                                                    const AffineSignal& u, const AffineSignal& y) {
  return ModalNormalEquationsClosedForm(spec, u, y,
                                        CpuHasAvx2() ? SimdVariant::kAvx2 : SimdVariant::kSse2);
}

ModalNormalEquations ModalNormalEquationsClosedForm(const ModalGramSpec& spec,
                                                    const AffineSignal& u, const AffineSignal& y,
                                                    SimdVariant variant) {
  CheckSimdVariant(variant, "ModalNormalEquationsClosedForm");
  const RunFittedKernel run_fitted = FittedKernel(variant);
  const Eigen::Index N = u.size;
  const long s = spec.begin;
  const Eigen::Index M = static_cast<Eigen::Index>(spec.modes.size());
  const Eigen::Index X = static_cast<Eigen::Index>(spec.x0.size());
  ModalNormalEquations r;
  r.G = Eigen::MatrixXd::Zero(spec.columns, spec.columns);
  r.g = Eigen::VectorXd::Zero(spec.columns);

  Accumulators acc(spec);
  // The regressors' values at the first fitted sample, and at each initial-state regressor's
  // end: w(L), R and U2 up to L (for the scale of the products with p^k), q(L).
  Eigen::ArrayXcd w_begin(M), q_begin(X), q_end(X);
  Eigen::MatrixXcd w_end(M, X), r_end(M, X);
  Eigen::ArrayXd u2_end(X);
  Eigen::Index live = X;  // the initial-state regressors not yet ended are a prefix
  auto end_regressors = [&](Eigen::Index k) {
    while (live > 0 && spec.x0[static_cast<size_t>(live - 1)].end <= k) {
      --live;
      for (Eigen::Index a = 0; a < M; ++a) {
        w_end(a, live) = Complex(acc.wr(a), acc.wi(a));
        r_end(a, live) = Complex(acc.Rr(a) - acc.cRr(a), acc.Ri(a) - acc.cRi(a));
      }
      u2_end(live) = acc.U2 - acc.cU2;
      q_end(live) = Complex(acc.qr(live), acc.qi(live));
    }
  };
  std::vector<double> ub(static_cast<size_t>(kChunk)), yb(ub.size());
  for (Eigen::Index k0 = 0; k0 < N; k0 += kChunk) {
    const Eigen::Index len = std::min(kChunk, N - k0);
    u.CopyTo(k0, len, ub.data());
    if (k0 + len > s) y.CopyTo(k0, len, yb.data());
    // Runs of samples between events: the first fitted sample, an x0 regressor's end.
    for (Eigen::Index j = 0; j < len;) {
      const Eigen::Index k = k0 + j;
      if (k < s) {  // burn-in: the regressors run, nothing is summed
        const Eigen::Index run = std::min<Eigen::Index>(len, s - k0) - j;
        RunBurnIn(acc, live, ub.data() + j, run);
        j += run;
        continue;
      }
      if (k == s) {
        for (Eigen::Index a = 0; a < M; ++a) w_begin(a) = Complex(acc.wr(a), acc.wi(a));
        for (Eigen::Index q = 0; q < X; ++q) q_begin(q) = Complex(acc.qr(q), acc.qi(q));
      }
      end_regressors(k);
      Eigen::Index stop = len;
      if (live > 0)
        stop = std::min<Eigen::Index>(stop, spec.x0[static_cast<size_t>(live - 1)].end - k0);
      run_fitted(acc, live, ub.data() + j, yb.data() + j, stop - j);
      j = stop;
    }
  }
  end_regressors(N);
  r.yy = acc.yy;
  const double uu = acc.U2 - acc.cU2;
  const Eigen::ArrayXd &pr = acc.pr, &pi = acc.pi, &wr = acc.wr, &wi = acc.wi, &Rr = acc.Rr,
                       &Ri = acc.Ri, &cRr = acc.cRr, &cRi = acc.cRi, &gr = acc.gr, &gi = acc.gi;
  const Eigen::ArrayXd &qpr = acc.qpr, &qpi = acc.qpi, &Vr = acc.Vr, &Vi = acc.Vi, &cVr = acc.cVr,
                       &cVi = acc.cVi, &hr = acc.hr, &hi = acc.hi;
  const double uy = acc.uy;

  // Entries whose bound is loose are summed sample by sample in a second pass (SumProducts).
  std::vector<Product> redo;
  auto accept = [&](double bound, double scale) {
    const double rel = bound / scale;
    const bool good = rel <= kModalGramTolerance;  // false also for NaN and a zero scale
    if (good) r.worst_bound = std::max(r.worst_bound, rel);
    return good;
  };
  Eigen::ArrayXcd lam(M), R(M), wN(M);
  for (Eigen::Index a = 0; a < M; ++a) {
    lam(a) = Complex(pr(a), pi(a));
    R(a) = Complex(Rr(a) - cRr(a), Ri(a) - cRi(a));
    wN(a) = Complex(wr(a), wi(a));
  }

  // sum w_a w_b (S) and sum w_a conj(w_b) (H), with the diagonal's sqrt(sum |w_a|^2) as scales.
  Eigen::ArrayXd scale_w(M);
  for (Eigen::Index a = 0; a < M; ++a) {
    const Entry h = SteinSum(lam(a), std::conj(lam(a)), R(a), std::conj(R(a)), uu, w_begin(a),
                             std::conj(w_begin(a)), wN(a), std::conj(wN(a)));
    scale_w(a) = std::sqrt(std::max(h.value.real(), 0.0));
  }
  for (Eigen::Index a = 0; a < M; ++a) {
    const ModalGramSpec::Mode& ma = spec.modes[static_cast<size_t>(a)];
    for (Eigen::Index b = a; b < M; ++b) {
      const ModalGramSpec::Mode& mb = spec.modes[static_cast<size_t>(b)];
      const Entry S =
          SteinSum(lam(a), lam(b), R(a), R(b), uu, w_begin(a), w_begin(b), wN(a), wN(b));
      const Entry H = SteinSum(lam(a), std::conj(lam(b)), R(a), std::conj(R(b)), uu, w_begin(a),
                               std::conj(w_begin(b)), wN(a), std::conj(wN(b)));
      if (accept(std::max(S.bound, H.bound), scale_w(a) * scale_w(b))) {
        PutProducts(r.G, ma.col, ma.pair, mb.col, mb.pair, S.value, H.value);
      } else {
        redo.push_back({a, b, -1, ma.col, ma.pair, mb.col, mb.pair});
      }
    }
    // With u (D): sum w_a u = R_a.
    if (spec.d_col >= 0) {
      PutProducts(r.G, spec.d_col, false, ma.col, ma.pair, R(a), std::conj(R(a)));
    }
    r.g(ma.col) = gr(a);
    if (ma.pair) r.g(ma.col + 1) = gi(a);
  }
  if (spec.d_col >= 0) {
    r.G(spec.d_col, spec.d_col) = uu;
    r.g(spec.d_col) = uy;
  }

  // The initial state's regressors: sums of geometric sequences over k = s .. L-1.
  Eigen::ArrayXcd xp(X);
  for (Eigen::Index q = 0; q < X; ++q) xp(q) = Complex(qpr(q), qpi(q));
  auto geometric = [&](Complex z, long end) {
    return Power(z, s) * GeometricSum(z, end - s).first;
  };
  Eigen::ArrayXd scale_q(X);
  for (Eigen::Index q = 0; q < X; ++q) {
    const long end = spec.x0[static_cast<size_t>(q)].end;
    scale_q(q) = std::sqrt(std::max(geometric(xp(q) * std::conj(xp(q)), end).real(), 0.0));
  }
  for (Eigen::Index q = 0; q < X; ++q) {
    const ModalGramSpec::X0& xq = spec.x0[static_cast<size_t>(q)];
    const bool pq = spec.modes[static_cast<size_t>(xq.mode)].pair;
    for (Eigen::Index t = q; t < X; ++t) {
      const ModalGramSpec::X0& xt = spec.x0[static_cast<size_t>(t)];
      const long end = std::min(xq.end, xt.end);
      PutProducts(r.G, xq.col, pq, xt.col, spec.modes[static_cast<size_t>(xt.mode)].pair,
                  geometric(xp(q) * xp(t), end), geometric(xp(q) * std::conj(xp(t)), end));
    }
    const Complex V(Vr(q) - cVr(q), Vi(q) - cVi(q));
    if (spec.d_col >= 0) PutProducts(r.G, spec.d_col, false, xq.col, pq, V, std::conj(V));
    r.g(xq.col) = hr(q);
    if (pq) r.g(xq.col + 1) = hi(q);
    // With the input regressors: (1 - p_a x) sum w_a x^k = x V + w_a(s) x^s - w_a(L) x^L.
    const Complex x = xp(q), xs = q_begin(q), xl = q_end(q);
    for (Eigen::Index a = 0; a < M; ++a) {
      const ModalGramSpec::Mode& ma = spec.modes[static_cast<size_t>(a)];
      const Complex wl = w_end(a, q), rl = r_end(a, q);
      // The scale: sum |w_a|^2 up to L.
      const Entry h = SteinSum(lam(a), std::conj(lam(a)), rl, std::conj(rl), u2_end(q), w_begin(a),
                               std::conj(w_begin(a)), wl, std::conj(wl));
      const Entry S = SteinSum(lam(a), x, 0.0, V, 0.0, w_begin(a), xs, wl, xl);
      const Entry H = SteinSum(lam(a), std::conj(x), 0.0, std::conj(V), 0.0, w_begin(a),
                               std::conj(xs), wl, std::conj(xl));
      if (accept(h.bound, h.value.real()) &&
          accept(std::max(S.bound, H.bound),
                 std::sqrt(std::max(h.value.real(), 0.0)) * scale_q(q))) {
        PutProducts(r.G, ma.col, ma.pair, xq.col, pq, S.value, H.value);
      } else {
        redo.push_back({a, -1, q, ma.col, ma.pair, xq.col, pq});
      }
    }
  }
  // Where more than half of the products need the second pass, one outer product per sample
  // (the caller's) is cheaper.
  const size_t products = static_cast<size_t>(M * (M + 1) / 2 + M * X);
  if (2 * redo.size() > products) return r;
  r.summed = static_cast<long>(redo.size());
  if (!redo.empty()) SumProducts(spec, u, &redo);
  for (const Product& e : redo) PutProducts(r.G, e.cx, e.px, e.cy, e.py, e.S, e.H);
  r.ok = r.G.allFinite() && r.g.allFinite() && std::isfinite(r.yy);
  return r;
}

}  // namespace sysid::internal
