#include "sysid/margins.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>

#include "internal/enum_name.h"
#include "internal/frequency_grid.h"
#include "internal/line_search.h"
#include "internal/number_format.h"
#include "sysid/balancing.h"
#include "sysid/frequency_response.h"

namespace sysid {
namespace {

using Complex = std::complex<double>;
constexpr double kPi = M_PI;
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();

// 1 + D is treated as zero below this (relative to max(1, |D|)): the loop is then ill-posed and
// A - B (1 + D)^{-1} C does not exist. A few ulps: anything larger is a legitimate (if extreme)
// direct feed-through.
constexpr double kIllPosedTol = 8 * kEps;

// Local grids start at this fraction of a critical point's distance d to the circle: inside
// |w - theta| < d the response is smooth on the scale d, so 1% of d is ample.
constexpr double kInnerFraction = 0.01;

// A polished phase root is genuine when |Im L / |L|| is below this. At a true root polished to
// root_tol it is |d(Im L/|L|)/dw| * 1e-13, below 1e-4 unless a pole lies within ~1e-9 of the
// circle (and those are on-circle poles, whose brackets are skipped); a sign change through a
// jump of arg L (a pole or zero on the circle) leaves |sin(arg L)| = O(1) on both sides.
constexpr double kPhaseRootTol = 1e-4;

// A zero of L on the circle (e.g. at z = -1 from (z + 1) factors) evaluates to rounding noise
// of random sign, which must not count as a phase crossing. |L| is taken as zero when it is
// below kNoiseMultiple times the rounding level of its evaluation, eps times the sum of the
// magnitudes of the modal terms (LoopEvaluator::Noise): L is then known to fewer than 3
// digits. Without a modal form, below kZeroFloor times the median |L| over the grid
// (~500 eps of the loop's typical level).
constexpr double kNoiseMultiple = 1000;
constexpr double kZeroFloor = 1e-13;

// Sign changes between values this small (relative) are rounding noise of a real-valued L.
constexpr double kNoiseFloor = 64 * kEps;

// Ties between margins (equal to this relative precision) go to the lowest frequency.
constexpr double kTieTol = 1e-12;

// How many of the smallest local minima of |1 + L| on the grid are refined.
constexpr int kModulusCandidates = 8;

std::string Num(double v) { return internal::FormatG(v, 6); }

using internal::Zeroin;

// Eigenvalues of A - B c (1 + c D)^{-1} C, the closed loop of c L in negative feedback.
// Real arithmetic when c is real. Returns false when 1 + c D = 0 or the solver fails.
bool ClosedLoopEigenvalues(const StateSpace& L, Complex c, Eigen::VectorXcd* eig) {
  const Complex den = 1.0 + c * L.D;
  if (std::abs(den) <= kIllPosedTol * std::max(1.0, std::abs(c * L.D))) return false;
  const Complex g = c / den;
  if (L.order() == 0) {
    eig->resize(0);
    return true;
  }
  // Both closed loops are balanced before the eigenvalue iteration (balancing.h): L itself is,
  // but k B C can unbalance it again.
  if (g.imag() == 0.0) {
    const Eigen::MatrixXd Acl = L.A - g.real() * (L.B * L.C);
    return BalancedEigenvalues(Acl, eig);
  }
  const Eigen::MatrixXcd Acl = L.A.cast<Complex>() - g * (L.B * L.C).cast<Complex>();
  if (!Acl.allFinite()) return false;
  // The scaling depends on the magnitudes only.
  const Eigen::VectorXd t =
      BalancingScale(Acl.cwiseAbs(), Eigen::VectorXd(), Eigen::RowVectorXd());
  const Eigen::MatrixXcd scaled = t.cwiseInverse().asDiagonal() * Acl * t.asDiagonal();
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(scaled, false);
  if (es.info() != Eigen::Success) return false;
  *eig = es.eigenvalues();
  return true;
}

double CertificateResidual(const StateSpace& L, Complex c, double w) {
  if (L.order() == 0) {
    // No states: the loop 1/(1 + c D) loses well-posedness exactly when 1 + c D = 0.
    return std::abs(1.0 + c * L.D);
  }
  Eigen::VectorXcd eig;
  if (!ClosedLoopEigenvalues(L, c, &eig)) return kInf;
  const Complex z = std::polar(1.0, w);
  return (eig.array() - z).abs().minCoeff();
}

// L(z) = D + sum_l r_l / (z - p_l), the modal form of FrequencyEvaluator (frequency_response.h),
// built from the eigen-decomposition ComputeMargins needs anyway for the poles, with the
// condition of V estimated by LU (O(n^2)) instead of an SVD, and the complex divisions written
// out (std::complex division calls a slow, overflow-guarded library routine; here
// 1e-11 < |z - p| < 3, far from overflow in |z - p|^2, so the plain formula is exact to
// rounding). For 56 states it builds in ~1 ms instead of ~6 ms (FrequencyEvaluator's SVD) and
// is about twice as fast per point (measured, bench/margins_bench.cc).
// Falls back to FrequencyEvaluator (which then picks its Hessenberg form) when the eigenvectors
// are ill conditioned.
class LoopEvaluator {
 public:
  LoopEvaluator(const StateSpace& L, const Eigen::EigenSolver<Eigen::MatrixXd>* eig) : d_(L.D) {
    const Eigen::Index n = L.order();
    if (n == 0) return;
    if (eig != nullptr && eig->info() == Eigen::Success) {
      const Eigen::MatrixXcd V = eig->eigenvectors();
      Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
      // Same threshold as FrequencyEvaluator: residues lose ~log10(cond V) digits.
      if (lu.rcond() >= 1.0 / kMaxModalCondition) {
        const Eigen::VectorXcd vb = lu.solve(L.B.cast<Complex>());
        const Eigen::RowVectorXcd cv = L.C.cast<Complex>() * V;
        const Eigen::VectorXcd p = eig->eigenvalues();
        bool finite = true;
        for (Eigen::Index l = 0; l < n; ++l) {
          const Complex r = cv(l) * vb(l);
          finite = finite && std::isfinite(r.real()) && std::isfinite(r.imag());
          pr_.push_back(p(l).real());
          pi_.push_back(p(l).imag());
          rr_.push_back(r.real());
          ri_.push_back(r.imag());
        }
        if (finite) return;
        pr_.clear();
        pi_.clear();
        rr_.clear();
        ri_.clear();
      }
    }
    fallback_ = std::make_unique<FrequencyEvaluator>(L);
  }

