// End-to-end tests of `flapkit report` (issue 7): the pipeline on the sample record in data/,
// the page and the files beside it, the page rendered by headless Chromium (every image loaded,
// the screenshot not blank), and the bad inputs: a non-empty folder without --force, a missing
// or unwritable parent folder, a failing stage named in the message, nothing left behind.
#include <gtest/gtest.h>
#include <png.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <regex>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace report_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;

// The report of the README's first command, made once for the suite (it takes about a second in
// Release and is read by several tests).
class ReportCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    out_ = dir_->File("report");
    result_ = new CommandResult(RunFlapkit(
        "report --data " + Quote(SourcePath("data/ident.csv")) + " --validate " +
        Quote(SourcePath("data/validate.csv")) + " --order 48 --reduce 12,4 --reference-hz 105 " +
        "--harmonics 4 --lift " + Quote(SourcePath("data/lift/lift_lookup.csv")) +
        " --lift-plant " + Quote(SourcePath("data/reference/appendix_plant_4th_order.json")) +
        " --u-limit 1.4 --mass-mg 56 --out " + Quote(out_) + " --json"));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static std::string Page() { return ReadBytes(out_ + "/index.html"); }

  static TempDir* dir_;
  static std::string out_;
  static CommandResult* result_;
};
TempDir* ReportCliTest::dir_ = nullptr;
std::string ReportCliTest::out_;
CommandResult* ReportCliTest::result_ = nullptr;

TEST_F(ReportCliTest, WritesThePageTheModelsTheControllerAndThePlots) {
  ASSERT_EQ(result_->exit_code, 0) << Show(*result_);
  const nlohmann::json j = nlohmann::json::parse(result_->out);
  EXPECT_EQ(j.value("index", ""), out_ + "/index.html");
  for (const char* name :
       {"index.html", "model_48.json", "model_12.json", "model_4.json", "controller.json",
        "controller_analyzed.json", "afc_controller.h", "bode.svg", "hsv_12.svg", "hsv_4.svg",
        "analyze_sensitivity.svg", "analyze_loop.svg", "simulate_time.svg", "simulate_params.svg",
        "simulate_psd.svg", "lift.svg", "fly.svg"}) {
    EXPECT_TRUE(fs::exists(out_ + "/" + name)) << name;
  }
  // The models beside the page are real models: the reduced one has 12 states.
  EXPECT_EQ(sysid::ReadStateSpace(out_ + "/model_12.json").order(), 12);
  // No temporary folder is left next to the report.
  for (const std::string& n : ListFolder(dir_->path())) EXPECT_EQ(n, "report");
}

TEST_F(ReportCliTest, PageIsSelfContainedAndShowsTheStagesNumbers) {
  ASSERT_EQ(result_->exit_code, 0) << Show(*result_);
  const std::string page = Page();
  ASSERT_FALSE(page.empty());
  // Self-contained: every image is a data: URI, nothing is fetched from a network.
  // (A plain search: std::regex recurses per character and overflows the stack on a 7 MB page.)
  int images = 0;
  for (size_t pos = page.find("<img "); pos != std::string::npos;
       pos = page.find("<img ", pos + 1)) {
    ++images;
    const size_t src = page.find(" src=\"", pos);
    ASSERT_NE(src, std::string::npos);
    EXPECT_EQ(page.compare(src + 6, 11, "data:image/"), 0) << page.substr(src, 40);
  }
  EXPECT_EQ(images, 10);  // bode, 2 HSV, 2 analyze, 3 simulate, lift, fly
  EXPECT_EQ(page.find("http://"), std::string::npos);
  EXPECT_EQ(page.find("https://"), std::string::npos);

  // The tables carry the numbers the commands report on their own (run independently here).
  const nlohmann::json a = JsonOutput(RunFlapkit(
      "analyze --plant " + Quote(out_ + "/model_48.json") + " --afc " +
      Quote(out_ + "/controller.json") + " --json"));
  ASSERT_TRUE(a["gain_margin_db"].is_number());
  EXPECT_NE(page.find("<td>" + Fmt(a["gain_margin_db"].get<double>(), 4) + "</td>"),
            std::string::npos);
  EXPECT_NE(page.find("<td>" + Fmt(a["phase_margin_deg"].get<double>(), 4) + "</td>"),
            std::string::npos);
  for (const auto& d : a["notch_depth_db"]) {
    EXPECT_NE(page.find("<td>" + Fmt(d.get<double>(), 4) + "</td>"), std::string::npos);
  }
  const nlohmann::json id = JsonOutput(RunFlapkit(
      "identify " + Quote(SourcePath("data/ident.csv")) + " --order 48 --validate " +
      Quote(SourcePath("data/validate.csv")) + " --json"));
  EXPECT_NE(page.find("<td>" + Fmt(id["fit_percent"].get<double>(), 5) + "</td>"),
            std::string::npos);
  // Table I's open-loop row: RMS of a unit sine, 1/sqrt(2) (u = y_d on a plant with |P| != 1
  // would give another value; the simulate stage reports e_y = y_d - y with no controller).
  EXPECT_NE(page.find("open loop"), std::string::npos);
}

