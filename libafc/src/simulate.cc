// Time-domain simulators of the AFC loops (afc/simulate.h): eqs. (10)-(18) of
// [PerezArancibia2011] (Figs. 5 and 6) and the LTI loop of Fig. 11 with Q(z) of eq. (25).
//
// Method. Every model (plant, model P-hat, Q) is stepped by sysid::FastSimulator
// (sysid/fast_simulator.h): transformed once to a realisation whose step costs O(n) (the
// block-diagonal or real modal form) when the eigenvector matrix is well conditioned, else the
// upper Hessenberg form (O(n^2) per step, backward stable whatever the eigenvectors). The
// input-output map is that of the original realisation up to rounding.
// The harmonics' sin(i theta) and cos(i theta) come from a rotation recurrence re-anchored to a
// direct, argument-reduced evaluation every kAnchorEvery samples.
#include "afc/simulate.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "afc/lti_equivalent.h"
#include "internal/number_format.h"
#include "sysid/fast_simulator.h"

namespace afc {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A time t is taken to fall on sample k when t f_s is within this many samples of k: the
// product t f_s of decimal inputs (0.347 * 10000 = 3470.0000000000005) is off by ~1e-12.
constexpr double kSampleTol = 1e-6;

// |e|, |e_used| or |u_law| above this (or not finite) is taken as divergence of the loop. Far
// above any physical value, and far enough below overflow that squares in RMS values stay finite.
constexpr double kDivergenceLimit = 1e150;

// The rotation recurrence (c, s) <- (c cos w - s sin w, s cos w + c sin w) gains ~2 eps of
// phase and modulus error per step; re-anchoring every 32 samples keeps it below ~1e-14.
constexpr long kAnchorEvery = 32;

std::string Shortest(double v) { return sysid::internal::FormatShortest(v); }
std::string Fixed(double v, int digits) { return sysid::internal::FormatFixed(v, digits); }

// Sample indices are saturated at +-2^62 before the conversion to long: a time of 1e15 s at
// 10 kHz is 1e19 samples, beyond a long, and the cast was undefined (it came out negative, so
// a step scheduled for t = 1e15 s was applied from t = 0). 2^62 is far beyond any run
// (docs/reliability.md limits a run to 1e9 samples) and leaves room for the +1 of a window end.
long SaturatedSample(double x) {
  constexpr double kCap = 4611686018427387904.0;  // 2^62
  if (!(x < kCap)) return static_cast<long>(kCap);  // also NaN: never inside a run
  if (x <= -kCap) return -static_cast<long>(kCap);
  return static_cast<long>(x);
}

// The first sample k with k / f_s >= t (to kSampleTol).
long CeilSample(double t, double fs) { return SaturatedSample(std::ceil(t * fs - kSampleTol)); }

// The last sample k with k / f_s <= t (to kSampleTol).
long FloorSample(double t, double fs) { return SaturatedSample(std::floor(t * fs + kSampleTol)); }

// ---------------------------------------------------------------------------------------------
// Phase of the reference, segment by segment.

// A stretch of samples with constant N: theta(k) = theta0 + 2 pi (k - begin) / n.
struct Segment {
  long begin = 0;
  double n = 0.0;
  double theta0 = 0.0;
};

// i theta(k) reduced to a few turns: fmod(i theta0, 2 pi) + 2 pi fmod(i (k - begin), n) / n.
// i (k - begin) is an exact integer in double and fmod is exact, so the error is a few ulps of
// 2 pi plus the (constant) rounding of i theta0, instead of ulps of i theta(k), which grows with k.
double ReducedPhase(int i, long k, const Segment& s) {
  const double turns = std::fmod(static_cast<double>(i) * static_cast<double>(k - s.begin), s.n);
  return std::fmod(i * s.theta0, kTwoPi) + kTwoPi * turns / s.n;
}

// The segments of a scenario: a new one wherever the N in force changes.
std::vector<Segment> SegmentsOf(const Scenario& sc) {
  std::vector<Segment> segs;
  const long K = sc.theta.size();
  for (long k = 0; k < K; ++k) {
    if (k == 0 || sc.samples_per_cycle(k) != sc.samples_per_cycle(k - 1)) {
      segs.push_back({k, sc.samples_per_cycle(k), sc.theta(k)});
    }
  }
  return segs;
}

// sin(i theta(k)) and cos(i theta(k)) for k = 0, 1, 2, ... in order, O(1) per sample.
class HarmonicOscillator {
 public:
  HarmonicOscillator(int index, const std::vector<Segment>& segments)
      : index_(index), segments_(&segments) {}

