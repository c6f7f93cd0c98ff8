// Time-domain simulators of the AFC loops of [PerezArancibia2011]: Fig. 5 (AFC), the harmonic
// rejection scheme (HRS, eqs. (16)-(18)) and Fig. 6 (model-based AFC), plus the LTI loop with the
// equivalent filter Q(z) of eqs. (22)/(25) for comparison.
//
// Signals, per sample k = 0 .. K-1 (t = k / f_s), with the conventions of afc/config.h:
//   theta(k)  reference phase: 2 pi k / N while N is constant; continuous across a frequency
//             switch (theta(k) = theta(k_s) + 2 pi (k - k_s) / N_new from the switch sample k_s)
//   y_d(k)    = A_r(k) sin(theta(k)),  r(k) = -y_d(k)                            eq. (10)
//   v(k)      = sum_j a_j sin(j theta(k) + phase_j) + noise_std * N(0, 1)  (output disturbance)
//   alpha_i(k), beta_i(k) updated from e_used(k-1) by eqs. (17)-(18) (e_used(-1) = 0)
//   u_law(k)  = -sum_i [alpha_i(k) sin(i theta(k)) + beta_i(k) cos(i theta(k))]    eq. (16)
//   u(k)      = clip(u_law(k), -u_limit, u_limit)  (the applied input; counted when clipped)
//   y(k)      = [P u](k) + v(k)      (measured output: plant from zero state, plus v)
//   e(k)      = y(k) + r(k)          eq. (11)
//   e_used(k) = e(k) for afc/hrs; for model-based (Fig. 6) y_hat(k) + r(k) with
//               y_hat = [P_hat u](k) from zero state (no disturbance, no noise).
// The harmonics' frequencies follow theta: harmonic i runs at i times the current f_r.
#ifndef AFC_SIMULATE_H_
#define AFC_SIMULATE_H_

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "afc/config.h"
#include "afc/psd.h"  // WelchPsd, once declared here
#include "sysid/state_space.h"
#include "sysid/summary.h"

namespace afc {

/// The exogenous signals of a run: theta, y_d, r, v (and the per-sample N), computed once and
/// shared by every simulator so that they see bit-identical inputs.
struct Scenario {
  double sample_rate_hz = 1.0;
  Eigen::VectorXd theta;              ///< reference phase, rad
  Eigen::VectorXd samples_per_cycle;  ///< N in force at each sample
  Eigen::VectorXd y_d, r, v;
};

/// Builds the scenario of `config.simulation` (validated by the caller). Throws
/// std::invalid_argument when a frequency step puts a harmonic of the law at or above Nyquist.
Scenario MakeScenario(const AfcConfig& config);

struct SimulationResult {
  Eigen::VectorXd t, y_d, r, u, y, e;  ///< the contract's CSV columns t,y_d,r,u,y,e
  Eigen::VectorXd e_used;              ///< the error the law saw (e, or e-hat for model-based)
  Eigen::MatrixXd alpha, beta;         ///< K x n, column i-1 for config.harmonics[i-1]
  long u_saturated_samples = 0;
  /// Steady-state window [first, last) in samples and the RMS values over it.
  long window_begin = 0, window_end = 0;
  double rms_error = 0.0;  ///< RMS of e over the window (Table I's measure)
  double rms_u = 0.0;      ///< RMS of u over the window
  double max_abs_u = 0.0;  ///< over the whole run
  /// RMS of the error without control over the same window: u = 0, so e = r + v (the level
  /// the controller is compared with; Table I's "without control").
  double rms_error_without_control = 0.0;
  std::vector<std::string> warnings;
  double seconds = 0.0;  ///< wall time of the simulation loop
  /// The common summary (sysid/summary.h): kOk, or kFailed when the run diverged (rms_error
  /// infinite; the message says where).
  sysid::Summary summary;
};

/// Conventions of both simulators (afc/src/simulate.cc):
///  - Steady-state window: [k0 + (K - k0) / 2, K) with k0 the first sample of the last amplitude
///    or frequency step inside the run (0 if none); `steady_from_s` / `steady_to_s` replace
///    either end ([from, to] inclusive, clamped to the run). An empty window throws
///    std::invalid_argument before simulating.
///  - Clipping: samples with |u_law| > u_limit are counted in u_saturated_samples and reported
///    by a warning ("u was clipped to +-1 on 123 of 100000 samples (0.12 %)").
///  - Divergence: when |e|, |e_used| or |u_law| exceeds 1e150 or is not finite at sample k, the
///    run stops there: every vector (and alpha, beta) holds samples 0 .. k-1 only, all finite, a
///    warning says where, and rms_error = rms_u = +infinity.
///  - Plant, model and sample rates must agree with config.sample_rate_hz (else
///    std::invalid_argument).
/// The adaptive law itself, eqs. (10)-(18), on `plant`. For Scheme::kModelBased `model` must be
/// given (the law is then driven by its output); for the other schemes it must be null.
/// Cost O(n_plant + n_model + harmonics) per sample after a one-off transformation of the
/// models to a form with cheap steps.
SimulationResult SimulateAdaptive(const sysid::StateSpace& plant, const AfcConfig& config,
                                  const Scenario& scenario,
                                  const sysid::StateSpace* model = nullptr);

/// The LTI loop: u = Q e with Q(z) of eq. (25) (afc/lti_equivalent.h), e = P u + v + r. Equal to
/// SimulateAdaptive (afc/hrs) while N is constant and u is not clipped; alpha and beta are
/// empty. Throws std::invalid_argument when the scenario switches frequency.
SimulationResult SimulateLti(const sysid::StateSpace& plant, const AfcConfig& config,
                             const Scenario& scenario);

/// The paper's Case 1 (Fig. 7), the scenario in open loop: the reference itself applied,
/// u = y_d, so y = [P y_d](k) + v(k) from zero state (no clipping, as in the experiment). It is
/// not the loop with the gains zeroed: that has u = 0 and y = v, without the fundamental, which
/// is what SimulationResult::rms_error_without_control measures. Throws std::invalid_argument
/// when the plant is invalid or the scenario's vectors differ in length.
Eigen::VectorXd OpenLoopOutput(const sysid::StateSpace& plant, const Scenario& scenario);

/// CSV text of a run: header `t,y_d,r,u,y,e`, round-trip numbers.
std::string TimeSeriesCsv(const SimulationResult& result);
/// CSV text of the adaptive parameters: `t,alpha_1,beta_1,...` (labels use the harmonic
/// indices of `config`), every `stride`-th sample.
std::string ParametersCsv(const SimulationResult& result, const AfcConfig& config, int stride = 1);

}  // namespace afc

#endif  // AFC_SIMULATE_H_