  Complex operator()(Complex z) const {
    if (fallback_) return fallback_->AtZ(z);
    const double zr = z.real(), zi = z.imag();
    double sr = d_, si = 0;
    const size_t n = pr_.size();
    for (size_t l = 0; l < n; ++l) {
      // r / (z - p) = r conj(z - p) / |z - p|^2
      const double dr = zr - pr_[l], di = zi - pi_[l];
      const double inv = 1.0 / (dr * dr + di * di);
      sr += (rr_[l] * dr + ri_[l] * di) * inv;
      si += (ri_[l] * dr - rr_[l] * di) * inv;
    }
    return {sr, si};
  }

  /// The rounding level of operator()(z): eps (|D| + sum |r_l| / |z - p_l|) in modal form,
  /// FrequencyEvaluator's estimate (eps times the sum of the magnitudes of its terms) for the
  /// fallback.
  double Noise(Complex z) const {
    if (fallback_) {
      double rounding = 0;
      fallback_->AtZ(z, &rounding);
      return rounding;
    }
    double s = std::abs(d_);
    for (size_t l = 0; l < pr_.size(); ++l) {
      s += std::hypot(rr_[l], ri_[l]) / std::hypot(z.real() - pr_[l], z.imag() - pi_[l]);
    }
    return kEps * s;
  }

