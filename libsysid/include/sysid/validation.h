// Model validation on a record: fit percent (normalised RMS error, as MATLAB's `compare`) and
// residual correlation tests ([Ljung1999], Section 16.6).
//
//   fit = 100 (1 - ||y - y_hat|| / ||y - mean(y)||)   [percent]
// y_hat is the model's simulated output from zero initial state. Residuals e = y - y_hat.
// fit_percent_x0 is the same fit from the least-squares initial state (MATLAB compare's
// 'estimate'): on a record that does not start from rest (a periodic input in steady state, a
// record cut out of a longer run) the zero-state fit charges the model with the transient.
// Whiteness: normalised autocorrelation r_e(tau) / r_e(0), tau = 1..lags, inside the band
// +-z / sqrt(N). Independence from the input: the normalised cross-correlation r_eu(tau),
// tau = -lags..lags, against the same kind of band. Each test has a stated false-alarm rate
// over all its lags: `confidence` is the probability that a white residual (independent of u)
// passes at every lag, at least. With m lags tested, each lag gets the Bonferroni band
// z = z_{1 - (1 - confidence) / (2 m)} (two-sided): 3.54 for 25 lags and 3.72 for 51 at 99 %,
// so that a correct model is called "not white" or "correlated" at most 1 % of the time. (The
// per-lag 99 % band, 2.576, calls a correct model "correlated" whenever 1 of 51 lags is
// outside, which chance alone does in 40 % of the records: 1 - 0.99^51.) The union bound holds
// whatever the correlation between the lags' estimates. For an output-error model
// (no noise model, as the subspace and B, D fits here) coloured output noise makes the
// residuals coloured even when the plant model is right; the input test is then the one that
// tells whether the plant dynamics are captured.
// The residuals of the correlation tests (and rms_error) are those of the chosen FitBasis: from
// zero state (the default), or from the least-squares initial state, which an unstable model
// needs: its zero-state simulation grows like |p|^k with the unstable pole p while the record's
// own initial state is left unexplained, so that residual says nothing about the model.
#ifndef SYSID_VALIDATION_H_
#define SYSID_VALIDATION_H_

#include <Eigen/Dense>
#include <vector>

#include "sysid/state_space.h"

namespace sysid {

/// 100 (1 - ||y - y_hat|| / ||y - mean(y)||). Throws std::invalid_argument on size mismatch.
double FitPercent(const Eigen::VectorXd& y, const Eigen::VectorXd& y_hat);

struct CorrelationTest {
  std::vector<int> lags;             ///< the lags tested
  std::vector<double> correlation;   ///< normalised correlation at each lag
  double bound = 0;                  ///< the band half-width z / sqrt(N) (Bonferroni z)
  double false_alarm_rate = 0;       ///< 1 - confidence: over all lags, for a white residual
  int outside = 0;                   ///< lags outside the band
  double max_abs = 0;                ///< largest |correlation|
  bool passed() const { return outside == 0; }
};

/// Autocorrelation of e at lags 1..max_lag against the Bonferroni band of family-wise
/// `confidence` (each of the max_lag lags at 1 - (1 - confidence) / max_lag).
CorrelationTest WhitenessTest(const Eigen::VectorXd& e, int max_lag = 25,
                              double confidence = 0.99);

/// Cross-correlation of e with u at lags -max_lag..max_lag (e(k) against u(k - tau)), against
/// the Bonferroni band of family-wise `confidence` over its 2 max_lag + 1 lags.
CorrelationTest InputCorrelationTest(const Eigen::VectorXd& e, const Eigen::VectorXd& u,
                                     int max_lag = 25, double confidence = 0.99);

/// Which simulation the residuals (and the headline fit of a report) come from.
enum class FitBasis { kZeroState, kInitialState };

/// "zero_state", "x0".
const char* ToString(FitBasis b);

struct ValidationReport {
  FitBasis basis = FitBasis::kZeroState;  ///< of the residuals, rms_error and fit()
  double fit_percent = 0;          ///< from zero initial state
  double fit_percent_x0 = 0;       ///< from the least-squares initial state
  Eigen::VectorXd x0;              ///< that initial state (the model's coordinates)
  double rms_error = 0;             ///< of the residuals on `basis`
  long samples = 0;
  CorrelationTest whiteness;        ///< of the residuals on `basis`
  CorrelationTest input_correlation;
  /// The fit on `basis`: fit_percent or fit_percent_x0.
  double fit() const { return basis == FitBasis::kInitialState ? fit_percent_x0 : fit_percent; }
};

/// Simulates `model` on u (means removed first when `detrend`, as for identification) and
/// compares with y; the residual statistics on `basis` (both fits are always computed).
ValidationReport ValidateModel(const StateSpace& model, const Eigen::VectorXd& u,
                               const Eigen::VectorXd& y, bool detrend = true, int max_lag = 25,
                               FitBasis basis = FitBasis::kZeroState);

/// The initial state x0 minimising ||e - (C A^k x0)_k|| (the free response that best explains
/// e, e.g. the zero-state residual of a simulation): the normal equations' Gram
/// sum_k (A^T)^k C^T C A^k by doubling in O(n^3 log N), the right side by a backward recursion
/// over the samples where A^k is above 1e-13 of its start; minimum-norm for unobservable
/// directions. `free_response` (optional) receives (C A^k x0)_k.
Eigen::VectorXd LeastSquaresInitialState(const StateSpace& model, const Eigen::VectorXd& e,
                                         Eigen::VectorXd* free_response = nullptr);

/// Two-sided standard normal quantile for a confidence level, e.g. 0.99 -> 2.5758.
double NormalQuantileTwoSided(double confidence);

}  // namespace sysid

#endif  // SYSID_VALIDATION_H_
