// End-to-end tests of `flapkit analyze --plant MODEL.json --afc CONFIG.json` against the public
// contract (docs/cli.md: the `analyze` row, the `margins` JSON keys plus `notch_depth_db` and
// `time_constant_s`, exit codes, the one-line error form, atomic outputs). The designs are the
// seed paper's case 2 (AFC, one harmonic) and case 3 (HRS, four harmonics) on the Appendix plant
// (data/reference/appendix_plant_4th_order.json); the reference numbers are docs/margins.md's,
// cross-checked there by brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/file_io.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace analyze_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Case 2 of the paper: AFC, gamma = -0.001, phi = 0.4 rad, N = 95.238 (f_r = 105 Hz).
json Case2() {
  return json::parse(R"({"format": "flapkit.afc/1", "sample_rate_hz": 10000,
      "reference_hz": 105.0, "samples_per_cycle": 95.238, "scheme": "afc",
      "harmonics": [{"index": 1, "gamma": -0.001, "phi_rad": 0.4}], "u_limit": 1.0})");
}

// Case 3 of the paper: HRS with four harmonics, as printed (closed loop unstable on this plant).
json Case3() {
  json c = Case2();
  c["scheme"] = "hrs";
  c["harmonics"] = json::parse(R"([{"index": 1, "gamma": 0.001, "phi_rad": 0.4},
      {"index": 2, "gamma": 0.001, "phi_rad": 0.0},
      {"index": 3, "gamma": 0.0005, "phi_rad": -0.1},
      {"index": 4, "gamma": 0.00001, "phi_rad": -0.8}])");
  return c;
}

// The keys docs/cli.md promises for `analyze --json` (the `margins` keys plus two).
const std::vector<std::string> kContractKeys = {
    "gain_margin_db", "gain_margin_hz",       "phase_margin_deg",   "phase_margin_hz",
    "modulus_margin", "delay_margin_samples", "closed_loop_stable", "max_pole_radius",
    "gain_crossings", "phase_crossings",      "notch_depth_db",     "time_constant_s"};

class AnalyzeCliTest : public TempDirTest {
 protected:
  std::string WriteConfig(const std::string& name, const json& config) const {
    return Write(name, config.dump(2) + "\n");
  }

  // `flapkit analyze --plant PLANT --afc CONFIG ARGS`.
  CommandResult Analyze(const std::string& config, const std::string& args = "",
                        const std::string& plant = AppendixPlantPath()) const {
    return RunFlapkit("analyze --plant " + Quote(plant) + " --afc " + Quote(config) + " " + args);
  }

  json AnalyzeJson(const std::string& config, const std::string& args = "") const {
    return QuietJsonOutput(Analyze(config, "--json " + args));
  }
  // AnalyzeJson of case 2 (written to case2.json) with `flag` naming the output file `path`.
  json AnalyzeCase2Writing(const std::string& flag, const std::string& path) const {
    return AnalyzeJson(WriteConfig("case2.json", Case2()), flag + " " + Quote(path));
  }

  // `flapkit analyze ARGS` on bad input with every output flag given, three ways: (a) -o,
  // --loop-out and --csv-prefix into an empty folder: nothing may appear there (nor in the test
  // folder); (b) the same with --json; (c) -o naming an existing file: it stays byte-for-byte
  // the same. Each run must be the contract's one-line error (exit 2).
  void ExpectRejected(const std::string& args, const std::string& prefix,
                      const std::vector<std::string>& words) {
    const std::string out = File("out");
    const std::string outputs = " -o " + Quote(out + "/c.json") + " --loop-out " +
                                Quote(out + "/l.json") + " --csv-prefix " + Quote(out + "/r_");
    ExpectRejectedLeavingNoFiles("analyze " + args, outputs, out, dir_.path(), prefix, words);
    {
      SCOPED_TRACE("existing -o: analyze " + args);
      const std::string sentinel = "{\"format\": \"flapkit.afc/1\", \"note\": \"before\"}\n";
      WriteText(out + "/c.json", sentinel);
      const CommandResult r = RunFlapkit("analyze " + args + outputs);
      ExpectOneLineError(r, prefix, words);
      EXPECT_EQ(ReadBytes(out + "/c.json"), sentinel) << "existing output changed on error";
      EXPECT_EQ(ListFolder(out), std::vector<std::string>{"c.json"});
    }
  }
  // ExpectRejected for `--plant PLANT --afc CONFIG ARGS`.
  void ExpectConfigRejected(const std::string& config, const std::string& args,
                            const std::string& prefix, const std::vector<std::string>& words) {
    ExpectRejected("--plant " + Quote(AppendixPlantPath()) + " --afc " + Quote(config) + " " + args,
                   prefix, words);
  }
};

