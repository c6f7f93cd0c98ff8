// Tests of StateSpace, Simulate and the flapkit.statespace/1 JSON form (sysid/state_space.h).
#include "sysid/state_space.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "sysid/error.h"
#include "sysid/file_io.h"
#include "util/test_util.h"

namespace sysid {
namespace state_space_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::AppendixPlant;
using flapkit_test::TempDir;
using flapkit_test::WriteText;

std::string ErrorOf(const std::string& text) {
  try {
    StateSpaceFromJson(ParseJson(text, "m.json"), "m.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StateSpaceTest, AppendixPlantDcGainAndPeakMatchThePaper) {
  const StateSpace p = AppendixPlant();
  // data/PROVENANCE.md: C (I - A)^{-1} B = 0.9955447796097237 for the printed matrices.
  EXPECT_NEAR(p.DcGain(), 0.9955447796097237, 1e-12);
  // paper_facts.md: the 4-decimal appendix matrices give a magnitude peak near 117.4 Hz.
  double best = 0, best_hz = 0;
  for (double f = 100; f <= 140; f += 0.01) {
    const double m = std::abs(p.Evaluate(f));
    if (m > best) best = m, best_hz = f;
  }
  EXPECT_NEAR(best_hz, 117.4, 0.1);
  EXPECT_LT(p.MaxPoleRadius(), 1.0);
}

TEST(StateSpaceTest, EvaluateMatchesDefinition) {
  // First-order system x+ = a x + b u, y = c x + d u: G(z) = d + c b / (z - a).
  StateSpace s;
  s.A = Eigen::MatrixXd::Constant(1, 1, 0.5);
  s.B = Eigen::VectorXd::Constant(1, 2.0);
  s.C = Eigen::RowVectorXd::Constant(1, 3.0);
  s.D = 0.25;
  s.sample_rate_hz = 100.0;
  const std::complex<double> z = std::polar(1.0, 2 * M_PI * 10.0 / 100.0);
  EXPECT_NEAR(std::abs(s.Evaluate(10.0) - (0.25 + 6.0 / (z - 0.5))), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(s.DcGain(), 0.25 + 6.0 / 0.5);
}

TEST(StateSpaceTest, SimulateGivesTheImpulseResponseMarkovParameters) {
  const StateSpace p = AppendixPlant();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(6);
  u(0) = 1.0;
  const Eigen::VectorXd y = Simulate(p, u);
  EXPECT_DOUBLE_EQ(y(0), p.D);
  Eigen::VectorXd x = p.B;
  for (int k = 1; k < 6; ++k) {
    EXPECT_NEAR(y(k), p.C.dot(x), 1e-15);  // C A^{k-1} B
    x = p.A * x;
  }
}

TEST(StateSpaceTest, TridiagonalFastPathEqualsDenseSimulation) {
  // A block-diagonal (modal) A takes the O(n) path; compare with the same system made dense by
  // an orthogonal change of coordinates (which does not change the output).
  StateSpace m;
  m.A = Eigen::MatrixXd::Zero(3, 3);
  m.A << 0.9, -0.2, 0, 0.2, 0.9, 0, 0, 0, -0.5;
  m.B.resize(3);
  m.B << 1.0, 0.0, 0.5;
  m.C.resize(3);
  m.C << 0.3, -0.7, 1.1;
  m.D = 0.1;
  StateSpace d = m;
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(
                                Eigen::MatrixXd::Random(3, 3)).householderQ();
  d.A = Q.transpose() * m.A * Q;
  d.B = Q.transpose() * m.B;
  d.C = m.C * Q;
  const Eigen::VectorXd u = flapkit_test::WhiteNoise(500, 1.0, 3);
  EXPECT_LT((Simulate(m, u) - Simulate(d, u)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(StateSpaceTest, JsonRoundTripIsExact) {
  StateSpace p = AppendixPlant();
  p.A(0, 1) = 0.1 + 0.2;  // not representable in few digits
  p.provenance = {{"method", "test"}};
  TempDir dir;
  WriteStateSpace(p, dir.File("p.json"));
  const StateSpace q = ReadStateSpace(dir.File("p.json"));
  EXPECT_EQ(q.A, p.A);
  EXPECT_EQ(q.B, p.B);
  EXPECT_EQ(q.C, p.C);
  EXPECT_EQ(q.D, p.D);
  EXPECT_EQ(q.sample_rate_hz, p.sample_rate_hz);
  EXPECT_EQ(q.provenance["method"], "test");
}

TEST(StateSpaceTest, ReadsTheSharedReferenceFile) {
  const StateSpace p =
      ReadStateSpace(flapkit_test::SourcePath("data/reference/appendix_plant_4th_order.json"));
  const StateSpace q = AppendixPlant();
  EXPECT_EQ(p.A, q.A);
  EXPECT_EQ(p.B, q.B);
  EXPECT_EQ(p.C, q.C);
}

TEST(StateSpaceTest, RejectsEveryMalformedModel) {
  const std::string ok_tail = R"("A": [[0.5]], "B": [[1]], "C": [[1]], "D": [[0]]})";
  EXPECT_EQ(ErrorOf(R"({"sample_rate_hz": 1, )" + ok_tail),
            "m.json: \"format\" is missing, expected \"flapkit.statespace/1\" (is this a model "
            "file?)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.afc/1", "sample_rate_hz": 1, )" + ok_tail),
            "m.json: \"format\" is \"flapkit.afc/1\", expected \"flapkit.statespace/1\" (is this "
            "a model file?)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": 0, )" + ok_tail),
            "m.json: \"sample_rate_hz\" is 0, must be positive (the sample rate in Hz)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": -5, )" + ok_tail),
            "m.json: \"sample_rate_hz\" is -5, must be positive (the sample rate in Hz)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1,
    "A": [[0.5, 1]], "B": [[1]], "C": [[1]], "D": [[0]]})"),
            "m.json: \"A\" is 1 x 2, it must be square (n x n)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1,
    "A": [[0.5]], "B": [[1], [2]], "C": [[1]], "D": [[0]]})"),
            "m.json: \"B\" is 2 x 1, expected 1 x 1 (SISO models only: one input)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1,
    "A": [[0.5]], "B": [[1]], "C": [[1, 2]], "D": [[0]]})"),
            "m.json: \"C\" is 1 x 2, expected 1 x 1 (SISO models only: one output)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1,
    "A": [[0.5]], "B": [[1]], "C": [[1]]})"),
            "m.json: missing key \"D\" (a model needs sample_rate_hz, A, B, C and D)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1,
    "A": [["x"]], "B": [[1]], "C": [[1]], "D": [[0]]})"),
            "m.json: \"A\"[0][0] is string, not a number (write a finite decimal number)");
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1,
    "A": [[0.5], [1, 2]], "B": [[1]], "C": [[1]], "D": [[0]]})"),
            "m.json: \"A\" row 1 has 2 entries, row 0 has 1 (every row must have the same "
            "length)");
  // JSON has no NaN or Inf literals; an overflowing number is the way to smuggle one in.
  EXPECT_EQ(ErrorOf(R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1,
    "A": [[1e999]], "B": [[1]], "C": [[1]], "D": [[0]]})"),
            "m.json: invalid JSON: number overflow parsing '1e999' (write finite numbers)");
  EXPECT_EQ(ErrorOf("[1, 2]"),
            "m.json: a model file must be a JSON object with \"format\": \"flapkit.statespace/1\"");
}

