// End-to-end tests of `flapkit tune` (apps/flapkit/tune_command.cc, afc/tune.h) against the
// public contract (docs/cli.md: the `tune` row, exit codes, the one-line error form, atomic
// outputs) and issue 5's acceptance run: on the Appendix plant
// (data/reference/appendix_plant_4th_order.json) with N = 95.238, 4 harmonics, band 0.5 Hz,
// GM >= 6 dB and PM >= 45 deg, the tuned loop is stable, meets both margins and every notch is
// at or below -20 dB; the written controller is what was checked (`flapkit analyze` on it gives
// the same numbers), a design that misses a constraint is never written (exit 1), and nonsense
// flags exit 2 with nothing written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "util/test_util.h"

namespace flapkit_test {
namespace tune_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string TruthPath() { return SourcePath("data/truth_plant.json"); }
std::string Case3Path() { return SourcePath("data/afc/case3_hrs.json"); }

// `--plant APPENDIX --samples-per-cycle 95.238 --harmonics 4`: the issue's acceptance run.
std::string AcceptanceArgs() {
  return "--plant " + Quote(AppendixPlantPath()) + " --samples-per-cycle 95.238 --harmonics 4";
}

// A margin in the JSON is met: a number at least `min`, or null (no crossing: infinite margin)
// when `null_is_infinite`.
void ExpectMarginAtLeast(const json& j, const std::string& key, double min, bool null_is_infinite,
                         const std::string& where) {
  SCOPED_TRACE(where + " " + key);
  ASSERT_TRUE(j.contains(key)) << j.dump(2);
  if (j.at(key).is_null() && null_is_infinite) return;
  ASSERT_TRUE(j.at(key).is_number()) << j.dump(2);
  EXPECT_GE(j.at(key).get<double>(), min) << j.dump(2);
}

class TuneCliTest : public TempDirTest {
 protected:
  CommandResult Tune(const std::string& args) const { return RunFlapkit("tune " + args); }

  // A successful `tune ARGS --json` run without warnings.
  json TuneJson(const std::string& args) const { return QuietJsonOutput(Tune(args + " --json")); }
  // TuneJson("--plant APPENDIX ARGS -o CONFIG"): a design for the Appendix plant written to the
  // file `config`.
  json TuneAppendixInto(const std::string& args, const std::string& config) const {
    return TuneJson("--plant " + Quote(AppendixPlantPath()) + " " + args + " -o " + Quote(config));
  }

  json AnalyzeJson(const std::string& config,
                   const std::string& plant = AppendixPlantPath()) const {
    return QuietJsonOutput(
        RunFlapkit("analyze --plant " + Quote(plant) + " --afc " + Quote(config) + " --json"));
  }

