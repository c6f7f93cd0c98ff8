// Direct tests of the report's typed run (apps/flapkit/report.h: ReportOptions with Validate(),
// RunReport returning a ReportOutcome, ReportHtml, ReportJson): the Outcome carries every stage's
// typed Outcome, the page is rendered from it alone (and shows its numbers), the stages' numbers
// agree with independent references (the synthetic record's truth, the balanced-truncation
// bound, the analysis recomputed from the files written), and a failing stage is named with the
// message its command gives. The command line is tested end to end in report_cli_test.cc.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "afc/config.h"
#include "afc/tune.h"
#include "flapkit/analyze.h"
#include "flapkit/common.h"
#include "flapkit/report.h"
#include "sysid/state_space.h"
#include "tests/apps/typed_runs.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace report_pipeline_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;

// The message of the exception `f()` throws, with whether it was a UsageError (exit 2).
template <typename F>
std::string ErrorOf(F&& f, bool* usage) {
  try {
    f();
  } catch (const flapkit::UsageError& e) {
    *usage = true;
    return e.what();
  } catch (const std::exception& e) {
    *usage = false;
    return e.what();
  }
  ADD_FAILURE() << "did not throw";
  return "";
}

// A record of the Appendix plant (4 states, 10 kHz) driven by white noise, with a little output
// noise (on noise-free, detrended data CVA warns of a tie at the cut), as in report_cli_test.cc;
// the report runs at order 4 with one reduced order 2, one harmonic of 105 Hz, 0.5 s.
class ReportPipelineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Eigen::VectorXd u = WhiteNoise(20000, 0.3, 7);
    const Eigen::VectorXd y = sysid::Simulate(plant_, u) + WhiteNoise(20000, 1e-4, 8);
    WriteIoCsv(dir_.File("rec.csv"), u, y, 10000.0);
    options_.data = dir_.File("rec.csv");
    options_.order = 4;
    options_.reduce = "2";
    options_.reference_hz = 105;
    options_.harmonics = 1;
    options_.seconds = 0.5;
    options_.out = dir_.File("out");
    options_.quiet = true;
  }

  TempDir dir_;
  const sysid::StateSpace plant_ = AppendixPlant();
  flapkit::ReportOptions options_;
};

