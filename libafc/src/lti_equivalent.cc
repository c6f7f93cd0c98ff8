#include "afc/lti_equivalent.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace afc {

sysid::StateSpace EquivalentQ(const AfcConfig& config) {
  const int m = static_cast<int>(config.harmonics.size());
  sysid::StateSpace q;
  q.sample_rate_hz = config.sample_rate_hz;
  q.A = Eigen::MatrixXd::Zero(2 * m, 2 * m);
  q.B = Eigen::VectorXd::Zero(2 * m);
  q.C = Eigen::RowVectorXd::Zero(2 * m);
  q.D = 0.0;
  for (int h = 0; h < m; ++h) {
    const Harmonic& hm = config.harmonics[static_cast<size_t>(h)];
    const double w = config.Omega(hm.index);
    const double c = std::cos(w), s = std::sin(w);
    q.A.block<2, 2>(2 * h, 2 * h) << c, -s, s, c;
    // Split |gamma| evenly between B and C so that neither carries the whole gain: the block's
    // states then have the size of sqrt|gamma| times the filtered error.
    const double scale = std::sqrt(std::abs(hm.gamma));
    const double sign = hm.gamma < 0 ? -1.0 : 1.0;
    q.B(2 * h) = scale;
    q.C(2 * h) = -sign * scale * std::cos(hm.phi_rad);
    q.C(2 * h + 1) = -sign * scale * std::sin(hm.phi_rad);
  }
  q.provenance = {{"method", "afc-lti-equivalent"},
                  {"equation", "Q(z) = -sum_i gamma_i (z cos phi_i - cos(w_i + phi_i)) / "
                               "(z^2 - 2 z cos w_i + 1), eq. (25)"},
                  {"samples_per_cycle", config.samples_per_cycle},
                  {"harmonics", static_cast<int>(config.harmonics.size())}};
  return q;
}

std::complex<double> EquivalentQAt(const AfcConfig& config, std::complex<double> z) {
  std::complex<double> sum = 0.0;
  for (const Harmonic& hm : config.harmonics) {
    const double w = config.Omega(hm.index);
    sum -= hm.gamma * (z * std::cos(hm.phi_rad) - std::cos(w + hm.phi_rad)) /
           (z * z - 2.0 * z * std::cos(w) + 1.0);
  }
  return sum;
}

namespace {
void CheckRates(const sysid::StateSpace& a, const sysid::StateSpace& b, const char* what) {
  if (!sysid::SameSampleRate(b.sample_rate_hz, a.sample_rate_hz)) {
    throw std::invalid_argument(std::string(what) + ": the models are sampled at " +
                                std::to_string(a.sample_rate_hz) + " Hz and " +
                                std::to_string(b.sample_rate_hz) +
                                " Hz (both must use the controller's sample rate)");
  }
}
}  // namespace

sysid::StateSpace LoopGain(const sysid::StateSpace& plant, const sysid::StateSpace& q) {
  CheckRates(plant, q, "LoopGain");
  const Eigen::Index np = plant.order(), nq = q.order();
  sysid::StateSpace l;
  l.sample_rate_hz = plant.sample_rate_hz;
  // u = Q e: x_q+ = A_q x_q + B_q e, u = C_q x_q + D_q e; y = P u; L = -y/e.
  l.A = Eigen::MatrixXd::Zero(np + nq, np + nq);
  l.A.topLeftCorner(np, np) = plant.A;
  l.A.topRightCorner(np, nq) = plant.B * q.C;
  l.A.bottomRightCorner(nq, nq) = q.A;
  l.B.resize(np + nq);
  l.B << plant.B * q.D, q.B;
  l.C.resize(np + nq);
  l.C << -plant.C, -plant.D * q.C;
  l.D = -plant.D * q.D;
  l.provenance = {{"method", "afc-loop-gain"}, {"equation", "L(z) = -P(z) Q(z), eq. (24)"},
                  {"plant_order", np}, {"q_order", nq}};
  return l;
}

sysid::StateSpace ErrorSensitivity(const sysid::StateSpace& loop) {
  const double f = 1.0 + loop.D;
  if (f == 0.0) {
    throw std::invalid_argument("ErrorSensitivity: 1 + D of the loop gain is 0, the loop is "
                                "ill-posed (no realization of 1/(1 + L))");
  }
  // e = r - L e  =>  with x+ = A x + B e, L e = C x + D e: e = (r - C x) / (1 + D).
  sysid::StateSpace s;
  s.sample_rate_hz = loop.sample_rate_hz;
  s.A = loop.A - loop.B * loop.C / f;
  s.B = loop.B / f;
  s.C = -loop.C / f;
  s.D = 1.0 / f;
  s.provenance = {{"method", "afc-error-sensitivity"},
                  {"equation", "S_e(z) = 1 / (1 - P(z) Q(z)) = 1 / (1 + L(z)), eq. (23)"}};
  return s;
}

sysid::StateSpace ModelBasedErrorMap(const sysid::StateSpace& plant,
                                     const sysid::StateSpace& model, const sysid::StateSpace& q) {
  CheckRates(plant, q, "ModelBasedErrorMap");
  CheckRates(model, q, "ModelBasedErrorMap");
  // Inner loop: e_hat = P_hat u + r, u = Q e_hat. With w = e_hat:
  //   w = r + P_hat Q w  =>  the map r -> u is Q / (1 - P_hat Q) = Q S_hat.
  const sysid::StateSpace inner = ErrorSensitivity(LoopGain(model, q));  // r -> e_hat
  // u = C_q x_q + D_q e_hat; the inner system's states are [x_phat; x_q].
  const Eigen::Index nm = model.order(), nq = q.order(), np = plant.order();
  const Eigen::Index ni = nm + nq;
  // r -> u: output u = C_q x_q + D_q (C_s x + D_s r).
  Eigen::RowVectorXd cu = q.D * inner.C;
  cu.tail(nq) += q.C;
  const double du = q.D * inner.D;
  // e_y = P u + r: states [x_p; x_inner].
  sysid::StateSpace s;
  s.sample_rate_hz = plant.sample_rate_hz;
  s.A = Eigen::MatrixXd::Zero(np + ni, np + ni);
  s.A.topLeftCorner(np, np) = plant.A;
  s.A.topRightCorner(np, ni) = plant.B * cu;
  s.A.bottomRightCorner(ni, ni) = inner.A;
  s.B.resize(np + ni);
  s.B << plant.B * du, inner.B;
  s.C.resize(np + ni);
  s.C << plant.C, plant.D * cu;
  s.D = plant.D * du + 1.0;
  s.provenance = {{"method", "afc-model-based-error-map"},
                  {"equation", "e_y / r = (1 - Q (P_hat - P)) / (1 - Q P_hat), Fig. 6"}};
  return s;
}

}  // namespace afc
