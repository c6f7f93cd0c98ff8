// AFC/HRS controller configurations: the `flapkit.afc/1` JSON form (docs/cli.md, "Controllers").
//
// The adaptive law of [PerezArancibia2011], eqs. (12)-(18), with the contract's conventions:
//   u(k)       = -sum_i [alpha_i(k) sin(i theta(k)) + beta_i(k) cos(i theta(k))]
//   alpha_i(k) = alpha_i(k-1) + gamma_i e_y(k-1) sin(i theta(k) + phi_i)
//   beta_i(k)  = beta_i(k-1)  + gamma_i e_y(k-1) cos(i theta(k) + phi_i)
//   e_y(k) = y(k) + r(k), r(k) = -y_d(k), theta(k) = 2 pi k / N, N = f_s / f_r (real),
// starting at k = 0 from zero plant state, alpha_i(-1) = beta_i(-1) = 0 and e_y(-1) = 0.
// `index` is the harmonic number i (1 = the fundamental f_r); the paper's n harmonics are
// i = 1..n, but any set of distinct positive indices is allowed.
//
// The optional "simulation" object holds the scenario `flapkit simulate` runs (reference
// amplitude and its steps, frequency switches, output disturbance); flags override it.
#ifndef AFC_CONFIG_H_
#define AFC_CONFIG_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace afc {

inline constexpr const char* kAfcFormat = "flapkit.afc/1";

/// `afc`: one harmonic, Fig. 5. `hrs`: n harmonics, eqs. (16)-(18). `model-based`: Fig. 6, the
/// law driven by the output of a model P-hat instead of the measured y.
enum class Scheme { kAfc, kHrs, kModelBased };
const char* ToString(Scheme scheme);

struct Harmonic {
  int index = 1;       ///< i >= 1: the harmonic at i f_r
  double gamma = 0.0;  ///< adaptation gain gamma_i (either sign)
  double phi_rad = 0.0;
};

/// From time t_s on, the reference amplitude A_r is `amplitude`.
struct AmplitudeStep {
  double t_s = 0.0;
  double amplitude = 0.0;
};

/// From time t_s on, the reference frequency is `reference_hz` (N = f_s / reference_hz). The
/// phase theta(k) stays continuous across the switch (docs/simulation.md).
struct FrequencyStep {
  double t_s = 0.0;
  double reference_hz = 0.0;
};

/// One harmonic of the output disturbance: v(k) += amplitude sin(index theta(k) + phase_rad).
struct DisturbanceHarmonic {
  int index = 2;
  double amplitude = 0.0;
  double phase_rad = 0.0;
};

struct Simulation {
  double amplitude = 1.0;  ///< A_r at t = 0
  double seconds = 1.0;    ///< duration T; samples k = 0 .. round(T f_s) - 1
  std::vector<AmplitudeStep> amplitude_steps;  ///< sorted by t_s
  std::vector<FrequencyStep> frequency_steps;  ///< sorted by t_s
  std::vector<DisturbanceHarmonic> disturbance;
  double noise_std = 0.0;  ///< white Gaussian noise added to v(k)
  std::uint64_t seed = 1;  ///< of the noise generator (std::mt19937_64)
  /// Steady-state window [from, to] in seconds for the RMS values; unset: the last half of the
  /// run after the last schedule change.
  std::optional<double> steady_from_s, steady_to_s;
};

struct AfcConfig {
  double sample_rate_hz = 10000.0;
  double samples_per_cycle = 0.0;  ///< N = f_s / f_r, real
  Scheme scheme = Scheme::kHrs;
  std::vector<Harmonic> harmonics;
  std::optional<double> u_limit;  ///< |u| <= u_limit; unset: no limit
  Simulation simulation;
  nlohmann::json predicted;  ///< null or the analyzer's predictions (kept on round trips)

  double reference_hz() const { return sample_rate_hz / samples_per_cycle; }
  /// w_i = 2 pi i / N, rad/sample.
  double Omega(int index) const;

  /// Empty when valid; otherwise one sentence: what is wrong and what to do. Checks: at least
  /// one harmonic, indices positive and distinct, N > 2, every harmonic below Nyquist
  /// (i / N < 1/2), finite gamma and phi, `afc` with exactly one harmonic, finite positive
  /// sample rate, u_limit > 0, simulation amplitudes >= 0, seconds > 0, step times >= 0.
  std::string Validate() const;
};

/// Parses and validates (the Validate() checks, plus: format tag, key types, reference_hz and
/// samples_per_cycle agreeing to 1e-4 relative when both are given). Throws sysid::InputError
/// naming `source` and the key.
AfcConfig AfcConfigFromJson(const nlohmann::json& j, const std::string& source = "");
/// Reads a `flapkit.afc/1` file (JSON syntax errors with line and column).
AfcConfig ReadAfcConfig(const std::string& path);
nlohmann::json ToJson(const AfcConfig& config);
/// Writes atomically.
void WriteAfcConfig(const AfcConfig& config, const std::string& path);

}  // namespace afc

#endif  // AFC_CONFIG_H_