  // `flapkit tune ARGS` on bad input: with -o and --header into an empty folder (unless
  // `outputs` names its own), with and without --json, the contract's one-line error (exit 2)
  // and no file in that folder nor in the test folder; then once more with -o naming an
  // existing file, which must stay byte-for-byte the same.
  void ExpectRejected(const std::string& args, const std::vector<std::string>& words,
                      const std::string& outputs = "") {
    const std::string out = File("out");
    const std::string flags =
        outputs.empty() ? " -o " + Quote(out + "/c.json") + " --header " + Quote(out + "/c.h")
                        : " " + outputs;
    ExpectRejectedLeavingNoFiles("tune " + args + flags, "", out, dir_.path(), "", words);
    if (outputs.empty()) {
      SCOPED_TRACE("existing -o: tune " + args);
      const std::string sentinel = "{\"format\": \"flapkit.afc/1\", \"note\": \"before\"}\n";
      WriteText(out + "/c.json", sentinel);
      const CommandResult r = Tune(args + flags);
      ExpectOneLineError(r, "", words);
      EXPECT_EQ(ReadBytes(out + "/c.json"), sentinel) << "existing output changed on error";
      EXPECT_EQ(ListFolder(out), std::vector<std::string>{"c.json"});
    }
  }
};

// ---------------------------------------------------------------------------------------------
// The issue's acceptance run.

TEST_F(TuneCliTest, AppendixFourHarmonicsMeetsTheIssuesTargets) {
  const std::string config = File("tuned.json"), header = File("tuned.h");
  const json j =
      TuneJson(AcceptanceArgs() + " -o " + Quote(config) + " --header " + Quote(header));
  ASSERT_TRUE(j.is_object());

  // Stable, GM >= 6 dB, PM >= 45 deg, every notch at or below -20 dB.
  EXPECT_EQ(j.at("feasible"), true);
  EXPECT_EQ(j.at("closed_loop_stable"), true) << j.dump(2);
  ASSERT_TRUE(j.at("max_pole_radius").is_number());
  EXPECT_LT(j.at("max_pole_radius").get<double>(), 1.0);
  ExpectMarginAtLeast(j, "gain_margin_db", 6.0, true, "tune");
  ExpectMarginAtLeast(j, "phase_margin_deg", 45.0, false, "tune");
  ASSERT_TRUE(j.at("notch_depth_db").is_array());
  ASSERT_EQ(j.at("notch_depth_db").size(), 4u);
  double worst = -1e300;
  for (const json& d : j.at("notch_depth_db")) {
    ASSERT_TRUE(d.is_number()) << j.at("notch_depth_db").dump();
    EXPECT_LE(d.get<double>(), -20.0) << j.at("notch_depth_db").dump();
    worst = std::max(worst, d.get<double>());
  }
  EXPECT_EQ(j.at("worst_notch_db").get<double>(), worst);
  ASSERT_TRUE(j.at("time_constant_s").is_array());
  ASSERT_EQ(j.at("time_constant_s").size(), 4u);
  for (const json& t : j.at("time_constant_s")) {
    ASSERT_TRUE(t.is_number()) << j.at("time_constant_s").dump();
    EXPECT_GT(t.get<double>(), 0.0);  // a decay, not a growth
  }
  EXPECT_EQ(j.at("outputs"), json::array({config, header}));
  ASSERT_TRUE(j.at("seconds").is_number());
  EXPECT_GT(j.at("seconds").get<double>(), 0.0);
  EXPECT_GT(j.at("evaluations").get<int>(), 0);

  // The per-harmonic table: 1..4 at i f_r, positive gains.
  const json& design = j.at("design");
  ASSERT_EQ(design.at("harmonics").size(), 4u);
  for (int h = 0; h < 4; ++h) {
    const json& e = design.at("harmonics")[h];
    EXPECT_EQ(e.at("index"), h + 1);
    EXPECT_NEAR(e.at("hz").get<double>(), (h + 1) * 10000.0 / 95.238, 1e-6);
    EXPECT_GT(e.at("gamma").get<double>(), 0.0);
    EXPECT_TRUE(std::isfinite(e.at("phi_rad").get<double>()));
    EXPECT_EQ(e.at("notch_depth_db"), j.at("notch_depth_db")[h]);
  }
  ASSERT_EQ(design.at("plants").size(), 1u);
  EXPECT_EQ(design.at("plants")[0].at("plant"), AppendixPlantPath());
  EXPECT_EQ(design.at("plants")[0].at("phase_margin_deg"), j.at("phase_margin_deg"));
  EXPECT_EQ(design.at("plants")[0].at("gain_margin_db"), j.at("gain_margin_db"));

  // The written controller: flapkit.afc/1, 4 harmonics, N, `predicted` filled in, equal to the
  // JSON's config.
  const json c = json::parse(ReadBytes(config));
  EXPECT_EQ(c.at("format"), "flapkit.afc/1");
  EXPECT_EQ(c.at("sample_rate_hz").get<double>(), 10000.0);
  EXPECT_EQ(c.at("samples_per_cycle").get<double>(), 95.238);
  EXPECT_EQ(c.at("scheme"), "hrs");
  ASSERT_EQ(c.at("harmonics").size(), 4u);
  for (int h = 0; h < 4; ++h) {
    EXPECT_EQ(c.at("harmonics")[h].at("index"), h + 1);
    EXPECT_EQ(c.at("harmonics")[h].at("gamma"), design.at("harmonics")[h].at("gamma"));
    EXPECT_EQ(c.at("harmonics")[h].at("phi_rad"), design.at("harmonics")[h].at("phi_rad"));
  }
  ASSERT_TRUE(c.contains("predicted")) << c.dump(2);
  const json& p = c.at("predicted");
  for (const char* k : {"closed_loop_stable", "max_pole_radius", "gain_margin_db",
                        "phase_margin_deg", "modulus_margin", "notch_depth_db",
                        "time_constant_s"}) {
    ASSERT_TRUE(p.contains(k)) << "predicted lacks " << k << ": " << p.dump();
    EXPECT_EQ(p.at(k), j.at(k)) << k;
  }
  EXPECT_EQ(c, j.at("config"));

  // The written file is what was checked: the analyzer on it gives the same numbers.
  const json a = AnalyzeJson(config);
  for (const char* k : {"closed_loop_stable", "max_pole_radius", "gain_margin_db",
                        "gain_margin_hz", "phase_margin_deg", "phase_margin_hz", "modulus_margin",
                        "notch_depth_db", "time_constant_s"}) {
    EXPECT_EQ(a.at(k), j.at(k)) << k;
  }

  // The C99 header for the target.
  const std::string h = ReadBytes(header);
  EXPECT_NE(h.find("static const afc_rt_params flapkit_afc_params"), std::string::npos) << h;
  EXPECT_NE(h.find("#define FLAPKIT_AFC_HARMONICS 4\n"), std::string::npos) << h;
  EXPECT_NE(h.find("#include \"afc_rt.h\""), std::string::npos) << h;
  EXPECT_NE(h.find("#define FLAPKIT_AFC_SAMPLES_PER_CYCLE 95.238"), std::string::npos) << h;
}

TEST_F(TuneCliTest, TextModeReportsTheTableAndTheFiles) {
  const std::string config = File("tuned.json"), header = File("tuned.h");
  const CommandResult r =
      Tune(AcceptanceArgs() + " -o " + Quote(config) + " --header " + Quote(header));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.err, "") << Show(r);
  EXPECT_NE(r.out.find("tuned 4 harmonic(s) at N = 95.238"), std::string::npos) << Show(r);
  EXPECT_NE(r.out.find("tuned design (checked by the analyzer):"), std::string::npos) << Show(r);
  EXPECT_NE(r.out.find(": stable"), std::string::npos) << Show(r);
  EXPECT_EQ(r.out.find("UNSTABLE"), std::string::npos) << Show(r);
  EXPECT_EQ(r.out.find("compared with"), std::string::npos) << Show(r);
  EXPECT_NE(r.out.find("wrote " + config + "\n"), std::string::npos) << Show(r);
  EXPECT_NE(r.out.find("wrote " + header + "\n"), std::string::npos) << Show(r);
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"tuned.h", "tuned.json"}));
}

