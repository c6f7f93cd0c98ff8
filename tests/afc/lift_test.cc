// Tests of afc/lift.h: the least-squares lines (hand-computed), Table II's definitions on a plant
// whose gain is known exactly, the recommendation, eq. (2), and the parser's located errors.
#include "afc/lift.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sysid/error.h"
#include "util/test_util.h"

namespace lift_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::GainDelay;  // P(z) = k / z: |P(e^{jw})| = k at every frequency

constexpr double kTol = 1e-12;

std::vector<afc::LiftPoint> Points(double hz, std::vector<std::pair<double, double>> al) {
  std::vector<afc::LiftPoint> out;
  for (const auto& [a, l] : al) out.push_back({hz, a, l, 0});
  return out;
}

// Hand derivation: A = (0,1,2,3), F = (1,3,5,8). mean A = 1.5, mean F = 4.25, S_xx = 5,
// S_xy = 11.5, S_yy = 26.75: slope = 2.3, intercept = 4.25 - 2.3 * 1.5 = 0.8; residuals
// (0.2, -0.1, -0.4, 0.3), SSE = 0.3, R^2 = 1 - 0.3 / 26.75; s^2 = 0.3 / 2 = 0.15,
// se(slope) = sqrt(0.15 / 5) = sqrt(0.03), se(intercept) = sqrt(0.15 (1/4 + 1.5^2 / 5)) = sqrt(0.105).
TEST(LiftLineTest, MatchesHandComputedFit) {
  const afc::LiftLines l = afc::FitLiftLines(Points(150, {{0, 1}, {1, 3}, {2, 5}, {3, 8}}));
  ASSERT_EQ(l.lines.size(), 1u);
  const afc::LiftLine& x = l.lines[0];
  EXPECT_NEAR(x.slope, 2.3, kTol);
  EXPECT_NEAR(x.intercept, 0.8, kTol);
  EXPECT_NEAR(x.r_squared, 1.0 - 0.3 / 26.75, kTol);
  EXPECT_NEAR(x.slope_std_error, std::sqrt(0.03), kTol);
  EXPECT_NEAR(x.intercept_std_error, std::sqrt(0.105), kTol);
  EXPECT_EQ(x.points, 4);
  EXPECT_TRUE(l.warnings.empty());
}

TEST(LiftLineTest, WarnsForTwoPointsAndLowRSquared) {
  auto pts = Points(120, {{1, 10}, {2, 20}});
  for (const auto& p : Points(135, {{0, 0}, {1, 5}, {2, 0}, {3, 5}})) pts.push_back(p);
  const afc::LiftLines l = afc::FitLiftLines(pts);
  ASSERT_EQ(l.lines.size(), 2u);
  EXPECT_EQ(l.lines[0].frequency_hz, 120);  // sorted
  EXPECT_NEAR(l.lines[0].slope, 10, kTol);
  EXPECT_TRUE(std::isnan(l.lines[0].slope_std_error));
  ASSERT_EQ(l.warnings.size(), 2u);
  EXPECT_NE(l.warnings[0].find("fewer than 3"), std::string::npos);
  EXPECT_NE(l.warnings[1].find("R^2"), std::string::npos);
}

// Hand derivation with |P| = 2, line F = 10 A - 5: A_max = 2 u_limit; target 15 needs A = 2,
// feasible at u_limit 1 (A_max = 2, the boundary is included), RMS of u = 2 / (2 sqrt 2);
// target 15.5 needs 2.05 > 2: infeasible; the largest lift is 10 * 2 - 5 = 15.
TEST(LiftPlanTest, TableTwoDefinitions) {
  const afc::LiftLines l = afc::FitLiftLines(Points(150, {{1, 5}, {2, 15}, {3, 25}}));
  afc::LiftPlan p = afc::PlanLift(l, GainDelay(2.0), 15.0, 1.0);
  ASSERT_EQ(p.feasibility.size(), 1u);
  EXPECT_NEAR(p.feasibility[0].plant_gain, 2.0, kTol);
  EXPECT_NEAR(p.feasibility[0].max_amplitude, 2.0, kTol);
  EXPECT_NEAR(p.feasibility[0].max_lift_mg, 15.0, 1e-11);
  EXPECT_NEAR(p.feasibility[0].amplitude_for_target, 2.0, kTol);
  EXPECT_TRUE(p.feasibility[0].feasible);
  EXPECT_NEAR(*p.feasibility[0].rms_u, 1.0 / std::sqrt(2.0), kTol);
  EXPECT_EQ(*p.recommended_hz, 150);
  // The common summary (sysid/summary.h; issue 17, item 6): kOk with a recommendation.
  EXPECT_EQ(p.summary.status, sysid::SummaryStatus::kOk);
  EXPECT_EQ(p.summary.message, "");
  EXPECT_EQ(p.summary.warnings, p.warnings);
  p = afc::PlanLift(l, GainDelay(2.0), 15.5, 1.0);
  EXPECT_FALSE(p.feasibility[0].feasible);
  EXPECT_FALSE(p.feasibility[0].rms_u);
  EXPECT_FALSE(p.recommended_hz);
  EXPECT_EQ(p.best_hz, 150);
  EXPECT_NEAR(p.best_max_lift_mg, 15.0, 1e-11);
  // No recommendation: kInfeasible, the message the largest lift of the hand derivation.
  EXPECT_EQ(p.summary.status, sysid::SummaryStatus::kInfeasible);
  EXPECT_EQ(p.summary.message,
            "no frequency reaches 15.5 mg within u_limit 1 (the most is 15 mg, at 150 Hz)");
  EXPECT_THROW(afc::PlanLift(l, GainDelay(2.0), 0.0), std::invalid_argument);
}

