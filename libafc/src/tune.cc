#include "afc/tune.h"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <limits>
#include <set>
#include <stdexcept>

#include "afc/lti_equivalent.h"
#include "internal/frequency_grid.h"
#include "internal/number_format.h"
#include "sysid/balancing.h"
#include "sysid/frequency_response.h"

namespace afc {
namespace {

using cd = std::complex<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double v, int digits = 4) { return sysid::internal::FormatG(v, digits); }

// Margins and notches of one design on one plant, read off a fixed grid (the optimiser's
// cheap model of the analyzer; the analyzer has the last word).
struct Estimate {
  double radius = 0, gm_db = kInf, pm_deg = kInf, mm = kInf;
  std::vector<double> notch_db;
};

// One plant, with P precomputed on the grid and on the notch bands.
class GridLoop {
 public:
  GridLoop(const sysid::StateSpace& plant, const TuneOptions& o) : plant_(sysid::Balance(plant)) {
    const int m = static_cast<int>(o.harmonics.size());
    for (int h = 0; h < m; ++h) omega_.push_back(2 * M_PI * o.harmonics[h] / o.samples_per_cycle);
    // The grid: linear and logarithmic base grids, geometric offsets around each harmonic (a
    // pole on the circle) and around each plant pole within 0.5 of the circle.
    std::vector<double> w;
    sysid::internal::AppendLinearGrid(4096, &w);
    for (int k = 0; k < 512; ++k) w.push_back(1e-5 * std::pow(M_PI / 1e-5, k / 511.0));
    // Around a harmonic (a pole on the circle): 1e-6 to 0.1 rad/sample, 5 % steps. The gain
    // crossings that bound each notch sit about one pole distance (1e-4 to 1e-2) away.
    for (double wi : omega_) sysid::internal::AppendAround(wi, 1e-6, 0.1, 1.05, &w);
    // Around a lightly damped plant pole at distance d from the circle: 0.05 d to 20 d, 10 %
    // steps; farther away the base grid resolves the response.
    const Eigen::VectorXcd poles = plant.Poles();
    for (Eigen::Index k = 0; k < poles.size(); ++k) {
      const double d = std::abs(1.0 - std::abs(poles(k)));
      if (d < 0.1 && poles(k).imag() >= 0) {
        w.push_back(std::arg(poles(k)));
        sysid::internal::AppendAround(std::arg(poles(k)), std::max(1e-9, 0.05 * d), 20 * d, 1.1,
                                      &w);
      }
    }
    sysid::internal::SortUnique(&w);
    for (double x : w) {
      bool at_harmonic = false;
      for (double wi : omega_) at_harmonic = at_harmonic || std::abs(x - wi) < 1e-9;
      if (!at_harmonic) w_.push_back(x);
    }
    const sysid::FrequencyEvaluator p(plant);
    Fill(w_, p, &pw_, &inv_den_);
    // Notch bands: uniform, centre left out.
    const double half = 2 * M_PI * o.band_hz / o.sample_rate_hz;
    bands_.resize(m);
    for (int h = 0; h < m; ++h) {
      Band& b = bands_[h];
      for (int k = -64; k <= 64; ++k) {
        if (k == 0) continue;
        const double x = omega_[h] + half * k / 64.0;
        if (x > 0 && x < M_PI) b.w.push_back(x);
      }
      Fill(b.w, p, &b.p, &b.inv_den);
    }
    // Closed loop: states [plant; Q], A_cl = [[A_p, B_p C_q], [B_q C_p, A_q + B_q D_p C_q]].
    n_ = plant.order();
    acl_ = Eigen::MatrixXd::Zero(n_ + 2 * m, n_ + 2 * m);
    acl_.topLeftCorner(n_, n_) = plant_.A;
  }