 private:
  static constexpr double kMaxModalCondition = 1e6;
  double d_;
  std::vector<double> pr_, pi_, rr_, ri_;
  std::unique_ptr<FrequencyEvaluator> fallback_;
};

struct CriticalPoint {
  double theta;  // angle in [0, pi]
  double dist;   // ||p| - 1|
  bool on_circle;
};

double DegreesOf(double rad) { return rad * 180.0 / kPi; }

}  // namespace

const char* ToString(MarginsStatus status) {
  static constexpr const char* kNames[] = {"success", "eigenvalue failure", "certificate failed"};
  return internal::EnumName<MarginsStatus::kCertificateFailed>(status, kNames, "unknown");
}

std::string MarginsOptions::Validate() const {
  if (linear_points < 16 || linear_points > 100000000) {
    return "linear_points is " + std::to_string(linear_points) + ": give 16 to 1e8";
  }
  if (log_points < 2 || log_points > 100000000) {
    return "log_points is " + std::to_string(log_points) + ": give 2 to 1e8";
  }
  if (!(min_log_w > 0 && min_log_w <= 0.1)) {
    return "min_log_w is " + Num(min_log_w) + " rad/sample: give a value in (0, 0.1]";
  }
  if (!(local_radius >= 0 && local_radius <= 1)) {
    return "local_radius is " + Num(local_radius) + ": give a value in [0, 1]";
  }
  if (!(local_ratio > 1 && local_ratio <= 2)) {
    return "local_ratio is " + Num(local_ratio) + ": give a value in (1, 2]";
  }
  if (!(min_offset > 0 && min_offset <= 1e-3)) {
    return "min_offset is " + Num(min_offset) + " rad/sample: give a value in (0, 1e-3]";
  }
  if (!(unit_circle_tol >= 0 && unit_circle_tol <= 1e-3)) {
    return "unit_circle_tol is " + Num(unit_circle_tol) + ": give a value in [0, 1e-3]";
  }
  if (!(root_tol > 0 && root_tol <= 1e-6)) {
    return "root_tol is " + Num(root_tol) + " rad/sample: give a value in (0, 1e-6]";
  }
  if (!(certificate_tol > 0 && certificate_tol < 1)) {
    return "certificate_tol is " + Num(certificate_tol) + ": give a value in (0, 1)";
  }
  return "";
}

double GainMarginCertificate(const StateSpace& L, double k, double w) {
  return CertificateResidual(Balance(L), Complex(k, 0.0), w);  // Balance validates L
}

double PhaseMarginCertificate(const StateSpace& L, double alpha_rad, double w) {
  return CertificateResidual(Balance(L), std::polar(1.0, alpha_rad), w);
}

namespace {

// The steps of ComputeMargins, in the order and with the numbers of the method in
// sysid/margins.h. Each works on the balanced loop L and records into the result `m`.

// Records the first failure only: later steps still run, and their results are reported.
void Fail(Margins* m, MarginsStatus status, const std::string& message) {
  if (m->status == MarginsStatus::kSuccess) {
    m->status = status;
    m->message = message;
  }
}

// Step 1's output: the critical points, the angles of the poles on the circle (sorted), and the
// eigen-decomposition of A that the modal evaluator reuses (null when n = 0).
struct CriticalPoints {
  std::vector<CriticalPoint> points;
  std::vector<double> on_circle;
  std::unique_ptr<Eigen::EigenSolver<Eigen::MatrixXd>> poles;
};

// 1. Critical points: poles and finite zeros near the unit circle.
CriticalPoints FindCriticalPoints(const StateSpace& L, const MarginsOptions& options, Margins* m) {
  CriticalPoints out;
  const int n = L.order();
  if (n > 0) {
    out.poles = std::make_unique<Eigen::EigenSolver<Eigen::MatrixXd>>(L.A, true);
    const Eigen::EigenSolver<Eigen::MatrixXd>& es = *out.poles;
    if (es.info() != Eigen::Success) {
      Fail(m, MarginsStatus::kEigenvalueFailure,
           "the eigenvalues of A (the poles of L) did not converge");
    } else {
      for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
        const Complex p = es.eigenvalues()(i);
        if (p.imag() < 0) continue;  // its conjugate has the same |angle|
        const double dist = std::abs(std::abs(p) - 1.0);
        if (dist > options.local_radius) continue;
        const bool oc = dist <= options.unit_circle_tol;
        const double theta = std::abs(std::arg(p));
        out.points.push_back({theta, dist, oc});
        if (oc) out.on_circle.push_back(theta);
      }
    }
    // Zeros: finite generalized eigenvalues of ([A B; C D], diag(I, 0)).
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 1, n + 1), N = M;
    M.topLeftCorner(n, n) = L.A;
    M.topRightCorner(n, 1) = L.B;
    M.bottomLeftCorner(1, n) = L.C;
    M(n, n) = L.D;
    N.topLeftCorner(n, n).setIdentity();
    Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> ges;
    ges.compute(M, N, false);
    if (ges.info() != Eigen::Success) {
      m->warnings.push_back(
          "the zeros of L could not be computed (QZ did not converge); the frequency grid is "
          "refined around the poles only");
    } else {
      for (Eigen::Index i = 0; i < ges.alphas().size(); ++i) {
        const double beta = ges.betas()(i);
        if (beta == 0.0) continue;
        const Complex z = ges.alphas()(i) / beta;
        if (!std::isfinite(z.real()) || !std::isfinite(z.imag()) || z.imag() < 0) continue;
        const double dist = std::abs(std::abs(z) - 1.0);
        if (dist > options.local_radius) continue;
        out.points.push_back({std::abs(std::arg(z)), dist, false});
      }
    }
  }
  std::sort(out.on_circle.begin(), out.on_circle.end());
  return out;
}