// ---------------------------------------------------------------------------------------------
// Results.

TEST_F(AnalyzeCliTest, Case2JsonHasTheContractKeysAndThePapersMargins) {
  const json j = AnalyzeJson(WriteConfig("case2.json", Case2()));
  ASSERT_TRUE(j.is_object());
  for (const std::string& k : kContractKeys) EXPECT_TRUE(j.contains(k)) << "missing key " << k;

  // docs/margins.md, "The paper's case 2": GM 34.70 dB at 60.32 Hz, PM 38.47 deg at 103.72 Hz,
  // modulus margin 0.616, delay margin 10.30 samples, stable with largest pole radius 0.99949.
  ASSERT_TRUE(j.at("gain_margin_db").is_number());
  ASSERT_TRUE(j.at("phase_margin_deg").is_number());
  EXPECT_NEAR(j.at("gain_margin_db").get<double>(), 34.70, 0.01);
  EXPECT_NEAR(j.at("phase_margin_deg").get<double>(), 38.47, 0.01);
  EXPECT_NEAR(j.at("gain_margin_hz").get<double>(), 60.32, 0.01);
  EXPECT_NEAR(j.at("phase_margin_hz").get<double>(), 103.72, 0.01);
  EXPECT_NEAR(j.at("modulus_margin").get<double>(), 0.616, 0.001);
  EXPECT_NEAR(j.at("delay_margin_samples").get<double>(), 10.30, 0.01);
  EXPECT_EQ(j.at("closed_loop_stable"), true);
  EXPECT_NEAR(j.at("max_pole_radius").get<double>(), 0.99949, 1e-5);
  EXPECT_LT(j.at("max_pole_radius").get<double>(), 1.0);

  // Crossings: two gain crossings around the resonance, the smallest margin being the PM; the
  // GM is the smallest of the phase crossings' margins.
  const json& gc = j.at("gain_crossings");
  ASSERT_TRUE(gc.is_array());
  ASSERT_EQ(gc.size(), 2u);
  double min_pm = 1e9;
  for (const json& c : gc) {
    ASSERT_TRUE(c.contains("hz") && c.contains("phase_margin_deg")) << c.dump();
    EXPECT_NEAR(c.at("hz").get<double>(), 105.0, 2.0);
    min_pm = std::min(min_pm, c.at("phase_margin_deg").get<double>());
  }
  EXPECT_EQ(min_pm, j.at("phase_margin_deg").get<double>());
  const json& pc = j.at("phase_crossings");
  ASSERT_TRUE(pc.is_array());
  ASSERT_FALSE(pc.empty());
  double min_gm = 1e9;
  for (const json& c : pc) {
    ASSERT_TRUE(c.contains("hz") && c.contains("gain_margin_db")) << c.dump();
    min_gm = std::min(min_gm, c.at("gain_margin_db").get<double>());
  }
  EXPECT_EQ(min_gm, j.at("gain_margin_db").get<double>());

  // Per harmonic: one entry each; a notch (|S_e| < 1 over the band) and a positive, finite
  // time constant -T_s / ln|p| of the closed-loop pole nearest the harmonic.
  ASSERT_TRUE(j.at("notch_depth_db").is_array());
  ASSERT_EQ(j.at("notch_depth_db").size(), 1u);
  ASSERT_TRUE(j.at("notch_depth_db")[0].is_number());
  EXPECT_LT(j.at("notch_depth_db")[0].get<double>(), 0.0);
  ASSERT_TRUE(j.at("time_constant_s").is_array());
  ASSERT_EQ(j.at("time_constant_s").size(), 1u);
  ASSERT_TRUE(j.at("time_constant_s")[0].is_number());
  const double tau = j.at("time_constant_s")[0].get<double>();
  EXPECT_GT(tau, 0.0);
  ASSERT_TRUE(j.contains("harmonics"));
  ASSERT_EQ(j.at("harmonics").size(), 1u);
  const double radius = j.at("harmonics")[0].at("pole_radius").get<double>();
  EXPECT_NEAR(tau, -1e-4 / std::log(radius), 1e-12 * tau);
  EXPECT_EQ(j.at("outputs"), json::array());
}