// Decodes a PNG (libpng's simplified API) to RGBA.
struct Image {
  unsigned width = 0, height = 0;
  std::vector<unsigned char> rgba;
};
bool ReadPng(const std::string& path, Image* im) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) return false;
  png.format = PNG_FORMAT_RGBA;
  im->width = png.width;
  im->height = png.height;
  im->rgba.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, im->rgba.data(), 0, nullptr)) {
    png_image_free(&png);
    return false;
  }
  return true;
}

std::string Chromium() {
  for (const char* c : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (::access(c, X_OK) == 0) return c;
  }
  return "";
}

TEST_F(ReportCliTest, HeadlessChromiumLoadsEveryImageAndDrawsThePage) {
  ASSERT_EQ(result_->exit_code, 0) << Show(*result_);
  const std::string chromium = Chromium();
  ASSERT_FALSE(chromium.empty())
      << "chromium not found: scripts/install_deps.sh installs Debian's chromium package";
  TempDir profile;
  const std::string common = Quote(chromium) + " --headless --no-sandbox --disable-gpu " +
                             "--hide-scrollbars --user-data-dir=" + Quote(profile.File("p")) +
                             " --virtual-time-budget=10000 ";
  const std::string url = "file://" + out_ + "/index.html";

  // The DOM after the load event: the page's script counts the images that decoded.
  const CommandResult dom = flapkit_test::Run("timeout 180 " + common + "--dump-dom " + Quote(url));
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  std::smatch m;
  const size_t body = dom.out.find("<body");
  ASSERT_NE(body, std::string::npos) << dom.out.substr(0, 2000);
  const std::string body_tag = dom.out.substr(body, dom.out.find('>', body) - body);
  ASSERT_TRUE(std::regex_search(
      body_tag, m, std::regex("data-images-total=\"(\\d+)\" data-images-loaded=\"(\\d+)\"")))
      << body_tag;
  EXPECT_EQ(m[1].str(), "10");
  EXPECT_EQ(m[2].str(), m[1].str()) << "some images did not load";

  // The screenshot is not blank: a good share of the pixels are not white and there are many
  // colours (text, the plots' lines).
  const std::string shot = profile.File("shot.png");
  const CommandResult s = flapkit_test::Run("timeout 180 " + common +
                                            "--window-size=1100,2400 --screenshot=" +
                                            Quote(shot) + " " + Quote(url));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  Image im;
  ASSERT_TRUE(ReadPng(shot, &im)) << shot;
  EXPECT_EQ(im.width, 1100u);
  EXPECT_EQ(im.height, 2400u);
  size_t ink = 0;
  std::set<unsigned> colours;
  for (size_t k = 0; k + 3 < im.rgba.size(); k += 4) {
    const unsigned r = im.rgba[k], g = im.rgba[k + 1], b = im.rgba[k + 2];
    if (r < 200 || g < 200 || b < 200) ++ink;
    if (colours.size() < 100000) colours.insert((r << 16) | (g << 8) | b);
  }
  const double share = static_cast<double>(ink) / (im.width * im.height);
  EXPECT_GT(share, 0.02) << "the page looks blank";
  EXPECT_GT(colours.size(), 50u);
}

