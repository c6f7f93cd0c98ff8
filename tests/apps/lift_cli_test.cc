// End-to-end tests of `flapkit lift` (docs/cli.md "lift", docs/lift_and_flight.md): the
// Table II pattern on the shipped synthetic record, the --json keys, eq. (2) with --force, and
// every bad input of issue 6 (exit 2, one line, nothing written; infeasible everywhere: exit 1).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "util/test_util.h"

namespace flapkit_test {
namespace lift_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

std::string Plant() { return Quote(SourcePath("data/reference/appendix_plant_4th_order.json")); }
std::string Data() { return Quote(SourcePath("data/lift/lift_lookup.csv")); }

TEST(LiftCliTest, TableTwoOnSyntheticRecord) {
  const json j = JsonOutput(
      RunFlapkit("lift " + Data() + " --plant " + Plant() + " --target-mg 35 --u-limit 1.4 --json"));
  ASSERT_TRUE(j.contains("lines") && j.contains("feasibility") && j.contains("recommended_hz"));
  ASSERT_EQ(j["lines"].size(), 5u);
  for (const json& l : j["lines"]) {
    for (const char* k : {"frequency_hz", "slope", "intercept", "r_squared", "points"})
      EXPECT_TRUE(l.contains(k)) << k;
    EXPECT_GT(l["r_squared"].get<double>(), 0.99);
  }
  const json& f = j["feasibility"];
  EXPECT_EQ(f[0]["frequency_hz"], 105.0);
  EXPECT_FALSE(f[0]["feasible"].get<bool>());
  EXPECT_TRUE(f[0]["rms_u"].is_null());
  const double paper[4] = {0.9340, 0.8606, 0.7521, 0.9408};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(f[i + 1]["rms_u"].get<double>(), paper[i], 0.01);
  EXPECT_EQ(j["recommended_hz"], 150.0);
  EXPECT_EQ(j["runner_up_hz"], 135.0);
}

TEST(LiftCliTest, InfeasibleEverywhereExitsOneWithBestFrequency) {
  // With |u| <= 1 the largest lift is 31.8 mg per wing, at 150 Hz.
  const CommandResult r = RunFlapkit("lift " + Data() + " --plant " + Plant() + " --target-mg 35");
  ExpectOneLineError(r, 1, "the best is 150 Hz, with at most 31.8");
}

TEST(LiftCliTest, ForceRecordMovingAverage) {
  TempDir d;
  std::string csv = "t,force_mg\n";
  for (int k = 0; k < 3000; ++k) {
    csv += std::to_string(k * 1e-4) + "," + std::to_string(30 + 80 * std::sin(2 * M_PI * k / 100.0)) +
           "\n";
  }
  WriteText(d.File("force.csv"), csv);
  const json j = JsonOutput(RunFlapkit("lift --force " + Quote(d.File("force.csv")) +
                                       " --nl 1000 --csv " + Quote(d.File("avg.csv")) + " --json"));
  EXPECT_NEAR(j["average_lift_mg"].get<double>(), 30.0, 1e-5);
  EXPECT_EQ(j["full_windows"], 2001);
  // One row per full window (k = 999 .. 2999); the sine has 10 periods per window, so every
  // average is 30 (to rounding of the 6-digit input).
  const CsvTable t = ReadCsv(d.File("avg.csv"));
  ASSERT_EQ(t.rows(), 2001u);
  for (size_t k = 0; k < t.rows(); ++k) EXPECT_NEAR(t.Column("average_mg")[k], 30.0, 1e-5);
}

class LiftBadInputTest : public ::testing::Test {
 protected:
  void Expect(const std::string& csv_text, const std::string& extra, const std::string& prefix,
              const std::vector<std::string>& words) {
    const std::string in = dir_.File("lift.csv");
    WriteText(in, csv_text);
    const auto before = ListFolder(dir_.path());
    for (const std::string& j : {std::string(), std::string(" --json")}) {
      const CommandResult r =
          RunFlapkit("lift " + Quote(in) + " --plant " + Plant() +
                     (extra.find("--target-mg") == std::string::npos ? " --target-mg 20 " : " ") +
                     extra + j);
      ExpectOneLineError(r, prefix.empty() ? "" : in + prefix, words);
      EXPECT_EQ(ListFolder(dir_.path()), before);
    }
  }
  TempDir dir_;
};

TEST_F(LiftBadInputTest, MissingColumn) {
  Expect("frequency_hz,amplitude\n150,1\n150,2\n", "", ":1:1: ", {"no column named 'lift_mg'"});
}
TEST_F(LiftBadInputTest, NonFiniteValue) {
  Expect("frequency_hz,amplitude,lift_mg\n150,1,inf\n150,2,3\n", "", ":2:7: ", {});
}
TEST_F(LiftBadInputTest, NegativeAmplitude) {
  Expect("frequency_hz,amplitude,lift_mg\n150,1,5\n150,-2,6\n", "", ":3:5: ", {"amplitude", ">= 0"});
}
TEST_F(LiftBadInputTest, SinglePoint) {
  Expect("frequency_hz,amplitude,lift_mg\n150,1,5\n", "", ":2:1: ", {"single point"});
}
TEST_F(LiftBadInputTest, TargetNotPositive) {
  Expect("150,1,5\n150,2,9\n", "--target-mg -1", "", {"--target-mg", "> 0"});
}

// ---------------------------------------------------------------------------------------------
// --plot (issue 7): Fig. 17 as SVG or PNG; bad names rejected before any work.

constexpr size_t kMinPlotBytes = 5000;  // an empty PLplot page is ~1-2 kB

TEST(LiftCliTest, PlotDrawsFigureSeventeenAsSvg) {
  TempDir d;
  const std::string plot = d.File("fig17.svg");
  const json j = JsonOutput(RunFlapkit("lift " + Data() + " --plant " + Plant() +
                                       " --target-mg 35 --u-limit 1.4 --plot " + Quote(plot) +
                                       " --json"));
  EXPECT_EQ(j["plots"], json::array({plot}));
  const std::string bytes = ReadBytes(plot);
  EXPECT_TRUE(HasSvgSignature(bytes));
  EXPECT_GT(bytes.size(), kMinPlotBytes);
  const std::string svg = SvgText(bytes);
  // One legend entry per frequency of the record, the axes with units, the target line.
  for (const char* text : {"105 Hz", "120 Hz", "135 Hz", "150 Hz", "180 Hz", "amplitude of y",
                           "average lift per wing (mg)", "target 35 mg per wing"})
    EXPECT_NE(svg.find(text), std::string::npos) << text;
  EXPECT_EQ(ListFolder(d.path()), std::vector<std::string>{"fig17.svg"});
}

TEST(LiftCliTest, PlotPngAndHumanOutputNamesTheFile) {
  TempDir d;
  const std::string plot = d.File("fig17.PNG");  // the extension is case-insensitive
  const CommandResult r = RunFlapkit("lift " + Data() + " --plant " + Plant() +
                                     " --target-mg 35 --u-limit 1.4 --plot " + Quote(plot));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  const std::string png = ReadBytes(plot);
  EXPECT_TRUE(HasPngSignature(png));
  EXPECT_GT(png.size(), kMinPlotBytes);
  EXPECT_NE(r.out.find("wrote " + plot + "\n"), std::string::npos) << Show(r);
}

TEST(LiftCliTest, PlotOfAForceRecord) {
  TempDir d;
  std::string csv = "t,force_mg\n";
  for (int k = 0; k < 3000; ++k) {
    csv += std::to_string(k * 1e-4) + "," +
           std::to_string(30 + 80 * std::sin(2 * M_PI * k / 100.0)) + "\n";
  }
  WriteText(d.File("force.csv"), csv);
  const json j = JsonOutput(RunFlapkit("lift --force " + Quote(d.File("force.csv")) +
                                       " --plot " + Quote(d.File("force.svg")) + " --json"));
  EXPECT_EQ(j["plots"], json::array({d.File("force.svg")}));
  const std::string bytes = ReadBytes(d.File("force.svg"));
  EXPECT_TRUE(HasSvgSignature(bytes));
  const std::string svg = SvgText(bytes);
  EXPECT_NE(svg.find("lift force (mg)"), std::string::npos);
  EXPECT_NE(svg.find("moving average"), std::string::npos);
}

TEST(LiftCliTest, NoPlotGivesAnEmptyPlotsArray) {
  const json j = JsonOutput(RunFlapkit("lift " + Data() + " --plant " + Plant() +
                                       " --target-mg 35 --u-limit 1.4 --json"));
  EXPECT_EQ(j["plots"], json::array());
}

TEST(LiftCliTest, PlotBadExtensionOrFolderExitsTwoAndWritesNothing) {
  TempDir d;
  const std::string base =
      "lift " + Data() + " --plant " + Plant() + " --target-mg 35 --u-limit 1.4";
  for (const std::string& j : {std::string(), std::string(" --json")}) {
    for (const std::string name : {"fig.pdf", "fig", "fig.svg.txt"}) {
      SCOPED_TRACE(name + j);
      ExpectOneLineError(RunFlapkit(base + " --plot " + Quote(d.File(name)) + j), "--plot: ",
                         {"must end in .svg or .png"});
    }
    ExpectOneLineError(RunFlapkit(base + " --plot " + Quote(d.File("none/fig.svg")) + j),
                       d.File("none/fig.svg") + ": folder", {"does not exist"});
    // --force checks the plot before reading the record or writing the CSV.
    ExpectOneLineError(RunFlapkit("lift --force " + Quote(d.File("absent.csv")) + " --csv " +
                                  Quote(d.File("avg.csv")) + " --plot " +
                                  Quote(d.File("f.pdf")) + j),
                       "--plot: ", {".pdf"});
  }
  EXPECT_EQ(ListFolder(d.path()), std::vector<std::string>{});
}

TEST(LiftCliTest, InfeasibleTargetWritesNoPlot) {
  TempDir d;
  const CommandResult r = RunFlapkit("lift " + Data() + " --plant " + Plant() +
                                     " --target-mg 35 --plot " + Quote(d.File("fig17.svg")));
  ExpectOneLineError(r, 1, "the best is 150 Hz");
  EXPECT_EQ(ListFolder(d.path()), std::vector<std::string>{});
}

}  // namespace
}  // namespace lift_cli_test
}  // namespace flapkit_test