TEST_F(AnalyzeCliTest, Case2TextReportsAStableLoop) {
  const CommandResult r = Analyze(WriteConfig("case2.json", Case2()));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.err, "") << Show(r);
  EXPECT_NE(r.out.find("closed loop:    stable"), std::string::npos) << Show(r);
  EXPECT_EQ(r.out.find("UNSTABLE"), std::string::npos) << Show(r);
  EXPECT_NE(r.out.find("34.70"), std::string::npos) << Show(r);
  EXPECT_NE(r.out.find("38.46"), std::string::npos) << Show(r);
}

TEST_F(AnalyzeCliTest, Case3IsUnstable) {
  const std::string config = WriteConfig("case3.json", Case3());
  const json j = AnalyzeJson(config);
  ASSERT_TRUE(j.is_object());
  for (const std::string& k : kContractKeys) EXPECT_TRUE(j.contains(k)) << "missing key " << k;
  EXPECT_EQ(j.at("closed_loop_stable"), false);
  // docs/margins.md, "The paper's case 3": radius 1.000524, PM 1.88 deg at 314.82 Hz, GM 45.12 dB.
  EXPECT_GT(j.at("max_pole_radius").get<double>(), 1.0);
  EXPECT_NEAR(j.at("max_pole_radius").get<double>(), 1.000524, 1e-6);
  EXPECT_NEAR(j.at("phase_margin_deg").get<double>(), 1.88, 0.01);
  EXPECT_NEAR(j.at("phase_margin_hz").get<double>(), 314.82, 0.01);
  EXPECT_NEAR(j.at("gain_margin_db").get<double>(), 45.12, 0.01);
  EXPECT_EQ(j.at("gain_crossings").size(), 8u);
  ASSERT_EQ(j.at("notch_depth_db").size(), 4u);
  ASSERT_EQ(j.at("time_constant_s").size(), 4u);
  // Every harmonic's nearest pole is outside the circle (docs/margins.md): the "time constant"
  // is then negative (growth), not a decay.
  for (const json& t : j.at("time_constant_s")) {
    ASSERT_TRUE(t.is_number()) << j.at("time_constant_s").dump();
    EXPECT_LT(t.get<double>(), 0.0);
  }

  const CommandResult text = Analyze(config);
  ASSERT_EQ(text.exit_code, 0) << Show(text);
  EXPECT_NE(text.out.find("UNSTABLE"), std::string::npos) << Show(text);
}

TEST_F(AnalyzeCliTest, OutputConfigCarriesThePredictionOfTheJson) {
  const std::string out = File("designed.json");
  const json j = AnalyzeCase2Writing("-o", out);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("outputs"), json::array({out}));

  const json c = json::parse(ReadBytes(out));
  EXPECT_EQ(c.at("format"), "flapkit.afc/1");
  EXPECT_EQ(c.at("scheme"), "afc");
  EXPECT_EQ(c.at("sample_rate_hz").get<double>(), 10000.0);
  EXPECT_EQ(c.at("samples_per_cycle").get<double>(), 95.238);
  ASSERT_EQ(c.at("harmonics").size(), 1u);
  EXPECT_EQ(c.at("harmonics")[0].at("index"), 1);
  EXPECT_EQ(c.at("harmonics")[0].at("gamma").get<double>(), -0.001);
  EXPECT_EQ(c.at("harmonics")[0].at("phi_rad").get<double>(), 0.4);
  EXPECT_EQ(c.at("u_limit").get<double>(), 1.0);
  ASSERT_TRUE(c.contains("predicted")) << c.dump(2);
  const json& p = c.at("predicted");
  for (const char* k :
       {"closed_loop_stable", "max_pole_radius", "gain_margin_db", "phase_margin_deg",
        "modulus_margin", "notch_depth_db", "time_constant_s"}) {
    ASSERT_TRUE(p.contains(k)) << "predicted lacks " << k << ": " << p.dump();
    EXPECT_EQ(p.at(k), j.at(k)) << k;  // round-trip numbers: equal, not close
  }

  // The written file is a valid controller: analyzing it again gives the same results.
  const json again = AnalyzeJson(out);
  for (const std::string& k : kContractKeys) EXPECT_EQ(again.at(k), j.at(k)) << k;
}