// A short record of the Appendix plant, for the runs below that need a whole pipeline.
class ReportInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const sysid::StateSpace p = AppendixPlant();
    const Eigen::VectorXd u = WhiteNoise(20000, 0.3, 7);
    // A little output noise: on noise-free, detrended data CVA warns of a tie at the cut
    // (subspace.h), and the failing-stage test wants the error line alone on stderr.
    const Eigen::VectorXd y = sysid::Simulate(p, u) + WhiteNoise(20000, 1e-4, 8);
    WriteIoCsv(dir_.File("rec.csv"), u, y, 10000.0);
  }
  std::string Args(const std::string& out) const {
    return "report --data " + Quote(dir_.File("rec.csv")) +
           // 0.5 s: 5000 samples, fewer than the simulation's default PSD segment (8192), which
           // failed the report's last stages before issue 16.
           " --order 4 --reduce 2 --reference-hz 105 --harmonics 1 --seconds 0.5 --out " +
           Quote(out);
  }
  TempDir dir_;
};

TEST_F(ReportInputTest, NonEmptyFolderNeedsForce) {
  const std::string out = dir_.File("out");
  fs::create_directory(out);
  WriteText(out + "/old.txt", "x");
  ExpectOneLineError(RunFlapkit(Args(out)), "--out", {"not empty", "--force"});
  EXPECT_TRUE(fs::exists(out + "/old.txt"));
  // Issue 16: --force deleted foreign files. It replaces only a folder a report wrote (its
  // manifest lists every file in it).
  ExpectOneLineError(RunFlapkit(Args(out) + " --force --quiet"), "--out",
                     {"was not written by flapkit report", ".flapkit-report-manifest"});
  EXPECT_TRUE(fs::exists(out + "/old.txt"));
  // An empty existing folder is fine without --force.
  const std::string empty = dir_.File("empty");
  fs::create_directory(empty);
  ASSERT_EQ(RunFlapkit(Args(empty) + " --quiet").exit_code, 0);
  EXPECT_TRUE(fs::exists(empty + "/index.html"));
  EXPECT_TRUE(fs::exists(empty + "/.flapkit-report-manifest"));
  // A report's folder is replaced with --force ...
  const CommandResult r = RunFlapkit(Args(empty) + " --force --quiet");
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_TRUE(fs::exists(empty + "/index.html"));
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"empty", "out", "rec.csv"}));
  // ... but not once a foreign file is in it (nothing runs: the check comes first).
  WriteText(empty + "/notes.txt", "mine");
  ExpectOneLineError(RunFlapkit(Args(empty) + " --force --quiet"), "--out",
                     {"notes.txt", "did not write"});
  EXPECT_TRUE(fs::exists(empty + "/notes.txt"));
}

// Issue 16: report checks its stages' parameters before the first stage runs.
TEST_F(ReportInputTest, TooShortASimulationIsRefusedBeforeAnyStage) {
  const CommandResult r = RunFlapkit("report --data " + Quote(dir_.File("rec.csv")) +
                                     " --order 4 --reduce 2 --reference-hz 105 --harmonics 1 "
                                     "--seconds 0.001 --out " + Quote(dir_.File("out")));
  ExpectOneLineError(r, "--seconds 0.001 is 10 samples", {"at least 16", "--seconds 0.0016"});
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"rec.csv"}));
}

