#include "afc/analyze.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "afc/lti_equivalent.h"
#include "sysid/frequency_response.h"

namespace afc {
namespace {

double Db(double magnitude) { return 20.0 * std::log10(magnitude); }

std::string Num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// |S_e(e^{jw})| = 1 / |1 - P Q| from P's evaluator and Q's closed form (eq. (25)); with a model
// P_hat (Fig. 6) |1 - Q (P_hat - P)| / |1 - Q P_hat|. Exact zeros of S_e (w at a harmonic, where
// Q is infinite) are never asked for.
struct SensitivityAt {
  const sysid::FrequencyEvaluator& p;
  const sysid::FrequencyEvaluator* model;
  const AfcConfig& config;
  double operator()(double w) const {
    const std::complex<double> z = std::polar(1.0, w);
    const std::complex<double> q = EquivalentQAt(config, z), pz = p.AtZ(z);
    if (!model) return 1.0 / std::abs(1.0 - pz * q);
    const std::complex<double> mz = model->AtZ(z);
    return std::abs(1.0 - q * (mz - pz)) / std::abs(1.0 - q * mz);
  }
};

// Golden-section search for the maximum of f on [a, b] (f unimodal there: the bracket comes from
// a grid fine enough to separate the peaks). 60 iterations shrink it by 0.618^60 ~ 3e-13.
template <typename F>
std::pair<double, double> MaximizeOn(const F& f, double a, double b) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < 60 && b - a > 1e-15; ++it) {
    if (f1 < f2) {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = f(x2);
    } else {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = f(x1);
    }
  }
  return f1 > f2 ? std::make_pair(x1, f1) : std::make_pair(x2, f2);
}

}  // namespace

std::string AnalyzeOptions::Validate() const {
  if (!(band_hz > 0) || !std::isfinite(band_hz)) {
    return "the notch band half-width must be positive (got " + std::to_string(band_hz) + " Hz)";
  }
  if (band_points < 8) return "band_points must be >= 8";
  return margins.Validate();
}

