// End-to-end tests of `flapkit compare` (docs/cli.md, "Extensions: compare"): two models'
// responses side by side, the relative error |G_A - G_B| / |G_B| per frequency, its largest value
// on the grid and over a --band, the CSV columns and every bad input with exit 2, one stderr line
// and nothing written. References: a model compared with itself (error exactly 0), with a copy
// whose gain is scaled by hand (a known constant error), and an independent evaluation of the
// error with sysid::FrequencyEvaluator on the documented grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/frequency_response.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace compare_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

// Scaling C and D by k scales G by k: |G - k G| / |k G| = |1 - k| / |k| at every frequency.
constexpr double kGain = 1.1;
// Rounding of two evaluations of G and of one subtraction: a few ulps of |G| relative to |G|.
constexpr double kRoundTol = 1e-13;

class CompareCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    plant_ = AppendixPlant();
    sysid::WriteStateSpace(plant_, File("plant.json"));
    scaled_ = plant_;
    scaled_.C *= kGain;
    scaled_.D *= kGain;
    sysid::WriteStateSpace(scaled_, File("scaled.json"));
  }
  std::string File(const std::string& name) const { return dir_.File(name); }
  json CompareJson(const std::string& args) {
    const CommandResult r = RunFlapkit("compare " + args + " --json");
    EXPECT_EQ(r.err, "") << Show(r);
    return JsonOutput(r);
  }
  // Bad input: exit 2, one line naming `needle`, and no --csv file created in a fresh folder.
  void ExpectRejected(const std::string& args, const std::string& needle) {
    SCOPED_TRACE("compare " + args);
    TempDir out;
    const CommandResult r = RunFlapkit("compare " + args + " --csv " + Quote(out.File("c.csv")));
    ExpectOneLineError(r, 2, needle);
    EXPECT_EQ(ListFolder(out.path()), std::vector<std::string>{}) << "a file was written";
  }
  TempDir dir_;
  sysid::StateSpace plant_, scaled_;
};

TEST_F(CompareCliTest, ModelWithItselfHasZeroError) {
  const std::string csv = File("self.csv");
  const json j = CompareJson(Quote(File("plant.json")) + " " + Quote(File("plant.json")) +
                             " --csv " + Quote(csv));
  EXPECT_EQ(j.at("max_relative_error").get<double>(), 0.0);
  EXPECT_EQ(j.at("max_abs_error").get<double>(), 0.0);
  EXPECT_EQ(j.at("rms_relative_error").get<double>(), 0.0);
  EXPECT_EQ(j.at("band"), nullptr);
  EXPECT_EQ(j.at("band_hz"), nullptr);
  EXPECT_EQ(j.at("model_a").at("kind"), "dense");
  EXPECT_EQ(j.at("model_a").at("order"), 4);
  EXPECT_EQ(j.at("sample_rate_hz").get<double>(), 10000.0);
  // The grid defaults of `bode`: fs/10^4 to Nyquist, 1000 points.
  EXPECT_EQ(j.at("from_hz").get<double>(), 1.0);
  EXPECT_EQ(j.at("to_hz").get<double>(), 5000.0);
  EXPECT_EQ(j.at("points"), 1000);
  EXPECT_EQ(j.at("csv"), csv);

  const CsvTable t = ReadCsv(csv);
  ASSERT_TRUE(t.ok);
  EXPECT_EQ(t.header,
            (std::vector<std::string>{"hz", "magnitude_db_a", "phase_deg_a", "magnitude_db_b",
                                      "phase_deg_b", "relative_error"}));
  ASSERT_EQ(t.rows(), 1000u);
  for (size_t k = 0; k < t.rows(); ++k) {
    EXPECT_EQ(t.Column("relative_error")[k], 0.0) << k;
    EXPECT_EQ(t.Column("magnitude_db_a")[k], t.Column("magnitude_db_b")[k]) << k;
    EXPECT_EQ(t.Column("phase_deg_a")[k], t.Column("phase_deg_b")[k]) << k;
  }
}

