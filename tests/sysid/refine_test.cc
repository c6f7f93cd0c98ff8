// Prediction-error refinement (sysid/refine.h, internal/modal_predictor.h): the modal form is the
// start model, the analytic Jacobian is the derivative of the prediction errors (checked against
// central differences of an independent predictor loop), the cost never increases, the stability
// guard holds, and the noise model predicts coloured output noise better than output error.
#include "sysid/refine.h"

#include <gtest/gtest.h>

#include <cmath>

#include "internal/modal_predictor.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace sysid {
namespace refine_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::MaxNormalizedResponseError;
using flapkit_test::WhiteNoise;

// A 2 x 2 real modal block of the pole r e^{j w}.
void PutPair(Eigen::MatrixXd& A, int s, double r, double w) {
  A(s, s) = A(s + 1, s + 1) = r * std::cos(w);
  A(s, s + 1) = -r * std::sin(w);
  A(s + 1, s) = r * std::sin(w);
}

// Five states (pairs at radius 0.97 and 0.9, a real pole at 0.6), D = 0.1, realised in a
// non-modal basis x = T x_m with a fixed, well-conditioned T: the refinement must find the
// modal form itself.
StateSpace FiveStatePlant() {
  StateSpace m;
  m.A = Eigen::MatrixXd::Zero(5, 5);
  PutPair(m.A, 0, 0.97, 0.25);
  PutPair(m.A, 2, 0.90, 1.1);
  m.A(4, 4) = 0.6;
  m.B.resize(5);
  m.B << 0.3, -0.2, 0.5, 0.1, 0.4;
  m.C.resize(5);
  m.C << 1.0, 0.4, -0.6, 0.8, 0.7;
  m.D = 0.1;
  m.sample_rate_hz = 1.0;
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(5, 5);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) T(i, j) += 0.3 * std::sin(1.0 + 3.0 * i + 7.0 * j);
  StateSpace s = m;
  s.A = T * m.A * T.inverse();
  s.B = T * m.B;
  s.C = m.C * T.inverse();
  return s;
}

// The one-step prediction errors of the innovations form x(k+1) = A x + B u + K e,
// e = y - C x - D u, from x(0) = x0: the defining recursion, with dense matrices.
Eigen::VectorXd PredictionErrors(const StateSpace& m, const Eigen::VectorXd& K,
                                 const Eigen::VectorXd& x0, const Eigen::VectorXd& u,
                                 const Eigen::VectorXd& y) {
  Eigen::VectorXd x = x0, e(u.size());
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    e(k) = y(k) - m.C.dot(x) - m.D * u(k);
    x = m.A * x + m.B * u(k) + K * e(k);
  }
  return e;
}

double MeanSquare(const Eigen::VectorXd& e) { return e.squaredNorm() / e.size(); }

// The modal form is the start model: the same frequency response (to rounding).
TEST(RefineTest, ModalFormIsTheStartModel) {
  const StateSpace p = FiveStatePlant();
  internal::ModalPredictor mp;
  ASSERT_EQ(mp.Build(p, 1e8), "");
  EXPECT_EQ(mp.parameters(), 3 * 5 + 1);
  const StateSpace m = mp.Model(mp.theta(), 1.0);
  EXPECT_LT(MaxNormalizedResponseError(m, p, 1e-3, 0.499), 1e-12);
  EXPECT_NEAR(mp.MaxPoleRadius(mp.theta()), 0.97, 1e-12);
}

