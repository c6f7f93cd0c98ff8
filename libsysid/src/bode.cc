#include "sysid/bode.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "internal/line_search.h"
#include "internal/number_format.h"
#include "sysid/balancing.h"
#include "sysid/frequency_response.h"
#include "sysid/sparse_model.h"

namespace sysid {
namespace {

using Complex = std::complex<double>;
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Largest number of grid maxima refined: an all-pass or flat response has a "local maximum"
// at almost every grid point (rounding noise); the 64 highest are enough, since refinement
// raises a maximum by at most the grid's local variation.
constexpr int kMaxRefinedMaxima = 64;

// Golden-section steps of the sparse peak search (SummarizeSparseResponse): each shrinks the
// bracket by 0.618; 80 steps take the two-grid-step bracket below 1e-16 relative, beyond which
// |G| values no longer order.
constexpr int kSparseGoldenSteps = 80;

// The peak search grid spans [kGridLowFraction * f_s/2, f_s/2] on a log scale (plus 0).
constexpr double kGridLowFraction = 1e-6;

std::string Shortest(double v) { return internal::FormatShortest(v); }

double PrincipalPhaseDeg(Complex g) {
  const double p = std::arg(g) * (180.0 / M_PI);
  return p <= -180.0 ? 180.0 : p;  // arg is in [-pi, pi]; the first point is in (-180, 180]
}

// G(z) and dG/dz = -C (zI - A)^{-2} B from the Hessenberg form A = Q H Q^T: one elimination of
// (zI - H) with pivoting between neighbouring rows (as in FrequencyEvaluator), applied to two
// right-hand sides. O(n^2) per point and backward stable whatever the eigenvectors.
class ResponseWithDerivative {
 public:
  explicit ResponseWithDerivative(const StateSpace& sys) : fs_(sys.sample_rate_hz), d_(sys.D) {
    if (sys.order() == 0) return;
    Eigen::HessenbergDecomposition<Eigen::MatrixXd> hess(sys.A);
    const Eigen::MatrixXd Q = hess.matrixQ();
    H_ = hess.matrixH();
    b_ = Q.transpose() * sys.B;
    c_ = sys.C * Q;
  }

  // Writes G and dG/dz at z.
  void AtZ(Complex z, Complex* g, Complex* dg) const {
    const Eigen::Index n = H_.rows();
    if (n == 0) {
      *g = d_;
      *dg = 0.0;
      return;
    }
    Eigen::MatrixXcd M = -H_.cast<Complex>();
    M.diagonal().array() += z;
    std::vector<char> swapped(static_cast<size_t>(n), 0);
    std::vector<Complex> mult(static_cast<size_t>(n), Complex(0));
    for (Eigen::Index k = 0; k + 1 < n; ++k) {
      if (std::abs(M(k + 1, k)) > std::abs(M(k, k))) {
        M.row(k).tail(n - k).swap(M.row(k + 1).tail(n - k));
        swapped[k] = 1;
      }
      if (M(k, k) == Complex(0)) continue;
      const Complex f = M(k + 1, k) / M(k, k);
      M.row(k + 1).tail(n - k) -= f * M.row(k).tail(n - k);
      mult[k] = f;
    }
    auto solve = [&](Eigen::VectorXcd& x) {
      for (Eigen::Index k = 0; k + 1 < n; ++k) {
        if (swapped[k]) std::swap(x(k), x(k + 1));
        x(k + 1) -= mult[k] * x(k);
      }
      for (Eigen::Index k = n - 1; k >= 0; --k) {
        Complex acc = x(k);
        for (Eigen::Index j = k + 1; j < n; ++j) acc -= M(k, j) * x(j);
        x(k) = acc / M(k, k);
      }
    };
    Eigen::VectorXcd x = b_.cast<Complex>();
    solve(x);  // x = (zI - H)^{-1} b
    const Complex cx = (c_.cast<Complex>() * x)(0);
    solve(x);  // x = (zI - H)^{-2} b
    *g = cx + d_;
    *dg = -(c_.cast<Complex>() * x)(0);
  }

  // d|G|^2/df at f (Hz): 2 Re(conj(G) dG/dz dz/dw) dw/df, z = e^{jw}, w = 2 pi f / f_s.
  double SlopeOfSquaredGain(double hz) const {
    const double w = 2.0 * M_PI * hz / fs_;
    const Complex z = std::polar(1.0, w);
    Complex g, dg;
    AtZ(z, &g, &dg);
    return 2.0 * std::real(std::conj(g) * dg * Complex(0.0, 1.0) * z) * (2.0 * M_PI / fs_);
  }