TEST_F(CompareCliTest, ScaledGainGivesTheKnownRelativeError) {
  const std::string csv = File("scaled.csv");
  // B is the reference: |G - 1.1 G| / |1.1 G| = 0.1 / 1.1 = 1/11.
  const json j = CompareJson(Quote(File("plant.json")) + " " + Quote(File("scaled.json")) +
                             " --points 300 --csv " + Quote(csv));
  const double expected = std::abs(1.0 - kGain) / kGain;
  EXPECT_NEAR(j.at("max_relative_error").get<double>(), expected, kRoundTol);
  EXPECT_NEAR(j.at("rms_relative_error").get<double>(), expected, kRoundTol);
  const CsvTable t = ReadCsv(csv);
  ASSERT_TRUE(t.ok);
  ASSERT_EQ(t.rows(), 300u);
  const std::vector<double> grid = sysid::LogGrid(1.0, 5000.0, 300);
  double max_abs = 0;
  for (size_t k = 0; k < t.rows(); ++k) {
    EXPECT_NEAR(t.Column("relative_error")[k], expected, kRoundTol) << k;
    EXPECT_NEAR(t.Column("magnitude_db_b")[k] - t.Column("magnitude_db_a")[k],
                20 * std::log10(kGain), 1e-11)
        << k;
    EXPECT_NEAR(t.Column("phase_deg_b")[k], t.Column("phase_deg_a")[k], 1e-9) << k;
    EXPECT_EQ(t.Column("hz")[k], grid[k]) << k;  // the documented grid, round-trip precision
    max_abs = std::max(max_abs, (kGain - 1.0) * std::abs(plant_.Evaluate(grid[k])));
  }
  // The absolute error is 0.1 |G|: largest at the resonance peak.
  EXPECT_NEAR(j.at("max_abs_error").get<double>(), max_abs, 1e-12 * max_abs);
  // The other way round, A is the reference: |1.1 G - G| / |G| = 0.1.
  const json k = CompareJson(Quote(File("scaled.json")) + " " + Quote(File("plant.json")));
  EXPECT_NEAR(k.at("max_relative_error").get<double>(), kGain - 1.0, kRoundTol);
}

TEST_F(CompareCliTest, CsvColumnsAreTheBodeResponse) {
  const std::string cmp = File("c.csv"), bode = File("b.csv");
  const std::string grid = " --from 10 --to 2000 --points 200";
  ASSERT_EQ(RunFlapkit("compare " + Quote(File("plant.json")) + " " + Quote(File("scaled.json")) +
                       grid + " --csv " + Quote(cmp))
                .exit_code,
            0);
  ASSERT_EQ(
      RunFlapkit("bode " + Quote(File("scaled.json")) + grid + " --csv " + Quote(bode)).exit_code,
      0);
  const CsvTable c = ReadCsv(cmp), b = ReadCsv(bode);
  ASSERT_TRUE(c.ok && b.ok);
  ASSERT_EQ(c.rows(), b.rows());
  for (size_t k = 0; k < c.rows(); ++k) {
    EXPECT_EQ(c.Column("hz")[k], b.Column("hz")[k]);
    EXPECT_NEAR(c.Column("magnitude_db_b")[k], b.Column("magnitude_db")[k], 1e-12) << k;
    EXPECT_NEAR(c.Column("phase_deg_b")[k], b.Column("phase_deg")[k], 1e-10) << k;
  }
}

