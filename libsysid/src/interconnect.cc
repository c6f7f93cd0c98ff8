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

// `a` and `b` side by side: A = diag(A_a, A_b), B and C sized for both states, the rate checked
// and kept; B, C and D are for the caller (the connection) to fill.
StateSpace SideBySide(const StateSpace& a, const StateSpace& b) {
  CheckRates(a, b);
  const Eigen::Index n1 = a.order(), n2 = b.order();
  StateSpace s;
  s.sample_rate_hz = a.sample_rate_hz;
  s.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = a.A;
  s.A.bottomRightCorner(n2, n2) = b.A;
  s.B.resize(n1 + n2);
  s.C.resize(n1 + n2);
  return s;
}
}  // namespace

StateSpace Series(const StateSpace& first, const StateSpace& second) {
  StateSpace s = SideBySide(first, second);
  s.A.bottomLeftCorner(second.order(), first.order()) = second.B * first.C;
  s.B << first.B, second.B * first.D;
  s.C << second.D * first.C, second.C;
  s.D = second.D * first.D;
  return s;
}

StateSpace Parallel(const StateSpace& g1, const StateSpace& g2) {
  StateSpace s = SideBySide(g1, g2);
  s.B << g1.B, g2.B;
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
