// Tests of FastSimulator (sysid/fast_simulator.h) against the defining recursion
// x(k+1) = A x(k) + B u(k), y(k) = C x(k) + D u(k) transcribed here with dense matrices, in each
// of its three forms: a block-diagonal A (used as it is), a dense A with well-conditioned
// eigenvectors (the modal form) and a defective A (a Jordan block: no eigenvector basis, the
// Hessenberg form), from zero and from a given initial state.
#include "sysid/fast_simulator.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "util/test_util.h"

namespace flapkit_test {
namespace fast_simulator_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using sysid::FastSimulator;
using sysid::StateSpace;

// The recursion itself, from x0.
Eigen::VectorXd Direct(const StateSpace& s, const Eigen::VectorXd& u, Eigen::VectorXd x) {
  Eigen::VectorXd y(u.size());
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    y(k) = s.C.dot(x) + s.D * u(k);
    x = s.A * x + s.B * u(k);
  }
  return y;
}

double MaxRelDiff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

StateSpace BlockDiagonal() {
  StateSpace m;
  m.A = Eigen::MatrixXd::Zero(5, 5);
  m.A(0, 0) = 0.9;
  m.A.block(1, 1, 2, 2) << 0.8, -0.5, 0.5, 0.8;
  m.A(3, 3) = -0.3;
  m.A(4, 4) = 0.2;
  m.B = Eigen::VectorXd::LinSpaced(5, 1.0, -1.0);
  m.C = Eigen::RowVectorXd::LinSpaced(5, 0.5, 2.0);
  m.D = 0.1;
  m.sample_rate_hz = 1000.0;
  return m;
}

// The same system in a dense basis: an orthogonal change of coordinates keeps the eigenvector
// matrix well conditioned, so the modal form is used.
StateSpace Dense() {
  StateSpace d = BlockDiagonal();
  Eigen::MatrixXd M(5, 5);
  for (int i = 0; i < 5; ++i) {
    for (int k = 0; k < 5; ++k) M(i, k) = std::sin(1.0 + 5 * i + k);
  }
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(M).householderQ();
  d.A = Q.transpose() * d.A * Q;
  d.B = Q.transpose() * d.B;
  d.C = d.C * Q;
  return d;
}

// A 4 x 4 Jordan block at 0.7 (defective), plus feedthrough.
StateSpace Jordan() {
  StateSpace j;
  j.A = 0.7 * Eigen::MatrixXd::Identity(4, 4);
  for (int i = 0; i + 1 < 4; ++i) j.A(i, i + 1) = 1.0;
  j.B = Eigen::VectorXd::Ones(4);
  j.C = Eigen::RowVectorXd::LinSpaced(4, 1.0, 4.0);
  j.D = -0.2;
  j.sample_rate_hz = 1000.0;
  return j;
}

// Rounding of O(n) operations per step over 400 steps of stable systems, times cond(S) of the
// transformation (1 for the permutation and the orthogonal Q, ~10 for the modal basis here).
// [measured 2e-15 block diagonal (exact), 3e-15 modal, 4e-15 Hessenberg]
constexpr double kRelTol = 1e-12;

TEST(FastSimulator, EachFormFollowsTheRecursionFromZeroAndFromAState) {
  const Eigen::VectorXd u = WhiteNoise(400, 1.0, 21);
  struct Case {
    const char* name;
    StateSpace sys;
    bool modal;
  };
  for (const Case& c : {Case{"block diagonal", BlockDiagonal(), true}, Case{"dense", Dense(), true},
                        Case{"Jordan", Jordan(), false}}) {
    SCOPED_TRACE(c.name);
    FastSimulator f(c.sys);
    EXPECT_EQ(f.modal(), c.modal);
    EXPECT_EQ(f.order(), c.sys.order());
    EXPECT_LT(MaxRelDiff(f.Run(u), Direct(c.sys, u, Eigen::VectorXd::Zero(c.sys.order()))),
              kRelTol);
    const Eigen::VectorXd x0 = Eigen::VectorXd::LinSpaced(c.sys.order(), -2.0, 3.0);
    FastSimulator g(c.sys);
    g.SetState(x0);
    EXPECT_LT(MaxRelDiff(g.Run(u), Direct(c.sys, u, x0)), kRelTol);
    // sysid::Simulate is this simulator.
    EXPECT_LT(MaxRelDiff(sysid::Simulate(c.sys, u, x0), Direct(c.sys, u, x0)), kRelTol);
  }
}

TEST(FastSimulator, BlockDiagonalFormIsTheRecursionToRounding) {
  // Used as it is (a permutation of the states): the same products as the recursion on each
  // block, so equal up to the order of the additions (a few ulps).
  const StateSpace m = BlockDiagonal();
  const Eigen::VectorXd u = WhiteNoise(50, 1.0, 4);
  FastSimulator f(m);
  const Eigen::VectorXd y = f.Run(u);
  const Eigen::VectorXd ref = Direct(m, u, Eigen::VectorXd::Zero(5));
  const double ulps = 8 * std::numeric_limits<double>::epsilon() * ref.cwiseAbs().maxCoeff();
  for (Eigen::Index k = 0; k < u.size(); ++k) EXPECT_NEAR(y(k), ref(k), ulps) << k;
}

TEST(FastSimulator, StaticGainAndBadStates) {
  StateSpace g = StaticGain(2.5);
  FastSimulator f(g);
  EXPECT_EQ(f.Output(2.0), 5.0);
  FastSimulator h(Jordan());
  try {
    h.SetState(Eigen::VectorXd::Zero(3));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "FastSimulator: the state has 3 entries, the model has 4 states");
  }
  StateSpace bad = Jordan();
  bad.A(0, 0) = std::nan("");
  EXPECT_THROW(FastSimulator{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace fast_simulator_test
}  // namespace flapkit_test