// 2. The grid: sorted, unique, in [0, pi], never at (or within half the smallest offset of) a
// pole on the circle.
std::vector<double> MakeGrid(const CriticalPoints& critical, const MarginsOptions& options) {
  std::vector<double> grid;
  const double h = kPi / options.linear_points;
  grid.reserve(static_cast<size_t>(options.linear_points + options.log_points) + 2 +
               critical.points.size() * 400);
  internal::AppendLinearGrid(options.linear_points, &grid);
  internal::AppendLogGrid(options.min_log_w, options.log_points, &grid);
  // Beyond delta_max the local spacing (ratio - 1) delta exceeds the linear grid's h.
  const double delta_max = h / (options.local_ratio - 1.0);
  for (const CriticalPoint& c : critical.points) {
    if (!c.on_circle) grid.push_back(c.theta);
    const double delta_min =
        c.on_circle ? options.min_offset : std::max(options.min_offset, kInnerFraction * c.dist);
    internal::AppendAround(c.theta, delta_min, delta_max, options.local_ratio, &grid);
  }
  internal::SortUnique(&grid);
  grid.erase(
      std::remove_if(grid.begin(), grid.end(), [](double w) { return !(w >= 0.0 && w <= kPi); }),
      grid.end());
  const std::vector<double>& on_circle = critical.on_circle;
  if (!on_circle.empty()) {
    const double keep_out = 0.5 * options.min_offset;
    grid.erase(std::remove_if(grid.begin(), grid.end(),
                              [&](double w) {
                                auto it = std::lower_bound(on_circle.begin(), on_circle.end(),
                                                           w - keep_out);
                                return it != on_circle.end() && *it <= w + keep_out;
                              }),
               grid.end());
  }
  return grid;
}

// L(e^{jw}) by the loop's evaluator, counting the evaluations (Margins::evaluations).
class CountingEvaluator {
 public:
  explicit CountingEvaluator(const LoopEvaluator& eval) : eval_(eval) {}
  Complex operator()(double w) const {
    ++count_;
    return eval_(std::polar(1.0, w));
  }
  double Noise(double w) const { return eval_.Noise(std::polar(1.0, w)); }
  int count() const { return count_; }

 private:
  const LoopEvaluator& eval_;
  mutable int count_ = 0;
};

// L on the grid. is_finite: L is a number there (the modulus margin's grid); valid: also
// nonzero (log|L| and arg L exist: the crossings' grid); blocked[i]: [grid[i], grid[i+1]]
// contains the angle of a pole on the circle.
struct GridValues {
  std::vector<double> w;
  std::vector<Complex> L;
  std::vector<char> is_finite, valid, blocked;
  size_t size() const { return w.size(); }
  bool usable(size_t i) const { return valid[i] && valid[i + 1] && !blocked[i]; }
};

