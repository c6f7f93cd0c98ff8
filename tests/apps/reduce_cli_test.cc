// End-to-end tests of `flapkit reduce` (contract: docs/cli.md): results, the written model, and
// every bad input of the issue with exit 2, one stderr line and nothing written.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "sysid/balanced_truncation.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace reduce_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

class ReduceCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // The Appendix plant in series with a 2-state low-pass: 6 states, stable.
    sysid::StateSpace lp;
    lp.sample_rate_hz = 10000;
    lp.A.resize(2, 2);
    lp.A << 0.5, 0.1, -0.1, 0.5;
    lp.B.resize(2);
    lp.B << 1.0, 0.0;
    lp.C.resize(2);
    lp.C << 0.3, 0.2;
    lp.D = 0.1;
    model_ = sysid::Series(AppendixPlant(), lp);
    sysid::WriteStateSpace(model_, dir_.File("m.json"));
  }
  std::string Cmd(const std::string& args) const {
    return FlapkitBinary() + " reduce " + args;
  }
  void ExpectRejected(const std::string& args, const std::string& needle) {
    const CommandResult r = flapkit_test::Run(Cmd(args + " -o " + dir_.File("out.json")));
    ExpectOneLineError(r, 2, needle);
    EXPECT_EQ(ListFolder(dir_.path()).size(), 1u) << "an output file was written";
  }
  TempDir dir_;
  sysid::StateSpace model_;
};

TEST_F(ReduceCliTest, WritesTheReducedModelAndReportsTheBound) {
  const CommandResult r = flapkit_test::Run(Cmd(dir_.File("m.json") + " --order 3 --json -o " +
                                  dir_.File("r.json")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["order"], 3);
  ASSERT_EQ(j["hankel_singular_values"].size(), 6u);
  const auto h = j["hankel_singular_values"].get<std::vector<double>>();
  EXPECT_NEAR(j["error_bound"].get<double>(), 2 * (h[3] + h[4] + h[5]), 1e-15);
  const sysid::StateSpace red = sysid::ReadStateSpace(dir_.File("r.json"));
  EXPECT_EQ(red.order(), 3);
  EXPECT_EQ(red.provenance["reduction"]["method"], "balanced");
  // Same result as the library call.
  sysid::ReduceOptions opt;
  opt.order = 3;
  const sysid::ReduceResult lib = sysid::ReduceModel(model_, opt);
  for (double f : {10.0, 117.0, 1000.0}) {
    EXPECT_NEAR(std::abs(red.Evaluate(f) - lib.model.Evaluate(f)), 0.0, 1e-12);
  }
}

TEST_F(ReduceCliTest, MatchDcAndBandRun) {
  CommandResult r = flapkit_test::Run(Cmd(dir_.File("m.json") + " --order 2 --method matchdc -o " +
                            dir_.File("r.json")));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(sysid::ReadStateSpace(dir_.File("r.json")).DcGain(), model_.DcGain(), 1e-12);
  r = flapkit_test::Run(Cmd(dir_.File("m.json") + " --order 4 --band 50:500 --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out)["error_bound"].is_null());
}

TEST_F(ReduceCliTest, RejectsOrdersOutOfRange) {
  ExpectRejected(dir_.File("m.json") + " --order 6", "must be below the model's order 6");
  ExpectRejected(dir_.File("m.json") + " --order 9", "must be below the model's order 6");
  ExpectRejected(dir_.File("m.json") + " --order 0", "--order is 0, must be at least 1");
  ExpectRejected(dir_.File("m.json") + " --order -2", "must be at least 1");
  ExpectRejected(dir_.File("m.json"), "--order is required");
}

TEST_F(ReduceCliTest, RejectsBadBands) {
  ExpectRejected(dir_.File("m.json") + " --order 3 --band 500:50", "0 < LO < HI");
  ExpectRejected(dir_.File("m.json") + " --order 3 --band 50:6000", "below the Nyquist");
  ExpectRejected(dir_.File("m.json") + " --order 3 --band 50", "give LO:HI in Hz");
  ExpectRejected(dir_.File("m.json") + " --order 3 --method fast", "choose balanced or matchdc");
}

TEST_F(ReduceCliTest, RejectsBadModelFiles) {
  struct Case {
    const char* name;
    const char* text;
    const char* needle;
  };
  const Case cases[] = {
      {"notjson.json", "this is not JSON", "invalid JSON"},
      {"nokeys.json", R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1})",
       "missing key \"A\""},
      {"dims.json",
       R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1, "A": [[0.5, 0], [0, 0.5]],
           "B": [[1]], "C": [[1, 1]], "D": [[0]]})",
       "\"B\" is 1 x 1, expected 2 x 1"},
      {"nan.json",
       R"({"format": "flapkit.statespace/1", "sample_rate_hz": 1, "A": [[0.5, 0], [0, 0.5]],
           "B": [[1], ["nan"]], "C": [[1, 1]], "D": [[0]]})",
       "not a number"},
      {"fs.json",
       R"({"format": "flapkit.statespace/1", "sample_rate_hz": -1, "A": [[0.5, 0], [0, 0.5]],
           "B": [[1], [1]], "C": [[1, 1]], "D": [[0]]})",
       "must be positive"},
  };
  for (const Case& c : cases) {
    TempDir d;
    WriteText(d.File(c.name), c.text);
    const CommandResult r = flapkit_test::Run(Cmd(d.File(c.name) + " --order 1 -o " + d.File("out.json")));
    ExpectOneLineError(r, 2, c.needle);
    EXPECT_NE(r.err.find(c.name), std::string::npos) << "the error names the file";
    EXPECT_EQ(ListFolder(d.path()).size(), 1u) << c.name;
  }
  ExpectRejected(dir_.File("missing.json") + " --order 1", "cannot read file");
}

TEST_F(ReduceCliTest, ExistingOutputIsUntouchedOnError) {
  WriteText(dir_.File("out.json"), "keep me");
  const CommandResult r = flapkit_test::Run(Cmd(dir_.File("m.json") + " --order 7 -o " + dir_.File("out.json")));
  EXPECT_EQ(r.exit_code, 2);
  std::ifstream in(dir_.File("out.json"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "keep me");
}

}  // namespace
}  // namespace reduce_cli_test
}  // namespace flapkit_test
