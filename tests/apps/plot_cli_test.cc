// The --plot options of bode, reduce and analyze (issue 7): the files PLplot writes (SVG by
// its svg driver, PNG by pngcairo), what they show (axis labels, legend entries, margins as
// <text> elements of the SVG), and the bad inputs: a plot file that is not .svg or .png, an
// unwritable folder, --overlay without --plot or at another sample rate: exit 2, one line,
// nothing written.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <string>

#include "sysid/balanced_truncation.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace plot_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

constexpr const char kPngSignature[] = "\x89PNG\r\n\x1a\n";

bool IsSvg(const std::string& bytes) {
  return bytes.rfind("<?xml", 0) == 0 && bytes.find("<svg") != std::string::npos &&
         bytes.find("</svg>") != std::string::npos;
}
bool IsPng(const std::string& bytes) { return bytes.rfind(std::string(kPngSignature, 8), 0) == 0; }

class PlotCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    full_ = AppendixPlant();
    sysid::WriteStateSpace(full_, dir_.File("p4.json"));
    sysid::ReduceOptions o;
    o.order = 2;
    sysid::WriteStateSpace(sysid::ReduceModel(full_, o).model, dir_.File("p2.json"));
  }
  TempDir dir_;
  sysid::StateSpace full_;
};

TEST_F(PlotCliTest, BodePlotOverlaysModelsInSvgAndPng) {
  const std::string svg = dir_.File("bode.svg"), png = dir_.File("bode.png");
  const nlohmann::json j = JsonOutput(RunFlapkit("bode " + Quote(dir_.File("p4.json")) +
                                                 " --overlay " + Quote(dir_.File("p2.json")) +
                                                 " --plot " + Quote(svg) + " --json"));
  EXPECT_EQ(j.value("plot", ""), svg);
  const std::string s = ReadBytes(svg);
  ASSERT_TRUE(IsSvg(s)) << s.substr(0, 200);
  EXPECT_GT(s.size(), 5000u);
  // Axis labels with units and one legend entry per model.
  EXPECT_TRUE(SvgHasText(s, "frequency (Hz)"));
  EXPECT_TRUE(SvgHasText(s, "magnitude (dB)"));
  EXPECT_TRUE(SvgHasText(s, "phase (degrees)"));
  EXPECT_TRUE(SvgHasText(s, "p4.json (4 states)"));
  EXPECT_TRUE(SvgHasText(s, "p2.json (2 states)"));

  const CommandResult r = RunFlapkit("bode " + Quote(dir_.File("p4.json")) + " --plot " +
                                     Quote(png));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_NE(r.out.find("wrote " + png), std::string::npos) << r.out;
  const std::string p = ReadBytes(png);
  EXPECT_TRUE(IsPng(p));
  EXPECT_GT(p.size(), 5000u);
}

TEST_F(PlotCliTest, ReducePlotMarksTheCut) {
  const std::string svg = dir_.File("hsv.svg");
  const CommandResult r = RunFlapkit("reduce " + Quote(dir_.File("p4.json")) +
                                     " --order 2 --plot " + Quote(svg));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  const std::string s = ReadBytes(svg);
  ASSERT_TRUE(IsSvg(s));
  EXPECT_TRUE(SvgHasText(s, "cut: order 2"));
  EXPECT_TRUE(SvgHasText(s, "kept (2)"));
  EXPECT_TRUE(SvgHasText(s, "discarded (2)"));
}