// ---------------------------------------------------------------------------------------------
// --compare, --reference-hz, robust tuning, --indices.

TEST_F(TuneCliTest, CompareShowsThePapersCase3BesideTheTunedDesign) {
  const json j = TuneJson(AcceptanceArgs() + " --compare " + Quote(Case3Path()));
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("closed_loop_stable"), true);
  ASSERT_TRUE(j.contains("compare")) << j.dump(2);
  const json& cmp = j.at("compare");
  ASSERT_TRUE(cmp.is_object());
  EXPECT_EQ(cmp.at("file"), Case3Path());
  ASSERT_EQ(cmp.at("plants").size(), 1u);
  // Case 3 as printed is unstable on the Appendix plant (docs/analysis.md, docs/margins.md).
  EXPECT_EQ(cmp.at("plants")[0].at("closed_loop_stable"), false) << cmp.dump(2);
  EXPECT_GT(cmp.at("plants")[0].at("max_pole_radius").get<double>(), 1.0);
  ASSERT_EQ(cmp.at("harmonics").size(), 4u);
  EXPECT_EQ(cmp.at("harmonics")[0].at("gamma").get<double>(), 0.001);
  EXPECT_EQ(cmp.at("harmonics")[3].at("phi_rad").get<double>(), -0.8);
  EXPECT_EQ(j.at("outputs"), json::array());  // nothing asked for, nothing written
  EXPECT_EQ(ListFolder(dir_.path()), std::vector<std::string>{});

  const CommandResult r = Tune(AcceptanceArgs() + " --compare " + Quote(Case3Path()));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.err, "") << Show(r);
  const size_t tuned = r.out.find("tuned design (checked by the analyzer):");
  const size_t compared = r.out.find("compared with " + Case3Path() + ":");
  ASSERT_NE(tuned, std::string::npos) << Show(r);
  ASSERT_NE(compared, std::string::npos) << Show(r);
  EXPECT_LT(tuned, compared);
  // Only case 3's table reports an unstable loop.
  const size_t unstable = r.out.find("UNSTABLE");
  ASSERT_NE(unstable, std::string::npos) << Show(r);
  EXPECT_GT(unstable, compared) << Show(r);
}