 private:
  double fs_;
  double d_;
  Eigen::MatrixXd H_;
  Eigen::VectorXd b_;
  Eigen::RowVectorXd c_;
};

struct Maximum {
  double hz = 0;
  double gain = 0;
  bool edge = false;
};

// Refines a grid maximum bracketed by [lo, hi]: Brent on -|G|, then bisection on the sign of
// d|G|^2/df (positive below the maximum, negative above), which locates it to a few ulps where
// |G| values alone stop at sqrt(eps) times the resonance width.
Maximum Refine(const FrequencyEvaluator& ev, const ResponseWithDerivative& slope, double lo,
               double hi, double tol_hz, int* evaluations) {
  auto neg_gain = [&](double hz) { return -std::abs(ev.AtHz(hz)); };
  // Brent's minimizer of -|G| from the golden-section point of [lo, hi], to about sqrt(eps)
  // relative (comparisons of |G| values resolve no better).
  const double x0 = lo + 0.5 * (3.0 - std::sqrt(5.0)) * (hi - lo);
  const internal::BrentMinimum brent =
      internal::BrentMinimize(neg_gain, lo, hi, x0, neg_gain(x0), std::sqrt(kEps), tol_hz / 3.0);
  *evaluations += 1 + brent.evaluations;
  double a = brent.a, b = brent.b, fx = brent.fx;
  double x = brent.x;
  // Bracket the sign change of the slope around x: from Brent's interval outwards (noise in |G|
  // can end Brent's search on an interval just beside the maximum), within [lo, hi].
  double step = std::max(b - a, 4.0 * kEps * std::abs(x));
  for (int iter = 0; iter < 60; ++iter) {
    a = std::max(lo, x - step);
    b = std::min(hi, x + step);
    const double sa = slope.SlopeOfSquaredGain(a), sb = slope.SlopeOfSquaredGain(b);
    *evaluations += 2;
    if (sa > 0.0 && sb < 0.0) break;
    if (a == lo && b == hi) return {x, -fx, false};  // no clean sign change: keep Brent's point
    step *= 4.0;
  }
  for (int iter = 0; iter < 200; ++iter) {
    const double m = 0.5 * (a + b);
    if (b - a <= tol_hz || m <= a || m >= b) break;
    const double sm = slope.SlopeOfSquaredGain(m);
    ++*evaluations;
    if (sm > 0.0) {
      a = m;
    } else if (sm < 0.0) {
      b = m;
    } else {
      a = b = m;
    }
  }
  // The slope's sign locates the maximum better than any comparison of |G| values (whose
  // rounding, ~1e-14 relative, is larger than the variation of |G| within 1e-6 Hz of a
  // resonance): keep this point and report |G| there.
  x = 0.5 * (a + b);
  fx = -std::abs(ev.AtHz(x));
  ++*evaluations;
  return {x, -fx, false};
}

// Distance below which a computed pole is indistinguishable from a point (1, or the unit
// circle): a few ulps of ||A||, the backward error of the eigenvalues of a non-defective A.
// Called with the balanced realisation only (balancing.h), so that ||A|| is the model's scale.
double PoleTolerance(const StateSpace& sys) {
  return 16.0 * kEps * std::max(1.0, sys.A.lpNorm<Eigen::Infinity>());
}

// The largest pole tolerance for which pole judgements mean anything: beyond it (||A|| > 3e11
// after balancing) rounding alone moves the poles by more than 1e-3, and "stable", "a pole at
// z = 1" or a DC gain are not determined by the model's numbers.
constexpr double kMaxPoleTolerance = 1e-3;

// Throws std::runtime_error (exit 1: the numbers cannot be judged) when the balanced `sys` is
// too badly scaled for its poles to be known: a stability verdict, a DC gain or an integrator
// claim would otherwise be made on rounding noise (an entry of 1e160 gave "unstable, largest
// radius 0.9956" next to "an integrator" and an all-NaN response).
void CheckPoleScale(const StateSpace& sys) {
  const double tol = PoleTolerance(sys);
  if (!(tol <= kMaxPoleTolerance)) {
    throw std::runtime_error(
        "the model's poles are not determined by its numbers: after balancing ||A|| is " +
        Shortest(sys.A.lpNorm<Eigen::Infinity>()) + ", so rounding alone moves them by up to " +
        Shortest(tol) + " (a sampled model has ||A|| of order one; check the model's entries)");
  }
}

// G(1), infinite when a pole is within PoleTolerance of z = 1 (the judgement of the poles, on
// the balanced `sys`). Throws std::runtime_error when G(1) is not finite without such a pole
// (overflow or a numerically singular I - A that the poles do not explain).
double CheckedDcGain(const StateSpace& sys) {
  if (sys.order() == 0) return sys.D;
  CheckPoleScale(sys);
  const double tol = PoleTolerance(sys);
  const Eigen::VectorXcd poles = sys.Poles();
  if (!poles.allFinite()) {
    throw std::runtime_error("the poles of the model could not be computed (the eigenvalue "
                             "iteration did not converge)");
  }
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    if (std::abs(poles(i) - 1.0) <= tol) return kInf;
  }
  // Infinite: I - A is singular to the LU's tolerance (relative to the balanced scale), a pole
  // at 1 to that judgement. Not a number: overflow, which is not an integrator.
  const double g = sys.DcGain();
  if (std::isnan(g)) {
    throw std::runtime_error(
        "the DC gain G(1) = D + C (I - A)^{-1} B is not a number although no pole is within " +
        Shortest(tol) + " of z = 1 (overflow in the model's scale; check the model's entries)");
  }
  return g;
}

}  // namespace