// The analytic Jacobian against central differences of the prediction errors, with and without
// the noise model, on a record long enough (600 samples) to use several blocks of rows and the
// output-error x0 window (the slowest pole 0.97 decays to 1e-13 in 980 samples: use a
// faster start, 0.9 radius, so that the window ends inside the record). The errors themselves
// are checked against the defining recursion (PredictionErrors).
TEST(RefineTest, JacobianMatchesCentralDifferences) {
  StateSpace p = FiveStatePlant();
  p.A *= 0.9 / 0.97;  // slowest pole 0.9: x0 window ceil(ln 1e-13 / ln 0.9) + 5 = 290 samples
  const Eigen::VectorXd u = WhiteNoise(600, 1.0, 21);
  const Eigen::VectorXd y = Simulate(FiveStatePlant(), u) + WhiteNoise(600, 0.1, 22);
  for (const bool noise : {false, true}) {
    SCOPED_TRACE(noise ? "noise model" : "output error");
    internal::ModalPredictor mp;
    ASSERT_EQ(mp.Build(p, 1e8), "");
    mp.SetNoiseModel(noise);
    Eigen::VectorXd theta = mp.theta();
    const int P = mp.parameters(), n = mp.states();
    // A start away from the data's optimum, x0 and (noise model) K non-zero.
    for (int i = 0; i < n; ++i) theta(mp.x0_offset() + i) = 0.5 * std::cos(2.0 * i);
    if (noise) {
      for (int i = 0; i < n; ++i) theta(2 * n + 1 + i) = 0.05 * std::sin(1.0 + i);
      ASSERT_LT(mp.PredictorRadius(theta), 1.0);
    }
    Eigen::VectorXd e;
    Eigen::MatrixXd J;
    mp.Evaluate(theta, u, y, nullptr, nullptr, &e, &J);
    const StateSpace m = mp.Model(theta, 1.0);
    const Eigen::VectorXd e_ref = PredictionErrors(m, mp.Gain(theta), mp.X0(theta), u, y);
    EXPECT_LT((e - e_ref).cwiseAbs().maxCoeff(), 1e-12 * e_ref.cwiseAbs().maxCoeff());
    double worst = 0;
    for (int c = 0; c < P; ++c) {
      const double h = 1e-6 * std::max(1.0, std::abs(theta(c)));
      Eigen::VectorXd tp = theta, tm = theta, ep, em;
      tp(c) += h;
      tm(c) -= h;
      mp.Evaluate(tp, u, y, nullptr, nullptr, &ep);
      mp.Evaluate(tm, u, y, nullptr, nullptr, &em);
      const Eigen::VectorXd fd = (ep - em) / (2 * h);
      const double scale = std::max(fd.cwiseAbs().maxCoeff(), 1e-300);
      worst = std::max(worst, (J.col(c) - fd).cwiseAbs().maxCoeff() / scale);
    }
    // Central differences: truncation O(h^2) ~ 1e-12, rounding ~ 1e-16 |e| / h ~ 1e-9.
    EXPECT_LT(worst, 1e-6);
    // The blocked normal equations are J^T J and J^T e (the x0 columns cut at 1e-13).
    Eigen::MatrixXd JtJ;
    Eigen::VectorXd Jte;
    const double sse = mp.Evaluate(theta, u, y, &JtJ, &Jte);
    EXPECT_NEAR(sse, e.squaredNorm(), 1e-12 * sse);
    const Eigen::MatrixXd G = J.transpose() * J;
    EXPECT_LT((JtJ - G).norm(), 1e-10 * G.norm());
    EXPECT_LT((Jte - J.transpose() * e).norm(), 1e-10 * (J.transpose() * e).norm() + 1e-12);
  }
}

// From a start with every pole moved (radius and angle) and B scaled, the output-error
// refinement reaches the noise floor: the cost is the output noise's variance (0.01) to within
// the sampling spread of 1,000 samples, and the response is that of the truth.
TEST(RefineTest, RecoversTheTruthFromAPerturbedStart) {
  const StateSpace truth = FiveStatePlant();
  const Eigen::VectorXd u = WhiteNoise(1000, 1.0, 31);
  const double sigma = 0.1;
  const Eigen::VectorXd y = Simulate(truth, u) + WhiteNoise(1000, sigma, 32);
  internal::ModalPredictor mp;
  ASSERT_EQ(mp.Build(truth, 1e8), "");
  Eigen::VectorXd theta = mp.theta();
  StateSpace start = mp.Model(theta, 1.0);
  for (int s = 0; s < 5;) {  // every pole: radius x 0.98 (real: x 0.9), angle x 1.05; B x 1.3
    if (s + 1 < 5 && start.A(s, s + 1) != 0) {
      const double r = std::hypot(start.A(s, s), start.A(s + 1, s));
      const double w = std::atan2(start.A(s + 1, s), start.A(s, s));
      PutPair(start.A, s, 0.98 * r, 1.05 * w);
      s += 2;
    } else {
      start.A(s, s) *= 0.9;
      s += 1;
    }
  }
  start.B *= 1.3;
  ASSERT_GT(MaxNormalizedResponseError(start, truth, 1e-3, 0.499), 0.3);
  const RefineResult r = RefineModel(start, u, y);
  EXPECT_TRUE(r.status == RefineStatus::kConverged || r.status == RefineStatus::kIterationLimit)
      << r.message;
  EXPECT_LT(r.cost_after, r.cost_before);
  EXPECT_GT(r.fit_after, r.fit_before);
  EXPECT_GT(r.cost_after, 0.85 * sigma * sigma);
  EXPECT_LT(r.cost_after, 1.1 * sigma * sigma);
  EXPECT_LT(MaxNormalizedResponseError(r.model, truth, 1e-3, 0.499), 0.03);
  EXPECT_LT(r.model.MaxPoleRadius(), 1.0);
  // The reported cost is the model's: its simulation from r.x0 on the (detrended) record.
  const Eigen::VectorXd ud = u.array() - u.mean(), yd = y.array() - y.mean();
  EXPECT_NEAR(MeanSquare(yd - Simulate(r.model, ud, r.x0)), r.cost_after, 1e-9 * r.cost_after);
}

