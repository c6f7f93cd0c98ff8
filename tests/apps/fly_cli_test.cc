// End-to-end tests of `flapkit fly` (docs/cli.md "fly", docs/lift_and_flight.md): the hover of
// the paper's 56 mg robot, the open-loop profile, the trajectory CSV, and bad input (exit 2 one
// line, nothing written; mass <= 0; hovering infeasible everywhere: exit 1).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "util/test_util.h"

namespace flapkit_test {
namespace fly_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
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

// ---------------------------------------------------------------------------------------------
// --plot (issue 7): Figs. 21-22 as SVG or PNG; bad names rejected before any work.

constexpr size_t kMinPlotBytes = 10000;  // an empty PLplot page is ~1-2 kB

TEST(FlyCliTest, PlannedPathPlotSvg) {
  TempDir d;
  const std::string plot = d.File("path.svg");
  const json j = JsonOutput(RunFlapkit(Base() + " --mass-mg 56 --path 0.3:3 --seconds 4 --plot " +
                                       Quote(plot) + " --json 2>/dev/null"));
  EXPECT_EQ(j["mode"], "planned-path");
  EXPECT_EQ(j["plots"], json::array({plot}));
  const std::string bytes = ReadBytes(plot);
  EXPECT_TRUE(HasSvgSignature(bytes));
  EXPECT_GT(bytes.size(), kMinPlotBytes);
  const std::string svg = SvgText(bytes);
  // Symbols typeset: x_d and F_L with subscripts (read back without the tags).
  for (const char* text : {"altitude x (mm)", "time (s)", "xd (planned path)", "x (simulated)",
                           "amplitude A of y", "lift per wing (mg)", "FL (lookup line at A)"})
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  EXPECT_EQ(ListFolder(d.path()), std::vector<std::string>{"path.svg"});
}

TEST(FlyCliTest, HoverPlotPngShowsTheSetpoint) {
  TempDir d;
  const std::string svg_name = d.File("hover.svg"), png_name = d.File("hover.png");
  const CommandResult r = RunFlapkit(Base() + " --mass-mg 56 --hover-m 0.025 --seconds 3 --plot " +
                                     Quote(png_name) + " --csv " + Quote(d.File("t.csv")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  const std::string png = ReadBytes(png_name);
  EXPECT_TRUE(HasPngSignature(png));
  EXPECT_GT(png.size(), kMinPlotBytes);
  EXPECT_NE(r.out.find("wrote " + png_name + "\n"), std::string::npos) << Show(r);
  const json j = JsonOutput(RunFlapkit(Base() + " --mass-mg 56 --hover-m 0.025 --seconds 3 "
                                       "--json --plot " + Quote(svg_name)));
  EXPECT_NE(SvgText(ReadBytes(svg_name)).find("setpoint 25 mm"), std::string::npos);
  EXPECT_EQ(j["outputs"], json::array());
}

TEST(FlyCliTest, PlotBadExtensionOrFolderExitsTwoAndWritesNothing) {
  TempDir d;
  for (const std::string& j : {std::string(), std::string(" --json")}) {
    for (const std::string name : {"fly.pdf", "fly"}) {
      SCOPED_TRACE(name + j);
      ExpectOneLineError(RunFlapkit(Base() + " --mass-mg 56 --csv " + Quote(d.File("t.csv")) +
                                    " --plot " + Quote(d.File(name)) + j),
                         "--plot: ", {"must end in .svg or .png"});
    }
    ExpectOneLineError(RunFlapkit(Base() + " --mass-mg 56 --csv " + Quote(d.File("t.csv")) +
                                  " --plot " + Quote(d.File("none/fly.svg")) + j),
                       d.File("none/fly.svg") + ": folder", {"does not exist"});
    ExpectOneLineError(RunFlapkit(Base() + " --mass-mg 56 --plot " + Quote(d.File("same.svg")) +
                                  " --csv " + Quote(d.File("same.svg")) + j),
                       d.File("same.svg"), {"--csv and --plot"});
  }
  EXPECT_EQ(ListFolder(d.path()), std::vector<std::string>{});
}

TEST(FlyCliTest, InfeasibleFlightWritesNoPlot) {
  TempDir d;
  const CommandResult r =
      RunFlapkit(Base() + " --mass-mg 100 --plot " + Quote(d.File("fly.svg")));
  ExpectOneLineError(r, 1, "the best is 150 Hz");
  EXPECT_EQ(ListFolder(d.path()), std::vector<std::string>{});
}

}  // namespace
}  // namespace fly_cli_test
}  // namespace flapkit_test