FrequencyResponseTable BodeResponse(const StateSpace& sys, const std::vector<double>& hz) {
  for (size_t k = 0; k < hz.size(); ++k) {
    if (!std::isfinite(hz[k]) || hz[k] < 0.0) {
      throw std::invalid_argument("BodeResponse: hz[" + std::to_string(k) + "] is " +
                                  Shortest(hz[k]) +
                                  ", frequencies must be finite and non-negative (Hz)");
    }
  }
  const FrequencyEvaluator ev(sys);  // validates sys
  const Eigen::Index order = sys.order();
  Eigen::VectorXcd g(static_cast<Eigen::Index>(hz.size()));
  for (size_t k = 0; k < hz.size(); ++k) {
    const Complex v = ev.AtHz(hz[k]);
    if (!std::isfinite(v.real()) || !std::isfinite(v.imag())) {
      // Never written out: a table of NaN is not a response (issue 16).
      const bool infinite = std::isinf(v.real()) || std::isinf(v.imag());
      throw std::runtime_error(
          "the frequency response at " + Shortest(hz[k]) + " Hz is " +
          (infinite ? std::string("infinite (a pole on the unit circle there, or an "
                                  "overflow of the model's scale: leave that frequency out "
                                  "of the grid, or check the model's entries)")
                    : "not a number (the " + std::to_string(order) +
                          "-state model's scale overflows double precision; check its "
                          "entries)"));
    }
    g(static_cast<Eigen::Index>(k)) = v;
  }
  FrequencyResponseTable t = ResponseTable(hz, g);
  t.modal = ev.modal();
  return t;
}

FrequencyResponseTable ResponseTable(const std::vector<double>& hz, const Eigen::VectorXcd& g) {
  if (g.size() != static_cast<Eigen::Index>(hz.size())) {
    throw std::invalid_argument("ResponseTable: " + std::to_string(g.size()) + " values for " +
                                std::to_string(hz.size()) + " frequencies (give one per point)");
  }
  FrequencyResponseTable t;
  const size_t n = hz.size();
  t.hz = hz;
  t.magnitude_db.resize(n);
  t.phase_deg.resize(n);
  t.re.resize(n);
  t.im.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const Complex v = g(static_cast<Eigen::Index>(k));
    t.re[k] = v.real();
    t.im[k] = v.imag();
    t.magnitude_db[k] = 20.0 * std::log10(std::abs(v));
    const double p = PrincipalPhaseDeg(v);
    // The principal value plus the multiple of 360 nearest the previous phase: exact multiples,
    // so no rounding accumulates over many turns.
    t.phase_deg[k] = k == 0 ? p : p + 360.0 * std::round((t.phase_deg[k - 1] - p) / 360.0);
  }
  return t;
}

