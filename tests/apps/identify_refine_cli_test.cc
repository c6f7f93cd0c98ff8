// `flapkit identify --refine [--noise-model] [--refine-iterations N]` (issue 15, item 3) on the
// synthetic lab-like records of scripts/gen_lab_records.py, whose truth is known (a lightly
// damped 6-state plant; see tests/apps/identify_lab_test.cc for the cases).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/csv.h"
#include "sysid/state_space.h"
#include "sysid/validation.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace identify_refine_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

// `gain`: how far --refine must raise the validation fit (from zero state) at order 6, in
// points: 0.3 on the low-pass record (b) and the short white one (d), where the subspace estimate
// is furthest from the truth's own fit; not lowered (0) on the sweep and the multisine, where it
// is already within 0.1 point of it. Measured, fit without -> with --refine (the truth's fit):
//   sweep      96.580 -> 96.601  (96.67)
//   lowpass    96.306 -> 96.780  (96.81)
//   multisine  77.561 -> 77.714  (77.66; steady state: the zero-state fit charges the transient)
//   white      69.425 -> 69.901  (70.00)
struct Case {
  const char* name;
  double gain;
};
const Case kCases[] = {{"sweep", 0.0}, {"lowpass", 0.3}, {"multisine", 0.0}, {"white", 0.3}};

class IdentifyRefineCliTest : public flapkit_test::LabRecordsTest {
 protected:
  static std::string Est(const std::string& c) { return Path(c + "_est.csv"); }
  static std::string Val(const std::string& c) { return Path(c + "_val.csv"); }
};

// --refine raises the validation fit on the low-pass record (b) and the short white record at
// 10 dB (d) and lowers it on none; its cost on the estimation record never increases; the JSON
// and the model's provenance report it.
TEST_F(IdentifyRefineCliTest, RefineRaisesTheValidationFitAndLowersItOnNone) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const std::string common = "identify " + Quote(Est(c.name)) + " --order 6 --validate " +
                               Quote(Val(c.name)) + " --json";
    const json plain = JsonOutput(RunFlapkit(common));
    const std::string model = Path(std::string(c.name) + "_refined.json");
    const json refined = JsonOutput(RunFlapkit(common + " --refine -o " + Quote(model)));
    ASSERT_TRUE(plain.is_object() && refined.is_object());
    EXPECT_TRUE(plain.at("refine").is_null());
    const json& rf = refined.at("refine");
    ASSERT_TRUE(rf.is_object()) << refined.dump();
    const double before = plain.at("fit_percent").get<double>();
    const double after = refined.at("fit_percent").get<double>();
    EXPECT_GT(after, before + c.gain) << "before " << before << ", after " << after;
    EXPECT_LE(rf.at("cost_after").get<double>(), rf.at("cost_before").get<double>());
    EXPECT_GE(rf.at("fit_percent_after").get<double>(), rf.at("fit_percent_before").get<double>());
    EXPECT_EQ(rf.at("criterion"), "simulation");
    EXPECT_GE(rf.at("iterations").get<int>(), 1);
    EXPECT_GE(rf.at("seconds").get<double>(), 0.0);
    EXPECT_TRUE(rf.at("K").is_null());
    EXPECT_TRUE(refined.at("stable").get<bool>());
    // Provenance records the refinement.
    const sysid::StateSpace m = sysid::ReadStateSpace(model);
    ASSERT_TRUE(m.provenance.contains("refine"));
    EXPECT_EQ(m.provenance.at("refine").at("iterations"), rf.at("iterations"));
    EXPECT_EQ(m.provenance.at("refine").at("cost_after"), rf.at("cost_after"));
    EXPECT_EQ(m.provenance.at("refine").at("max_iterations"), 20);
  }
}

// --noise-model: a Kalman gain of the model's order with a stable predictor, one-step prediction
// errors no larger than the simulation errors of output error; the summary says so.
TEST_F(IdentifyRefineCliTest, NoiseModelGivesAStablePredictor) {
  const std::string common = "identify " + Quote(Est("white")) + " --order 6 --json --refine";
  const json oe = JsonOutput(RunFlapkit(common));
  const json pe = JsonOutput(RunFlapkit(common + " --noise-model"));
  ASSERT_TRUE(oe.is_object() && pe.is_object());
  const json& r = pe.at("refine");
  EXPECT_EQ(r.at("criterion"), "prediction");
  ASSERT_TRUE(r.at("K").is_array());
  EXPECT_EQ(r.at("K").size(), 6u);
  EXPECT_LT(r.at("predictor_max_pole_radius").get<double>(), 1.0);
  EXPECT_LE(r.at("cost_after").get<double>(), oe.at("refine").at("cost_after").get<double>());
  const CommandResult text =
      RunFlapkit("identify " + Quote(Est("white")) + " --order 6 --refine --noise-model");
  EXPECT_EQ(text.exit_code, 0) << Show(text);
  EXPECT_NE(text.out.find("refined (one-step prediction error, with a noise model K)"),
            std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("predictor A - K C: largest pole radius"), std::string::npos);
}

// Bad values and combinations: exit 2, one line naming the flag and the fix, no model file.
TEST_F(IdentifyRefineCliTest, BadRefineFlagsAreOneLineErrors) {
  const std::string base = "identify " + Quote(Est("sweep")) + " --order 6 ";
  const std::string out = Path("never.json");
  ExpectOneLineError(RunFlapkit(base + "--noise-model -o " + Quote(out)),
                     "--noise-model is a kind of refinement", {"--refine --noise-model"});
  ExpectOneLineError(RunFlapkit(base + "--refine-iterations 5 -o " + Quote(out)),
                     "--refine-iterations 5 counts the iterations of --refine", {"--refine"});
  for (const std::string bad : {"0", "-3", "2.5", "abc", "10001", "1e3"}) {
    SCOPED_TRACE(bad);
    ExpectOneLineError(
        RunFlapkit(base + "--refine --refine-iterations " + bad + " -o " + Quote(out)),
        "--refine-iterations is '" + bad + "': give a whole number from 1 to 10000", {});
  }
  EXPECT_TRUE(ReadBytes(out).empty());
  // A good count is used.
  const json j = JsonOutput(RunFlapkit(base + "--refine --refine-iterations 2 --json"));
  ASSERT_TRUE(j.is_object());
  EXPECT_LE(j.at("refine").at("iterations").get<int>(), 2);
  EXPECT_EQ(j.at("refine").at("max_iterations"), 2);
}

}  // namespace
}  // namespace identify_refine_cli_test
}  // namespace flapkit_test