GridValues EvaluateOnGrid(std::vector<double> grid, const std::vector<double>& on_circle,
                          const CountingEvaluator& at) {
  GridValues g;
  g.w = std::move(grid);
  const size_t G = g.w.size();
  g.L.resize(G);
  g.is_finite.resize(G);
  g.valid.resize(G);
  for (size_t i = 0; i < G; ++i) {
    g.L[i] = at(g.w[i]);
    g.is_finite[i] = std::isfinite(g.L[i].real()) && std::isfinite(g.L[i].imag());
    g.valid[i] = g.is_finite[i] && std::abs(g.L[i]) > 0;
  }
  g.blocked.assign(G, 0);
  for (double theta : on_circle) {
    auto it = std::upper_bound(g.w.begin(), g.w.end(), theta);
    if (it != g.w.begin() && it != g.w.end())
      g.blocked[static_cast<size_t>(it - g.w.begin()) - 1] = 1;
  }
  return g;
}

// 3a. Gain crossings: sign changes of log|L| (docs/margins.md, "What counts as a crossing").
// A grid value with |log|L|| within the rounding level of |L| (kNoiseFloor, or 16 times
// L's own rounding level relative to |L|) has no sign: |L| = 1 to rounding. A crossing is a
// change from a strictly positive to a strictly negative value (or back) across a run of such
// points; touching |L| = 1 (at w = 0 where |L| is even in w, e.g. a loop with DC gain exactly
// 1 and |L| < 1 elsewhere) is not a crossing, nor is rounding noise about 1.
std::vector<GainCrossing> FindGainCrossings(const GridValues& g, const CountingEvaluator& at,
                                            double fs, const MarginsOptions& options) {
  const size_t G = g.size();
  auto log_abs = [&](double w) { return std::log(std::abs(at(w))); };
  std::vector<double> gain_roots;
  {
    std::vector<int> sign(G, 0);
    std::vector<double> f(G, 0.0);
    for (size_t i = 0; i < G; ++i) {
      if (!g.valid[i]) continue;
      f[i] = std::log(std::abs(g.L[i]));
      double tol = kNoiseFloor;
      if (std::abs(f[i]) < 1e-6) tol = std::max(tol, 16 * at.Noise(g.w[i]) / std::abs(g.L[i]));
      sign[i] = f[i] > tol ? 1 : (f[i] < -tol ? -1 : 0);
    }
    long last = -1;  // the last grid point with a sign, connected to i by usable brackets
    for (size_t i = 0; i < G; ++i) {
      if (i > 0 && !g.usable(i - 1)) last = -1;
      if (!g.valid[i] || sign[i] == 0) continue;
      if (last >= 0 && sign[static_cast<size_t>(last)] != sign[i]) {
        const size_t a = static_cast<size_t>(last);
        gain_roots.push_back(Zeroin(log_abs, g.w[a], g.w[i], f[a], f[i], options.root_tol));
      }
      last = static_cast<long>(i);
    }
  }
  std::sort(gain_roots.begin(), gain_roots.end());
  std::vector<GainCrossing> out;
  for (size_t r = 0; r < gain_roots.size(); ++r) {
    const double w = gain_roots[r];
    if (r > 0 && w - gain_roots[r - 1] <= 2 * options.root_tol) continue;
    const Complex l = at(w);
    if (!std::isfinite(l.real()) || !std::isfinite(l.imag())) continue;
    GainCrossing c;
    c.w = w;
    c.hz = w * fs / (2 * kPi);
    double psi = std::arg(l);
    if (psi <= -kPi) psi = kPi;
    c.phase_deg = DegreesOf(psi);
    const double pm = kPi - std::abs(psi);
    c.phase_margin_deg = DegreesOf(pm);
    const double lag = std::fmod(psi + kPi, 2 * kPi);  // delay's phase lag that reaches -1
    c.delay_margin_samples = w > 0 ? pm / w : (pm == 0 ? 0.0 : kInf);
    c.destabilizing_delay_samples = w > 0 ? lag / w : (lag == 0 ? 0.0 : kInf);
    out.push_back(c);
  }
  return out;
}