std::string FrequencyResponseCsv(const FrequencyResponseTable& t) {
  std::string s = "hz,magnitude_db,phase_deg,re,im\n";
  s.reserve(s.size() + t.size() * 5 * 25);
  char buf[160];
  for (size_t k = 0; k < t.size(); ++k) {
    char* p = buf;
    char* const end = buf + sizeof buf;
    for (const double v : {t.hz[k], t.magnitude_db[k], t.phase_deg[k], t.re[k], t.im[k]}) {
      if (p != buf) *p++ = ',';
      p = std::to_chars(p, end, v).ptr;  // shortest round-trip form (at most 24 chars)
    }
    *p++ = '\n';
    s.append(buf, p);
  }
  return s;
}

std::string BodeSummaryOptions::Validate() const {
  if (!(damping_threshold > 0.0 && damping_threshold <= 1.0)) {
    return "damping_threshold is " + Shortest(damping_threshold) +
           ", must be in (0, 1] (a damping ratio; default 0.3)";
  }
  if (peak_grid_points < 16 || peak_grid_points > 10000000) {
    return "peak_grid_points is " + std::to_string(peak_grid_points) +
           ", must be in [16, 10000000] (default 20000)";
  }
  if (!(peak_tolerance_hz >= 0.0) || !std::isfinite(peak_tolerance_hz)) {
    return "peak_tolerance_hz is " + Shortest(peak_tolerance_hz) +
           ", must be finite and >= 0 (Hz; default 1e-9)";
  }
  return "";
}

BodeSummary SummarizeResponse(const StateSpace& model, const BodeSummaryOptions& options) {
  if (const std::string err = options.Validate(); !err.empty()) {
    throw std::invalid_argument("SummarizeResponse: " + err);
  }
  // The DC gain, the pole judgements (their tolerance is relative to ||A||) and the peak's
  // refinement work on the balanced realisation (balancing.h): the same G(z), with every
  // tolerance relative to the model's own scale instead of its largest entry.
  const StateSpace sys = Balance(model);  // validates model
  CheckPoleScale(sys);
  const FrequencyEvaluator ev(sys);
  const double fs = sys.sample_rate_hz;
  const double nyquist = 0.5 * fs;
  BodeSummary s;
  s.modal = ev.modal();

  // DC gain.
  s.dc_gain = CheckedDcGain(sys);
  if (!std::isfinite(s.dc_gain)) {
    s.dc_gain = kInf;
    s.dc_gain_db = kInf;
    s.dc_gain_message =
        "the model has a pole at z = 1 (an integrator): the DC gain G(1) is infinite";
  } else if (s.dc_gain == 0.0) {
    s.dc_gain_db = -kInf;
    s.dc_gain_message = "G(1) = 0: the model has a zero at z = 1 (the DC gain is -inf dB)";
  } else {
    s.dc_gain_defined = true;
    s.dc_gain_db = 20.0 * std::log10(std::abs(s.dc_gain));
  }

  // Poles and modes.
  const Eigen::VectorXcd poles = sys.Poles();
  const StabilityJudgement judgement = JudgeStability(sys);
  s.max_pole_radius = judgement.max_pole_radius;
  s.stable = judgement.stable;
  if (!s.stable) s.warnings.push_back(judgement.warning);
  std::vector<double> pole_hz;
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    const Complex p = poles(i);
    if (!(p.imag() > 0.0)) continue;
    const Complex sp = fs * std::log(p);
    Mode m;
    m.pole = p;
    m.pole_radius = std::abs(p);
    m.natural_frequency_hz = std::abs(sp) / (2.0 * M_PI);
    m.damping_ratio = -sp.real() / std::abs(sp);
    m.damped_frequency_hz = sp.imag() / (2.0 * M_PI);
    if (m.damped_frequency_hz > 0.0 && m.damped_frequency_hz < nyquist) {
      pole_hz.push_back(m.damped_frequency_hz);
    }
    s.pole_pairs.push_back(m);
  }
  std::sort(s.pole_pairs.begin(), s.pole_pairs.end(), [](const Mode& a, const Mode& b) {
    return a.natural_frequency_hz != b.natural_frequency_hz
               ? a.natural_frequency_hz < b.natural_frequency_hz
               : a.damping_ratio < b.damping_ratio;
  });
  for (const Mode& m : s.pole_pairs) {
    if (m.damping_ratio < options.damping_threshold) s.modes.push_back(m);
  }

  // Peak: dense grid, then refinement of its highest local maxima.
  std::vector<double> grid = LogGrid(kGridLowFraction * nyquist, nyquist, options.peak_grid_points);
  grid.push_back(0.0);
  grid.insert(grid.end(), pole_hz.begin(), pole_hz.end());
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  std::vector<double> gain(grid.size());
  for (size_t k = 0; k < grid.size(); ++k) {
    gain[k] = std::abs(ev.AtHz(grid[k]));
    if (std::isnan(gain[k])) {
      throw std::runtime_error("the frequency response at " + Shortest(grid[k]) +
                               " Hz is not a number (the model's scale overflows double "
                               "precision; check its entries)");
    }
    if (!std::isfinite(gain[k])) {  // a pole on the unit circle, at a grid point
      s.peak_hz = grid[k];
      s.peak_gain = kInf;
      s.peak_db = kInf;
      s.peak_at_band_edge = k == 0 || k + 1 == grid.size();
      s.peak_evaluations = static_cast<int>(k + 1);
      return s;
    }
  }
  s.peak_evaluations = static_cast<int>(grid.size());
  const size_t last = grid.size() - 1;
  std::vector<size_t> interior;
  Maximum best;
  best.gain = -1.0;
  auto consider = [&best](const Maximum& m) {
    if (m.gain > best.gain) best = m;
  };
  if (gain[0] >= gain[1]) consider({grid[0], gain[0], true});
  if (gain[last] >= gain[last - 1]) consider({grid[last], gain[last], true});
  for (size_t k = 1; k < last; ++k) {
    if (gain[k] > gain[k - 1] && gain[k] >= gain[k + 1]) interior.push_back(k);
  }
  if (interior.size() > static_cast<size_t>(kMaxRefinedMaxima)) {
    std::partial_sort(interior.begin(), interior.begin() + kMaxRefinedMaxima, interior.end(),
                      [&gain](size_t a, size_t b) { return gain[a] > gain[b]; });
    interior.resize(kMaxRefinedMaxima);
  }
  if (!interior.empty()) {
    const ResponseWithDerivative slope(sys);
    for (const size_t k : interior) {
      Maximum m = Refine(ev, slope, grid[k - 1], grid[k + 1], options.peak_tolerance_hz,
                         &s.peak_evaluations);
      // Never worse than the grid, beyond rounding (the refined point is at least as good up to
      // the ~1e-14 relative noise of |G|; a bigger shortfall means the refinement failed).
      if (m.gain < gain[k] * (1.0 - 1e-12)) m = {grid[k], gain[k], false};
      consider(m);
    }
  }
  s.peak_hz = best.hz;
  s.peak_gain = best.gain;
  s.peak_db = 20.0 * std::log10(best.gain);
  s.peak_at_band_edge = best.edge;
  return s;
}

