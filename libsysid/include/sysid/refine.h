// Prediction-error refinement of an identified model: the simulation (output-error) criterion,
// optionally followed by one-step prediction errors with a noise model (Kalman gain K), as
// MATLAB's ssest/pem refine an n4sid estimate ([Ljung1999], Sections 7.2 and 10.2).
//
// Model (symbols of state_space.h; K and e of the innovations form, [Ljung1999] eq. (4.84)):
//   x(k+1) = A x(k) + B u(k) + K e(k),   y(k) = C x(k) + D u(k) + e(k),   x(0) = x0.
// Output error (K = 0): minimise V(theta) = (1/N) sum_k (y(k) - y_sim(k))^2 over A, B, C, D
// and x0, y_sim the simulation from x0. With the noise model, afterwards: minimise the mean
// square of the one-step prediction errors e(k) = y(k) - y^(k | k-1) over A, B, C, D, K and x0,
// starting from the output-error result with K = 0 (where the two criteria agree).
//
// Method.
//  1. Parametrisation: real modal coordinates (a 1 x 1 block per real pole, [[a, -b], [b, a]]
//     per complex pair; C fixed block by block so that no direction is redundant): 3n + 1
//     parameters (4n + 1 with K), each pole's stability a test on its own block. The start is
//     converted through the eigenvectors of A; x0 starts at the least-squares initial state of
//     the start model (validation.h), so the start's cost is its cost with its best x0.
//  2. Jacobian: analytic; the sensitivity of the prediction to each parameter is the output of
//     a first- or second-order recursion driven by the state, the input or the prediction error
//     (internal/modal_predictor.h), O(n) per sample for all parameters together (O(p n) with
//     the noise model, through the predictor's error filter).
//  3. Iteration: Levenberg-Marquardt of MINPACK (Eigen's unsupported NonLinearOptimization
//     module, lmder: trust region, scaling by the Jacobian's column norms), given the problem in
//     its square-root normal-equation form: residual [R^{-T} J^T e; sqrt(|e|^2 - |R^{-T}J^T e|^2)],
//     Jacobian [R; 0], R^T R = J^T J. LM's step, its predicted and actual reductions and its
//     convergence tests depend on J and e only through J^T J, J^T e and |e|, so this is the same
//     iteration in O(p^2) memory, with J^T J accumulated in blocks of rows.
//  4. Guards: a trial step that puts a pole beyond `max_pole_radius` (unless
//     `keep_stable` is off), or makes the predictor A - K C unstable, is rejected and the trust
//     region shrunk (LM's rule for a failed step). The result is the start unless the cost
//     decreased.
//
// Cost: per evaluation O(N p^2) for J^T J (p = 3n + 1; the x0 columns only while A^k has not
// decayed) plus O(N n) for the sensitivities; one evaluation per LM iteration and per trial step
// whose cost decreased (a trial whose cost increased costs one simulation, O(N n)).
// With the noise model O(N p n) more per evaluation. Memory O(p^2 + 256 p) beyond the data.
#ifndef SYSID_REFINE_H_
#define SYSID_REFINE_H_

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "sysid/state_space.h"
#include "sysid/summary.h"

namespace sysid {

struct RefineOptions {
  /// Levenberg-Marquardt iterations (Jacobian evaluations) per stage, 1 to 10000 (20: MATLAB
  /// ssest's default MaxIterations).
  int max_iterations = 20;
  /// Stop when the actual and predicted relative reductions of the sum of squares are both at
  /// most this (MINPACK's ftol), in [0, 1).
  double function_tolerance = 1e-8;
  /// Stop when the trust region is below this fraction of the scaled parameter norm (MINPACK's
  /// xtol), in [0, 1).
  double parameter_tolerance = 1e-8;
  /// After the output-error stage, estimate K by one-step prediction errors.
  bool noise_model = false;
  /// Reject steps that put a pole beyond max_pole_radius (the start must be inside it).
  bool keep_stable = true;
  /// In (0, 1]; the default is that of SubspaceOptions::max_pole_radius.
  double max_pole_radius = 1.0 - 1e-6;
  /// Remove the means of u and y first (as identification does; the model maps deviations).
  bool detrend = true;
  /// The modal form is refused above this condition of the (unit-norm) eigenvector matrix:
  /// nearly coincident poles, where modal coordinates are ill-conditioned.
  double max_eigenvector_condition = 1e8;

  /// Empty when valid, else what is wrong.
  std::string Validate() const;
};

enum class RefineStatus {
  kConverged,       ///< a tolerance was met; the cost decreased
  kIterationLimit,  ///< max_iterations reached; the cost decreased
  kNoImprovement,   ///< the cost did not decrease: the start is returned
  kNotRefined,      ///< the start cannot be refined (message): it is returned unchanged
};

/// "converged", "iteration_limit", "no_improvement", "not_refined".
const char* ToString(RefineStatus s);

struct RefineResult {
  RefineStatus status = RefineStatus::kNotRefined;
  std::string message;  ///< the stopping rule met, or why not refined
  std::vector<std::string> warnings;
  StateSpace model;           ///< refined (real modal form), or the start
  Eigen::VectorXd x0;         ///< initial state of the record (model coordinates)
  Eigen::VectorXd K;          ///< Kalman gain (noise model only; else empty)
  int iterations = 0;         ///< LM iterations, all stages
  int evaluations = 0;        ///< cost evaluations (simulations), all stages
  int rejected_unstable = 0;  ///< trial steps rejected by the stability guard
  /// The criterion minimised last ("simulation", or "prediction" with the noise model) as the
  /// mean square error on the estimation record (units of y squared), and as a fit percent
  /// 100 (1 - |e| / |y - mean(y)|), before (the start; for prediction errors with K = 0, the
  /// same as its simulation) and after.
  const char* criterion = "simulation";
  double cost_before = 0, cost_after = 0;
  double fit_before = 0, fit_after = 0;
  /// The simulation cost after the output-error stage (equals cost_after without noise model).
  double simulation_cost_after = 0;
  double max_pole_radius = 0;            ///< of the result
  double predictor_max_pole_radius = 0;  ///< of A - K C (noise model), else of A
  double seconds = 0;
  /// The common summary (sysid/summary.h): kConverged -> kOk; kIterationLimit and
  /// kNoImprovement -> kNotConverged; kNotRefined -> kFailed (the start is returned); message
  /// as above.
  Summary summary;
};

/// Refines `start` on the record u, y. Throws std::invalid_argument for invalid options, sizes
/// that disagree, non-finite samples or a record shorter than the parameters; numerical
/// outcomes are statuses. The result's provenance is the start's.
RefineResult RefineModel(const StateSpace& start, const Eigen::VectorXd& u,
                         const Eigen::VectorXd& y, const RefineOptions& options = {});

}  // namespace sysid

#endif  // SYSID_REFINE_H_
