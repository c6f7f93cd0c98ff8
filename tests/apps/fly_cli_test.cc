// End-to-end tests of `flapkit fly` (docs/cli.md "fly", docs/lift_and_flight.md): the hover of
// the paper's 56 mg robot, the open-loop profile, the trajectory CSV, and bad input (exit 2 one
// line, nothing written; mass <= 0; hovering infeasible everywhere: exit 1).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "util/test_util.h"

namespace flapkit_test {
namespace {

using nlohmann::json;

std::string Base() {
  return "fly --lift " + Quote(SourcePath("data/lift/lift_lookup.csv")) + " --plant " +
         Quote(SourcePath("data/reference/appendix_plant_4th_order.json"));
}

TEST(FlyCliTest, HoverWritesTrajectoryAndSettles) {
  TempDir d;
  const json j = JsonOutput(RunFlapkit(Base() + " --mass-mg 56 --hover-m 0.025 --seconds 3 --csv " +
                                       Quote(d.File("traj.csv")) + " --json 2>/dev/null"));
  EXPECT_EQ(j["mode"], "hover");
  EXPECT_EQ(j["frequency_hz"], 150.0);  // the only frequency that carries 28 mg with |u| <= 1
  ASSERT_TRUE(j["settling_time_s"].is_number());
  EXPECT_LT(j["settling_time_s"].get<double>(), 2.0);
  EXPECT_LT(std::abs(j["steady_state_error_m"].get<double>()), 1e-4);
  EXPECT_LT(j["steady_max_abs_error_m"].get<double>(), 1e-3);
  const CsvTable t = ReadCsv(d.File("traj.csv"));
  ASSERT_TRUE(t.ok);
  EXPECT_EQ(t.header, (std::vector<std::string>{"t", "x", "x_dot", "F_L_star", "F_L", "amplitude",
                                                "x_d", "x_measured"}));
  EXPECT_EQ(t.rows(), 3000u);
  EXPECT_NEAR(t.Column("x").back(), 0.025, 1e-3);
}

TEST(FlyCliTest, OpenLoopAmplitudeProfile) {
  const json j = JsonOutput(RunFlapkit(Base() + " --mass-mg 70 --u-limit 1.4 --frequency-hz 150 "
                                       "--amplitude 1.7 --amplitude-step 0.347:1.4 --seconds 2 "
                                       "--json 2>/dev/null"));
  EXPECT_EQ(j["mode"], "amplitude-profile");
  EXPECT_GT(j["max_altitude_m"].get<double>(), 0.0);
  EXPECT_TRUE(j["overshoot_percent"].is_null());
}

void ExpectRejected(const std::string& args, int code, const std::vector<std::string>& words) {
  TempDir d;
  for (const std::string& j : {std::string(), std::string(" --json")}) {
    const CommandResult r =
        RunFlapkit(Base() + " " + args + " --csv " + Quote(d.File("out.csv")) + j);
    if (code == 2) {
      ExpectOneLineError(r, "", words);
    } else {
      ExpectOneLineError(r, code, words.at(0));
    }
    EXPECT_EQ(ListFolder(d.path()), std::vector<std::string>{});
  }
}

TEST(FlyCliTest, RejectsMassNotPositive) {
  ExpectRejected("--mass-mg 0", 2, {"--mass-mg", "> 0"});
  ExpectRejected("--mass-mg -5", 2, {"--mass-mg"});
}
TEST(FlyCliTest, InfeasibleEverywhereExitsOne) {
  ExpectRejected("--mass-mg 100", 1, {"the best is 150 Hz, with at most 31.8"});
}
TEST(FlyCliTest, RejectsUnknownFrequencyAndTwoModes) {
  ExpectRejected("--mass-mg 56 --frequency-hz 140", 2, {"no lift line at 140 Hz"});
  ExpectRejected("--mass-mg 56 --hover-m 0.02 --path 0.3:3", 2, {"give one of"});
}
TEST(FlyCliTest, RejectsBadLiftRecord) {
  TempDir d;
  WriteText(d.File("bad.csv"), "frequency_hz,amplitude,lift_mg\n150,1,5\n150,-2,6\n");
  const CommandResult r = RunFlapkit(
      "fly --lift " + Quote(d.File("bad.csv")) + " --plant " +
      Quote(SourcePath("data/reference/appendix_plant_4th_order.json")) + " --mass-mg 56");
  ExpectOneLineError(r, d.File("bad.csv") + ":3:5: ", {"amplitude"});
}

}  // namespace
}  // namespace flapkit_test