// 3b. Phase crossings: Im L = 0 with Re L < 0; w = 0 and w = pi where L is real.
std::vector<PhaseCrossing> FindPhaseCrossings(const GridValues& g, const CountingEvaluator& at,
                                              double D, double fs, const MarginsOptions& options) {
  const size_t G = g.size();
  double median_abs = 0;
  bool dynamic = false;  // L - D not identically zero (otherwise Im L is zero everywhere)
  {
    std::vector<double> mags;
    mags.reserve(G);
    for (size_t i = 0; i < G; ++i) {
      if (!g.valid[i]) continue;
      mags.push_back(std::abs(g.L[i]));
      if (std::abs(g.L[i] - D) > kNoiseFloor * std::max(1.0, std::abs(D))) dynamic = true;
    }
    if (!mags.empty()) {
      std::nth_element(mags.begin(), mags.begin() + mags.size() / 2, mags.end());
      median_abs = mags[mags.size() / 2];
    }
  }
  const double zero_floor = kZeroFloor * median_abs;
  auto sin_arg = [&](double w) {
    const Complex l = at(w);
    return l.imag() / std::abs(l);
  };
  std::vector<std::pair<double, double>> phase_roots;  // (w, Re L)
  auto candidate = [&](double w, Complex l) {
    const double zero_level = std::max(zero_floor, kNoiseMultiple * at.Noise(w));
    if (l.real() < 0 && std::abs(l) > zero_level) phase_roots.emplace_back(w, l.real());
  };
  if (G > 0) {
    if (g.w.front() == 0.0 && g.valid.front()) candidate(0.0, g.L.front().real());
    if (g.w.back() == kPi && g.valid.back()) candidate(kPi, g.L.back().real());
  }
  if (dynamic) {
    std::vector<double> s(G);
    for (size_t i = 0; i < G; ++i) s[i] = g.valid[i] ? g.L[i].imag() / std::abs(g.L[i]) : 0.0;
    for (size_t i = 1; i + 1 < G; ++i) {
      // An exact zero of Im L on the grid, with a sign change across it.
      if (g.valid[i] && s[i] == 0.0 && g.usable(i - 1) && g.usable(i) &&
          ((s[i - 1] < 0 && s[i + 1] > 0) || (s[i - 1] > 0 && s[i + 1] < 0))) {
        candidate(g.w[i], g.L[i]);
      }
    }
    for (size_t i = 0; i + 1 < G; ++i) {
      if (!g.usable(i) || !((s[i] < 0 && s[i + 1] > 0) || (s[i] > 0 && s[i + 1] < 0))) continue;
      if (std::max(std::abs(s[i]), std::abs(s[i + 1])) <= kNoiseFloor) continue;
      // w = 0 and pi are endpoints where Im L = 0 identically; their values are rounding.
      if (g.w[i] == 0.0 || g.w[i + 1] == kPi) continue;
      const double w = Zeroin(sin_arg, g.w[i], g.w[i + 1], s[i], s[i + 1], options.root_tol);
      const Complex l = at(w);
      if (!std::isfinite(l.real()) || !std::isfinite(l.imag())) continue;
      if (std::abs(l.imag()) > kPhaseRootTol * std::abs(l)) continue;  // a jump, not a root
      candidate(w, l);
    }
  }
  std::sort(phase_roots.begin(), phase_roots.end());
  std::vector<PhaseCrossing> out;
  for (size_t r = 0; r < phase_roots.size(); ++r) {
    if (r > 0 && phase_roots[r].first - phase_roots[r - 1].first <= 2 * options.root_tol) continue;
    PhaseCrossing c;
    c.w = phase_roots[r].first;
    c.hz = c.w * fs / (2 * kPi);
    c.loop_gain = phase_roots[r].second;
    c.gain_margin_db = -20.0 * std::log10(std::abs(c.loop_gain));
    out.push_back(c);
  }
  return out;
}

