// `flapkit identify --order MIN:MAX` (issue 15, item 5): an order scan from one projection, one
// table, the best order written. The truth: record (d) of scripts/gen_lab_records.py, 1,000
// samples of white noise through a known 6-state plant at 10 dB SNR, with an independent
// validation record; a second realisation (--seed 1) checks that the choice is not one
// record's luck.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace identify_scan_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

// The truth plant of scripts/gen_lab_records.py has 6 states (three modes).
constexpr int kTrueOrder = 6;
// The scan's models and a direct run of the same order and horizon are the same computation
// (one projection, then the same per-order fit): equal to rounding.
constexpr double kSameModel = 1e-12;

class IdentifyScanTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    for (int seed : {0, 1}) {
      ASSERT_NO_FATAL_FAILURE(GenerateLabRecords(dir_->File("seed" + std::to_string(seed)),
                                                 " --seed " + std::to_string(seed)));
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Path(int seed, const std::string& name) {
    return dir_->File("seed" + std::to_string(seed) + "/" + name);
  }
  static std::string Out(const std::string& name) { return dir_->File(name); }

  static TempDir* dir_;
};
TempDir* IdentifyScanTest::dir_ = nullptr;

// With --validate the scan takes the lowest order within this many points of the best
// validation fit (docs/cli.md, "Order scans").
constexpr double kFitTolerance = 0.5;

// The table has one row per order, in order; the chosen row is the one the documented rule
// picks and the top-level results are its own.
void CheckTable(const json& j, int lo, int hi, bool by_validation) {
  const json& rows = j.at("order_scan");
  ASSERT_EQ(rows.size(), static_cast<size_t>(hi - lo + 1));
  size_t best = 0;
  for (size_t k = 0; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k].at("order").get<int>(), lo + static_cast<int>(k));
    EXPECT_LE(rows[k].at("fit_percent").get<double>(), 100.0);
    EXPECT_TRUE(rows[k].at("stable").is_boolean());
    EXPECT_GE(rows[k].at("reflected_poles").get<int>(), 0);
    const bool better = by_validation
                            ? rows[k].at("fit_percent_x0").get<double>() >
                                  rows[best].at("fit_percent_x0").get<double>()
                            : rows[k].at("mdl").get<double>() < rows[best].at("mdl").get<double>();
    if (better) best = k;
  }
  if (by_validation) {
    const double top = rows[best].at("fit_percent_x0").get<double>();
    for (size_t k = 0; k < rows.size(); ++k) {
      if (rows[k].at("fit_percent_x0").get<double>() >= top - kFitTolerance) {
        best = k;
        break;
      }
    }
  }
  EXPECT_EQ(j.at("order").get<int>(), rows[best].at("order").get<int>());
  EXPECT_EQ(j.at("fit_percent").get<double>(), rows[best].at("fit_percent").get<double>());
  EXPECT_EQ(j.at("order_chosen_by").get<std::string>(), by_validation ? "fit_percent_x0" : "mdl");
}

// The scan picks the true order on record (d), by validation fit with --validate and by MDL
// without, on two realisations (seeds 0 and 1) and with the estimation and validation records
// swapped: eight choices, all 6. (Measured 2026-12-17, docs/identification.md "Order scans":
// over seeds 0-9, each also swapped, both rules picked 6 on all 20.)
TEST_F(IdentifyScanTest, PicksTheTrueOrderOnTheWhiteNoiseRecord) {
  for (int seed : {0, 1}) {
    for (bool swap : {false, true}) {
      const std::string est = Path(seed, swap ? "white_val.csv" : "white_est.csv");
      const std::string val = Path(seed, swap ? "white_est.csv" : "white_val.csv");
      SCOPED_TRACE(est);
      const json by_fit = JsonOutput(RunFlapkit(
          "identify " + Quote(est) + " --order 2:12 --validate " + Quote(val) + " --json"));
      ASSERT_TRUE(by_fit.is_object());
      CheckTable(by_fit, 2, 12, true);
      EXPECT_EQ(by_fit.at("order").get<int>(), kTrueOrder);
      const json by_mdl = JsonOutput(RunFlapkit("identify " + Quote(est) + " --order 2:12 --json"));
      ASSERT_TRUE(by_mdl.is_object());
      CheckTable(by_mdl, 2, 12, false);
      EXPECT_EQ(by_mdl.at("order").get<int>(), kTrueOrder);
    }
  }
}

