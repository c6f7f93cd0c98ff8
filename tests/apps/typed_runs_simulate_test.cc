// Direct tests of the typed runs of simulate, analyze, lift, fly and margins (issue 17, item 2:
// flapkit/<cmd>.h): Options::Validate rejects a bad value with the command's message before any
// work, Run<Cmd> returns the Outcome whose fields the --json rendering then shows, and a run
// that fails after warnings still prints them (WarningsOnError). The command lines themselves
// are tested in the *_cli_test.cc files; the references here are definitions and hand
// derivations, written next to each check.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "flapkit/analyze.h"
#include "flapkit/common.h"
#include "flapkit/fly.h"
#include "flapkit/lift.h"
#include "flapkit/margins.h"
#include "flapkit/simulate.h"
#include "sysid/file_io.h"
#include "sysid/state_space.h"
#include "tests/apps/typed_runs.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace typed_runs_simulate_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

std::string Data(const std::string& name) { return SourcePath("data/" + name); }

}  // namespace
}  // namespace typed_runs_simulate_test

using typed_runs_simulate_test::Data;

// L = K z^-1 crosses the negative real axis only at Nyquist (z = -1: L = -K), so its gain
// margin is 1/K (hand derivation): 20 log10(2) dB for K = 0.5, at f_s / 2 = 5 kHz.
TEST(TypedRuns, MarginsOutcomeIsWhatTheJsonShows) {
  TempDir dir;
  const std::string loop = dir.File("loop.json");
  sysid::WriteFileAtomic(loop, sysid::DumpJson(sysid::ToJson(GainDelay(0.5))));
  flapkit::MarginsOptions options;
  options.loop = loop;
  const flapkit::MarginsOutcome out = flapkit::RunMargins(options);
  ASSERT_TRUE(out.margins.gain_margin_db.has_value());
  EXPECT_NEAR(*out.margins.gain_margin_db, 20 * std::log10(2.0), 1e-9);
  EXPECT_NEAR(*out.margins.gain_margin_hz, 5000.0, 1e-6);
  EXPECT_TRUE(out.margins.closed_loop_stable);
  const nlohmann::json j = flapkit::MarginsJson(out);
  EXPECT_EQ(j["gain_margin_db"].get<double>(), *out.margins.gain_margin_db);
  EXPECT_EQ(j["order"].get<int>(), 1);
  EXPECT_EQ(flapkit::MarginsText(out).rfind("loop: " + loop + ", 1 states at 10000 Hz", 0), 0u);
}

TEST(TypedRuns, ValidateRejectsBadValuesWithTheCommandsMessages) {
  flapkit::LiftOptions lift;
  lift.lift = Data("lift/lift_lookup.csv");
  lift.plant = Data("reference/appendix_plant_4th_order.json");
  lift.target_mg = 35;
  lift.wings = 0;
  EXPECT_EQ(UsageErrorOf([&] { lift.Validate(); }), "--wings is 0: give 1 or more");
  lift.wings = 2;
  lift.u_limit = "-1";
  EXPECT_EQ(UsageErrorOf([&] { lift.Validate(); }),
            "--u-limit is '-1': give a limit > 0, or none (no limit)");

  flapkit::FlyOptions fly;
  fly.mass_mg = 56;
  fly.path = "0.05:1";
  fly.hover_m = 0.02;
  EXPECT_EQ(UsageErrorOf([&] { fly.Validate(); }),
            "give one of --amplitude/--amplitude-step (open loop), --path H:T (planned) or "
            "--hover-m X (feedback)");

  flapkit::SimulateOptions sim;
  sim.plant = Data("reference/appendix_plant_4th_order.json");
  sim.afc = Data("afc/case2_afc.json");
  sim.params_stride = 0;
  EXPECT_EQ(UsageErrorOf([&] { sim.Validate(); }), "--params-stride must be >= 1");
  sim.params_stride = 10;
  sim.psd_segment = 8;
  EXPECT_EQ(UsageErrorOf([&] { sim.Validate(); }), "--psd-segment is 8: give 16 to 16777216");
  sim.psd_segment.reset();
  EXPECT_EQ(UsageErrorOf([&] { sim.Validate(); }), "");
  // The run validates too: no file is read, nothing is written.
  sim.max_samples = 0;
  EXPECT_EQ(UsageErrorOf([&] { flapkit::RunSimulate(sim); }),
            "--max-samples is 0: give 1 to 1000000000 (the config's own limit)");

  flapkit::AnalyzeOptions an;
  an.plant = sim.plant;
  an.afc = sim.afc;
  an.points = 3;
  EXPECT_EQ(UsageErrorOf([&] { an.Validate(); }), "--points is 3: give 16 to 1000000");
}