  Estimate Evaluate(const std::vector<double>& gamma, const std::vector<double>& phi) {
    const int m = static_cast<int>(omega_.size());
    std::vector<double> a(m), b(m);  // Q term i: -gamma (z a_i - b_i) / den_i
    for (int h = 0; h < m; ++h) {
      a[h] = gamma[h] * std::cos(phi[h]);
      b[h] = gamma[h] * std::cos(omega_[h] + phi[h]);
    }
    auto q_at = [&](double w, const std::vector<cd>& inv_den, size_t k) {
      const cd z = std::polar(1.0, w);
      cd q = 0;
      for (int h = 0; h < m; ++h) q -= (z * a[h] - b[h]) * inv_den[k * m + h];
      return q;
    };
    Estimate e;
    // Margins on the grid.
    const size_t K = w_.size();
    std::vector<cd> L(K);
    for (size_t k = 0; k < K; ++k) L[k] = -pw_[k] * q_at(w_[k], inv_den_, k);
    for (size_t k = 0; k < K; ++k) e.mm = std::min(e.mm, std::abs(1.0 + L[k]));
    for (size_t k = 0; k + 1 < K; ++k) {
      bool spans_harmonic = false;
      for (double wi : omega_) spans_harmonic = spans_harmonic || (w_[k] < wi && wi < w_[k + 1]);
      if (spans_harmonic) continue;
      const double la = std::log(std::abs(L[k])), lb = std::log(std::abs(L[k + 1]));
      if ((la < 0) != (lb < 0)) {
        const double t = la / (la - lb);
        const cd lc = L[k] + t * (L[k + 1] - L[k]);
        e.pm_deg = std::min(e.pm_deg, 180.0 - std::abs(std::arg(lc)) * 180.0 / M_PI);
      }
      const double ia = L[k].imag(), ib = L[k + 1].imag();
      if ((ia < 0) != (ib < 0) || ia == 0) {
        const double t = ia == ib ? 0.0 : ia / (ia - ib);
        const cd lc = L[k] + t * (L[k + 1] - L[k]);
        if (lc.real() < 0 && std::abs(lc) < 1) {
          e.gm_db = std::min(e.gm_db, -20.0 * std::log10(std::abs(lc)));
        }
      }
    }
    // Notches.
    for (int h = 0; h < m; ++h) {
      const Band& bd = bands_[h];
      double worst = 0;
      for (size_t k = 0; k < bd.w.size(); ++k) {
        const cd l = -bd.p[k] * q_at(bd.w[k], bd.inv_den, k);
        worst = std::max(worst, 1.0 / std::abs(1.0 + l));
      }
      e.notch_db.push_back(20.0 * std::log10(worst));
    }
    // Closed-loop poles. The Q rows and columns are rebuilt from scratch on every call (acl_ is
    // reused across evaluations; only the plant block stays).
    const int nq = 2 * m;
    Eigen::RowVectorXd cq(nq);
    Eigen::VectorXd bq = Eigen::VectorXd::Zero(nq);
    for (int h = 0; h < m; ++h) {
      const double s = std::sqrt(gamma[h]);
      bq(2 * h) = s;  // B_q block: [s, 0]
      cq(2 * h) = -s * std::cos(phi[h]);
      cq(2 * h + 1) = -s * std::sin(phi[h]);
    }
    Eigen::MatrixXd aq = Eigen::MatrixXd::Zero(nq, nq);
    for (int h = 0; h < m; ++h) {
      const double c = std::cos(omega_[h]), sn = std::sin(omega_[h]);
      aq.block<2, 2>(2 * h, 2 * h) << c, -sn, sn, c;
    }
    // u = C_q x_q; the Q input is e = C_p x + D_p u: A_cl = [[A_p, B_p C_q],
    // [B_q C_p, A_q + B_q D_p C_q]].
    acl_.topRightCorner(n_, nq) = plant_.B * cq;
    acl_.bottomLeftCorner(nq, n_) = bq * plant_.C;
    acl_.bottomRightCorner(nq, nq) = aq + bq * plant_.D * cq;
    Eigen::VectorXcd eig;
    if (!sysid::BalancedEigenvalues(acl_, &eig)) {
      e.radius = kInf;
    } else {
      e.radius = eig.cwiseAbs().maxCoeff();
    }
    return e;
  }