TEST_F(ReportPipelineTest, OutcomeHoldsEveryStageAndThePageShowsIt) {
  const flapkit::ReportOutcome r = flapkit::RunReport(options_);
  const std::string out = fs::path(dir_.File("out")).lexically_normal().string();
  EXPECT_EQ(r.out, out);
  EXPECT_EQ(r.index, out + "/index.html");
  EXPECT_EQ(r.orders, std::vector<int>{2});
  // The stages in the order they ran (the page's timing table).
  std::vector<std::string> names;
  for (const auto& [name, s] : r.stage_seconds) {
    names.push_back(name);
    EXPECT_GE(s, 0.0) << name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"identify", "reduce to 2", "bode", "bode 2", "tune",
                                             "analyze", "analyze on 2", "simulate",
                                             "simulate model-based 2"}));
  EXPECT_FALSE(r.lift.has_value());
  EXPECT_FALSE(r.fly.has_value());

  // identify: the record is the Appendix plant's output (plus 1e-4 noise): a 4th-order model
  // with the plant's response and a fit near 100 %; the model file beside the page is it.
  const flapkit::IdentifyOutcome& id = r.identify;
  EXPECT_EQ(id.order, 4);
  EXPECT_GT(id.report.fit(), 99.0);
  EXPECT_LT(MaxNormalizedResponseError(id.model, plant_, 1.0, 4999.0), 1e-2);
  EXPECT_EQ(sysid::ReadStateSpace(out + "/model_4.json").A, id.model.A);

  // reduce: 2 states, and the bound ||G - G_r||_inf <= 2 (sigma_3 + sigma_4) of balanced
  // truncation (Enns; Glover 1984) from the Outcome's own Hankel singular values.
  ASSERT_EQ(r.reductions.size(), 1u);
  const sysid::ReduceResult& red = r.reductions[0].dense;
  EXPECT_EQ(red.model.order(), 2);
  ASSERT_EQ(red.hankel_singular_values.size(), 4);
  const Eigen::VectorXd& hsv = red.hankel_singular_values;
  EXPECT_NEAR(red.error_bound, 2 * (hsv(2) + hsv(3)), 1e-12 * hsv(0));
  ASSERT_EQ(r.bodes.size(), 1u);

  // analyze: the margins are those of the files written, analyzed again here.
  flapkit::AnalyzeOptions ao;
  ao.plant = out + "/model_4.json";
  ao.afc = out + "/controller.json";
  const flapkit::AnalyzeOutcome again = flapkit::RunAnalyze(ao);
  const sysid::Margins& m = r.analysis.analysis.margins;
  ASSERT_TRUE(m.gain_margin_db.has_value());
  ASSERT_TRUE(m.phase_margin_deg.has_value());
  EXPECT_EQ(*m.gain_margin_db, *again.analysis.margins.gain_margin_db);
  EXPECT_EQ(*m.phase_margin_deg, *again.analysis.margins.phase_margin_deg);
  // tune's constraints (defaults GM >= 6 dB, PM >= 45 deg) hold on the model it was tuned on.
  EXPECT_GE(*m.gain_margin_db, 6.0);
  EXPECT_GE(*m.phase_margin_deg, 45.0);

  // The model-based controller is the tuned one in the scheme of Fig. 6, without predictions.
  const afc::AfcConfig mb = afc::ReadAfcConfig(out + "/controller_model_based.json");
  EXPECT_EQ(mb.scheme, afc::Scheme::kModelBased);
  EXPECT_TRUE(mb.predicted.is_null());
  ASSERT_EQ(mb.harmonics.size(), r.tune.config.harmonics.size());
  EXPECT_EQ(mb.harmonics[0].gamma, r.tune.config.harmonics[0].gamma);
  EXPECT_EQ(mb.harmonics[0].phi_rad, r.tune.config.harmonics[0].phi_rad);
  ASSERT_EQ(r.simulations_model_based.size(), 1u);
  EXPECT_EQ(r.simulations_model_based[0].config.scheme, afc::Scheme::kModelBased);

  // The page is rendered from the Outcome alone (and the figures beside it), and shows its
  // numbers: the fit, the margins, the error bound.
  const std::string page = ReadBytes(r.index);
  EXPECT_EQ(flapkit::ReportHtml(r, r.out), page);
  for (const std::string& cell :
       {Fmt(id.report.fit(), 5), Fmt(*m.gain_margin_db, 4), Fmt(*m.phase_margin_deg, 4),
        Fmt(red.error_bound, 4), Fmt(r.simulation.result.rms_error, 5)}) {
    EXPECT_NE(page.find("<td>" + cell + "</td>"), std::string::npos) << cell;
  }
  // The --json summary is the Outcome's numbers.
  const nlohmann::json j = flapkit::ReportJson(r);
  EXPECT_EQ(j.at("index"), r.index);
  EXPECT_EQ(j.at("fit_percent").get<double>(), id.report.fit());
  EXPECT_EQ(j.at("gain_margin_db").get<double>(), *m.gain_margin_db);
  EXPECT_EQ(j.at("stage_seconds").size(), names.size());
  EXPECT_EQ(flapkit::ReportText(r).rfind("wrote " + r.index + " (", 0), 0u);
}