// The written model is the one a direct run of that order gives (same horizon: 30 for every
// order up to 24 on this record), compared by frequency response; the model file records the
// scan.
TEST_F(IdentifyScanTest, ChosenModelEqualsADirectRunOfItsOrder) {
  const std::string est = Path(0, "white_est.csv"), val = Path(0, "white_val.csv");
  const CommandResult scan = RunFlapkit("identify " + Quote(est) + " --order 2:12 --validate " +
                                        Quote(val) + " -o " + Quote(Out("scan.json")));
  ASSERT_EQ(scan.exit_code, 0) << Show(scan);
  const CommandResult direct = RunFlapkit("identify " + Quote(est) + " --order 6 --validate " +
                                          Quote(val) + " -o " + Quote(Out("direct.json")));
  ASSERT_EQ(direct.exit_code, 0) << Show(direct);
  const sysid::StateSpace a = sysid::ReadStateSpace(Out("scan.json"));
  const sysid::StateSpace b = sysid::ReadStateSpace(Out("direct.json"));
  ASSERT_EQ(a.order(), kTrueOrder);
  EXPECT_LT(MaxNormalizedResponseError(a, b, 1.0, 499.0), kSameModel);
  EXPECT_EQ(a.provenance.at("order_scan").get<std::string>(), "2:12");
  EXPECT_EQ(a.provenance.at("horizon").get<int>(), b.provenance.at("horizon").get<int>());
  // The text summary: a header, one line per order, the chosen order marked once.
  const std::vector<std::string> lines = SplitLines(scan.out);
  int rows = 0, marked = 0;
  for (const std::string& l : lines) {
    if (l.rfind("  ", 0) == 0 && l.find("failed") == std::string::npos &&
        (l.find(" yes ") != std::string::npos || l.find(" no ") != std::string::npos)) {
      ++rows;
    }
    if (l.find("<- chosen") != std::string::npos) {
      ++marked;
      EXPECT_EQ(l.rfind("      6 ", 0), 0u) << l;
    }
  }
  EXPECT_EQ(rows, 11) << scan.out;
  EXPECT_EQ(marked, 1) << scan.out;
  EXPECT_NE(scan.out.find("chosen: order 6, the lowest order within 0.5 points of the largest "
                          "fit_percent_x0 on the validation record"),
            std::string::npos)
      << scan.out;
}

// A scan of one order is that order.
TEST_F(IdentifyScanTest, ScanOfOneOrder) {
  const json j =
      JsonOutput(RunFlapkit("identify " + Quote(Path(0, "white_est.csv")) + " --order 4:4 --json"));
  ASSERT_TRUE(j.is_object());
  CheckTable(j, 4, 4, false);
  EXPECT_EQ(j.at("order").get<int>(), 4);
}

// Bad ranges: exit 2, one line naming the value and the fix, nothing written.
TEST_F(IdentifyScanTest, BadRangesAreUsageErrors) {
  const std::string est = Quote(Path(0, "white_est.csv"));
  const std::string out = Out("bad.json");
  struct Bad {
    const char* args;
    const char* needle;
  };
  const Bad bad[] = {
      {"--order 2:", "--order is '2:': a scan is MIN:MAX with two whole numbers"},
      {"--order :5", "--order is ':5': a scan is MIN:MAX with two whole numbers"},
      {"--order a:b", "--order is 'a:b': a scan is MIN:MAX with two whole numbers"},
      {"--order 2:4:6", "--order is '2:4:6': a scan is MIN:MAX"},
      {"--order 5:3", "--order is '5:3': MIN exceeds MAX (give --order 3:5)"},
      {"--order 0:4", "--order is '0:4': orders start at 1"},
      {"--order 2:2000", "--order is '2:2000': the largest order is 1000"},
      {"--order 2:4 --method arx", "--order 2:4 (an order scan) is for the subspace methods"},
      {"--order 2:12 --horizon 10", "horizon 10 must exceed the order 12"},
  };
  for (const Bad& b : bad) {
    SCOPED_TRACE(b.args);
    const CommandResult r = RunFlapkit("identify " + est + " " + b.args + " -o " + Quote(out));
    ExpectOneLineError(r, 2, b.needle);
    EXPECT_TRUE(ReadBytes(out).empty());
  }
}

}  // namespace
}  // namespace identify_scan_test
}  // namespace flapkit_test

// Issue 15's capabilities at other sample rates (loose end of item 8): the lab-like records of
// scripts/gen_lab_records.py written at 1 kHz (the default) and at 50 kHz (`--fs 50000`: every
// frequency scaled by 50, so that the sampled plant and the records are the same numbers up to
// rounding, and only the time column and the rates differ). At both rates the white record (d)
// is identified at the true order, refined with --refine and order-scanned; each result is held
// to the truth (truth.json, the exact sampled plant) over the same band scaled with the rate,
// and the two rates give the same fits (the discrete-time problem is the same).
namespace flapkit_test {
namespace identify_scan_test {
namespace rates {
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
      ASSERT_NO_FATAL_FAILURE(GenerateLabRecords(dir_->File(fs), std::string(" --fs ") + fs));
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
}  // namespace rates
}  // namespace identify_scan_test
}  // namespace flapkit_test