TEST_F(PlotCliTest, AnalyzePlotsSensitivityAndLoopWithMargins) {
  const std::string prefix = dir_.File("case2_");
  const nlohmann::json j = JsonOutput(
      RunFlapkit("analyze --plant " + Quote(dir_.File("p4.json")) + " --afc " +
                 Quote(SourcePath("data/afc/case2_afc.json")) + " --plot-prefix " +
                 Quote(prefix) + " --json"));
  ASSERT_TRUE(j.contains("plots"));
  ASSERT_EQ(j["plots"].size(), 2u);
  const std::string se = ReadBytes(prefix + "sensitivity.svg");
  const std::string loop = ReadBytes(prefix + "loop.svg");
  ASSERT_TRUE(IsSvg(se));
  ASSERT_TRUE(IsSvg(loop));
  EXPECT_TRUE(SvgHasText(se, "|Se|"));  // S with the subscript e (a tspan)
  EXPECT_TRUE(SvgHasText(se, "|Q|"));
  // The margins printed on the plot are the ones analyze reports (the contract's keys).
  ASSERT_TRUE(j["gain_margin_db"].is_number());
  ASSERT_TRUE(j["phase_margin_deg"].is_number());
  char gm[64], pm[64];
  std::snprintf(gm, sizeof gm, "GM %.4g dB", j["gain_margin_db"].get<double>());
  std::snprintf(pm, sizeof pm, "PM %.4g deg", j["phase_margin_deg"].get<double>());
  EXPECT_TRUE(SvgHasText(loop, gm)) << gm;
  EXPECT_TRUE(SvgHasText(loop, pm)) << pm;

  const CommandResult png = RunFlapkit(
      "analyze --plant " + Quote(dir_.File("p4.json")) + " --afc " +
      Quote(SourcePath("data/afc/case2_afc.json")) + " --plot-prefix " + Quote(prefix) +
      " --plot-format png");
  ASSERT_EQ(png.exit_code, 0) << Show(png);
  EXPECT_TRUE(IsPng(ReadBytes(prefix + "loop.png")));
}

TEST_F(PlotCliTest, BadPlotNamesAreRejectedAndNothingIsWritten) {
  const std::string m = Quote(dir_.File("p4.json"));
  const size_t before = ListFolder(dir_.path()).size();
  ExpectOneLineError(RunFlapkit("bode " + m + " --plot " + Quote(dir_.File("b.pdf")) +
                                " --csv " + Quote(dir_.File("b.csv"))),
                     "--plot", {"must end in .svg or .png", "b.pdf"});
  ExpectOneLineError(RunFlapkit("bode " + m + " --plot " + Quote(dir_.File("noext"))),
                     "--plot", {"no extension"});
  ExpectOneLineError(RunFlapkit("reduce " + m + " --order 2 --plot " +
                                Quote(dir_.File("h.jpg")) + " -o " + Quote(dir_.File("r.json"))),
                     "--plot", {".jpg"});
  ExpectOneLineError(
      RunFlapkit("analyze --plant " + m + " --afc " +
                 Quote(SourcePath("data/afc/case2_afc.json")) + " --plot-prefix " +
                 Quote(dir_.File("a_")) + " --plot-format pdf"),
      "--plot-format", {"svg or png"});
  ExpectOneLineError(RunFlapkit("bode " + m + " --plot " + Quote(dir_.File("no/such/b.svg"))),
                     "", {"does not exist"});
  ExpectOneLineError(RunFlapkit("bode " + m + " --overlay " + Quote(dir_.File("p2.json"))),
                     "--overlay", {"--plot"});
  // An overlay at another sample rate is refused before anything is written.
  sysid::StateSpace slow = full_;
  slow.sample_rate_hz = 5000;
  sysid::WriteStateSpace(slow, dir_.File("slow.json"));
  ExpectOneLineError(RunFlapkit("bode " + m + " --overlay " + Quote(dir_.File("slow.json")) +
                                " --plot " + Quote(dir_.File("b.svg")) + " --csv " +
                                Quote(dir_.File("b.csv"))),
                     "--overlay", {"5000", "sample rate"});
  EXPECT_EQ(ListFolder(dir_.path()).size(), before + 1) << "only slow.json is new";
}

TEST_F(PlotCliTest, UnwritableFolderIsRejected) {
  if (::geteuid() == 0) {
    // root writes anywhere; a file where the folder should be is refused for everyone.
    WriteText(dir_.File("file"), "x");
    ExpectOneLineError(RunFlapkit("bode " + Quote(dir_.File("p4.json")) + " --plot " +
                                  Quote(dir_.File("file/b.svg"))),
                       "", {"does not exist"});
    return;
  }
  const std::string ro = dir_.File("ro");
  ASSERT_EQ(::mkdir(ro.c_str(), 0555), 0);
  ExpectOneLineError(RunFlapkit("bode " + Quote(dir_.File("p4.json")) + " --plot " +
                                Quote(ro + "/b.svg")),
                     "", {"not writable"});
}

}  // namespace
}  // namespace plot_cli_test
}  // namespace flapkit_test