TEST_F(AnalyzeCliTest, LoopOutReadsBackIntoMarginsWithTheSameMargins) {
  const std::string loop = File("loop.json");
  const json a = AnalyzeCase2Writing("--loop-out", loop);
  ASSERT_TRUE(a.is_object());
  EXPECT_EQ(a.at("outputs"), json::array({loop}));

  const sysid::StateSpace L = sysid::ReadStateSpace(loop);
  EXPECT_EQ(L.order(), 6);
  EXPECT_EQ(L.sample_rate_hz, 10000.0);

  const CommandResult r = RunFlapkit("margins " + Quote(loop) + " --json");
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  const json m = JsonOutput(r);
  ASSERT_TRUE(m.is_object());
  for (const char* k : {"gain_margin_db", "gain_margin_hz", "phase_margin_deg", "phase_margin_hz",
                        "modulus_margin", "delay_margin_samples", "max_pole_radius"}) {
    ASSERT_TRUE(m.at(k).is_number()) << k;
    EXPECT_NEAR(m.at(k).get<double>(), a.at(k).get<double>(),
                1e-9 * std::max(1.0, std::abs(a.at(k).get<double>())))
        << k;
  }
  EXPECT_EQ(m.at("closed_loop_stable"), a.at("closed_loop_stable"));
  ASSERT_EQ(m.at("gain_crossings").size(), a.at("gain_crossings").size());
  ASSERT_EQ(m.at("phase_crossings").size(), a.at("phase_crossings").size());
  for (size_t i = 0; i < m.at("gain_crossings").size(); ++i) {
    EXPECT_NEAR(m["gain_crossings"][i]["hz"].get<double>(),
                a["gain_crossings"][i]["hz"].get<double>(), 1e-9);
  }
  EXPECT_NEAR(m.at("gain_margin_db").get<double>(), 34.70, 0.01);
  EXPECT_NEAR(m.at("phase_margin_deg").get<double>(), 38.47, 0.01);
}

