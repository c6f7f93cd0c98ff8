// Direct tests of the typed runs of identify, reduce, bode, compare and tune (apps/flapkit/
// <cmd>.h: Options with Validate(), Run<Cmd> returning an Outcome, <Cmd>Json and <Cmd>Text): the
// Outcome's fields against independent references, the JSON showing those same fields, and
// Validate() refusing a bad value with the command's message. The command-line behaviour itself
// is tested end to end in the <cmd>_cli_test.cc files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "flapkit/bode.h"
#include "flapkit/common.h"
#include "flapkit/compare.h"
#include "flapkit/identify.h"
#include "flapkit/reduce.h"
#include "flapkit/tune.h"
#include "sysid/frequency_response.h"
#include "sysid/state_space.h"
#include "tests/apps/typed_runs.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace typed_runs_identify_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

// G(z) = b / (z - a): one real pole. DC gain G(1) = b / (1 - a) (hand derivation).
sysid::StateSpace FirstOrder(double a, double b) {
  sysid::StateSpace g;
  g.A = Eigen::MatrixXd::Constant(1, 1, a);
  g.B = Eigen::MatrixXd::Constant(1, 1, b);
  g.C = Eigen::MatrixXd::Constant(1, 1, 1.0);
  g.D = 0.0;
  g.sample_rate_hz = 1000.0;
  return g;
}

class TypedRunsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    plant_ = AppendixPlant();
    sysid::WriteStateSpace(plant_, dir_.File("plant.json"));
  }
  std::string File(const std::string& name) const { return dir_.File(name); }

  TempDir dir_;
  sysid::StateSpace plant_;
};

// A noise-free record of the Appendix plant (4 states) is fitted exactly by a 4th-order model:
// the Outcome's model reproduces the plant's response, its fit is ~100 %, and the JSON shows the
// Outcome's numbers.
TEST_F(TypedRunsTest, RunIdentifyReturnsTheModelItWrites) {
  constexpr long kSamples = 4000;
  const Eigen::VectorXd u = WhiteNoise(kSamples, 0.3, 17);
  const Eigen::VectorXd y = sysid::Simulate(plant_, u);
  std::ostringstream csv;
  csv.precision(17);
  csv << "t,u,y\n";
  for (long k = 0; k < kSamples; ++k) csv << k / 1e4 << "," << u(k) << "," << y(k) << "\n";
  WriteText(File("rec.csv"), csv.str());

  flapkit::IdentifyOptions o;
  o.data = File("rec.csv");
  o.order = "4";
  o.no_detrend = true;  // the record starts from rest with no offsets: nothing to remove
  o.out = File("model.json");
  const flapkit::IdentifyOutcome r = flapkit::RunIdentify(o);
  EXPECT_EQ(r.order, 4);
  EXPECT_EQ(r.samples, kSamples);
  EXPECT_DOUBLE_EQ(r.sample_rate_hz, 1e4);
  EXPECT_EQ(r.output, o.out);
  // Noise-free data of a 4th-order plant: the model is the plant up to rounding (1e-6 of the
  // largest |G| on the grid is far below any identification error with noise).
  EXPECT_LT(MaxNormalizedResponseError(r.model, plant_, 1.0, 5000.0), 1e-6);
  EXPECT_GT(r.report.fit(), 99.99);
  // The file written is the Outcome's model.
  const sysid::StateSpace written = sysid::ReadStateSpace(o.out);
  EXPECT_LT(MaxNormalizedResponseError(written, r.model, 1.0, 5000.0), 1e-12);

  const nlohmann::json j = flapkit::IdentifyJson(r);
  EXPECT_EQ(j["order"], 4);
  EXPECT_EQ(j["samples"], kSamples);
  EXPECT_DOUBLE_EQ(j["fit_percent"].get<double>(), r.report.fit());
  EXPECT_EQ(j["output"], o.out);
  EXPECT_EQ(j["singular_values"].size(), static_cast<size_t>(r.singular_values.size()));
  EXPECT_NE(flapkit::IdentifyText(r).find("wrote " + o.out + "\n"), std::string::npos);
}