// Two feasible lines on |P| = 2, target 10: at 100 Hz F = 10 A (A = 1, RMS 1/(2 sqrt 2));
// at 200 Hz F = 20 A (A = 0.5, RMS 0.5/(2 sqrt 2)): 200 Hz is recommended, 100 Hz runner-up.
TEST(LiftPlanTest, RecommendsSmallestRmsOfU) {
  auto pts = Points(100, {{0, 0}, {1, 10}, {2, 20}});
  for (const auto& q : Points(200, {{0, 0}, {1, 20}, {2, 40}})) pts.push_back(q);
  const afc::LiftPlan p = afc::PlanLift(afc::FitLiftLines(pts), GainDelay(2.0), 10.0);
  EXPECT_NEAR(*p.feasibility[1].rms_u, 0.5 / (2 * std::sqrt(2.0)), kTol);
  EXPECT_EQ(*p.recommended_hz, 200);
  EXPECT_EQ(*p.runner_up_hz, 100);
}

// The shipped synthetic record on the Appendix plant reproduces Table II's pattern with
// u_limit = 1.4 (data/lift/PROVENANCE.md): 105 Hz infeasible, RMS of u within 0.01 of
// 0.9340, 0.8606, 0.7521, 0.9408 (the lines were designed for this; the rest is fit noise).
TEST(LiftPlanTest, SyntheticRecordGivesTableTwoPattern) {
  const afc::LiftRecord rec =
      afc::ReadLiftCsv(flapkit_test::SourcePath("data/lift/lift_lookup.csv"));
  const afc::LiftPlan p =
      afc::PlanLift(afc::FitLiftLines(rec.points), flapkit_test::AppendixPlant(), 35.0, 1.4);
  ASSERT_EQ(p.feasibility.size(), 5u);
  EXPECT_FALSE(p.feasibility[0].feasible);
  const double paper[4] = {0.9340, 0.8606, 0.7521, 0.9408};
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(p.feasibility[i + 1].rms_u);
    EXPECT_NEAR(*p.feasibility[i + 1].rms_u, paper[i], 0.01) << p.feasibility[i + 1].frequency_hz;
  }
  EXPECT_EQ(*p.recommended_hz, 150);
  EXPECT_EQ(*p.runner_up_hz, 135);
  EXPECT_GT(p.feasibility[3].max_lift_mg, 50.0);  // the paper's "maneuverability"
}

// Eq. (2) by hand: f = (1, 2, 3, 4, 5), N_L = 2: (-, 1.5, 2.5, 3.5, 4.5).
// Issue 16: an unstable plant's |P(e^{jw})| is not a steady-state gain, which the plan uses
// as one. The plan is still made (the numbers are those of |P|), with the warning bode prints
// (sysid::JudgeStability, docs/reliability.md). P = 2 / (z - a): stable for a = 0.5, a pole
// on the circle for a = 1 (not stable either), unstable for a = 1.2.
TEST(LiftPlanTest, UnstablePlantIsWarnedAbout) {
  const afc::LiftLines l = afc::FitLiftLines(Points(150, {{1, 5}, {2, 15}, {3, 25}}));
  for (double a : {0.5, 1.0, 1.2}) {
    sysid::StateSpace p = GainDelay(2.0);
    p.A(0, 0) = a;
    const afc::LiftPlan plan = afc::PlanLift(l, p, 15.0, 1.0);
    if (a < 1) {
      EXPECT_TRUE(plan.warnings.empty()) << a;
      continue;
    }
    ASSERT_EQ(plan.warnings.size(), 1u) << a;
    EXPECT_NE(plan.warnings[0].find("the plant is unstable (largest pole radius"),
              std::string::npos)
        << plan.warnings[0];
    EXPECT_NE(plan.warnings[0].find("not its steady-state gain"), std::string::npos);
  }
  EXPECT_TRUE(afc::PlanLift(l, GainDelay(2.0), 15.0, 1.0).warnings.empty());
}