TEST_F(AnalyzeCliTest, CsvPrefixWritesQSeAndL) {
  const std::string config = WriteConfig("case2.json", Case2());
  const std::string prefix = File("resp_");
  const json j = AnalyzeJson(config, "--csv-prefix " + Quote(prefix));
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("outputs"), json::array({prefix + "q.csv", prefix + "se.csv", prefix + "l.csv"}));
  EXPECT_EQ(ListFolder(dir_.path()),
            (std::vector<std::string>{"case2.json", "resp_l.csv", "resp_q.csv", "resp_se.csv"}));

  const std::vector<std::string> header = {"hz", "magnitude_db", "phase_deg", "re", "im"};
  for (const char* n : {"q", "se", "l"}) {
    const std::string path = prefix + n + ".csv";
    EXPECT_EQ(SplitLines(ReadBytes(path)).at(0), "hz,magnitude_db,phase_deg,re,im") << path;
  }
  const CsvTable q = ReadCsv(prefix + "q.csv");  // also checks every cell is a finite number
  const CsvTable se = ReadCsv(prefix + "se.csv");
  const CsvTable l = ReadCsv(prefix + "l.csv");
  ASSERT_TRUE(q.ok && se.ok && l.ok);
  EXPECT_EQ(q.header, header);
  EXPECT_EQ(se.header, header);
  EXPECT_EQ(l.header, header);
  ASSERT_GT(q.rows(), 1000u);
  ASSERT_EQ(se.rows(), q.rows());
  ASSERT_EQ(l.rows(), q.rows());
  EXPECT_EQ(se.Column("hz"), q.Column("hz"));
  EXPECT_EQ(l.Column("hz"), q.Column("hz"));

  const sysid::StateSpace P = sysid::ReadStateSpace(AppendixPlantPath());
  const std::vector<double>& hz = q.Column("hz");
  double worst_se = 0, worst_l = 0, worst_db = 0, band_max_db = -1e9;
  for (size_t k = 0; k < hz.size(); ++k) {
    if (k > 0) {
      EXPECT_GT(hz[k], hz[k - 1]) << "grid not increasing at row " << k + 2;
    }
    EXPECT_GT(hz[k], 0.0);
    EXPECT_LT(hz[k], 5000.0 + 1e-9);
    const std::complex<double> qk(q.Column("re")[k], q.Column("im")[k]);
    const std::complex<double> sk(se.Column("re")[k], se.Column("im")[k]);
    const std::complex<double> lk(l.Column("re")[k], l.Column("im")[k]);
    // |S_e| = 1 / |1 + L| (no model: S_e = 1 / (1 + L)), row by row.
    const double want = 1.0 / std::abs(1.0 + lk);
    worst_se = std::max(worst_se, std::abs(std::abs(sk) - want) / std::max(1.0, want));
    // L = -P Q.
    const std::complex<double> lp = -P.Evaluate(hz[k]) * qk;
    worst_l = std::max(worst_l, std::abs(lk - lp) / std::max(1.0, std::abs(lp)));
    // magnitude_db is 20 log10 |re + j im| in every file.
    for (const CsvTable* t : {&q, &se, &l}) {
      const double mag = std::hypot(t->Column("re")[k], t->Column("im")[k]);
      worst_db = std::max(worst_db, std::abs(t->Column("magnitude_db")[k] - 20 * std::log10(mag)));
    }
    if (std::abs(hz[k] - 105.000105) <= 0.5) {
      band_max_db = std::max(band_max_db, se.Column("magnitude_db")[k]);
    }
  }
  EXPECT_LE(worst_se, 1e-9);
  EXPECT_LE(worst_l, 1e-9);
  EXPECT_LE(worst_db, 1e-9);
  // The notch depth is the largest |S_e| over the band: no grid point in the band exceeds it,
  // and the 0.01 Hz grid gets within a small fraction of a dB of it.
  const double depth = j.at("notch_depth_db")[0].get<double>();
  EXPECT_LE(band_max_db, depth + 1e-9);
  EXPECT_GT(band_max_db, depth - 0.1);
}

TEST_F(AnalyzeCliTest, AllOutputsAtOnce) {
  const std::string config = WriteConfig("case3.json", Case3());
  const CommandResult r =
      Analyze(config, "-o " + Quote(File("c.json")) + " --loop-out " + Quote(File("l.json")) +
                          " --csv-prefix " + Quote(File("x")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  for (const char* f : {"c.json", "l.json", "xq.csv", "xse.csv", "xl.csv"}) {
    EXPECT_NE(r.out.find("wrote " + File(f)), std::string::npos) << f << "\n" << Show(r);
  }
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"c.json", "case3.json", "l.json",
                                                               "xl.csv", "xq.csv", "xse.csv"}));
  EXPECT_EQ(json::parse(ReadBytes(File("c.json"))).at("predicted").at("closed_loop_stable"), false);
  EXPECT_EQ(sysid::ReadStateSpace(File("l.json")).order(), 12);
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit 2, one line, nothing written.

TEST_F(AnalyzeCliTest, ConfigNotJsonNamesLineAndColumn) {
  const std::string cfg = Write("bad.json",
                                "{\n  \"format\": \"flapkit.afc/1\",\n  \"sample_rate_hz\": 10000,,"
                                "\n  \"reference_hz\": 105\n}\n");
  ExpectConfigRejected(cfg, "", cfg + ":3:", {"invalid JSON"});
  ExpectConfigRejected(Write("empty.json", ""), "", File("empty.json") + ":", {"JSON"});
}

TEST_F(AnalyzeCliTest, ConfigOfAnotherFormat) {
  json c = Case2();
  c["format"] = "flapkit.statespace/1";
  ExpectConfigRejected(WriteConfig("c.json", c), "", File("c.json") + ": ",
                       {"format", "flapkit.afc/1"});
  // A model file given as the controller.
  ExpectConfigRejected(AppendixPlantPath(), "", AppendixPlantPath() + ": ", {"flapkit.afc/1"});
  ExpectConfigRejected(Write("arr.json", "[1, 2]\n"), "", File("arr.json") + ": ",
                       {"flapkit.afc/1"});
}