TEST(TypedRunsValidate, IdentifyRefusesABadOrderAndMethod) {
  flapkit::IdentifyOptions o;
  o.data = "rec.csv";
  o.order = "x";
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }),
            "--order is 'x': give a positive integer (e.g. 48), a range MIN:MAX (e.g. 2:12) or "
            "'auto'");
  o.order = "4";
  o.method = "pca";
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }),
            "--method is 'pca': choose n4sid, moesp, cva or arx");
  o.method = "cva";
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }), "");
}

// Balanced truncation's bound ||G - G_r||_inf <= 2 sum of the discarded Hankel singular values
// (Enns 1984, Glover 1984): the Outcome's bound is that sum, and the reduced model meets it.
TEST_F(TypedRunsTest, RunReduceReturnsTheBoundItMeets) {
  flapkit::ReduceOptions o;
  o.model = File("plant.json");
  o.order = 2;
  o.order_given = true;
  o.out = File("r2.json");
  const flapkit::ReduceOutcome r = flapkit::RunReduce(o);
  ASSERT_FALSE(r.sparse);
  const Eigen::VectorXd& h = r.dense.hankel_singular_values;
  ASSERT_EQ(h.size(), 4);
  EXPECT_NEAR(r.dense.error_bound, 2 * (h(2) + h(3)), 1e-12 * h(0));
  EXPECT_EQ(r.dense.model.order(), 2);
  EXPECT_EQ(r.full_order, 4);
  const sysid::FrequencyEvaluator full(plant_), reduced(r.dense.model);
  const std::vector<double> grid = sysid::LogGrid(1.0, 5000.0, 400);
  const Eigen::VectorXcd g = full.AtHz(grid), gr = reduced.AtHz(grid);
  EXPECT_LE((g - gr).cwiseAbs().maxCoeff(), r.dense.error_bound * (1 + 1e-9));

  const nlohmann::json j = flapkit::ReduceJson(r);
  EXPECT_DOUBLE_EQ(j["error_bound"].get<double>(), r.dense.error_bound);
  EXPECT_EQ(j["order"], 2);
  EXPECT_EQ(j["output"], o.out);
  EXPECT_EQ(sysid::ReadStateSpace(o.out).order(), 2);
}

TEST(TypedRunsValidate, ReduceRefusesAMissingModelAndOrder) {
  flapkit::ReduceOptions o;
  o.order_given = true;
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }),
            "reduce needs a model: MODEL.json, or --mtx PREFIX --fs HZ for a sparse descriptor "
            "model (see 'flapkit help reduce')");
  o.model = "m.json";
  o.order_given = false;
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }), "--order is required (the states to keep)");
}

// G(z) = b / (z - a) at z = 1: b / (1 - a); no complex poles, so no pole pairs.
TEST_F(TypedRunsTest, RunBodeReturnsTheDcGainOfAFirstOrderModel) {
  constexpr double a = 0.9, b = 0.5;
  sysid::WriteStateSpace(FirstOrder(a, b), File("g1.json"));
  flapkit::BodeOptions o;
  o.model = File("g1.json");
  o.csv = File("g1.csv");
  o.points = "11";
  const flapkit::BodeOutcome r = flapkit::RunBode(o);
  EXPECT_NEAR(r.summary.dc_gain, b / (1 - a), 1e-12);
  EXPECT_TRUE(r.summary.pole_pairs.empty());
  // The default grid: f_s / 10^4 to the Nyquist frequency (docs/cli.md).
  EXPECT_DOUBLE_EQ(r.from_hz, 0.1);
  EXPECT_DOUBLE_EQ(r.to_hz, 500.0);
  EXPECT_EQ(r.points, 11);
  const nlohmann::json j = flapkit::BodeJson(r);
  EXPECT_DOUBLE_EQ(j["dc_gain"].get<double>(), r.summary.dc_gain);
  EXPECT_EQ(j["csv"], o.csv);
  // A header and one row per grid point.
  const std::string text = ReadBytes(o.csv);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 12);
}