  // Moves to sample k (called with k = 0, 1, 2, ...).
  void Step(long k) {
    const std::vector<Segment>& segs = *segments_;
    if (next_ < segs.size() && segs[next_].begin == k) {
      const Segment& s = segs[next_++];
      segment_ = &s;
      const double w = kTwoPi * index_ / s.n;
      cw_ = std::cos(w);
      sw_ = std::sin(w);
    }
    if ((k - segment_->begin) % kAnchorEvery == 0) {
      const double p = ReducedPhase(index_, k, *segment_);
      s_ = std::sin(p);
      c_ = std::cos(p);
    } else {
      const double s = s_ * cw_ + c_ * sw_;
      c_ = c_ * cw_ - s_ * sw_;
      s_ = s;
    }
  }
  double sin() const { return s_; }
  double cos() const { return c_; }

 private:
  int index_;
  const std::vector<Segment>* segments_;
  const Segment* segment_ = nullptr;
  size_t next_ = 0;
  double cw_ = 1.0, sw_ = 0.0, s_ = 0.0, c_ = 1.0;
};

// ---------------------------------------------------------------------------------------------
// The loop shared by both simulators.

void CheckScenario(const Scenario& sc, const AfcConfig& config, const char* who) {
  const Eigen::Index K = sc.theta.size();
  if (K == 0 || sc.samples_per_cycle.size() != K || sc.y_d.size() != K || sc.r.size() != K ||
      sc.v.size() != K) {
    throw std::invalid_argument(std::string(who) +
                                ": the scenario's vectors are empty or of different lengths "
                                "(build it with afc::MakeScenario)");
  }
  if (!sysid::SameSampleRate(sc.sample_rate_hz, config.sample_rate_hz)) {
    throw std::invalid_argument(std::string(who) + ": the scenario is sampled at " +
                                Shortest(sc.sample_rate_hz) + " Hz but the controller at " +
                                Shortest(config.sample_rate_hz) +
                                " Hz (build the scenario from the same config)");
  }
}

void CheckModel(const sysid::StateSpace& sys, const AfcConfig& config, const char* who,
                const char* what) {
  sys.Validate();
  if (!sysid::SameSampleRate(sys.sample_rate_hz, config.sample_rate_hz)) {
    throw std::invalid_argument(std::string(who) + ": the " + what + " is sampled at " +
                                Shortest(sys.sample_rate_hz) + " Hz but the controller at " +
                                Shortest(config.sample_rate_hz) +
                                " Hz (resample or identify the model at the controller's rate)");
  }
}

// Steady-state window [begin, end) in samples (afc/simulate.h). Throws when it is empty.
std::pair<long, long> SteadyWindow(const AfcConfig& config, long K) {
  const Simulation& sim = config.simulation;
  const double fs = config.sample_rate_hz;
  // The last schedule change that happens inside the run.
  long k0 = 0;
  for (const AmplitudeStep& s : sim.amplitude_steps) {
    const long k = std::max(0L, CeilSample(s.t_s, fs));
    if (k < K) k0 = std::max(k0, k);
  }
  for (const FrequencyStep& s : sim.frequency_steps) {
    const long k = std::max(0L, CeilSample(s.t_s, fs));
    if (k < K) k0 = std::max(k0, k);
  }
  long begin = k0 + (K - k0) / 2, end = K;
  if (sim.steady_from_s) {
    if (!std::isfinite(*sim.steady_from_s)) {
      throw std::invalid_argument("simulation.steady_from_s is not finite (give a time in s)");
    }
    begin = std::clamp(CeilSample(*sim.steady_from_s, fs), 0L, K);
  }
  if (sim.steady_to_s) {
    if (!std::isfinite(*sim.steady_to_s)) {
      throw std::invalid_argument("simulation.steady_to_s is not finite (give a time in s)");
    }
    end = std::clamp(FloorSample(*sim.steady_to_s, fs) + 1, 0L, K);
  }
  if (begin >= end) {
    const double T = static_cast<double>(K) / fs;
    throw std::invalid_argument(
        "the steady-state window [" + Shortest(static_cast<double>(begin) / fs) + ", " +
        Shortest(static_cast<double>(end) / fs) + ") s is empty in a run of " + Shortest(T) +
        " s (simulation.steady_from_s = " +
        (sim.steady_from_s ? Shortest(*sim.steady_from_s) : std::string("unset")) +
        ", steady_to_s = " + (sim.steady_to_s ? Shortest(*sim.steady_to_s) : std::string("unset")) +
        "); choose steady_from_s < steady_to_s inside [0, " + Shortest(T) + "]");
  }
  return {begin, end};
}

double Rms(const Eigen::VectorXd& x, long begin, long end) {
  return std::sqrt(x.segment(begin, end - begin).squaredNorm() / static_cast<double>(end - begin));
}

// Runs u(k) = clip(law.Input(k)), y = P u + v, e = y + r, e_used = e or y_hat + r, then
// law.Observe(k, e_used(k)). `law.Input(k)` may only use e_used up to k - 1.
template <typename Law>
SimulationResult RunLoop(const sysid::StateSpace& plant, const sysid::StateSpace* model,
                         const AfcConfig& config, const Scenario& sc, Law& law) {
  const long K = sc.theta.size();
  const auto [win_begin, win_end] = SteadyWindow(config, K);
  const double fs = sc.sample_rate_hz;
  sysid::FastSimulator p(plant);
  std::optional<sysid::FastSimulator> m;
  if (model) m.emplace(*model);

  SimulationResult res;
  res.u.resize(K);
  res.y.resize(K);
  res.e.resize(K);
  res.e_used.resize(K);
  const bool limited = config.u_limit.has_value();
  const double limit = limited ? *config.u_limit : kInf;
  long clipped = 0, done = K;

  const auto start = std::chrono::steady_clock::now();
  for (long k = 0; k < K; ++k) {
    const double u_law = law.Input(k);
    double u = u_law;
    if (limited && std::abs(u_law) > limit) {
      u = u_law > 0 ? limit : -limit;
      ++clipped;
    }
    const double y = p.Output(u) + sc.v(k);
    const double e = y + sc.r(k);
    const double e_used = m ? m->Output(u) + sc.r(k) : e;
    if (!(std::abs(u_law) <= kDivergenceLimit && std::abs(e) <= kDivergenceLimit &&
          std::abs(e_used) <= kDivergenceLimit)) {
      if (limited && std::abs(u_law) > limit) --clipped;
      done = k;
      break;
    }
    res.u(k) = u;
    res.y(k) = y;
    res.e(k) = e;
    res.e_used(k) = e_used;
    law.Observe(k, e_used);
    p.Advance(u);
    if (m) m->Advance(u);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  res.t.resize(K);
  for (long k = 0; k < K; ++k) res.t(k) = static_cast<double>(k) / fs;
  res.y_d = sc.y_d;
  res.r = sc.r;
  if (done < K) {
    for (Eigen::VectorXd* v : {&res.t, &res.y_d, &res.r, &res.u, &res.y, &res.e, &res.e_used}) {
      v->conservativeResize(done);
    }
    res.warnings.push_back("the loop diverged at t = " + Shortest(static_cast<double>(done) / fs) +
                           " s (sample " + std::to_string(done) + " of " + std::to_string(K) +
                           "): |e| or |u| exceeded 1e150; the results hold the " +
                           std::to_string(done) + " samples before it");
  }
  res.u_saturated_samples = clipped;
  if (clipped > 0) {
    res.warnings.push_back(
        "u was clipped to +-" + Shortest(limit) + " on " + std::to_string(clipped) + " of " +
        std::to_string(done) + " samples (" +
        Fixed(100.0 * static_cast<double>(clipped) / static_cast<double>(done), 2) + " %)");
  }
  res.window_begin = std::min(win_begin, done);
  res.window_end = std::min(win_end, done);
  if (done < K) {
    res.rms_error = res.rms_u = kInf;
  } else {
    res.rms_error = Rms(res.e, win_begin, win_end);
    res.rms_u = Rms(res.u, win_begin, win_end);
  }
  res.max_abs_u = done > 0 ? res.u.cwiseAbs().maxCoeff() : 0.0;
  // The error without control over the same window (u = 0: e = r + v), for comparison.
  double rms_open = 0;
  for (long k = res.window_begin; k < res.window_end; ++k) {
    const double e = res.r(k) + (k < sc.v.size() ? sc.v(k) : 0.0);
    rms_open += e * e;
  }
  const long wn = res.window_end - res.window_begin;
  res.rms_error_without_control = wn > 0 ? std::sqrt(rms_open / static_cast<double>(wn)) : 0.0;
  // The common summary (sysid/summary.h): a diverged run failed; its message is the warning
  // that says where (the first one pushed above).
  res.summary = sysid::MakeSummary(
      done < K ? sysid::SummaryStatus::kFailed : sysid::SummaryStatus::kOk,
      done < K ? res.warnings.front() : std::string(), res.warnings, res.seconds);
  return res;
}

// Eqs. (16)-(18): alpha_i(k) = alpha_i(k-1) + gamma_i e(k-1) sin(i theta(k) + phi_i), beta_i
// likewise with cos, u(k) = -sum_i [alpha_i(k) sin(i theta(k)) + beta_i(k) cos(i theta(k))].
class AdaptiveLaw {
 public:
  AdaptiveLaw(const AfcConfig& config, const std::vector<Segment>& segments, long K,
              SimulationResult* res)
      : res_(res) {
    const size_t n = config.harmonics.size();
    for (const Harmonic& h : config.harmonics) {
      osc_.emplace_back(h.index, segments);
      gamma_.push_back(h.gamma);
      cos_phi_.push_back(std::cos(h.phi_rad));
      sin_phi_.push_back(std::sin(h.phi_rad));
    }
    alpha_.assign(n, 0.0);
    beta_.assign(n, 0.0);
    res_->alpha.resize(K, static_cast<Eigen::Index>(n));
    res_->beta.resize(K, static_cast<Eigen::Index>(n));
  }

  double Input(long k) {
    double u = 0.0;
    for (size_t i = 0; i < osc_.size(); ++i) {
      HarmonicOscillator& o = osc_[i];
      o.Step(k);
      const double s = o.sin(), c = o.cos();
      // sin(i theta + phi) and cos(i theta + phi) by the addition theorems. e_prev_ = 0 at
      // k = 0 (e_used(-1) = 0), so alpha_i(0) = beta_i(0) = 0.
      const double ge = gamma_[i] * e_prev_;
      alpha_[i] += ge * (s * cos_phi_[i] + c * sin_phi_[i]);
      beta_[i] += ge * (c * cos_phi_[i] - s * sin_phi_[i]);
      res_->alpha(k, static_cast<Eigen::Index>(i)) = alpha_[i];
      res_->beta(k, static_cast<Eigen::Index>(i)) = beta_[i];
      u -= alpha_[i] * s + beta_[i] * c;
    }
    return u;
  }
  void Observe(long /*k*/, double e_used) { e_prev_ = e_used; }

 private:
  SimulationResult* res_;
  std::vector<HarmonicOscillator> osc_;
  std::vector<double> gamma_, cos_phi_, sin_phi_, alpha_, beta_;
  double e_prev_ = 0.0;
};

// u = Q e with D_Q = 0: u(k) = C_Q x_Q(k), x_Q(k+1) = A_Q x_Q(k) + B_Q e(k).
class LtiLaw {
 public:
  explicit LtiLaw(const sysid::StateSpace& q) : q_(q) {}
  double Input(long /*k*/) { return q_.Output(0.0); }
  void Observe(long /*k*/, double e) { q_.Advance(e); }

 private:
  sysid::FastSimulator q_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------

Scenario MakeScenario(const AfcConfig& config) {
  const Simulation& sim = config.simulation;
  const double fs = config.sample_rate_hz;
  const long K = std::llround(sim.seconds * fs);
  if (!(K >= 1)) {
    throw std::invalid_argument("simulation.seconds = " + Shortest(sim.seconds) +
                                " gives no samples at " + Shortest(fs) +
                                " Hz (give a duration of at least one sample)");
  }
  int max_index = 0;
  for (const Harmonic& h : config.harmonics) max_index = std::max(max_index, h.index);

  // Segments of constant N, from the frequency steps (stable-sorted by time; the last of
  // several steps falling on one sample wins).
  std::vector<FrequencyStep> fsteps = sim.frequency_steps;
  std::stable_sort(fsteps.begin(), fsteps.end(),
                   [](const FrequencyStep& a, const FrequencyStep& b) { return a.t_s < b.t_s; });
  std::vector<std::pair<long, double>> changes;  // (sample, N)
  for (const FrequencyStep& s : fsteps) {
    if (!(std::isfinite(s.reference_hz) && s.reference_hz > 0.0) || !std::isfinite(s.t_s)) {
      throw std::invalid_argument("the frequency step at t = " + Shortest(s.t_s) +
                                  " s has "
                                  "reference_hz = " +
                                  Shortest(s.reference_hz) +
                                  " (give a finite positive frequency and time)");
    }
    if (max_index * s.reference_hz >= 0.5 * fs) {
      throw std::invalid_argument(
          "the frequency step at t = " + Shortest(s.t_s) + " s to " + Shortest(s.reference_hz) +
          " Hz puts harmonic " + std::to_string(max_index) + " at " +
          Shortest(max_index * s.reference_hz) + " Hz, at or above the Nyquist frequency " +
          Shortest(0.5 * fs) + " Hz (lower the frequency or drop the harmonic)");
    }
    const long k = std::max(0L, CeilSample(s.t_s, fs));
    if (k >= K) continue;
    if (!changes.empty() && changes.back().first == k) {
      changes.back().second = fs / s.reference_hz;
    } else {
      changes.emplace_back(k, fs / s.reference_hz);
    }
  }

  std::vector<AmplitudeStep> asteps = sim.amplitude_steps;
  std::stable_sort(asteps.begin(), asteps.end(),
                   [](const AmplitudeStep& a, const AmplitudeStep& b) { return a.t_s < b.t_s; });

  Scenario sc;
  sc.sample_rate_hz = fs;
  sc.theta.resize(K);
  sc.samples_per_cycle.resize(K);
  sc.y_d.resize(K);
  sc.r.resize(K);
  sc.v.resize(K);

  // Pass 1: the phase and the N in force.
  Segment seg{0, config.samples_per_cycle, 0.0};
  size_t next_change = 0;
  for (long k = 0; k < K; ++k) {
    if (next_change < changes.size() && changes[next_change].first == k) {
      // theta stays continuous: the new segment starts where the old one has got to.
      const double theta_k = seg.theta0 + kTwoPi * static_cast<double>(k - seg.begin) / seg.n;
      seg = Segment{k, changes[next_change++].second, theta_k};
    }
    // Exactly 2 pi k / N in the first segment (theta0 = 0, begin = 0).
    sc.theta(k) = seg.theta0 + kTwoPi * static_cast<double>(k - seg.begin) / seg.n;
    sc.samples_per_cycle(k) = seg.n;
  }

  // Pass 2: y_d, r and v, with sin/cos of the harmonics of theta from the oscillators the
  // simulators use.
  const std::vector<Segment> segments = SegmentsOf(sc);
  HarmonicOscillator fundamental(1, segments);
  std::vector<HarmonicOscillator> dist;
  std::vector<double> dist_cos, dist_sin;
  for (const DisturbanceHarmonic& d : sim.disturbance) {
    dist.emplace_back(d.index, segments);
    dist_cos.push_back(d.amplitude * std::cos(d.phase_rad));
    dist_sin.push_back(d.amplitude * std::sin(d.phase_rad));
  }
  std::mt19937_64 gen(sim.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  size_t next_amp = 0;
  double amplitude = sim.amplitude;
  for (long k = 0; k < K; ++k) {
    while (next_amp < asteps.size() && CeilSample(asteps[next_amp].t_s, fs) <= k) {
      amplitude = asteps[next_amp++].amplitude;
    }
    fundamental.Step(k);
    sc.y_d(k) = amplitude * fundamental.sin();  // eq. (10)
    sc.r(k) = -sc.y_d(k);
    double v = 0.0;
    for (size_t j = 0; j < dist.size(); ++j) {
      // a_j sin(j theta + phase_j) by the addition theorem.
      dist[j].Step(k);
      v += dist[j].sin() * dist_cos[j] + dist[j].cos() * dist_sin[j];
    }
    if (sim.noise_std != 0.0) v += sim.noise_std * normal(gen);
    sc.v(k) = v;
  }
  return sc;
}

SimulationResult SimulateAdaptive(const sysid::StateSpace& plant, const AfcConfig& config,
                                  const Scenario& scenario, const sysid::StateSpace* model) {
  const char* who = "SimulateAdaptive";
  CheckScenario(scenario, config, who);
  CheckModel(plant, config, who, "plant");
  if (config.scheme == Scheme::kModelBased) {
    if (!model) {
      throw std::invalid_argument(
          "SimulateAdaptive: the model-based scheme (Fig. 6) needs the model P-hat; none was "
          "given (pass it, or choose scheme afc or hrs)");
    }
    CheckModel(*model, config, who, "model P-hat");
  } else if (model) {
    throw std::invalid_argument(
        "SimulateAdaptive: a model P-hat was given but the scheme is not model-based (drop the "
        "model, or choose scheme model-based)");
  }
  const std::vector<Segment> segments = SegmentsOf(scenario);
  SimulationResult res;
  AdaptiveLaw law(config, segments, scenario.theta.size(), &res);
  SimulationResult out = RunLoop(plant, model, config, scenario, law);
  out.alpha = std::move(res.alpha);
  out.beta = std::move(res.beta);
  if (out.alpha.rows() != out.e.size()) {
    out.alpha.conservativeResize(out.e.size(), out.alpha.cols());
    out.beta.conservativeResize(out.e.size(), out.beta.cols());
  }
  return out;  // out.summary filled by RunLoop
}

SimulationResult SimulateLti(const sysid::StateSpace& plant, const AfcConfig& config,
                             const Scenario& scenario) {
  const char* who = "SimulateLti";
  CheckScenario(scenario, config, who);
  CheckModel(plant, config, who, "plant");
  const double n0 = scenario.samples_per_cycle(0);
  if ((scenario.samples_per_cycle.array() != n0).any()) {
    throw std::invalid_argument(
        "SimulateLti: the scenario switches frequency, and Q(z) of eq. (25) holds for one N "
        "only (simulate the switch with SimulateAdaptive)");
  }
  if (n0 != config.samples_per_cycle) {
    throw std::invalid_argument(
        "SimulateLti: the scenario runs at N = " + Shortest(n0) + " but the controller has N = " +
        Shortest(config.samples_per_cycle) + " (build the scenario from the same config)");
  }
  const sysid::StateSpace q = EquivalentQ(config);
  if (q.D != 0.0) {
    throw std::invalid_argument("SimulateLti: Q has D = " + Shortest(q.D) +
                                ", which would close an algebraic loop (eq. (25) has D = 0)");
  }
  LtiLaw law(q);
  return RunLoop(plant, nullptr, config, scenario, law);
}

// ---------------------------------------------------------------------------------------------
// CSV.

namespace {
// Appends the values as one CSV row in shortest round-trip form.
void AppendRow(std::string& s, std::initializer_list<double> values) {
  bool first = true;
  for (const double v : values) {
    if (!first) s.push_back(',');
    first = false;
    sysid::internal::AppendShortest(s, v);
  }
  s.push_back('\n');
}
}  // namespace

Eigen::VectorXd OpenLoopOutput(const sysid::StateSpace& plant, const Scenario& scenario) {
  if (scenario.v.size() != scenario.y_d.size()) {
    throw std::invalid_argument(
        "OpenLoopOutput: the scenario's y_d and v have different lengths (build it with "
        "afc::MakeScenario)");
  }
  return sysid::Simulate(plant, scenario.y_d) + scenario.v;
}

std::string TimeSeriesCsv(const SimulationResult& result) {
  const Eigen::Index K = result.t.size();
  for (const Eigen::VectorXd* v : {&result.y_d, &result.r, &result.u, &result.y, &result.e}) {
    if (v->size() != K) {
      throw std::invalid_argument("TimeSeriesCsv: the result's columns have different lengths");
    }
  }
  std::string s = "t,y_d,r,u,y,e\n";
  s.reserve(s.size() + static_cast<size_t>(K) * 6 * 24);
  for (Eigen::Index k = 0; k < K; ++k) {
    AppendRow(s, {result.t(k), result.y_d(k), result.r(k), result.u(k), result.y(k), result.e(k)});
  }
  return s;
}

std::string ParametersCsv(const SimulationResult& result, const AfcConfig& config, int stride) {
  if (stride < 1) {
    throw std::invalid_argument("ParametersCsv: stride is " + std::to_string(stride) +
                                ", must be at least 1");
  }
  const Eigen::Index n = static_cast<Eigen::Index>(config.harmonics.size());
  const Eigen::Index K = result.t.size();
  if (result.alpha.cols() != n || result.beta.cols() != n || result.alpha.rows() != K ||
      result.beta.rows() != K) {
    throw std::invalid_argument(
        "ParametersCsv: the result holds " + std::to_string(result.alpha.cols()) +
        " harmonics' parameters for " + std::to_string(result.alpha.rows()) +
        " samples, the config has " + std::to_string(n) + " harmonics and the run " +
        std::to_string(K) + " samples (pass a SimulateAdaptive result and its config)");
  }
  std::string s = "t";
  for (const Harmonic& h : config.harmonics) {
    s += ",alpha_" + std::to_string(h.index) + ",beta_" + std::to_string(h.index);
  }
  s.push_back('\n');
  for (Eigen::Index k = 0; k < K; k += stride) {
    sysid::internal::AppendShortest(s, result.t(k));
    for (Eigen::Index i = 0; i < n; ++i) {
      s.push_back(',');
      sysid::internal::AppendShortest(s, result.alpha(k, i));
      s.push_back(',');
      sysid::internal::AppendShortest(s, result.beta(k, i));
    }
    s.push_back('\n');
  }
  return s;
}

}  // namespace afc
