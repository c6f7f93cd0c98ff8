// End-to-end checks of issue 16's numerical limits and judgements (docs/reliability.md,
// "Numerical limits and judgements"): each bad request is one line on stderr with the contract's
// exit code and writes nothing; each judgement is the one bode makes.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace numerics_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

std::string Plant() { return Quote(SourcePath("data/reference/appendix_plant_4th_order.json")); }
std::string Lift() { return Quote(SourcePath("data/lift/lift_lookup.csv")); }
std::string Case2() { return Quote(SourcePath("data/afc/case2_afc.json")); }

std::string WriteModel(const TempDir& d, const std::string& name, const sysid::StateSpace& s) {
  sysid::WriteStateSpace(s, d.File(name));
  return Quote(d.File(name));
}

TEST(NumericsCliTest, TinyNotchBandIsBadInput) {
  ExpectOneLineError(RunFlapkit("analyze --plant " + Plant() + " --afc " + Case2() +
                                " --band-hz 1e-9"),
                     2, "--band-hz");
}

TEST(NumericsCliTest, SensorDelayLongerThanTheFlightIsBadInput) {
  for (const std::string delay : {"1e300", "5"}) {
    ExpectOneLineError(RunFlapkit("fly --lift " + Lift() + " --plant " + Plant() +
                                  " --mass-mg 56 --hover-m 0.025 --seconds 1 --sensor-delay-s " +
                                  delay),
                       2, "sensor delay");
  }
}

TEST(NumericsCliTest, ReduceOfAModelWithNoStablePartIsBadInput) {
  TempDir d;
  sysid::StateSpace s;
  s.A = Eigen::MatrixXd::Zero(3, 3);
  s.A.diagonal() << 2.0, 3.0, 1.5;
  s.B = Eigen::VectorXd::Ones(3);
  s.C = Eigen::RowVectorXd::Ones(3);
  s.D = 0;
  s.sample_rate_hz = 1000;
  const std::string m = WriteModel(d, "unstable.json", s);
  for (const std::string extra : {"", " --method matchdc", " --band 10:100"}) {
    ExpectOneLineError(
        RunFlapkit("reduce " + m + " --order 2 -o " + Quote(d.File("r.json")) + extra), 2,
        "unstable part");
  }
  EXPECT_FALSE(std::filesystem::exists(d.File("r.json")));
}

TEST(NumericsCliTest, BodeOfAModelWhosePolesAreNotDeterminedFailsAndWritesNothing) {
  TempDir d;
  sysid::StateSpace s = AppendixPlant();
  s.A(0, 1) = 1e160;
  const std::string m = WriteModel(d, "huge.json", s);
  ExpectOneLineError(RunFlapkit("bode " + m + " --csv " + Quote(d.File("b.csv"))), 1,
                     "not determined");
  EXPECT_FALSE(std::filesystem::exists(d.File("b.csv")));
}

TEST(NumericsCliTest, SimulateAboveTheSampleLimitIsBadInput) {
  const std::string base = "simulate --plant " + Plant() + " --afc " + Case2();
  // 3e3 s at 10 kHz: 3e7 samples, above the default 2e7.
  ExpectOneLineError(RunFlapkit(base + " --seconds 3000"), 2, "--max-samples");
  ExpectOneLineError(RunFlapkit(base + " --seconds 1 --max-samples 5000"), 2,
                     "above the limit of 5000 samples");
  ExpectOneLineError(RunFlapkit(base + " --max-samples 0"), 2, "--max-samples");
}

TEST(NumericsCliTest, LiftWithAnUnstablePlantWarnsAsBodeDoes) {
  TempDir d;
  sysid::StateSpace s = AppendixPlant();
  s.A *= 1.05;  // every pole radius times 1.05: the largest (0.969) is above 1
  ASSERT_GT(s.MaxPoleRadius(), 1.0);
  const std::string m = WriteModel(d, "unstable.json", s);
  const CommandResult r = RunFlapkit("lift " + Lift() + " --plant " + m + " --target-mg 5");
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_NE(r.err.find("the plant is unstable (largest pole radius"), std::string::npos)
      << Show(r);
  const CommandResult b = RunFlapkit("bode " + m);
  EXPECT_NE(b.err.find("the model is unstable (largest pole radius"), std::string::npos)
      << Show(b);
}

}  // namespace
}  // namespace numerics_cli_test
}  // namespace flapkit_test
