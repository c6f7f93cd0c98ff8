// The libraries' messages name option fields ('order', 'band', 'band_hz'); the program shows
// its flags (--order, --band, --band-hz) through its one field -> flag table (FlagText,
// apps/flapkit/common.cc; issue 17, item 6). Each case below is a message the library writes
// (checked field-named in tests/sysid/summary_test.cc, tests/afc/analyze_test.cc), and the error
// line the program prints for it, whole, as it printed it before the libraries stopped naming
// flags.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace flag_messages_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

// x(k+1) = diag(poles) x(k) + u(k), y = 1^T x, sampled at 10 kHz.
std::string WriteDiagonal(const TempDir& dir, const std::string& name,
                          const std::vector<double>& poles, double d = 0.0) {
  const Eigen::Index n = static_cast<Eigen::Index>(poles.size());
  sysid::StateSpace s;
  s.sample_rate_hz = 10000;
  s.A = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) s.A(i, i) = poles[static_cast<size_t>(i)];
  s.B = Eigen::VectorXd::Ones(n);
  s.C = Eigen::RowVectorXd::Ones(n);
  s.D = d;
  sysid::WriteStateSpace(s, dir.File(name));
  return dir.File(name);
}

// The error line on stderr, exit 2, and the same message as --json's "error" (FailRun, app.cc).
void ExpectErrorLine(const std::string& args, const std::string& message) {
  const CommandResult r = RunFlapkit(args);
  EXPECT_EQ(r.exit_code, 2) << Show(r);
  EXPECT_EQ(r.err, "flapkit: error: " + message + "\n") << Show(r);
  const CommandResult j = RunFlapkit(args + " --json");
  EXPECT_EQ(j.exit_code, 2) << Show(j);
  EXPECT_EQ(nlohmann::json::parse(j.out).value("error", ""), message) << Show(j);
}

}  // namespace
}  // namespace flag_messages_cli_test
}  // namespace flapkit_test

namespace flapkit_test {
namespace flag_messages_cli_test {

// ReduceModel: "'band' upper edge ..." and "'order' 1 is below ... (give 'order' 2 or more)".
TEST(FlagMessagesCliTest, ReduceNamesOrderAndBand) {
  TempDir dir;
  const std::string m = WriteDiagonal(dir, "m.json", {0.9, 0.5, 0.2});
  ExpectErrorLine("reduce " + Quote(m) + " --order 1 --band 1000:6000",
                  "--band upper edge 6000 Hz must be below the Nyquist frequency 5000 Hz");
  const std::string u = WriteDiagonal(dir, "u.json", {1.2, 1.1, 0.5});
  ExpectErrorLine("reduce " + Quote(u) + " --order 1",
                  "--order 1 is below the 2 states of the model's unstable part, which reduce "
                  "keeps exactly (give --order 2 or more)");
  EXPECT_EQ(ListFolder(dir.path()).size(), 2u) << "an output was written";
}

// Analyze: "... give a wider band ('band_hz')".
TEST(FlagMessagesCliTest, AnalyzeNamesBandHz) {
  TempDir dir;
  WriteText(dir.File("c.json"), R"({"format": "flapkit.afc/1", "sample_rate_hz": 10000,
      "reference_hz": 105.0, "samples_per_cycle": 95.238, "scheme": "afc",
      "harmonics": [{"index": 1, "gamma": -0.001, "phi_rad": 0.4}], "u_limit": 1.0})");
  const std::string plant = SourcePath("data/reference/appendix_plant_4th_order.json");
  const CommandResult r = RunFlapkit("analyze --plant " + Quote(plant) + " --afc " +
                                     Quote(dir.File("c.json")) + " --band-hz 1e-9");
  EXPECT_EQ(r.exit_code, 2) << Show(r);
  EXPECT_NE(r.err.find("the analysis' resolution next to a harmonic: give a wider band "
                       "(--band-hz)\n"),
            std::string::npos)
      << Show(r);
  EXPECT_EQ(r.err.find("band_hz"), std::string::npos) << Show(r);
}

// ComputeMargins' messages carry no "ComputeMargins: " prefix for the program to strip.
TEST(FlagMessagesCliTest, MarginsIllPosedLoopNamesTheFile) {
  TempDir dir;
  const std::string l = WriteDiagonal(dir, "l.json", {0.5}, -1.0);
  const CommandResult r = RunFlapkit("margins " + Quote(l));
  EXPECT_EQ(r.exit_code, 2) << Show(r);
  EXPECT_EQ(r.err.rfind("flapkit: error: " + l + ": D is -1: the loop is ill-posed", 0), 0u)
      << Show(r);
  EXPECT_EQ(r.err.find("ComputeMargins"), std::string::npos) << Show(r);
}

}  // namespace flag_messages_cli_test
}  // namespace flapkit_test