// The cost never increases: more iterations never give a higher cost (LM is deterministic and
// accepts only decreasing steps), and a start that is already optimal is returned as it is.
TEST(RefineTest, CostNeverIncreases) {
  const StateSpace truth = FiveStatePlant();
  const Eigen::VectorXd u = WhiteNoise(800, 1.0, 41);
  const Eigen::VectorXd y = Simulate(truth, u) + WhiteNoise(800, 0.2, 42);
  StateSpace start = truth;
  start.A *= 0.99;
  double previous = INFINITY;
  RefineResult last;
  for (const int iterations : {1, 2, 5, 40}) {
    SCOPED_TRACE(iterations);
    RefineOptions o;
    o.max_iterations = iterations;
    const RefineResult r = RefineModel(start, u, y, o);
    EXPECT_LE(r.cost_after, r.cost_before);
    EXPECT_LE(r.cost_after, previous);
    EXPECT_LE(r.iterations, iterations);
    previous = r.cost_after;
    last = r;
  }
  EXPECT_EQ(last.status, RefineStatus::kConverged) << last.message;
  // Refining the optimum again: nothing to gain; the start comes back unchanged or slightly
  // better, never worse.
  const RefineResult again = RefineModel(last.model, u, y);
  EXPECT_LE(again.cost_after, again.cost_before);
  EXPECT_NEAR(again.cost_after, last.cost_after, 1e-6 * last.cost_after);
  if (again.status == RefineStatus::kNoImprovement) {
    EXPECT_EQ(again.model.A, last.model.A);
    EXPECT_EQ(again.model.B, last.model.B);
  }
}

// The stability guard: the data come from a pair just outside the unit circle (radius 1.002),
// the start is inside (0.995). With the guard the result stays inside max_pole_radius (steps
// beyond it were rejected); without it (--allow-unstable) the pole goes outside, where the data
// put it, which shows that the guard is what kept it in.
TEST(RefineTest, StabilityGuardKeepsPolesInside) {
  auto pair = [](double r) {
    StateSpace s;
    s.A = Eigen::MatrixXd::Zero(2, 2);
    PutPair(s.A, 0, r, 0.3);
    s.B = Eigen::Vector2d(1.0, 0.5);
    s.C = Eigen::RowVector2d(1.0, 0.0);
    s.sample_rate_hz = 1.0;
    return s;
  };
  const Eigen::VectorXd u = WhiteNoise(400, 1.0, 51);
  const Eigen::VectorXd y = Simulate(pair(1.002), u) + WhiteNoise(400, 0.05, 52);
  RefineOptions o;
  o.detrend = false;
  const RefineResult kept = RefineModel(pair(0.995), u, y, o);
  EXPECT_LT(kept.cost_after, kept.cost_before);
  EXPECT_LT(kept.max_pole_radius, o.max_pole_radius);
  EXPECT_LT(kept.model.MaxPoleRadius(), 1.0);
  EXPECT_GT(kept.rejected_unstable, 0);
  o.keep_stable = false;
  const RefineResult unguarded = RefineModel(pair(0.995), u, y, o);
  EXPECT_GT(unguarded.model.MaxPoleRadius(), 1.0);
  EXPECT_NEAR(unguarded.model.MaxPoleRadius(), 1.002, 5e-4);
  EXPECT_LT(unguarded.cost_after, kept.cost_after);
}

