#include "sysid/interconnect.h"

#include <cmath>
#include <stdexcept>

namespace sysid {
namespace {
void CheckRates(const StateSpace& a, const StateSpace& b) {
  if (!SameSampleRate(b.sample_rate_hz, a.sample_rate_hz)) {
    throw std::invalid_argument("models sampled at " + std::to_string(a.sample_rate_hz) +
                                " Hz and " + std::to_string(b.sample_rate_hz) +
                                " Hz cannot be connected (resample one of them)");
  }
}
}  // namespace

StateSpace Series(const StateSpace& first, const StateSpace& second) {
  CheckRates(first, second);
  const Eigen::Index n1 = first.order(), n2 = second.order();
  StateSpace s;
  s.sample_rate_hz = first.sample_rate_hz;
  s.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = first.A;
  s.A.bottomRightCorner(n2, n2) = second.A;
  s.A.bottomLeftCorner(n2, n1) = second.B * first.C;
  s.B.resize(n1 + n2);
  s.B << first.B, second.B * first.D;
  s.C.resize(n1 + n2);
  s.C << second.D * first.C, second.C;
  s.D = second.D * first.D;
  return s;
}

StateSpace Parallel(const StateSpace& g1, const StateSpace& g2) {
  CheckRates(g1, g2);
  const Eigen::Index n1 = g1.order(), n2 = g2.order();
  StateSpace s;
  s.sample_rate_hz = g1.sample_rate_hz;
  s.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = g1.A;
  s.A.bottomRightCorner(n2, n2) = g2.A;
  s.B.resize(n1 + n2);
  s.B << g1.B, g2.B;
  s.C.resize(n1 + n2);
  s.C << g1.C, g2.C;
  s.D = g1.D + g2.D;
  return s;
}

StateSpace Scale(const StateSpace& g, double k) {
  StateSpace s = g;
  s.C *= k;
  s.D *= k;
  return s;
}

}  // namespace sysid