TEST(TypedRunsValidate, BodeRefusesOnePoint) {
  flapkit::BodeOptions o;
  o.model = "m.json";
  o.points = "1";
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }),
            "--points is '1': give an integer from 2 to 10000000 (default 1000)");
}

// A copy of G with C and D scaled by k is k G: |k G - G| / |G| = |k - 1| at every frequency.
TEST_F(TypedRunsTest, RunCompareReturnsAKnownConstantError) {
  constexpr double k = 1.1;
  sysid::StateSpace scaled = plant_;
  scaled.C *= k;
  scaled.D *= k;
  sysid::WriteStateSpace(scaled, File("scaled.json"));
  flapkit::CompareOptions o;
  o.model_a = File("scaled.json");
  o.model_b = File("plant.json");
  o.points = "50";
  o.band = "50:500";
  const flapkit::CompareOutcome r = flapkit::RunCompare(o);
  ASSERT_EQ(r.relative_error.size(), 50u);
  for (double e : r.relative_error) EXPECT_NEAR(e, k - 1, 1e-12);
  EXPECT_NEAR(r.all.relative, k - 1, 1e-12);
  EXPECT_NEAR(r.all.rms_relative, k - 1, 1e-12);
  ASSERT_TRUE(r.band.has_value());
  EXPECT_NEAR(r.band->relative, k - 1, 1e-12);
  EXPECT_TRUE(r.warnings.empty());
  const nlohmann::json j = flapkit::CompareJson(r);
  EXPECT_DOUBLE_EQ(j["max_relative_error"].get<double>(), r.all.relative);
  EXPECT_EQ(j["band"]["points"], 50);
  EXPECT_EQ(j["model_a"]["order"], 4);
}

TEST(TypedRunsValidate, CompareRefusesAReversedBand) {
  flapkit::CompareOptions o;
  o.model_a = "a.json";
  o.model_b = "b.json";
  o.band = "500:50";
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }),
            "--band is '500:50': need 0 < LO < HI (Hz; the grid is logarithmic)");
}

// One harmonic at 105 Hz on the Appendix plant (the paper's Case 2 setting): the design written
// meets the default constraints (GM >= 6 dB, PM >= 45 deg) by the analyzer's own check.
TEST_F(TypedRunsTest, RunTuneReturnsAFeasibleDesignItWrites) {
  flapkit::TuneOptions o;
  o.plants = {File("plant.json")};
  o.reference_hz = 105.0;
  o.harmonics = 1;
  o.output = File("controller.json");
  o.quiet = true;
  const flapkit::TuneOutcome r = flapkit::RunTune(o);
  ASSERT_TRUE(r.result.feasible);
  ASSERT_EQ(r.config.harmonics.size(), 1u);
  const sysid::Margins& m = r.result.analyses.front().margins;
  EXPECT_TRUE(m.closed_loop_stable);
  // A margin that does not exist (no crossover) is infinite: met.
  if (m.gain_margin_db) {
    EXPECT_GE(*m.gain_margin_db, 6.0);
  }
  if (m.phase_margin_deg) {
    EXPECT_GE(*m.phase_margin_deg, 45.0);
  }
  EXPECT_DOUBLE_EQ(r.options.samples_per_cycle, 1e4 / 105.0);
  ASSERT_EQ(r.outputs, std::vector<std::string>{o.output});
  const nlohmann::json j = flapkit::TuneJson(r);
  EXPECT_EQ(j["feasible"], true);
  EXPECT_EQ(j["outputs"][0], o.output);
  EXPECT_DOUBLE_EQ(j["design"]["harmonics"][0]["gamma"].get<double>(), r.config.harmonics[0].gamma);
}

TEST(TypedRunsValidate, TuneRefusesNoPlant) {
  flapkit::TuneOptions o;
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }), "give at least one --plant MODEL.json");
  o.plants = {"p.json"};
  o.reference_hz = 105.0;
  EXPECT_EQ(UsageErrorOf([&] { o.Validate(); }),
            "give one of --harmonics n (harmonics 1..n) and --indices 1,2,...");
}

}  // namespace
}  // namespace typed_runs_identify_test
}  // namespace flapkit_test