// The run's length is seconds * f_s samples (the definition of --seconds); the JSON shows the
// Outcome's numbers, and the file written is the one listed.
TEST(TypedRuns, SimulateOutcomeIsWhatTheJsonShows) {
  TempDir dir;
  flapkit::SimulateOptions o;
  o.plant = Data("reference/appendix_plant_4th_order.json");
  o.afc = Data("afc/case2_afc.json");
  o.seconds = 0.2;
  o.csv = dir.File("run.csv");
  o.quiet = true;
  const flapkit::SimulateOutcome out = flapkit::RunSimulate(o);
  EXPECT_EQ(out.result.t.size(), 2000);  // 0.2 s at 10 kHz
  EXPECT_EQ(out.outputs, std::vector<std::string>{o.csv});
  EXPECT_TRUE(out.plots.empty());
  EXPECT_EQ(ReadCsv(o.csv).rows(), 2000u);
  const nlohmann::json j = flapkit::SimulateJson(out);
  EXPECT_EQ(j["samples"].get<long>(), 2000);
  EXPECT_EQ(j["samples_requested"].get<long>(), 2000);
  EXPECT_EQ(j["rms_error"].get<double>(), out.result.rms_error);
  EXPECT_EQ(j["scheme"], "afc");
  EXPECT_EQ(j["harmonics"].size(), out.config.harmonics.size());
  EXPECT_NE(flapkit::SimulateText(out).find("wrote " + o.csv + "\n"), std::string::npos);
}

// Without --band-hz and without a tuned band, the notch half-width is the default f_r / 210
// (docs/analysis.md), with f_r = f_s / N of case 2's config (10 kHz, N = 95.238: ~0.5 Hz); the
// Appendix plant has 4 states.
TEST(TypedRuns, AnalyzeOutcomeIsWhatTheJsonShows) {
  flapkit::AnalyzeOptions o;
  o.plant = Data("reference/appendix_plant_4th_order.json");
  o.afc = Data("afc/case2_afc.json");
  const flapkit::AnalyzeOutcome out = flapkit::RunAnalyze(o);
  EXPECT_EQ(out.band_source, "default");
  EXPECT_NEAR(out.band_hz, 10000.0 / 95.238 / 210.0, 1e-12);
  EXPECT_EQ(out.plant_order, 4);
  EXPECT_TRUE(out.warnings.empty());
  const nlohmann::json j = flapkit::AnalyzeJson(out);
  EXPECT_EQ(j["band_source"], "default");
  EXPECT_EQ(j["band_hz"].get<double>(), out.band_hz);
  EXPECT_EQ(j["plant_order"].get<int>(), 4);
  EXPECT_EQ(j["model"], nullptr);
  EXPECT_EQ(j["harmonics"].size(), out.analysis.harmonics.size());
  EXPECT_EQ(j["closed_loop_stable"].get<bool>(), out.analysis.margins.closed_loop_stable);
  EXPECT_EQ(flapkit::AnalyzeText(out).rfind("design: " + o.afc + ", scheme afc", 0), 0u);
}

// The lookup's recommendation is a frequency of the record and feasible (its line reaches the
// target within the limit); the JSON shows the Outcome's plan. A target beyond every line is a
// NumericalError (exit 1), as on the command line.
TEST(TypedRuns, LiftOutcomeIsWhatTheJsonShows) {
  flapkit::LiftOptions o;
  o.lift = Data("lift/lift_lookup.csv");
  o.plant = Data("reference/appendix_plant_4th_order.json");
  o.target_mg = 35;
  o.u_limit = "1.4";
  const flapkit::LiftOutcome out = flapkit::RunLift(o);
  ASSERT_TRUE(out.plan.recommended_hz.has_value());
  bool feasible = false;
  for (const afc::LiftFeasibility& fe : out.plan.feasibility) {
    if (fe.frequency_hz == *out.plan.recommended_hz) feasible = fe.feasible;
  }
  EXPECT_TRUE(feasible);
  const nlohmann::json j = flapkit::LiftJson(out);
  EXPECT_EQ(j["recommended_hz"].get<double>(), *out.plan.recommended_hz);
  EXPECT_EQ(j["lines"].size(), out.lines.lines.size());
  EXPECT_EQ(j["u_limit"].get<double>(), 1.4);
  o.target_mg = 1e6;
  EXPECT_THROW(flapkit::RunLift(o), flapkit::NumericalError);
}

// WarningsOnError: the warnings so far reach stderr when the run fails, and only then.
TEST(TypedRuns, WarningsOfAFailingRunArePrinted) {
  std::vector<std::string> warnings = {"first", "second"};
  testing::internal::CaptureStderr();
  { flapkit::WarningsOnError guard(&warnings); }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  testing::internal::CaptureStderr();
  try {
    flapkit::WarningsOnError guard(&warnings);
    throw flapkit::NumericalError("x");
  } catch (const flapkit::NumericalError&) {
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "flapkit: warning: first\nflapkit: warning: second\n");
}

}  // namespace flapkit_test