 private:
  struct Band {
    std::vector<double> w;
    std::vector<cd> p, inv_den;
  };

  void Fill(const std::vector<double>& w, const sysid::FrequencyEvaluator& p, std::vector<cd>* pw,
            std::vector<cd>* inv_den) const {
    const int m = static_cast<int>(omega_.size());
    pw->resize(w.size());
    inv_den->resize(w.size() * m);
    for (size_t k = 0; k < w.size(); ++k) {
      const cd z = std::polar(1.0, w[k]);
      (*pw)[k] = p.AtZ(z);
      for (int h = 0; h < m; ++h) {
        (*inv_den)[k * m + h] = 1.0 / (z * z - 2.0 * z * std::cos(omega_[h]) + 1.0);
      }
    }
  }

  // Balanced (sysid/balancing.h): the closed-loop matrix built from it below is then as well
  // scaled as the plant allows, and its eigenvalues carry errors relative to that scale.
  sysid::StateSpace plant_;
  std::vector<double> omega_, w_;
  std::vector<cd> pw_, inv_den_;
  std::vector<Band> bands_;
  int n_ = 0;
  Eigen::MatrixXd acl_;
};

struct Limits {
  double gm_db, pm_deg, mm, radius;
};

struct Problem {
  std::vector<GridLoop>* loops = nullptr;
  const TuneOptions* o = nullptr;
  Limits lim{};
  int m = 0;
  int evaluations = 0;
  // The best feasible point seen (by the grid estimate), in case COBYLA ends elsewhere.
  std::vector<double> best_x;
  double best_t = kInf;
  // The point that meets the margins (by the grid estimate) with the deepest worst notch, met
  // or not: when no point meets the notch requirement, the design to report (a stable one,
  // whose notches the caller can set against the band; afc::LargestBandMeeting).
  std::vector<double> margin_x;
  double margin_t = kInf;
};

void Unpack(const double* x, int m, std::vector<double>* gamma, std::vector<double>* phi) {
  gamma->resize(m);
  phi->resize(m);
  for (int h = 0; h < m; ++h) {
    (*gamma)[h] = std::pow(10.0, x[2 * h]);
    (*phi)[h] = x[2 * h + 1];
  }
}

int ConstraintCount(const Problem& p) {
  const int per_plant = p.m + 3 + (p.o->min_modulus_margin ? 1 : 0);
  return per_plant * static_cast<int>(p.loops->size());
}

// Constraints c_j(x) <= 0, scaled to comparable units (1 ~ 1 dB, 10 degrees, 1e-3 in radius).
void Constraints(unsigned mc, double* result, unsigned n, const double* x, double* grad,
                 void* data) {
  (void)mc;
  (void)n;
  (void)grad;
  Problem& p = *static_cast<Problem*>(data);
  ++p.evaluations;
  std::vector<double> gamma, phi;
  Unpack(x, p.m, &gamma, &phi);
  const double t = x[2 * p.m];
  int j = 0;
  bool feasible = true;
  for (GridLoop& loop : *p.loops) {
    const Estimate e = loop.Evaluate(gamma, phi);
    for (int h = 0; h < p.m; ++h) {
      const double w = p.o->weights.empty() ? 1.0 : p.o->weights[h];
      result[j++] = w * e.notch_db[h] - t;
    }
    const double cr = std::isfinite(e.radius) ? (e.radius - p.lim.radius) * 1e3 : 1e3;
    const double cg = std::max(-20.0, p.lim.gm_db - std::min(e.gm_db, 1e3));
    const double cp = std::max(-20.0, (p.lim.pm_deg - std::min(e.pm_deg, 1e3)) / 10.0);
    result[j++] = cr;
    result[j++] = cg;
    result[j++] = cp;
    feasible = feasible && cr <= 0 && cg <= 0 && cp <= 0;
    if (p.o->min_modulus_margin) {
      const double cm = (p.lim.mm - e.mm) * 10.0;
      result[j++] = cm;
      feasible = feasible && cm <= 0;
    }
  }
  if (feasible) {
    // Keep the best grid-feasible point by its true worst weighted notch (the notch entries
    // are w * notch - t).
    double true_t = -kInf;
    const int per_plant = p.m + 3 + (p.o->min_modulus_margin ? 1 : 0);
    for (size_t l = 0; l < p.loops->size(); ++l) {
      for (int h = 0; h < p.m; ++h) {
        true_t = std::max(true_t, result[static_cast<int>(l) * per_plant + h] + t);
      }
    }
    if (true_t < p.margin_t) {
      p.margin_t = true_t;
      p.margin_x.assign(x, x + 2 * p.m);
    }
    if (p.o->max_notch_db && true_t > *p.o->max_notch_db) return;
    if (true_t < p.best_t) {
      p.best_t = true_t;
      p.best_x.assign(x, x + 2 * p.m);
    }
  }
}

double Objective(unsigned n, const double* x, double* grad, void* data) {
  (void)data;
  if (grad) {
    for (unsigned k = 0; k < n; ++k) grad[k] = 0;
    grad[n - 1] = 1;
  }
  return x[n - 1];
}

// One COBYLA run from x0 (2m entries); returns the best grid-feasible point (or x0's end point
// when none was feasible) in x0.
void RunCobyla(Problem& p, std::vector<double>& x0, const std::vector<double>& lo,
               const std::vector<double>& hi) {
  const int m = p.m;
  const unsigned dim = static_cast<unsigned>(2 * m + 1);
  std::vector<double> x(x0);
  // Start t at the start's worst weighted notch plus a little, so the start is feasible in t.
  {
    std::vector<double> gamma, phi;
    Unpack(x0.data(), m, &gamma, &phi);
    double t0 = -kInf;
    for (GridLoop& loop : *p.loops) {
      const Estimate e = loop.Evaluate(gamma, phi);
      for (int h = 0; h < m; ++h) {
        const double w = p.o->weights.empty() ? 1.0 : p.o->weights[h];
        t0 = std::max(t0, w * e.notch_db[h]);
      }
    }
    x.push_back(std::min(100.0, t0 + 1.0));
  }
  std::vector<double> lb(lo), ub(hi);
  lb.push_back(-400.0);
  ub.push_back(200.0);
  nlopt_opt opt = nlopt_create(NLOPT_LN_COBYLA, dim);
  nlopt_set_lower_bounds(opt, lb.data());
  nlopt_set_upper_bounds(opt, ub.data());
  nlopt_set_min_objective(opt, Objective, &p);
  const int mc = ConstraintCount(p);
  std::vector<double> tol(mc, 1e-6);
  nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(mc), Constraints, &p, tol.data());
  std::vector<double> step(dim);
  for (int h = 0; h < m; ++h) {
    step[2 * h] = 0.25;      // log10 gamma
    step[2 * h + 1] = 0.25;  // phi, rad
  }
  step[dim - 1] = 3.0;  // dB
  nlopt_set_initial_step(opt, step.data());
  nlopt_set_maxeval(opt, p.o->max_evaluations);
  nlopt_set_xtol_rel(opt, 1e-5);
  double f = 0;
  nlopt_optimize(opt, x.data(), &f);  // any exit code: the best feasible point is kept below
  nlopt_destroy(opt);
  x.pop_back();
  if (p.best_x.empty()) x0 = x;
}

}  // namespace

