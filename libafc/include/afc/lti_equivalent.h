// The LTI equivalent of the adaptive law, eqs. (19)-(25) of [PerezArancibia2011]:
//
//   Q(z) = -sum_i gamma_i (z cos phi_i - cos(w_i + phi_i)) / (z^2 - 2 z cos w_i + 1),
//   w_i = 2 pi i / N,
//
// the operator from e_y to u of eqs. (16)-(18) from zero initial conditions (docs/analysis.md
// derives it: u(k) = -sum_i gamma_i sum_{l<k} e_y(l) cos(w_i (k-1-l) - phi_i)).
//
// Realisation: one 2-state block per harmonic, in parallel (block-diagonal A), never one
// high-degree polynomial. Block i is the rotation by w_i,
//   A_i = [[cos w_i, -sin w_i], [sin w_i, cos w_i]],  B_i = s_i [1, 0]^T,
//   C_i = -sign(gamma_i) s_i [cos phi_i, sin phi_i],  s_i = sqrt|gamma_i|,
// whose impulse response C_i A_i^{m} B_i = -gamma_i cos(m w_i - phi_i) is that of the i-th term.
// Its poles e^{+-j w_i} are exactly on the unit circle (to rounding of cos and sin).
#ifndef AFC_LTI_EQUIVALENT_H_
#define AFC_LTI_EQUIVALENT_H_

#include <complex>

#include "afc/config.h"
#include "sysid/state_space.h"

namespace afc {

/// Q(z) of eq. (25) for `config.harmonics` at N = config.samples_per_cycle. D = 0.
sysid::StateSpace EquivalentQ(const AfcConfig& config);

/// Q(z) evaluated from the closed form of eq. (25) at the complex point z (for checks and plots).
std::complex<double> EquivalentQAt(const AfcConfig& config, std::complex<double> z);

/// L(z) = -P(z) Q(z), eq. (24). States: [plant; Q].
sysid::StateSpace LoopGain(const sysid::StateSpace& plant, const sysid::StateSpace& q);

/// The closed loop from r (or v) to e_y: S_e = 1 / (1 - P Q) = 1 / (1 + L), eq. (23), with the
/// states of L. Throws std::invalid_argument when 1 + D_L = 0.
sysid::StateSpace ErrorSensitivity(const sysid::StateSpace& loop);

/// The model-based scheme (Fig. 6) as an LTI map from r to e_y: u = Q (P_hat u + r), then
/// e_y = P u + r, i.e. e_y / r = (1 - Q (P_hat - P)) / (1 - Q P_hat). States: [P; P_hat; Q].
/// Equal to ErrorSensitivity(LoopGain(P, Q)) in transfer function when P_hat = P.
sysid::StateSpace ModelBasedErrorMap(const sysid::StateSpace& plant,
                                     const sysid::StateSpace& model, const sysid::StateSpace& q);

}  // namespace afc

#endif  // AFC_LTI_EQUIVALENT_H_