// The gain margin (the smallest k = 1/|L| > 1 over the phase crossings), the phase and delay
// margins (the smallest over the gain crossings); ties go to the lowest frequency.
void SelectMargins(Margins* m) {
  for (const PhaseCrossing& c : m->phase_crossings) {
    const double k = 1.0 / std::abs(c.loop_gain);
    if (k > 1.0 && (!m->gain_margin || k < *m->gain_margin * (1 - kTieTol))) {
      m->gain_margin = k;
      m->gain_margin_db = c.gain_margin_db;
      m->gain_margin_w = c.w;
      m->gain_margin_hz = c.hz;
    }
  }
  for (const GainCrossing& c : m->gain_crossings) {
    if (!m->phase_margin_deg || c.phase_margin_deg < *m->phase_margin_deg - 180 * kTieTol) {
      m->phase_margin_deg = c.phase_margin_deg;
      m->phase_margin_w = c.w;
      m->phase_margin_hz = c.hz;
      const double psi = c.phase_deg;  // rotate L onto -1: alpha = sign(psi) PM
      m->phase_margin_rotation_deg = psi >= 0 ? c.phase_margin_deg : -c.phase_margin_deg;
    }
    if (!m->delay_margin_samples ||
        c.delay_margin_samples < *m->delay_margin_samples * (1 - kTieTol)) {
      m->delay_margin_samples = c.delay_margin_samples;
      m->delay_margin_hz = c.hz;
    }
    if (!m->destabilizing_delay_samples ||
        c.destabilizing_delay_samples < *m->destabilizing_delay_samples) {
      m->destabilizing_delay_samples = c.destabilizing_delay_samples;
    }
  }
}

// 4. Modulus margin: the kModulusCandidates smallest local minima of |1 + L| on the grid, each
// refined by Brent's minimizer between its neighbours.
void FindModulusMargin(const GridValues& g, const CountingEvaluator& at, double fs, Margins* m) {
  const size_t G = g.size();
  auto dist = [&](double w) { return std::abs(1.0 + at(w)); };
  std::vector<std::pair<double, size_t>> minima;
  // Over every point where L is finite, zeros of L included: L = 0 has min |1 + L| = 1.
  std::vector<double> md(G, kInf);
  for (size_t i = 0; i < G; ++i) {
    if (g.is_finite[i]) md[i] = std::abs(1.0 + g.L[i]);
  }
  for (size_t i = 0; i < G; ++i) {
    if (!g.is_finite[i]) continue;
    const bool left = i == 0 || md[i] <= md[i - 1];
    const bool right = i + 1 == G || md[i] <= md[i + 1];
    if (left && right) minima.emplace_back(md[i], i);
  }
  std::sort(minima.begin(), minima.end());
  m->modulus_margin = kInf;
  for (size_t c = 0; c < minima.size() && c < static_cast<size_t>(kModulusCandidates); ++c) {
    const size_t i = minima[c].second;
    double best_w = g.w[i], best = minima[c].first;
    const double lo = i > 0 && g.is_finite[i - 1] && !g.blocked[i - 1] ? g.w[i - 1] : g.w[i];
    const double hi = i + 1 < G && g.is_finite[i + 1] && !g.blocked[i] ? g.w[i + 1] : g.w[i];
    if (hi > lo) {
      // The bracket is two grid steps, and the grid step is at most a tenth of the scale on
      // which L varies there; a location error of 1e-8 bracket widths then changes the
      // (quadratic) minimum by ~1e-16 relative.
      const internal::BrentMinimum r = internal::BrentMinimize(
          dist, lo, hi, g.w[i], minima[c].first, 2 * kEps, 1e-8 * (hi - lo));
      if (std::isfinite(r.fx) && r.fx < best) {
        best = r.fx;
        best_w = r.x;
      }
    }
    if (best < m->modulus_margin) {
      m->modulus_margin = best;
      m->modulus_margin_w = best_w;
    }
  }
  m->modulus_margin_hz = m->modulus_margin_w * fs / (2 * kPi);
}

// 5. Closed loop: the eigenvalues of A - B (1 + D)^{-1} C and their largest modulus.
void AnalyzeClosedLoop(const StateSpace& L, Margins* m) {
  Eigen::VectorXcd cl;
  if (!ClosedLoopEigenvalues(L, Complex(1.0, 0.0), &cl)) {
    Fail(m, MarginsStatus::kEigenvalueFailure,
         "the eigenvalues of A - B (1 + D)^{-1} C (the closed-loop poles) did not converge");
    m->closed_loop_stable = false;
    m->max_pole_radius = kInf;
  } else {
    m->closed_loop_poles = cl;
    m->max_pole_radius = L.order() > 0 ? cl.cwiseAbs().maxCoeff() : 0.0;
    m->closed_loop_stable = m->max_pole_radius < 1.0;
  }
}