// Coloured output noise: y from an innovations form with K != 0 (H = 1 + C (zI - A)^{-1} K),
// e white with variance 0.25. Output error leaves the coloured noise H e in its residual (mean
// square sigma^2 (1 + sum_k (C A^k K)^2), about 2.6 sigma^2 here); the noise model's one-step
// prediction error is the innovation, sigma^2, with a stable predictor A - K C.
TEST(RefineTest, NoiseModelPredictsColouredNoiseBetterThanOutputError) {
  StateSpace truth;
  truth.A = Eigen::MatrixXd::Zero(3, 3);
  PutPair(truth.A, 0, 0.95, 0.4);
  truth.A(2, 2) = 0.7;
  truth.B = Eigen::Vector3d(0.5, 0.2, 0.6);
  truth.C = Eigen::RowVector3d(1.0, 0.0, 1.0);
  truth.sample_rate_hz = 1.0;
  const Eigen::Vector3d K(0.4, 0.3, 0.5);
  const long N = 2000;
  const double sigma = 0.5;
  const Eigen::VectorXd u = WhiteNoise(N, 1.0, 61), e = WhiteNoise(N, sigma, 62);
  Eigen::VectorXd y(N), x = Eigen::VectorXd::Zero(3);
  for (long k = 0; k < N; ++k) {
    y(k) = truth.C.dot(x) + e(k);
    x = truth.A * x + truth.B * u(k) + K * e(k);
  }
  double h2 = 1;  // sum of squares of H's impulse response
  Eigen::VectorXd a = K;
  for (int k = 0; k < 400; ++k, a = truth.A * a) h2 += std::pow(truth.C.dot(a), 2);
  ASSERT_GT(h2, 2.0);
  RefineOptions o;
  const RefineResult oe = RefineModel(truth, u, y, o);
  o.noise_model = true;
  const RefineResult pe = RefineModel(truth, u, y, o);
  EXPECT_STREQ(pe.criterion, "prediction");
  ASSERT_EQ(pe.K.size(), 3);
  EXPECT_NEAR(pe.simulation_cost_after, oe.cost_after, 1e-9 * oe.cost_after);
  EXPECT_LT(pe.cost_after, 0.6 * oe.cost_after);
  EXPECT_LT(pe.cost_after, 1.1 * sigma * sigma);
  EXPECT_GT(pe.cost_after, 0.9 * sigma * sigma);
  // A - K C of the returned model, computed here.
  const Eigen::MatrixXd AK = pe.model.A - pe.K * pe.model.C;
  const double rho =
      Eigen::EigenSolver<Eigen::MatrixXd>(AK, false).eigenvalues().cwiseAbs().maxCoeff();
  EXPECT_LT(rho, 1.0);
  EXPECT_NEAR(rho, pe.predictor_max_pole_radius, 1e-9);
  // Its prediction errors from r.x0 are the reported cost.
  const Eigen::VectorXd ud = u.array() - u.mean(), yd = y.array() - y.mean();
  EXPECT_NEAR(MeanSquare(PredictionErrors(pe.model, pe.K, pe.x0, ud, yd)), pe.cost_after,
              1e-9 * pe.cost_after);
}

// Nearly coincident poles (a Jordan block): the modal form is ill-conditioned; the start is
// returned unchanged with a message saying why.
TEST(RefineTest, CoincidentPolesAreNotRefined) {
  StateSpace s;
  s.A.resize(2, 2);
  s.A << 0.9, 1.0, 0.0, 0.9;
  s.B = Eigen::Vector2d(0.0, 1.0);
  s.C = Eigen::RowVector2d(1.0, 0.0);
  s.sample_rate_hz = 1.0;
  const Eigen::VectorXd u = WhiteNoise(300, 1.0, 71);
  const Eigen::VectorXd y = Simulate(s, u) + WhiteNoise(300, 0.1, 72);
  const RefineResult r = RefineModel(s, u, y);
  EXPECT_EQ(r.status, RefineStatus::kNotRefined);
  EXPECT_NE(r.message.find("nearly coincide"), std::string::npos) << r.message;
  EXPECT_EQ(r.model.A, s.A);
  EXPECT_EQ(r.cost_after, r.cost_before);
}

TEST(RefineTest, BadOptionsAndInputs) {
  RefineOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.max_iterations = 0;
  EXPECT_EQ(o.Validate(), "max_iterations is 0: give 1 to 10000");
  o = RefineOptions();
  o.max_pole_radius = 1.5;
  EXPECT_EQ(o.Validate(), "max_pole_radius is 1.5: give a value in (0, 1]");
  o = RefineOptions();
  o.function_tolerance = -1;
  EXPECT_EQ(o.Validate(), "function_tolerance is -1: give a value in [0, 1)");
  const StateSpace p = FiveStatePlant();
  const Eigen::VectorXd u = WhiteNoise(100, 1.0, 81);
  EXPECT_THROW(RefineModel(p, u, u.head(99)), std::invalid_argument);
  EXPECT_EQ(flapkit_test::InvalidArgumentOf([&] { RefineModel(p, u.head(16), u.head(16)); }),
            "the record has 16 samples, too few to refine 16 parameters (give a longer record or "
            "a lower order)");
}

}  // namespace
}  // namespace refine_test
}  // namespace sysid