// Issue 16: lift was quadratic in the rows (every row was compared with every other row, and
// every point with every distinct frequency; 100,000 rows took 19.7 s). The grouping is one sort
// and one comparison per point: counted here, not timed (bench/lift_bench.cc times it).
TEST(LiftLineTest, GroupingCostIsLinearInTheRows) {
  for (const int frequencies : {10, 1000, 20000}) {
    std::vector<afc::LiftPoint> pts;
    for (int k = frequencies - 1; k >= 0; --k) {  // reverse order: the sort has work to do
      const double hz = 100.0 + 0.01 * k;
      pts.push_back({hz, 1.0, 10.0 + k, 0});
      pts.push_back({hz * (1 + 1e-12), 2.0, 30.0 + k, 0});  // the same frequency to 1e-9
    }
    long comparisons = -1;
    const std::vector<std::vector<size_t>> g = afc::FrequencyGroups(pts, &comparisons);
    EXPECT_EQ(comparisons, static_cast<long>(pts.size()) - 1);
    ASSERT_EQ(g.size(), static_cast<size_t>(frequencies));
    for (size_t i = 0; i < g.size(); ++i) {
      ASSERT_EQ(g[i].size(), 2u);
      EXPECT_LT(g[i][0], g[i][1]);  // the file's order within a group
      EXPECT_EQ(pts[g[i][0]].frequency_hz, 100.0 + 0.01 * static_cast<double>(i));
    }
    const afc::LiftLines l = afc::FitLiftLines(pts);
    ASSERT_EQ(l.lines.size(), static_cast<size_t>(frequencies));
    EXPECT_NEAR(l.lines.back().slope, 20.0, 1e-9);  // (30 + k) - (10 + k) per unit amplitude
  }
}

TEST(MovingAverageLiftTest, EquationTwo) {
  Eigen::VectorXd f(5);
  f << 1, 2, 3, 4, 5;
  const Eigen::VectorXd a = afc::MovingAverageLift(f, 2);
  EXPECT_TRUE(std::isnan(a(0)));
  for (int k = 1; k < 5; ++k) EXPECT_NEAR(a(k), k + 0.5, kTol);
  // A sinusoid of period 100 samples around 30 mg: every full window of 1000 averages to 30.
  Eigen::VectorXd s(5000);
  for (long k = 0; k < s.size(); ++k) s(k) = 30 + 80 * std::sin(2 * M_PI * k / 100.0);
  const Eigen::VectorXd b = afc::MovingAverageLift(s, 1000);
  for (long k = 999; k < s.size(); ++k) ASSERT_NEAR(b(k), 30.0, 1e-9);
  EXPECT_THROW(afc::MovingAverageLift(s, 0), std::invalid_argument);
}

void ExpectInputError(const std::string& text, long line, long column, const std::string& needle) {
  try {
    afc::ParseLiftCsv(text, "lift.csv");
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const sysid::InputError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), column) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(ParseLiftCsvTest, LocatedErrors) {
  ExpectInputError("frequency_hz,amplitude\n150,1\n150,2\n", 1, 1, "no column named 'lift_mg'");
  ExpectInputError("frequency_hz,amplitude,lift_mg\n150,1,5\n150,-2,6\n", 3, 5, "amplitude");
  ExpectInputError("# c\nfrequency_hz,amplitude,lift_mg\n150,1,5\n150,2,6\n120,1,3\n", 5, 1,
                   "single point");
  ExpectInputError("150,1,5\n150,1,6\n", 1, 5, "same amplitude");
  ExpectInputError("frequency_hz,amplitude,lift_mg\n150,1,nan\n150,2,6\n", 2, 7, "");
  ExpectInputError("150,1\n150,2\n", 1, 1, "3 columns");
}

TEST(ParseLiftCsvTest, ColumnsByNameInAnyOrder) {
  const afc::LiftRecord r =
      afc::ParseLiftCsv("lift_mg;frequency_hz;amplitude\r\n5;150;1\r\n7;150;2\r\n", "x.csv");
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.points[1].frequency_hz, 150);
  EXPECT_EQ(r.points[1].amplitude, 2);
  EXPECT_EQ(r.points[1].lift_mg, 7);
  EXPECT_EQ(r.points[1].line, 3);
}

// Issue 16: a UTF-8 byte order mark (Excel's "CSV UTF-8") made the header's first name
// "\xEF\xBB\xBFfrequency_hz", which identify's reader accepted and this one refused.
TEST(ParseLiftCsvTest, AcceptsAUtf8ByteOrderMarkLikeTheRecordReader) {
  const afc::LiftRecord r = afc::ParseLiftCsv(
      "\xEF\xBB\xBF" "frequency_hz,amplitude,lift_mg\r\n150,1,5\r\n150,2,7\r\n", "x.csv");
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.points[0].frequency_hz, 150);
  EXPECT_EQ(r.points[1].lift_mg, 7);
}

}  // namespace
}  // namespace lift_test