TEST_F(TuneCliTest, ReferenceHzGivesNAsFsOverFr) {
  const std::string config = File("c.json");
  const json j = TuneAppendixInto("--reference-hz 105 --harmonics 1", config);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("closed_loop_stable"), true);
  const json c = json::parse(ReadBytes(config));
  EXPECT_EQ(c.at("samples_per_cycle").get<double>(), 10000.0 / 105.0);
  EXPECT_NEAR(c.at("reference_hz").get<double>(), 105.0, 1e-9);
  EXPECT_EQ(c.at("scheme"), "afc");  // one harmonic
  ASSERT_EQ(c.at("harmonics").size(), 1u);
  EXPECT_EQ(c.at("harmonics")[0].at("index"), 1);
  EXPECT_NEAR(j.at("design").at("harmonics")[0].at("hz").get<double>(), 105.0, 1e-9);
}

TEST_F(TuneCliTest, RobustTuningMeetsTheMarginsOnEveryPlant) {
  const std::string config = File("robust.json");
  const json j =
      TuneJson("--plant " + Quote(AppendixPlantPath()) + " --plant " + Quote(TruthPath()) +
               " --samples-per-cycle 95.238 --harmonics 2 -o " + Quote(config));
  ASSERT_TRUE(j.is_object());
  const json& plants = j.at("design").at("plants");
  ASSERT_EQ(plants.size(), 2u) << j.dump(2);
  EXPECT_EQ(plants[0].at("plant"), AppendixPlantPath());
  EXPECT_EQ(plants[1].at("plant"), TruthPath());
  for (size_t l = 0; l < plants.size(); ++l) {
    const std::string where = "plant " + std::to_string(l + 1);
    EXPECT_EQ(plants[l].at("closed_loop_stable"), true) << where << "\n" << plants[l].dump(2);
    EXPECT_LT(plants[l].at("max_pole_radius").get<double>(), 1.0) << where;
    ExpectMarginAtLeast(plants[l], "gain_margin_db", 6.0, true, where);
    ExpectMarginAtLeast(plants[l], "phase_margin_deg", 45.0, false, where);
    EXPECT_EQ(plants[l].at("notch_depth_db").size(), 2u) << where;
  }
  // The analyzer on the written file agrees, plant by plant.
  const std::vector<std::string> paths = {AppendixPlantPath(), TruthPath()};
  for (size_t l = 0; l < paths.size(); ++l) {
    SCOPED_TRACE(paths[l]);
    const json a = AnalyzeJson(config, paths[l]);
    for (const char* k : {"closed_loop_stable", "gain_margin_db", "phase_margin_deg",
                          "notch_depth_db"}) {
      EXPECT_EQ(a.at(k), plants[l].at(k)) << k;
    }
  }
  const json c = json::parse(ReadBytes(config));
  EXPECT_EQ(c.at("harmonics").size(), 2u);
  EXPECT_EQ(c.at("predicted").at("tuned").at("plants"),
            json::array({AppendixPlantPath(), TruthPath()}));
}