// A stage that fails is named, its exit code kept, and nothing is left behind: tune refuses the
// 2nd harmonic of 4 kHz, 8 kHz, above the Nyquist frequency 5 kHz of the 10 kHz record.
TEST_F(ReportPipelineTest, AFailingStageIsNamedAndNothingIsLeftBehind) {
  options_.reference_hz = 4000;
  options_.harmonics = 2;
  bool usage = false;
  const std::string e = ErrorOf([&] { flapkit::RunReport(options_); }, &usage);
  EXPECT_TRUE(usage) << e;
  EXPECT_EQ(e.rfind("report: stage 'tune' failed: ", 0), 0u) << e;
  EXPECT_NE(e.find("8000 Hz"), std::string::npos) << e;
  EXPECT_NE(e.find("Nyquist (5000 Hz)"), std::string::npos) << e;
  EXPECT_EQ(ListFolder(dir_.path()), std::vector<std::string>{"rec.csv"});

  // A record that does not read fails as the identify stage, before any folder is made.
  WriteText(dir_.File("bad.csv"), "t,u,y\n0,1,2\n1e-4,x,3\n");
  options_.data = dir_.File("bad.csv");
  const std::string b = ErrorOf([&] { flapkit::RunReport(options_); }, &usage);
  EXPECT_TRUE(usage) << b;
  EXPECT_EQ(b.rfind("report: stage 'identify' failed: " + dir_.File("bad.csv") + ":3:", 0), 0u)
      << b;
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"bad.csv", "rec.csv"}));
}

// The flags passed on to tune are read as tune's own parser reads them, and a value tune's
// parser refuses is refused with tune's message, named as the tune stage's failure.
TEST_F(ReportPipelineTest, TuneFlagsAreReadAsTuneReadsThem) {
  options_.min_gm_db = "7.5";
  options_.notch_half_width_hz = "0.25";
  options_.max_notch_db = "none";
  const flapkit::TuneOptions t = options_.TuneStageOptions("p.json", "c.json", "c.h");
  EXPECT_EQ(t.plants, std::vector<std::string>{"p.json"});
  EXPECT_EQ(*t.reference_hz, 105.0);
  EXPECT_EQ(*t.harmonics, 1);
  EXPECT_EQ(t.search.min_gm_db, 7.5);
  EXPECT_EQ(t.search.min_pm_deg, afc::TuneOptions{}.min_pm_deg);  // not given: tune's default
  EXPECT_EQ(*t.band_hz, 0.25);
  EXPECT_FALSE(t.max_pole_radius.has_value());
  EXPECT_EQ(t.max_notch_db, "none");

  // The reference: what `flapkit tune` says of --min-gm-db abc (its parser, before any file).
  const CommandResult cli = RunFlapkit(
      "tune --plant p.json --reference-hz 105 --harmonics 1 "
      "--min-gm-db abc");
  ASSERT_EQ(cli.exit_code, 2) << Show(cli);
  const std::string prefix = "flapkit: error: ";
  ASSERT_EQ(cli.err.rfind(prefix, 0), 0u) << cli.err;
  const std::string tune_says = cli.err.substr(prefix.size(), cli.err.size() - prefix.size() - 1);
  EXPECT_NE(tune_says.find("--min-gm-db is 'abc': give a number"), std::string::npos);
  options_.min_gm_db = "abc";
  EXPECT_EQ(UsageErrorOf([&] { options_.TuneStageOptions("p.json", "c.json", "c.h"); }), tune_says);
  bool usage = false;
  EXPECT_EQ(ErrorOf([&] { flapkit::RunReport(options_); }, &usage),
            "report: stage 'tune' failed: " + tune_says);
  EXPECT_TRUE(usage);
  EXPECT_EQ(ListFolder(dir_.path()), std::vector<std::string>{"rec.csv"});
}

TEST_F(ReportPipelineTest, ValidateRefusesBadFlagsWithTheCommandsMessages) {
  flapkit::ReportOptions none;
  EXPECT_EQ(UsageErrorOf([&] { none.Validate(); }),
            "--data is required (the identification record, CSV)");
  options_.reduce = "2,4";
  EXPECT_EQ(UsageErrorOf([&] { options_.Validate(); }), "--reduce 4 is not below --order 4");
  options_.reduce = "2,x";
  EXPECT_EQ(UsageErrorOf([&] { options_.ReducedOrders(); }),
            "--reduce is '2,x': give the reduced orders as a comma-separated list, e.g. "
            "--reduce 12,4");
  options_.reduce = "3,1";
  EXPECT_EQ(options_.ReducedOrders(), (std::vector<int>{3, 1}));
  EXPECT_EQ(ListFolder(dir_.path()), std::vector<std::string>{"rec.csv"});
}

}  // namespace
}  // namespace report_pipeline_test
}  // namespace flapkit_test