// One certificate: the distance from e^{jw} of the closed-loop pole of c L nearest it, into
// *residual; above the tolerance, a failure naming `margin` ("gain margin 6 dB at 10 Hz") and
// the factor c ("k", "e^{j alpha}").
void Certify(const StateSpace& L, Complex c, double w, const std::string& margin,
             const char* factor, const MarginsOptions& options, std::optional<double>* residual,
             Margins* m) {
  const double r = CertificateResidual(L, c, w);
  *residual = r;
  if (!(r <= options.certificate_tol)) {
    Fail(m, MarginsStatus::kCertificateFailed,
         margin + ": the nearest closed-loop pole of " + factor + " L is " + Num(r) +
             " from e^{jw} (tolerance " + Num(options.certificate_tol) + ")");
  }
}

// 6. Certificates: a closed-loop pole on the unit circle at each reported margin.
void CertifyMargins(const StateSpace& L, const MarginsOptions& options, Margins* m) {
  if (m->gain_margin) {
    Certify(L, Complex(*m->gain_margin, 0.0), *m->gain_margin_w,
            "gain margin " + Num(*m->gain_margin_db) + " dB at " + Num(*m->gain_margin_hz) + " Hz",
            "k", options, &m->gain_margin_certificate_residual, m);
  }
  if (m->phase_margin_deg) {
    const double alpha = *m->phase_margin_rotation_deg * kPi / 180.0;
    Certify(
        L, std::polar(1.0, alpha), *m->phase_margin_w,
        "phase margin " + Num(*m->phase_margin_deg) + " deg at " + Num(*m->phase_margin_hz) + " Hz",
        "e^{j alpha}", options, &m->phase_margin_certificate_residual, m);
  }
}

}  // namespace

Margins ComputeMargins(const StateSpace& loop, const MarginsOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  // Everything below works on the balanced realisation (balancing.h): the same L(z) and poles,
  // with eigenvalues, residues and closed-loop poles whose errors are relative to the loop's
  // own scale rather than to its largest entry (a companion-form plant has entries from 1e-11
  // to 2e8, and its closed-loop poles came out 1e-2 from the circle at a true gain margin).
  const StateSpace L = Balance(loop);  // validates loop
  if (const std::string err = options.Validate(); !err.empty()) {
    throw std::invalid_argument(err);
  }
  if (std::abs(1.0 + L.D) <= kIllPosedTol * std::max(1.0, std::abs(L.D))) {
    throw std::invalid_argument(
        "D is " + Num(L.D) +
        ": the loop is ill-posed (1 + D = 0, so 1/(1 + L) has no realization; a loop gain "
        "needs |1 + D| > 0, usually D = 0)");
  }
  Margins m;
  const double fs = L.sample_rate_hz;
  const CriticalPoints critical = FindCriticalPoints(L, options, &m);  // 1.
  m.unit_circle_pole_w = critical.on_circle;
  const LoopEvaluator eval(L, critical.poles.get());
  const CountingEvaluator at(eval);
  const GridValues grid =
      EvaluateOnGrid(MakeGrid(critical, options), critical.on_circle, at);  // 2.
  m.grid_points = static_cast<int>(grid.size());
  m.gain_crossings = FindGainCrossings(grid, at, fs, options);         // 3a.
  m.phase_crossings = FindPhaseCrossings(grid, at, L.D, fs, options);  // 3b.
  SelectMargins(&m);
  FindModulusMargin(grid, at, fs, &m);                  // 4.
  AnalyzeClosedLoop(L, &m);                             // 5.
  if (options.certify) CertifyMargins(L, options, &m);  // 6.
  m.evaluations = at.count();
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m.summary =
      MakeSummary(m.status == MarginsStatus::kSuccess ? SummaryStatus::kOk : SummaryStatus::kFailed,
                  m.message, m.warnings, m.seconds);
  return m;
}

}  // namespace sysid