TEST_F(TuneCliTest, IndicesTuneOnlyTheHarmonicsGiven) {
  const std::string config = File("c.json");
  const json j = TuneAppendixInto("--samples-per-cycle 95.238 --indices 1,3", config);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("closed_loop_stable"), true);
  ExpectMarginAtLeast(j, "gain_margin_db", 6.0, true, "tune");
  ExpectMarginAtLeast(j, "phase_margin_deg", 45.0, false, "tune");
  const json& hs = j.at("design").at("harmonics");
  ASSERT_EQ(hs.size(), 2u);
  EXPECT_EQ(hs[0].at("index"), 1);
  EXPECT_EQ(hs[1].at("index"), 3);
  EXPECT_NEAR(hs[1].at("hz").get<double>(), 3 * 10000.0 / 95.238, 1e-6);
  EXPECT_EQ(j.at("notch_depth_db").size(), 2u);
  const json c = json::parse(ReadBytes(config));
  ASSERT_EQ(c.at("harmonics").size(), 2u);
  EXPECT_EQ(c.at("harmonics")[0].at("index"), 1);
  EXPECT_EQ(c.at("harmonics")[1].at("index"), 3);
  EXPECT_EQ(c.at("scheme"), "hrs");
}

// ---------------------------------------------------------------------------------------------
// Constraints that cannot be met: exit 1, one line with what is infeasible, nothing written.
// PM >= 89 deg is met only by negligible gains with notches above -3 dB (docs/tuning.md), which
// the default depth requirement rejects; the run below also asks for -20 dB.

