// Discrete-time SISO state-space models and their `flapkit.statespace/1` JSON form.
//
//   x(k+1) = A x(k) + B u(k)
//   y(k)   = C x(k) + D u(k)
//
// A is n x n, B n x 1, C 1 x n, D 1 x 1 (the symbols of eqs. (3)-(4) of [PerezArancibia2011]),
// sampled at `sample_rate_hz`. The JSON form is the contract in docs/cli.md:
//   {"format": "flapkit.statespace/1", "sample_rate_hz": 10000,
//    "A": [[...]], "B": [[...]], "C": [[...]], "D": [[...]], "provenance": {...}}
#ifndef SYSID_STATE_SPACE_H_
#define SYSID_STATE_SPACE_H_

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <string>

namespace sysid {

inline constexpr const char* kStateSpaceFormat = "flapkit.statespace/1";

struct StateSpace {
  Eigen::MatrixXd A;       ///< n x n state matrix
  Eigen::VectorXd B;       ///< n x 1 input matrix
  Eigen::RowVectorXd C;    ///< 1 x n output matrix
  double D = 0.0;          ///< direct feed-through
  double sample_rate_hz = 1.0;
  nlohmann::json provenance = nlohmann::json::object();  ///< free-form, kept on round trips

  int order() const { return static_cast<int>(A.rows()); }
  double sample_time() const { return 1.0 / sample_rate_hz; }

  /// Throws std::invalid_argument unless the dimensions agree, every entry is finite and the
  /// sample rate is positive and finite.
  void Validate() const;

  /// Frequency response G(e^{j w}) at w = 2 pi hz / fs. One point; for many points use
  /// FrequencyResponse (frequency_response.h), which reduces A to Hessenberg form once.
  std::complex<double> Evaluate(double hz) const;

  // Evaluate, Poles, MaxPoleRadius and DcGain work on the balanced realisation (balancing.h):
  // their accuracy and their judgements (a singular I - A) are relative to the model's own
  // scale, not to its largest entry.

  /// Poles: the eigenvalues of A (of the balanced A; the same set). All NaN when the eigenvalue
  /// iteration does not converge.
  Eigen::VectorXcd Poles() const;

  /// Largest pole modulus (0 for a static gain; NaN when Poles() fails). A model is stable when
  /// this is below 1.
  double MaxPoleRadius() const;

  /// Steady-state gain G(1) = D + C (I - A)^{-1} B. Infinite or NaN when A has a pole at 1.
  double DcGain() const;
};

/// Two models are connected, compared or run together only when their sample rates agree to
/// this relative tolerance: equal but for the rounding of a rate written in decimal.
constexpr double kSampleRateRelTol = 1e-9;

/// True unless |rate_hz - reference_hz| > kSampleRateRelTol |reference_hz| (the one sample-rate
/// equality test of the libraries and the program).
inline bool SameSampleRate(double rate_hz, double reference_hz) {
  return !(std::abs(rate_hz - reference_hz) > kSampleRateRelTol * std::abs(reference_hz));
}

/// Simulates y for input u from state x0 (zero when empty) with FastSimulator
/// (sysid/fast_simulator.h): O(n) per sample in the block-diagonal or modal form, O(n^2 / 2)
/// when the eigenvectors are ill conditioned. Validates `sys` (StateSpace::Validate).
Eigen::VectorXd Simulate(const StateSpace& sys, const Eigen::VectorXd& u,
                         const Eigen::VectorXd& x0 = Eigen::VectorXd());

/// The largest order of a dense model a file may declare (docs/reliability.md, "Numerical
/// limits and judgements"): 2000 states by default, the environment variable
/// FLAPKIT_MAX_STATES (1 to 1000000) when set. The dense algorithms (eigenvalues, margins,
/// balanced truncation) are cubic in the order.
constexpr int kDefaultMaxDenseStates = 2000;
int MaxDenseStates();

/// JSON <-> StateSpace. FromJson validates everything (format tag, keys, dimensions, finite
/// numbers, positive sample rate, at most MaxDenseStates() states) and throws InputError naming
/// `source` and the offending key.
nlohmann::json ToJson(const StateSpace& sys);
StateSpace StateSpaceFromJson(const nlohmann::json& j, const std::string& source = "");

/// Reads a `flapkit.statespace/1` file. Throws InputError (with line and column for JSON syntax
/// errors) on any problem.
StateSpace ReadStateSpace(const std::string& path);

/// Writes atomically (temporary file + rename). Throws std::runtime_error when it cannot.
void WriteStateSpace(const StateSpace& sys, const std::string& path);

}  // namespace sysid

#endif  // SYSID_STATE_SPACE_H_