std::string TuneOptions::Validate() const {
  if (!(sample_rate_hz > 0) || !std::isfinite(sample_rate_hz)) return "the sample rate must be positive";
  if (!(samples_per_cycle > 2) || !std::isfinite(samples_per_cycle)) {
    return "N = f_s / f_r must be above 2 (the reference below Nyquist)";
  }
  if (harmonics.empty()) return "give at least one harmonic";
  std::set<int> seen;
  for (int i : harmonics) {
    if (i <= 0) return "harmonic index " + std::to_string(i) + " is not positive";
    if (!seen.insert(i).second) return "harmonic index " + std::to_string(i) + " is given twice";
    if (2.0 * i >= samples_per_cycle) {
      return "harmonic " + std::to_string(i) + " is at " + Num(i * sample_rate_hz / samples_per_cycle, 8) +
             " Hz, at or above Nyquist (" + Num(sample_rate_hz / 2, 8) + " Hz)";
    }
  }
  if (!weights.empty() && weights.size() != harmonics.size()) {
    return "give one weight per harmonic (" + std::to_string(harmonics.size()) + ")";
  }
  for (double w : weights)
    if (!(w > 0) || !std::isfinite(w)) return "weights must be positive";
  if (!std::isfinite(min_gm_db) || min_gm_db < 0) return "the minimum gain margin must be >= 0 dB";
  if (!std::isfinite(min_pm_deg) || min_pm_deg < 0 || min_pm_deg >= 180) {
    return "the minimum phase margin must be in [0, 180) degrees";
  }
  if (min_modulus_margin && !(*min_modulus_margin > 0 && *min_modulus_margin <= 1)) {
    return "the minimum modulus margin must be in (0, 1]";
  }
  if (!(band_hz > 0) || !std::isfinite(band_hz)) return "the notch band half-width must be positive";
  if (band_hz < MinBandHz(sample_rate_hz)) {
    return "the notch band half-width " + Num(band_hz) + " Hz is below " +
           Num(MinBandHz(sample_rate_hz)) +
           " Hz (1e-9 rad/sample), the analysis' resolution next "
           "to a harmonic: give a wider band ('band_hz')";
  }
  if (max_notch_db && !std::isfinite(*max_notch_db)) return "the notch requirement must be finite";
  if (!(max_pole_radius > 0 && max_pole_radius < 1)) return "the pole-radius limit must be in (0, 1)";
  if (!(gamma_min > 0 && gamma_min < gamma_max && std::isfinite(gamma_max))) {
    return "the gamma bounds must satisfy 0 < min < max";
  }
  if (start_scales.empty()) return "give at least one start";
  if (max_evaluations < 10) return "allow at least 10 evaluations per start";
  if (max_evaluations > kMaxTuneEvaluations) {
    return "'max_evaluations' is " + std::to_string(max_evaluations) + ", above tune's limit of " +
           std::to_string(kMaxTuneEvaluations) +
           " per start and round (it bounds a run to minutes; the search stalls after a few "
           "hundred): give at most " +
           std::to_string(kMaxTuneEvaluations);
  }
  if (!scheme.empty() && scheme != "afc" && scheme != "hrs") return "scheme must be afc or hrs";
  if (scheme == "afc" && harmonics.size() != 1) return "scheme afc has one harmonic";
  return "";
}

