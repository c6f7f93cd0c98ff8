// Issue 15's capabilities at other sample rates (loose end of item 8): the lab-like records of
// scripts/gen_lab_records.py written at 1 kHz (the default) and at 50 kHz (`--fs 50000`: every
// frequency scaled by 50, so that the sampled plant and the records are the same numbers up to
// rounding, and only the time column and the rates differ). At both rates the white record (d)
// is identified at the true order, refined with --refine and order-scanned; each result is held
// to the truth (truth.json, the exact sampled plant) over the same band scaled with the rate,
// and the two rates give the same fits (the discrete-time problem is the same).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace identify_rates_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

constexpr int kTrueOrder = 6;
// The band where record (d) carries the response at 1 kHz (5-200 Hz, as in identify_lab_test.cc),
// and the bound on max |G - G_truth| / max |G_truth| there: identify_lab_test.cc's bound for the
// white record (0.20; measured 0.134 at 1 kHz), also after --refine.
constexpr double kBandLo = 5.0, kBandHi = 200.0;
constexpr double kResponse = 0.20;
// The records at the two rates differ by rounding only (the sweep of phases and the ZOH
// discretisation round differently): the fits agree to far better than this, in points.
constexpr double kSameFit = 1e-6;

class IdentifyRatesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    for (const char* fs : {"1000", "50000"}) {
      const CommandResult r =
          flapkit_test::Run("python3 " + Quote(SourcePath("scripts/gen_lab_records.py")) +
                            " --out " + Quote(dir_->File(fs)) + " --fs " + fs);
      ASSERT_EQ(r.exit_code, 0) << Show(r);
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Path(double fs, const std::string& name) {
    return dir_->File(std::to_string(static_cast<long>(fs)) + "/" + name);
  }
  static TempDir* dir_;
};
TempDir* IdentifyRatesTest::dir_ = nullptr;

struct Result {
  json plain, refined, scan;
};

TEST_F(IdentifyRatesTest, IdentifyRefineAndScanHoldAt1kHzAnd50kHz) {
  Result at[2];
  const double rates[2] = {1000.0, 50000.0};
  for (int i = 0; i < 2; ++i) {
    const double fs = rates[i], scale = fs / 1000.0;
    SCOPED_TRACE(fs);
    const std::string est = Quote(Path(fs, "white_est.csv")),
                      val = Quote(Path(fs, "white_val.csv"));
    const sysid::StateSpace truth = sysid::ReadStateSpace(Path(fs, "truth.json"));
    ASSERT_EQ(truth.sample_rate_hz, fs);
    const std::string common = "identify " + est + " --order 6 --validate " + val + " --json -o ";
    const std::string plain_model = Path(fs, "m6.json"), refined_model = Path(fs, "m6r.json");
    Result& r = at[i];
    r.plain = JsonOutput(RunFlapkit(common + Quote(plain_model)));
    r.refined = JsonOutput(RunFlapkit(common + Quote(refined_model) + " --refine"));
    r.scan = JsonOutput(RunFlapkit("identify " + est + " --order 2:12 --validate " + val +
                                   " --json -o " + Quote(Path(fs, "scan.json"))));
    ASSERT_TRUE(r.plain.is_object() && r.refined.is_object() && r.scan.is_object());
    // The rate is the record's; the models' responses are the truth's over the scaled band.
    for (const std::string& m : {plain_model, refined_model, Path(fs, "scan.json")}) {
      SCOPED_TRACE(m);
      const sysid::StateSpace model = sysid::ReadStateSpace(m);
      EXPECT_EQ(model.order(), kTrueOrder);
      EXPECT_NEAR(model.sample_rate_hz, fs, 1e-9 * fs);
      EXPECT_LT(MaxNormalizedResponseError(model, truth, kBandLo * scale, kBandHi * scale),
                kResponse);
    }
    // --refine does not lower the validation fit; the scan picks the true order.
    EXPECT_GE(r.refined.at("fit_percent").get<double>(), r.plain.at("fit_percent").get<double>());
    EXPECT_TRUE(r.refined.at("refine").is_object());
    EXPECT_EQ(r.scan.at("order").get<int>(), kTrueOrder);
    EXPECT_TRUE(r.refined.at("stable").get<bool>());
  }
  // The same discrete-time problem at both rates: the same fits.
  for (const char* key : {"fit_percent", "fit_percent_x0"}) {
    SCOPED_TRACE(key);
    EXPECT_NEAR(at[0].plain.at(key).get<double>(), at[1].plain.at(key).get<double>(), kSameFit);
    EXPECT_NEAR(at[0].refined.at(key).get<double>(), at[1].refined.at(key).get<double>(), kSameFit);
    EXPECT_NEAR(at[0].scan.at(key).get<double>(), at[1].scan.at(key).get<double>(), kSameFit);
  }
}

}  // namespace
}  // namespace identify_rates_test
}  // namespace flapkit_test