TEST_F(CompareCliTest, BandRestrictsTheWorstError) {
  // A = the plant with D raised by delta: G_A - G_B = delta, so e(f) = delta / |G_B(f)|, which
  // grows where |G| falls off (above the resonance): the band's worst is below the grid's.
  constexpr double kDelta = 0.01;
  sysid::StateSpace offset = plant_;
  offset.D += kDelta;
  sysid::WriteStateSpace(offset, File("offset.json"));
  const json j = CompareJson(Quote(File("offset.json")) + " " + Quote(File("plant.json")) +
                             " --band 50:500 --points 400");
  ASSERT_TRUE(j.at("band").is_object()) << j.dump();
  EXPECT_EQ(j.at("band_hz"), json({50.0, 500.0}));
  EXPECT_EQ(j.at("band").at("points"), 400);
  // Independent evaluation on the documented band grid.
  const sysid::FrequencyEvaluator ev(plant_);
  double worst = 0, worst_hz = 0, worst_all = 0;
  for (double f : sysid::LogGrid(50.0, 500.0, 400)) {
    const double e = kDelta / std::abs(ev.AtHz(f));
    if (e > worst) {
      worst = e;
      worst_hz = f;
    }
  }
  for (double f : sysid::LogGrid(1.0, 5000.0, 400)) {
    worst_all = std::max(worst_all, kDelta / std::abs(ev.AtHz(f)));
  }
  const json& band = j.at("band");
  EXPECT_NEAR(band.at("max_relative_error").get<double>(), worst, 1e-10 * worst);
  EXPECT_EQ(band.at("max_relative_error_hz").get<double>(), worst_hz);
  EXPECT_NEAR(band.at("max_abs_error").get<double>(), kDelta, 1e-15);
  EXPECT_NEAR(j.at("max_relative_error").get<double>(), worst_all, 1e-10 * worst_all);
  EXPECT_LT(band.at("max_relative_error").get<double>(),
            0.5 * j.at("max_relative_error").get<double>());

  const CommandResult text = RunFlapkit("compare " + Quote(File("offset.json")) + " " +
                                        Quote(File("plant.json")) + " --band 50:500");
  ASSERT_EQ(text.exit_code, 0) << Show(text);
  for (const char* w : {"largest relative error", "largest absolute error", "band 50 to 500 Hz",
                        "|A-B|/|B|", "(the reference)"}) {
    EXPECT_NE(text.out.find(w), std::string::npos) << w << "\n" << Show(text);
  }
}

TEST_F(CompareCliTest, HelpListsTheCommandBetweenBodeAndMargins) {
  const CommandResult overview = RunFlapkit("help");
  ASSERT_EQ(overview.exit_code, 0) << Show(overview);
  const size_t bode = overview.out.find("bode"), compare = overview.out.find("compare"),
               margins = overview.out.find("margins");
  ASSERT_NE(compare, std::string::npos) << Show(overview);
  EXPECT_LT(bode, compare);
  EXPECT_LT(compare, margins);
  const CommandResult help = RunFlapkit("help compare");
  EXPECT_EQ(help.exit_code, 0) << Show(help);
  for (const char* flag : {"--band", "--from", "--to", "--points", "--fs", "--csv", "--json"}) {
    EXPECT_NE(help.out.find(flag), std::string::npos) << flag << "\n" << Show(help);
  }
}

TEST_F(CompareCliTest, RejectsBadInput) {
  const std::string a = Quote(File("plant.json")), b = Quote(File("scaled.json"));
  sysid::StateSpace other_rate = plant_;
  other_rate.sample_rate_hz = 8000;
  sysid::WriteStateSpace(other_rate, File("8k.json"));
  ExpectRejected(a + " " + Quote(File("8k.json")), "same sample rate");
  ExpectRejected(a + " " + b + " --fs 10000", "--fs applies to mtx:PREFIX models only");
  ExpectRejected(a + " mtx:" + Quote(File("beam")), "needs --fs");
  ExpectRejected(a + " " + b + " --band 500:50", "0 < LO < HI");
  ExpectRejected(a + " " + b + " --band 50", "give LO:HI in Hz");
  ExpectRejected(a + " " + b + " --band 50:6000", "Nyquist");
  ExpectRejected(a + " " + b + " --to 6000", "above the Nyquist frequency 5000 Hz");
  ExpectRejected(a + " " + b + " --from 100 --to 50", "must be below --to");
  ExpectRejected(a + " " + b + " --points 1", "--points is '1'");
  ExpectRejected(a + " " + Quote(File("missing.json")), "cannot read");
  WriteText(File("bad.json"), "{\"format\": \"flapkit.statespace/1\",\n");
  ExpectRejected(a + " " + Quote(File("bad.json")), File("bad.json") + ":");
  ExpectRejected(a, "model_b");
  // An existing CSV stays as it was.
  WriteText(File("keep.csv"), "keep me");
  const CommandResult r = RunFlapkit("compare " + a + " " + Quote(File("8k.json")) + " --csv " +
                                     Quote(File("keep.csv")));
  ExpectOneLineError(r, 2, "same sample rate");
  EXPECT_EQ(ReadBytes(File("keep.csv")), "keep me");
}

}  // namespace
}  // namespace compare_cli_test
}  // namespace flapkit_test