Harmonic StartingHarmonic(const sysid::StateSpace& plant, double samples_per_cycle, int index,
                          double distance) {
  const double w = 2 * M_PI * index / samples_per_cycle;
  const cd p = plant.Evaluate(w * plant.sample_rate_hz / (2 * M_PI));
  Harmonic h;
  h.index = index;
  h.phi_rad = std::remainder(std::arg(p) - w, 2 * M_PI);
  h.gamma = 2.0 * distance / std::max(std::abs(p), 1e-300);
  return h;
}

std::vector<std::string> Violations(const Analysis& a, const TuneOptions& o) {
  std::vector<std::string> v;
  const sysid::Margins& m = a.margins;
  if (!m.closed_loop_stable) {
    v.push_back("closed loop unstable (largest pole radius " + Num(m.max_pole_radius, 10) + ")");
  } else if (m.max_pole_radius > o.max_pole_radius) {
    v.push_back("largest closed-loop pole radius " + Num(m.max_pole_radius, 10) + " > " +
                Num(o.max_pole_radius, 10));
  }
  if (m.gain_margin_db && *m.gain_margin_db < o.min_gm_db) {
    v.push_back("gain margin " + Num(*m.gain_margin_db) + " dB < " + Num(o.min_gm_db) + " dB");
  }
  if (m.phase_margin_deg && *m.phase_margin_deg < o.min_pm_deg) {
    v.push_back("phase margin " + Num(*m.phase_margin_deg) + " deg < " + Num(o.min_pm_deg) +
                " deg");
  }
  if (o.min_modulus_margin && m.modulus_margin < *o.min_modulus_margin) {
    v.push_back("modulus margin " + Num(m.modulus_margin) + " < " + Num(*o.min_modulus_margin));
  }
  if (o.max_notch_db) {
    for (const HarmonicAnalysis& h : a.harmonics) {
      if (h.notch_depth_db > *o.max_notch_db) {
        v.push_back("notch at harmonic " + std::to_string(h.index) + " " + Num(h.notch_depth_db) +
                    " dB > " + Num(*o.max_notch_db) + " dB");
      }
    }
  }
  if (m.status != sysid::MarginsStatus::kSuccess) v.push_back("margins: " + m.message);
  return v;
}