std::string SparseSummaryOptions::Validate() const {
  if (peak_grid_points < 16 || peak_grid_points > 10000000) {
    return "peak_grid_points is " + std::to_string(peak_grid_points) +
           ", must be from 16 to 10000000";
  }
  return "";
}

SparseResponseSummary SummarizeSparseResponse(const SparseFrequencyEvaluator& ev,
                                              double sample_rate_hz,
                                              const SparseSummaryOptions& options) {
  if (const std::string err = options.Validate(); !err.empty()) {
    throw std::invalid_argument("SummarizeSparseResponse: " + err);
  }
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0)) {
    throw std::invalid_argument("SummarizeSparseResponse: sample_rate_hz is " +
                                Shortest(sample_rate_hz) + ", must be positive and finite");
  }
  SparseResponseSummary s;
  // DC gain G(1): one solve with E - A, singular when there is a pole at z = 1.
  s.dc_gain = std::numeric_limits<double>::quiet_NaN();
  try {
    s.dc_gain = ev.AtZ(1.0).real();
  } catch (const std::exception& e) {
    s.dc_gain_message =
        std::string("E - A is singular (a pole at z = 1: the DC gain is infinite): ") + e.what();
  }
  if (s.dc_gain_message.empty() && !std::isfinite(s.dc_gain)) {
    s.dc_gain_message = "G(1) is not finite (a pole at z = 1: the DC gain is infinite)";
  } else if (s.dc_gain_message.empty() && s.dc_gain == 0.0) {
    s.dc_gain_message = "G(1) is 0 (a zero at z = 1: -inf dB)";
  }
  s.dc_gain_defined = s.dc_gain_message.empty();

  // The peak: the grid, then golden-section refinement of the best interior point between its
  // neighbours.
  const double nyquist = 0.5 * sample_rate_hz;
  std::vector<double> grid = {0.0};
  const std::vector<double> log =
      LogGrid(kGridLowFraction * nyquist, nyquist, static_cast<int>(options.peak_grid_points));
  grid.insert(grid.end(), log.begin(), log.end());
  const Eigen::VectorXcd g = ev.AtHz(grid);
  s.peak_evaluations = static_cast<long>(grid.size());
  Eigen::Index best = 0;
  for (Eigen::Index k = 1; k < g.size(); ++k) {
    if (std::abs(g(k)) > std::abs(g(best))) best = k;
  }
  s.peak_hz = grid[best];
  s.peak_gain = std::abs(g(best));
  if (best == 0 || best == g.size() - 1) {
    s.peak_at_band_edge = true;
    return s;
  }
  double a = grid[best - 1], b = grid[best + 1];
  int evaluations = 0;
  const auto [x, gx] = internal::GoldenSectionMaximum(
      [&](double hz) { return std::abs(ev.AtHz(hz)); }, &a, &b, kSparseGoldenSteps, &evaluations);
  s.peak_evaluations += evaluations;
  if (gx > s.peak_gain) {
    s.peak_hz = x;
    s.peak_gain = gx;
  }
  return s;
}

