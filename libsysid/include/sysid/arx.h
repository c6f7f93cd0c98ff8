// ARX identification by linear least squares, converted to a state-space model.
//
//   A(q) y(k) = B(q) u(k - nk) + e(k),
//   A(q) = 1 + a_1 q^-1 + ... + a_na q^-na,   B(q) = b_1 + b_2 q^-1 + ... + b_nb q^-(nb-1)
// (MATLAB's arx with orders [na nb nk]). The normal equations are formed from lagged sample
// cross-products (internal/hankel_gram.h) in O(N (na + nb)), then solved by a scaled Cholesky
// factorisation. The transfer function B(z) z^-nk / A(z) is realised in observable canonical
// form of order max(na, nk + nb - 1); an unstable estimate is stabilised by reflection with
// B and D re-fitted (as for the subspace methods).
#ifndef SYSID_ARX_H_
#define SYSID_ARX_H_

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "sysid/state_space.h"
#include "sysid/summary.h"

namespace sysid {

struct ArxOptions {
  int na = 0;  ///< poles, >= 0
  int nb = 1;  ///< numerator coefficients, >= 1
  int nk = 1;  ///< input delay in samples, >= 0 (0 gives a direct feed-through D)
  bool detrend = true;
  bool stabilize = true;
  double max_pole_radius = 1.0 - 1e-6;
  std::string Validate() const;
};

struct ArxResult {
  bool success = true;
  std::string message;
  std::vector<std::string> warnings;
  Eigen::VectorXd a;   ///< a_1..a_na
  Eigen::VectorXd b;   ///< b_1..b_nb
  StateSpace model;
  bool stabilized = false;
  int reflected_poles = 0;
  double max_pole_radius_before = 0;
  double rms_residual = 0;  ///< of the one-step equation error
  double seconds = 0;
  /// The common summary (sysid/summary.h), filled from the fields above: kOk, or kFailed (success
  /// false).
  Summary summary;
};

/// Fits an ARX model. Throws std::invalid_argument for invalid options or data (too short,
/// constant input, non-finite samples).
ArxResult IdentifyArx(const Eigen::VectorXd& u, const Eigen::VectorXd& y, double sample_rate_hz,
                      const ArxOptions& options);

/// Observable canonical realisation of (b_0 + b_1 z^-1 + ... + b_n z^-n) /
/// (1 + a_1 z^-1 + ... + a_n z^-n); num and den hold the coefficients of z^0..z^-n (den(0) = 1).
StateSpace TransferFunctionToStateSpace(const Eigen::VectorXd& num, const Eigen::VectorXd& den,
                                        double sample_rate_hz);

}  // namespace sysid

#endif  // SYSID_ARX_H_