TuneResult Tune(const std::vector<sysid::StateSpace>& plants, const TuneOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (const std::string err = o.Validate(); !err.empty()) throw std::invalid_argument(err);
  if (plants.empty()) throw std::invalid_argument("Tune: give at least one plant");
  for (const sysid::StateSpace& p : plants) {
    p.Validate();
    if (!sysid::SameSampleRate(p.sample_rate_hz, o.sample_rate_hz)) {
      throw std::invalid_argument("a plant is sampled at " + Num(p.sample_rate_hz, 10) +
                                  " Hz, the controller at " + Num(o.sample_rate_hz, 10) + " Hz");
    }
  }
  const int m = static_cast<int>(o.harmonics.size());
  std::vector<GridLoop> loops;
  loops.reserve(plants.size());
  for (const sysid::StateSpace& p : plants) {
    loops.emplace_back(p, o);
  }

  AfcConfig config;
  config.sample_rate_hz = o.sample_rate_hz;
  config.samples_per_cycle = o.samples_per_cycle;
  config.scheme = o.scheme == "afc" || (o.scheme.empty() && m == 1) ? Scheme::kAfc : Scheme::kHrs;
  config.u_limit = o.u_limit;

  // Bounds: log10 gamma within the gamma bounds; phi within +-pi of the start.
  const double band_w = 2 * M_PI * o.band_hz / o.sample_rate_hz;
  Problem prob;
  prob.loops = &loops;
  prob.o = &o;
  // The grid estimates of the margins are close to, but not exactly, the analyzer's: aim a
  // little inside the constraints from the start (0.05 dB, 0.1 degree, 0.001).
  prob.lim = {o.min_gm_db + 0.05, o.min_pm_deg + 0.1,
              o.min_modulus_margin.value_or(0.0) + (o.min_modulus_margin ? 0.001 : 0.0),
              o.max_pole_radius};
  prob.m = m;
  TuneResult result;
  std::vector<double> best_x;
  double best_t = kInf;
  auto bounds = [&](const std::vector<double>& x0, std::vector<double>* lo, std::vector<double>* hi) {
    lo->assign(2 * m, 0);
    hi->assign(2 * m, 0);
    for (int h = 0; h < m; ++h) {
      (*lo)[2 * h] = std::log10(o.gamma_min);
      (*hi)[2 * h] = std::log10(o.gamma_max);
      (*lo)[2 * h + 1] = x0[2 * h + 1] - M_PI;
      (*hi)[2 * h + 1] = x0[2 * h + 1] + M_PI;
    }
  };
  int searches = 0;
  std::vector<double> margin_x;  // over all searches: Problem::margin_x with the least margin_t
  double margin_t = kInf;
  for (int round = 0; round < 4; ++round) {
    result.rounds = round + 1;
    auto start_at = [&](double scale) {
      std::vector<double> x0(2 * m);
      for (int h = 0; h < m; ++h) {
        const Harmonic s0 = StartingHarmonic(plants[0], o.samples_per_cycle, o.harmonics[h],
                                             scale * band_w);
        x0[2 * h] = std::clamp(std::log10(s0.gamma), std::log10(o.gamma_min),
                               std::log10(o.gamma_max));
        x0[2 * h + 1] = s0.phi_rad;
      }
      return x0;
    };
    bool found = false;
    auto search_from = [&](std::vector<double> x0) {
      std::vector<double> lo, hi;
      bounds(x0, &lo, &hi);
      prob.best_x.clear();
      prob.best_t = kInf;
      prob.margin_x.clear();
      prob.margin_t = kInf;
      RunCobyla(prob, x0, lo, hi);
      if (!prob.best_x.empty() && prob.best_t < best_t) {
        best_t = prob.best_t;
        best_x = prob.best_x;
        found = true;
      } else if (best_x.empty() && prob.best_x.empty()) {
        best_x = x0;  // nothing feasible yet: keep where the search ended
      }
      if (!prob.margin_x.empty() && prob.margin_t < margin_t) {
        margin_t = prob.margin_t;
        margin_x = prob.margin_x;
      }
      if (o.progress) {
        o.progress("round " + std::to_string(round + 1) + ", search " +
                   std::to_string(++searches) + ": " + std::to_string(prob.evaluations) +
                   " evaluations, " +
                   (std::isfinite(best_t) ? "best worst notch " + Num(best_t) + " dB"
                                          : std::string("nothing feasible yet")));
      }
    };
    if (round == 0) {
      for (double scale : o.start_scales) search_from(start_at(scale));
      // No start reached a feasible point (a lightly damped plant mode next to a harmonic can
      // make every fast design unstable): try slower designs, 1 down to 0.01 band half-widths,
      // until one does.
      for (double scale : {1.0, 0.3, 0.1, 0.03, 0.01}) {
        if (found) break;
        search_from(start_at(scale));
      }
      // Still nothing meets every constraint: report the design that meets the margins with
      // the deepest notches, if any did, rather than where the last search ended.
      if (!found && !margin_x.empty()) best_x = margin_x;
    } else {
      search_from(best_x);
    }
    if (round > 0 && !found) break;  // the tightened search found nothing: keep the last check
    // The analyzer's check on every plant.
    config.harmonics.clear();
    for (int h = 0; h < m; ++h) {
      Harmonic hm;
      hm.index = o.harmonics[h];
      hm.gamma = std::pow(10.0, best_x[2 * h]);
      hm.phi_rad = std::remainder(best_x[2 * h + 1], 2 * M_PI);
      config.harmonics.push_back(hm);
    }
    AnalyzeOptions ao;
    ao.band_hz = o.band_hz;
    result.analyses.clear();
    result.violations.clear();
    double short_gm = 0, short_pm = 0, short_mm = 0, short_r = 0;
    for (size_t l = 0; l < plants.size(); ++l) {
      result.analyses.push_back(Analyze(plants[l], config, ao));
      const Analysis& a = result.analyses.back();
      for (const std::string& v : Violations(a, o)) {
        result.violations.push_back((plants.size() > 1 ? "plant " + std::to_string(l + 1) + ": " : "") + v);
      }
      const sysid::Margins& mg = a.margins;
      if (mg.gain_margin_db) short_gm = std::max(short_gm, o.min_gm_db - *mg.gain_margin_db);
      if (mg.phase_margin_deg) short_pm = std::max(short_pm, o.min_pm_deg - *mg.phase_margin_deg);
      if (o.min_modulus_margin) short_mm = std::max(short_mm, *o.min_modulus_margin - mg.modulus_margin);
      short_r = std::max(short_r, mg.max_pole_radius - o.max_pole_radius);
    }
    result.feasible = result.violations.empty();
    if (result.feasible) break;
    // The grid was optimistic: tighten by the shortfall (and a little more) and search again
    // from the best point.
    prob.lim.gm_db += std::max(0.0, short_gm) + 0.1;
    prob.lim.pm_deg += std::max(0.0, short_pm) + 0.2;
    prob.lim.mm += std::max(0.0, short_mm) + 0.002;
    prob.lim.radius -= std::max(0.0, short_r) + 1e-7;
    best_t = kInf;
  }
  result.evaluations = prob.evaluations;
  result.worst_notch_db = -kInf;
  for (const Analysis& a : result.analyses)
    for (const HarmonicAnalysis& h : a.harmonics)
      result.worst_notch_db = std::max(result.worst_notch_db, h.notch_depth_db);
  if (result.feasible && result.worst_notch_db > -3.0) {
    result.warnings.push_back("the worst notch is " + Num(result.worst_notch_db) +
                              " dB: the margins are met only with gains so small that the design "
                              "barely rejects anything (require depth with 'max_notch_db', or "
                              "relax the margins)");
  }
  config.predicted = PredictedJson(result.analyses.front());
  config.predicted["tuned_for_plants"] = static_cast<int>(plants.size());
  result.config = config;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string violated;
  for (const std::string& v : result.violations) violated += (violated.empty() ? "" : "; ") + v;
  result.summary = sysid::MakeSummary(
      result.feasible ? sysid::SummaryStatus::kOk : sysid::SummaryStatus::kInfeasible,
      violated.empty() ? "no design meets the constraints" : violated, result.warnings,
      result.seconds);
  return result;
}