Analysis Analyze(const sysid::StateSpace& plant, const AfcConfig& config,
                 const AnalyzeOptions& options, const sysid::StateSpace* model) {
  const auto start = std::chrono::steady_clock::now();
  plant.Validate();
  if (model) {
    model->Validate();
    if (!sysid::SameSampleRate(model->sample_rate_hz, config.sample_rate_hz)) {
      throw std::invalid_argument(
          "the model is sampled at " + std::to_string(model->sample_rate_hz) +
          " Hz but the controller at " + std::to_string(config.sample_rate_hz) + " Hz");
    }
  }
  const std::string problem = config.Validate();
  if (!problem.empty()) throw std::invalid_argument(problem);
  if (!sysid::SameSampleRate(plant.sample_rate_hz, config.sample_rate_hz)) {
    throw std::invalid_argument(
        "the plant is sampled at " + std::to_string(plant.sample_rate_hz) +
        " Hz but the controller at " + std::to_string(config.sample_rate_hz) +
        " Hz (use a model identified at the controller's rate)");
  }
  // The options' own checks; the band's lower limit depends on the config's sample rate.
  if (const std::string err = options.Validate(); !err.empty()) throw std::invalid_argument(err);
  if (options.band_hz < MinBandHz(config.sample_rate_hz)) {
    throw std::invalid_argument("the notch band half-width " + Num(options.band_hz) +
                                " Hz is below " + Num(MinBandHz(config.sample_rate_hz)) +
                                " Hz (1e-9 rad/sample at " + Num(config.sample_rate_hz) +
                                " Hz), the analysis' resolution next to a harmonic: give "
                                "a wider band ('band_hz')");
  }
  if (static_cast<long>(config.harmonics.size()) > options.max_harmonics) {
    throw std::invalid_argument(
        "the controller has " + std::to_string(config.harmonics.size()) +
        " harmonics, above the analysis' limit of " + std::to_string(options.max_harmonics) +
        " (the margins are cubic in the loop's order, 2 states per harmonic: give "
        "'max_harmonics' " +
        std::to_string(config.harmonics.size()) + " to analyze it anyway)");
  }

  Analysis a;
  a.q = EquivalentQ(config);
  a.loop = LoopGain(model ? *model : plant, a.q);
  a.sensitivity = model ? ModelBasedErrorMap(plant, *model, a.q) : ErrorSensitivity(a.loop);
  a.margins = sysid::ComputeMargins(a.loop, options.margins);
  if (model) {
    // The closed loop is the cascade of the inner loop and P: its poles are both sets.
    const Eigen::VectorXcd inner = a.margins.closed_loop_poles, outer = plant.Poles();
    Eigen::VectorXcd all(inner.size() + outer.size());
    all << inner, outer;
    a.margins.closed_loop_poles = all;
    double r = 0;
    for (Eigen::Index k = 0; k < all.size(); ++k) r = std::max(r, std::abs(all(k)));
    a.margins.max_pole_radius = r;
    a.margins.closed_loop_stable = r < 1.0;
  }
  a.warnings = a.margins.warnings;
  if (a.margins.status != sysid::MarginsStatus::kSuccess) {
    a.warnings.push_back("margins: " + a.margins.message);
  }
  a.peak_sensitivity_db = -Db(a.margins.modulus_margin);
  a.peak_sensitivity_hz = a.margins.modulus_margin_hz;
  if (model) a.warnings.push_back("model-based scheme: margins are those of the loop -P_hat Q "
                                  "that closes in the controller; notches are of the true "
                                  "map r -> e_y with P");

  const double fs = config.sample_rate_hz;
  const double to_w = 2.0 * M_PI / fs;
  const sysid::FrequencyEvaluator p(plant);
  std::optional<sysid::FrequencyEvaluator> pm;
  if (model) pm.emplace(*model);
  const SensitivityAt se{p, model ? &*pm : nullptr, config};
  const Eigen::VectorXcd& poles = a.margins.closed_loop_poles;
  for (const Harmonic& h : config.harmonics) {
    HarmonicAnalysis ha;
    ha.index = h.index;
    const double wi = config.Omega(h.index);
    ha.hz = wi / to_w;
    ha.plant = p.AtZ(std::polar(1.0, wi));

    // Nearest closed-loop pole and its time constant.
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index k = 0; k < poles.size(); ++k) {
      const double d = std::abs(poles(k) - std::polar(1.0, wi));
      if (d < best) {
        best = d;
        ha.nearest_pole = poles(k);
      }
    }
    // The conjugate of the pole nearest e^{+j w_i} is nearest e^{-j w_i}: report the one in the
    // upper half plane.
    if (ha.nearest_pole.imag() < 0) ha.nearest_pole = std::conj(ha.nearest_pole);
    ha.pole_radius = std::abs(ha.nearest_pole);
    const double ln_r = std::log(ha.pole_radius);
    ha.time_constant_s = ln_r == 0.0 ? std::numeric_limits<double>::infinity()
                                     : -1.0 / (fs * ln_r);

    // Notch depth: the largest |S_e| over the band. Grid: uniform over the band, plus the angles
    // of the closed-loop poles that fall in it and offsets of their distance to the circle (a
    // lightly damped closed-loop pole makes a peak as narrow as that distance), then a
    // golden-section refinement around the best grid point. The band's centre (a zero of S_e)
    // is left out.
    const double lo = std::max(1e-12, (ha.hz - options.band_hz) * to_w);
    const double hi = std::min(M_PI - 1e-12, (ha.hz + options.band_hz) * to_w);
    std::vector<double> grid;
    for (int k = 0; k <= options.band_points; ++k) {
      grid.push_back(lo + (hi - lo) * k / options.band_points);
    }
    for (Eigen::Index k = 0; k < poles.size(); ++k) {
      const double ang = std::abs(std::arg(poles(k)));
      const double d = std::abs(1.0 - std::abs(poles(k)));
      if (ang < lo || ang > hi) continue;
      for (double f : {0.0, -1.0, 1.0, -0.5, 0.5, -2.0, 2.0}) {
        const double w = ang + f * d;
        if (w >= lo && w <= hi) grid.push_back(w);
      }
    }
    std::sort(grid.begin(), grid.end());
    std::vector<double> vals;
    std::vector<double> kept;
    for (double w : grid) {
      if (std::abs(w - wi) < 1e-12) continue;
      kept.push_back(w);
      vals.push_back(se(w));
    }
    if (kept.empty()) {  // excluded by the band check above; never read an empty grid
      throw std::logic_error("Analyze: no point of the notch band of harmonic " +
                             std::to_string(h.index) + " is away from the harmonic");
    }
    size_t kmax = 0;
    for (size_t k = 1; k < vals.size(); ++k)
      if (vals[k] > vals[kmax]) kmax = k;
    double w_best = kept[kmax], v_best = vals[kmax];
    // Refine every local maximum of the grid, not only the best grid point: with several peaks
    // in the band the best grid point may sit on a lower peak than one that falls between grid
    // points (case 2 over +-20 Hz: 4.153 dB instead of 4.211 dB).
    for (size_t k = 1; k + 1 < kept.size(); ++k) {
      if (vals[k] < vals[k - 1] || vals[k] < vals[k + 1]) continue;
      const double a0 = kept[k - 1], b0 = kept[k + 1];
      // Do not refine across the harmonic itself (S_e = 0 there, Q infinite).
      if (a0 < wi && wi < b0) continue;
      const auto [w, v] = MaximizeOn(se, a0, b0);
      if (v > v_best) {
        w_best = w;
        v_best = v;
      }
    }
    ha.notch_depth_db = Db(v_best);
    ha.notch_worst_hz = w_best / to_w;
    a.harmonics.push_back(ha);
  }
  a.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  a.summary = sysid::MakeSummary(a.margins.status == sysid::MarginsStatus::kSuccess
                                     ? sysid::SummaryStatus::kOk
                                     : sysid::SummaryStatus::kFailed,
                                 "margins: " + a.margins.message, a.warnings, a.seconds);
  return a;
}

double DefaultBandHz(double reference_hz) { return 0.5 * reference_hz / 105.0; }

nlohmann::json PredictedJson(const Analysis& a) {
  using nlohmann::json;
  auto opt = [](const std::optional<double>& v) -> json {
    if (!v || !std::isfinite(*v)) return nullptr;
    return *v;
  };
  json depth = json::array(), tau = json::array();
  for (const HarmonicAnalysis& h : a.harmonics) {
    depth.push_back(h.notch_depth_db);
    tau.push_back(std::isfinite(h.time_constant_s) ? json(h.time_constant_s) : json(nullptr));
  }
  return {{"closed_loop_stable", a.margins.closed_loop_stable},
          {"max_pole_radius", a.margins.max_pole_radius},
          {"gain_margin_db", opt(a.margins.gain_margin_db)},
          {"phase_margin_deg", opt(a.margins.phase_margin_deg)},
          {"modulus_margin", a.margins.modulus_margin},
          {"notch_depth_db", depth},
          {"time_constant_s", tau}};
}

}  // namespace afc