TEST_F(AnalyzeCliTest, NoHarmonics) {
  json c = Case2();
  c["harmonics"] = json::array();
  ExpectConfigRejected(WriteConfig("c.json", c), "", File("c.json") + ": ", {"no harmonics"});
  c.erase("harmonics");
  ExpectConfigRejected(WriteConfig("d.json", c), "", File("d.json") + ": ", {"harmonics"});
}

TEST_F(AnalyzeCliTest, DuplicatedHarmonicIndex) {
  json c = Case3();
  c["harmonics"][1]["index"] = 1;
  ExpectConfigRejected(WriteConfig("c.json", c), "", File("c.json") + ": ", {"index 1", "twice"});
}

TEST_F(AnalyzeCliTest, HarmonicIndexZero) {
  json c = Case2();
  c["harmonics"][0]["index"] = 0;
  ExpectConfigRejected(WriteConfig("c.json", c), "", File("c.json") + ": ",
                       {"index 0", "not positive"});
  c["harmonics"][0]["index"] = 1.5;
  ExpectConfigRejected(WriteConfig("d.json", c), "", File("d.json") + ": ", {"whole number"});
}

TEST_F(AnalyzeCliTest, SamplesPerCycleAtMostTwo) {
  json c = Case2();
  c.erase("reference_hz");
  c["samples_per_cycle"] = 2;
  ExpectConfigRejected(WriteConfig("c.json", c), "", File("c.json") + ": ",
                       {"samples_per_cycle", "above 2"});
  c["samples_per_cycle"] = 1.5;
  ExpectConfigRejected(WriteConfig("d.json", c), "", File("d.json") + ": ", {"above 2"});
}

TEST_F(AnalyzeCliTest, HarmonicAtOrAboveNyquist) {
  json c = Case2();
  c["harmonics"][0]["index"] = 48;  // 48 * 105 Hz = 5040 Hz > 5000 Hz
  ExpectConfigRejected(WriteConfig("c.json", c), "", File("c.json") + ": ",
                       {"harmonic 48", "Nyquist"});
  // N = 100 exactly: harmonic 50 sits at Nyquist itself.
  json d = Case3();
  d.erase("reference_hz");
  d["samples_per_cycle"] = 100;
  d["harmonics"][3]["index"] = 50;
  ExpectConfigRejected(WriteConfig("d.json", d), "", File("d.json") + ": ",
                       {"harmonic 50", "Nyquist"});
}

TEST_F(AnalyzeCliTest, ReferenceAndSamplesPerCycleDisagree) {
  json c = Case2();
  c["reference_hz"] = 100.0;
  ExpectConfigRejected(WriteConfig("c.json", c), "", File("c.json") + ": ",
                       {"reference_hz", "samples_per_cycle", "disagree"});
}

TEST_F(AnalyzeCliTest, PlantAtAnotherSampleRate) {
  json p = json::parse(ReadBytes(AppendixPlantPath()));
  p["sample_rate_hz"] = 5000;
  const std::string plant = Write("plant5k.json", p.dump(2));
  const std::string cfg = WriteConfig("c.json", Case2());
  ExpectRejected("--plant " + Quote(plant) + " --afc " + Quote(cfg), plant + ": ",
                 {"5000 Hz", "10000 Hz"});
  // The same for the model-based scheme's --model.
  json mb = Case2();
  mb["scheme"] = "model-based";
  const std::string mbc = WriteConfig("mb.json", mb);
  ExpectRejected(
      "--plant " + Quote(AppendixPlantPath()) + " --afc " + Quote(mbc) + " --model " + Quote(plant),
      plant + ": ", {"5000 Hz"});
}