std::optional<double> LargestBandMeeting(const std::vector<sysid::StateSpace>& plants,
                                         const AfcConfig& config, double max_notch_db,
                                         double band_hz) {
  if (plants.empty()) throw std::invalid_argument("LargestBandMeeting: give at least one plant");
  if (!(band_hz > 0) || !std::isfinite(band_hz)) {
    throw std::invalid_argument("LargestBandMeeting: the band half-width must be positive");
  }
  constexpr int kOffsets = 400;
  const double limit = std::pow(10.0, max_notch_db / 20.0);
  const double to_w = 2 * M_PI / config.sample_rate_hz;
  // passing[k]: offset k and every smaller one meet the requirement at every harmonic and plant.
  int passing = kOffsets;
  for (const sysid::StateSpace& plant : plants) {
    const sysid::FrequencyEvaluator p(plant);
    for (const Harmonic& h : config.harmonics) {
      const double centre = h.index * config.reference_hz();
      for (int k = 0; k < passing; ++k) {
        const double d = band_hz * std::pow(1e-4, 1.0 - k / (kOffsets - 1.0));
        bool ok = true;
        for (double f : {centre - d, centre + d}) {
          if (f <= 0 || f >= config.sample_rate_hz / 2) continue;
          const cd z = std::polar(1.0, f * to_w);
          const double se = 1.0 / std::abs(1.0 - p.AtZ(z) * EquivalentQAt(config, z));
          ok = ok && std::isfinite(se) && se <= limit;
        }
        if (!ok) {
          passing = k;
          break;
        }
      }
    }
  }
  if (passing == 0) return std::nullopt;
  return band_hz * std::pow(1e-4, 1.0 - (passing - 1) / (kOffsets - 1.0));
}

}  // namespace afc