StabilityJudgement JudgeStability(const StateSpace& model, const std::string& consequence) {
  const StateSpace sys = Balance(model);  // validates model
  StabilityJudgement j;
  if (sys.order() == 0) return j;
  CheckPoleScale(sys);
  const Eigen::VectorXcd poles = sys.Poles();
  if (!poles.allFinite()) {
    throw std::runtime_error(
        "the poles of the model could not be computed (the eigenvalue iteration did not "
        "converge or overflowed; largest entry of A " +
        Shortest(model.A.cwiseAbs().maxCoeff()) + ")");
  }
  j.max_pole_radius = poles.cwiseAbs().maxCoeff();
  j.stable = j.max_pole_radius < 1.0 - PoleTolerance(sys);
  if (!j.stable) {
    j.warning = "the model is unstable (largest pole radius " + Shortest(j.max_pole_radius) +
                "): " + consequence;
  }
  return j;
}

StateSpace NormalizeDcGain(const StateSpace& sys) {
  const double g = CheckedDcGain(Balance(sys));  // validates sys
  if (!std::isfinite(g)) {
    throw std::invalid_argument(
        "NormalizeDcGain: the DC gain G(1) is infinite (the model has a pole at z = 1, an "
        "integrator); only a model with a finite nonzero DC gain can be normalized to 0 dB");
  }
  if (g == 0.0) {
    throw std::invalid_argument(
        "NormalizeDcGain: the DC gain G(1) is 0 (the model has a zero at z = 1); only a model "
        "with a finite nonzero DC gain can be normalized to 0 dB");
  }
  StateSpace out = sys;
  double factor = 1.0 / g;
  out.C *= factor;
  out.D *= factor;
  if (!std::isfinite(factor) || !out.C.allFinite() || !std::isfinite(out.D)) {
    throw std::invalid_argument("NormalizeDcGain: the DC gain G(1) = " + Shortest(g) +
                                " is too small to divide C and D by without overflow");
  }
  // Divide out the rounding residue of the first scaling; keep a pass only if it helps.
  double err = std::abs(out.DcGain() - 1.0);
  for (int pass = 0; pass < 2 && err > 0.0; ++pass) {
    const double g2 = out.DcGain();
    StateSpace next = out;
    next.C /= g2;
    next.D /= g2;
    const double err2 = std::abs(next.DcGain() - 1.0);
    if (!(err2 < err)) break;
    out = std::move(next);
    factor /= g2;
    err = err2;
  }
  if (!out.provenance.is_object()) out.provenance = nlohmann::json::object();
  double prior = 1.0;
  const auto it = out.provenance.find("dc_normalization_factor");
  if (it != out.provenance.end() && it->is_number()) prior = it->get<double>();
  out.provenance["dc_normalization_factor"] = prior * factor;
  out.provenance["dc_gain_before_normalization"] = g;
  return out;
}

}  // namespace sysid