TEST(StateSpaceTest, JsonSyntaxErrorNamesLineAndColumn) {
  const std::string err = ErrorOf("{\n  \"format\": \"flapkit.statespace/1\",\n  oops\n}");
  EXPECT_EQ(err.rfind("m.json:3:3: invalid JSON: syntax error", 0), 0u) << err;
}

TEST(StateSpaceTest, MissingFileIsAnInputError) {
  EXPECT_THROW(ReadStateSpace("/nonexistent/model.json"), InputError);
}

TEST(StateSpaceTest, WriteIsAtomicAndLeavesNoTemporaryFiles) {
  TempDir dir;
  const std::string path = dir.File("m.json");
  WriteText(path, "old contents");
  StateSpace bad = AppendixPlant();
  bad.B(0) = NAN;
  EXPECT_THROW(WriteStateSpace(bad, path), std::invalid_argument);
  EXPECT_EQ(ReadFile(path), "old contents");
  EXPECT_THROW(WriteStateSpace(AppendixPlant(), dir.File("no/such/dir/m.json")),
               std::runtime_error);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

// Issue 16: the state count is a documented limit (2000 by default, FLAPKIT_MAX_STATES to
// raise it), checked before any matrix is read: an input error naming the limit and the remedy.
TEST(StateSpaceTest, StateCountAboveTheLimitIsAnInputError) {
  auto model = [](int n) {
    StateSpace s;
    s.A = Eigen::MatrixXd::Identity(n, n) * 0.5;
    s.B = Eigen::VectorXd::Ones(n);
    s.C = Eigen::RowVectorXd::Ones(n);
    s.D = 0;
    s.sample_rate_hz = 100;
    return ToJson(s);
  };
  ASSERT_EQ(kDefaultMaxDenseStates, 2000);
  unsetenv("FLAPKIT_MAX_STATES");
  EXPECT_EQ(MaxDenseStates(), 2000);
  // 2001 rows of one number each: rejected on the row count alone.
  nlohmann::json big = model(1);
  big["A"] = nlohmann::json::array();
  for (int i = 0; i < 2001; ++i) big["A"].push_back(nlohmann::json::array({0.0}));
  try {
    StateSpaceFromJson(big, "big.json");
    ADD_FAILURE() << "2001 states accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("limit of 2000 states"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("FLAPKIT_MAX_STATES"), std::string::npos) << e.what();
  }
  setenv("FLAPKIT_MAX_STATES", "5", 1);
  EXPECT_EQ(MaxDenseStates(), 5);
  EXPECT_THROW(StateSpaceFromJson(model(6), "six.json"), InputError);
  EXPECT_EQ(StateSpaceFromJson(model(5), "five.json").order(), 5);
  setenv("FLAPKIT_MAX_STATES", "not a number", 1);
  EXPECT_EQ(MaxDenseStates(), 2000);
  unsetenv("FLAPKIT_MAX_STATES");
  EXPECT_EQ(StateSpaceFromJson(model(6), "six.json").order(), 6);
}

}  // namespace
}  // namespace state_space_test
}  // namespace sysid