TEST_F(TuneCliTest, InfeasibleConstraintsExitOneAndWriteNothing) {
  const std::string args = "--plant " + Quote(AppendixPlantPath()) +
                           " --samples-per-cycle 95.238 --harmonics 8 --min-pm-deg 89"
                           " --max-notch-db -20 --max-evaluations 50";
  const std::string out = File("out");
  fs::create_directory(out);
  const std::string flags =
      " -o " + Quote(out + "/c.json") + " --header " + Quote(out + "/c.h");
  for (const std::string& extra : {std::string(), std::string(" --json")}) {
    SCOPED_TRACE("tune " + args + extra);
    const CommandResult r = Tune(args + flags + extra);
    ExpectOneLineError(r, 1, "no design meets the constraints");
    EXPECT_NE(r.err.find("nothing written"), std::string::npos) << Show(r);
    EXPECT_NE(r.err.find("PM >= 89 deg"), std::string::npos) << Show(r);
    EXPECT_NE(r.err.find("notches <= -20 dB"), std::string::npos) << Show(r);
    // What the best design misses is named: its phase margin or its notches.
    EXPECT_TRUE(r.err.find("phase margin") != std::string::npos ||
                r.err.find("notch at harmonic") != std::string::npos)
        << Show(r);
    EXPECT_NE(r.err.find("best found"), std::string::npos) << Show(r);
    // What binds is named, with the flag that would accept the best design.
    EXPECT_NE(r.err.find("binding: "), std::string::npos) << Show(r);
    EXPECT_NE(r.err.find("would accept the best found"), std::string::npos) << Show(r);
    EXPECT_EQ(ListFolder(out), std::vector<std::string>{}) << "output created on failure";
    if (!extra.empty()) {
      // --json on failure: one JSON object with the error and the best design found.
      const json j = json::parse(r.out);
      EXPECT_EQ(j.at("exit_code"), 1);
      EXPECT_EQ(j.at("feasible"), false);
      EXPECT_EQ(j.at("best").at("harmonics").size(), 8u) << j.dump(2);
      EXPECT_EQ(j.at("best").at("config").at("format"), "flapkit.afc/1");
      EXPECT_FALSE(j.at("binding").empty());
      EXPECT_FALSE(j.at("violations").empty());
    } else {
      EXPECT_EQ(r.out, "");
    }
  }
  // An existing -o stays as it was.
  const std::string sentinel = "{\"format\": \"flapkit.afc/1\", \"note\": \"before\"}\n";
  WriteText(out + "/c.json", sentinel);
  const CommandResult r = Tune(args + flags);
  ExpectOneLineError(r, 1, "nothing written");
  EXPECT_EQ(ReadBytes(out + "/c.json"), sentinel);
  EXPECT_EQ(ListFolder(out), std::vector<std::string>{"c.json"});
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit 2, one line, nothing written.

TEST_F(TuneCliTest, HarmonicCountMustBePositive) {
  const std::string base = "--plant " + Quote(AppendixPlantPath()) + " --samples-per-cycle 95.238";
  ExpectRejected(base + " --harmonics 0", {"--harmonics"});
  ExpectRejected(base + " --harmonics -1", {"harmonics"});
}

TEST_F(TuneCliTest, BandMustBePositive) {
  ExpectRejected(AcceptanceArgs() + " --band-hz -1", {"band"});
  ExpectRejected(AcceptanceArgs() + " --band-hz 0", {"band", "positive"});
}

TEST_F(TuneCliTest, HarmonicsAboveNyquist) {
  ExpectRejected("--plant " + Quote(AppendixPlantPath()) + " --samples-per-cycle 5 --harmonics 3",
                 {"harmonic 3", "Nyquist"});
}

TEST_F(TuneCliTest, ExactlyOneOfReferenceHzAndSamplesPerCycle) {
  ExpectRejected("--plant " + Quote(AppendixPlantPath()) +
                     " --reference-hz 105 --samples-per-cycle 95.238 --harmonics 4",
                 {"--reference-hz", "--samples-per-cycle"});
  ExpectRejected("--plant " + Quote(AppendixPlantPath()) + " --harmonics 4",
                 {"--reference-hz", "--samples-per-cycle"});
}

TEST_F(TuneCliTest, ExactlyOneOfHarmonicsAndIndices) {
  const std::string base = "--plant " + Quote(AppendixPlantPath()) + " --samples-per-cycle 95.238";
  ExpectRejected(base + " --harmonics 2 --indices 1,2", {"--harmonics", "--indices"});
  ExpectRejected(base, {"--harmonics", "--indices"});
}

TEST_F(TuneCliTest, IndicesMustBeNumbers) {
  ExpectRejected(
      "--plant " + Quote(AppendixPlantPath()) + " --samples-per-cycle 95.238 --indices 1,x",
      {"--indices", "\"x\"", "not a number"});
}

TEST_F(TuneCliTest, OneWeightPerHarmonic) {
  ExpectRejected(AcceptanceArgs() + " --weights 1,2", {"weight", "4"});
  ExpectRejected(AcceptanceArgs() + " --weights 1,1,1,1,1", {"weight", "4"});
}

TEST_F(TuneCliTest, PhaseMarginBelow180) {
  ExpectRejected(AcceptanceArgs() + " --min-pm-deg 200", {"phase margin", "180"});
}

TEST_F(TuneCliTest, ModulusMarginAtMostOne) {
  ExpectRejected(AcceptanceArgs() + " --min-modulus-margin 2", {"modulus margin"});
}

TEST_F(TuneCliTest, PlantRequiredAndMustExist) {
  ExpectRejected("--samples-per-cycle 95.238 --harmonics 4", {"--plant"});
  const std::string missing = File("no_such_plant.json");
  ExpectRejected("--plant " + Quote(missing) + " --samples-per-cycle 95.238 --harmonics 4",
                 {missing});
}

TEST_F(TuneCliTest, PlantsMustShareTheSampleRate) {
  json p = json::parse(ReadBytes(AppendixPlantPath()));
  p["sample_rate_hz"] = 20000;
  const std::string other = Write("plant_20k.json", p.dump(2) + "\n");
  ExpectRejected("--plant " + Quote(AppendixPlantPath()) + " --plant " + Quote(other) +
                     " --samples-per-cycle 95.238 --harmonics 2",
                 {other, "sample"});
}

TEST_F(TuneCliTest, OutputAndHeaderMustDiffer) {
  const std::string out = File("out");
  ExpectRejected(AcceptanceArgs(), {"-o", "--header"},
                 "-o " + Quote(out + "/x") + " --header " + Quote(out + "/x"));
  // The same file spelled differently: else the header replaces the controller after both
  // were reported written.
  ExpectRejected(AcceptanceArgs(), {"-o", "--header"},
                 "-o " + Quote(out + "/x") + " --header " + Quote(out + "/./x"));
  ExpectRejected(AcceptanceArgs(), {"-o", "--header"},
                 "--header " + Quote(out + "/x") + " -o " + Quote(out + "/../out/x"));
  fs::create_directory_symlink(out, File("link"));
  ExpectRejected(AcceptanceArgs(), {"-o", "--header"},
                 "-o " + Quote(out + "/x") + " --header " + Quote(File("link") + "/x"));
  // Different files in one folder are fine (the acceptance test writes both).
}

TEST_F(TuneCliTest, HeaderPrefixMustBeACIdentifier) {
  ExpectRejected("--plant " + Quote(AppendixPlantPath()) +
                     " --samples-per-cycle 95.238 --harmonics 1 --header-prefix 9bad",
                 {"--header-prefix"});
}

TEST_F(TuneCliTest, CompareNeedsAnAfcConfig) {
  ExpectRejected(AcceptanceArgs() + " --compare " + Quote(AppendixPlantPath()),
                 {AppendixPlantPath(), "flapkit.afc/1"});
}

TEST_F(TuneCliTest, OutputFolderMustExist) {
  const std::string missing = File("no_such_folder");
  ExpectRejected(AcceptanceArgs(), {missing},
                 "-o " + Quote(missing + "/c.json") + " --header " + Quote(File("out") + "/c.h"));
  ExpectRejected(AcceptanceArgs(), {missing},
                 "-o " + Quote(File("out") + "/c.json") + " --header " + Quote(missing + "/c.h"));
}

// The issue's example of constraints that cannot be met, as given: PM >= 89 deg with 8
// harmonics. The margins alone are reachable with negligible gains, but not with the default
// notch requirement (-3 dB): exit 1 naming it. With --max-notch-db none the margins-only design
// is accepted, with a warning that it barely rejects anything.
TEST_F(TuneCliTest, PhaseMarginEightyNineWithEightHarmonics) {
  const std::string args = "--plant " + Quote(AppendixPlantPath()) +
                           " --samples-per-cycle 95.238 --harmonics 8 --min-pm-deg 89"
                           " --max-evaluations 60";
  const CommandResult r = Tune(args);
  ExpectOneLineError(r, 1, "notches <= -3 dB");
  const CommandResult none = Tune(args + " --max-notch-db none --json");
  ASSERT_EQ(none.exit_code, 0) << Show(none);
  EXPECT_NE(none.err.find("barely rejects"), std::string::npos) << Show(none);
  const nlohmann::json j = JsonOutput(none);
  EXPECT_GE(j.at("phase_margin_deg").get<double>(), 89.0);
}

}  // namespace
}  // namespace tune_cli_test
}  // namespace flapkit_test