// Issue 16: --out . --force deleted the working folder's contents, and --out DIR --force the
// record DIR held.
TEST_F(ReportInputTest, OutNeverHoldsAnInputOrTheWorkingFolder) {
  const std::string cd = "cd " + Quote(dir_.path()) + " && " + FlapkitBinary() + " ";
  for (const char* out : {".", "..", "./"}) {
    const CommandResult r = flapkit_test::Run(cd + Args(out) + " --force --quiet");
    ExpectOneLineError(r, "--out", {"working folder"});
  }
  fs::create_directory(dir_.File("sub"));
  WriteText(dir_.File("sub/rec.csv"), "t,u,y\n0,1,2\n");
  const CommandResult r = RunFlapkit("report --data " + Quote(dir_.File("sub/rec.csv")) +
                                     " --order 4 --reduce 2 --reference-hz 105 --harmonics 1 "
                                     "--force --out " + Quote(dir_.File("sub")));
  ExpectOneLineError(r, "--out", {"contains the input", "rec.csv"});
  EXPECT_TRUE(fs::exists(dir_.File("sub/rec.csv")));
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"rec.csv", "sub"}));
}

TEST_F(ReportInputTest, MissingOrUnwritableParentIsRejected) {
  ExpectOneLineError(RunFlapkit(Args(dir_.File("no/such/out"))), "--out", {"does not exist"});
  WriteText(dir_.File("file"), "x");
  ExpectOneLineError(RunFlapkit(Args(dir_.File("file"))), "--out", {"not a folder"});
  if (::geteuid() != 0) {
    const std::string ro = dir_.File("ro");
    ASSERT_EQ(::mkdir(ro.c_str(), 0555), 0);
    ExpectOneLineError(RunFlapkit(Args(ro + "/out")), "--out", {"not writable"});
  }
  EXPECT_EQ(ListFolder(dir_.path()).size(), ::geteuid() != 0 ? 3u : 2u);
}

TEST_F(ReportInputTest, AFailingStageIsNamedAndNothingIsLeftBehind) {
  WriteText(dir_.File("bad.csv"), "t,u,y\n0,1,2\n1e-4,x,3\n");
  const CommandResult r = RunFlapkit("report --data " + Quote(dir_.File("bad.csv")) +
                                     " --order 4 --reduce 2 --reference-hz 105 --harmonics 1 "
                                     "--out " + Quote(dir_.File("out")));
  ExpectOneLineError(r, "report: stage 'identify' failed: ", {"bad.csv", "3"});
  // A stage that fails later is named too (tune: the 2nd harmonic of 4 kHz is above the
  // Nyquist frequency), and the models written by the earlier stages are gone with the
  // temporary folder.
  const CommandResult t = RunFlapkit("report --data " + Quote(dir_.File("rec.csv")) +
                                     " --order 4 --reduce 2 --reference-hz 4000 --harmonics 2 "
                                     "--out " + Quote(dir_.File("out")));
  ExpectOneLineError(t, "report: stage 'tune' failed: ", {});
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"bad.csv", "rec.csv"}));
}

TEST_F(ReportInputTest, BadFlagsExit2) {
  const std::string out = Quote(dir_.File("out"));
  const std::string data = Quote(dir_.File("rec.csv"));
  ExpectOneLineError(RunFlapkit("report --data " + data + " --harmonics 1 --out " + out),
                     "--reference-hz", {"required"});
  ExpectOneLineError(RunFlapkit("report --data " + data + " --reference-hz 105 --out " + out),
                     "--harmonics", {"required"});
  ExpectOneLineError(RunFlapkit("report --data " + data +
                                " --reference-hz 105 --harmonics 1 --order 4 --reduce 4 --out " +
                                out),
                     "--reduce", {"not below"});
  ExpectOneLineError(RunFlapkit("report --data " + data +
                                " --reference-hz 105 --harmonics 1 --reduce 12,x --out " + out),
                     "--reduce", {"12,x"});
  ExpectOneLineError(RunFlapkit("report --reference-hz 105 --harmonics 1 --out " + out),
                     "--data", {"required"});
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"rec.csv"}));
}

}  // namespace
}  // namespace report_cli_test
}  // namespace flapkit_test