TEST_F(AnalyzeCliTest, NonFiniteGamma) {
  const std::string text = Case2().dump(2);
  const std::string bad = "\"gamma\": -0.001";
  ASSERT_NE(text.find(bad), std::string::npos) << text;
  std::string t = text;
  t.replace(t.find(bad), bad.size(), "\"gamma\": 1e999");
  ExpectConfigRejected(Write("c.json", t), "", File("c.json") + ": ", {"finite"});
  t = text;
  t.replace(t.find(bad), bad.size(), "\"gamma\": null");
  ExpectConfigRejected(Write("d.json", t), "", File("d.json") + ": ", {"gamma", "number"});
}

TEST_F(AnalyzeCliTest, BandHzMustBePositive) {
  const std::string cfg = WriteConfig("c.json", Case2());
  ExpectConfigRejected(cfg, "--band-hz 0", "--band-hz is 0", {"positive"});
  ExpectConfigRejected(cfg, "--band-hz -1", "--band-hz is -1", {"positive"});
  ExpectConfigRejected(cfg, "--band-hz=-0.5", "--band-hz is -0.5", {"positive"});
  ExpectConfigRejected(cfg, "--band-hz nan", "--band-hz is nan", {"positive"});
  ExpectConfigRejected(cfg, "--band-hz abc", "", {"--band-hz", "abc"});
}

TEST_F(AnalyzeCliTest, MissingPlantOrConfig) {
  const std::string cfg = WriteConfig("c.json", Case2());
  ExpectRejected("--afc " + Quote(cfg), "", {"--plant", "required"});
  ExpectRejected("--plant " + Quote(AppendixPlantPath()), "", {"--afc", "required"});
}

TEST_F(AnalyzeCliTest, PlantOrConfigFileNotFound) {
  const std::string cfg = WriteConfig("c.json", Case2());
  const std::string missing = File("no_such_plant.json");
  ExpectRejected("--plant " + Quote(missing) + " --afc " + Quote(cfg), missing + ": ",
                 {"cannot read"});
  const std::string missing_cfg = File("no_such_config.json");
  ExpectConfigRejected(missing_cfg, "", missing_cfg + ": ", {"cannot read"});
  ExpectConfigRejected(dir_.path(), "", dir_.path() + ": ", {"folder"});
}

TEST_F(AnalyzeCliTest, ModelWithANonModelBasedScheme) {
  const std::string cfg = WriteConfig("c.json", Case2());
  ExpectConfigRejected(cfg, "--model " + Quote(AppendixPlantPath()), "--model",
                       {"model-based", "afc"});
  const std::string hrs = WriteConfig("h.json", Case3());
  ExpectConfigRejected(hrs, "--model " + Quote(AppendixPlantPath()), "--model",
                       {"model-based", "hrs"});
}

TEST_F(AnalyzeCliTest, OutputFolderDoesNotExist) {
  const std::string cfg = WriteConfig("c.json", Case2());
  const std::string base = "--plant " + Quote(AppendixPlantPath()) + " --afc " + Quote(cfg);
  const std::string gone = File("missing_folder");
  const std::vector<std::string> before = ListFolder(dir_.path());
  const std::vector<std::string> flags = {"-o", "--loop-out", "--csv-prefix"};
  for (const std::string& flag : flags) {
    SCOPED_TRACE(flag);
    // The other outputs into a real folder: they must not be written either.
    const std::string out = File("out");
    fs::remove_all(out);
    fs::create_directory(out);
    std::string args = base;
    for (const std::string& f : flags) {
      args += " " + f + " " +
              Quote((f == flag ? gone : out) + "/x" + (f == "--csv-prefix" ? "" : ".json"));
    }
    for (const std::string& extra : {std::string(), std::string(" --json")}) {
      const CommandResult r = RunFlapkit("analyze " + args + extra);
      ExpectOneLineError(r, gone + "/x", {"does not exist"});
      EXPECT_EQ(ListFolder(out), std::vector<std::string>{});
    }
    fs::remove_all(out);
    EXPECT_EQ(ListFolder(dir_.path()), before);
    EXPECT_FALSE(fs::exists(gone));
  }
}

TEST_F(AnalyzeCliTest, UnknownFlag) {
  const std::string cfg = WriteConfig("c.json", Case2());
  ExpectConfigRejected(cfg, "--frobnicate", "", {"--frobnicate"});
}

}  // namespace
}  // namespace analyze_cli_test
}  // namespace flapkit_test
