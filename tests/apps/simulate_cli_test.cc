// End-to-end tests of `flapkit simulate --plant MODEL.json --afc CONFIG.json` against the public
// contract (docs/cli.md: the `simulate` row, its JSON keys `rms_error`, `rms_u`,
// `u_saturated_samples`, the CSV columns `t,y_d,r,u,y,e`, the conventions y_d(k) = A_r sin(2 pi
// k / N), r = -y_d, e = y + r, exit codes, the one-line error form and atomic outputs). The
// design is the seed paper's case 2 (AFC, gamma = -0.001, phi = 0.4 rad, N = 95.238) on the
// Appendix plant (data/reference/appendix_plant_4th_order.json).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <complex>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/file_io.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace simulate_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kFs = 10000.0;
constexpr double kN = 95.238;

json Case2() {
  return json::parse(R"({"format": "flapkit.afc/1", "sample_rate_hz": 10000,
      "reference_hz": 105.0, "samples_per_cycle": 95.238, "scheme": "afc",
      "harmonics": [{"index": 1, "gamma": -0.001, "phi_rad": 0.4}], "u_limit": 1.0})");
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

class SimulateCliTest : public TempDirTest {
 protected:
  void SetUp() override { case2_ = WriteConfig("case2.json", Case2()); }

  std::string WriteConfig(const std::string& name, const json& config) const {
    return Write(name, config.dump(2) + "\n");
  }

  CommandResult Simulate(const std::string& args, const std::string& config = "") const {
    return RunFlapkit("simulate --plant " + Quote(AppendixPlantPath()) + " --afc " +
                      Quote(config.empty() ? case2_ : config) + " " + args);
  }
  // A successful `--json` run without warnings.
  json SimulateJson(const std::string& args, const std::string& config = "") const {
    return QuietJsonOutput(Simulate("--json " + args, config));
  }
  // SimulateJson(ARGS FLAG PATH) into *j, which must be a JSON object, and the CSV file it
  // wrote at `path` into *t, which must be readable (fatal failures: call it in
  // ASSERT_NO_FATAL_FAILURE).
  void SimulateWriting(const std::string& args, const std::string& flag, const std::string& path,
                       json* j, CsvTable* t) const {
    *j = SimulateJson(args + " " + flag + " " + Quote(path));
    ASSERT_TRUE(j->is_object());
    *t = ReadCsv(path);
    ASSERT_TRUE(t->ok);
  }
  // SimulateWriting, and the file's first line is `header` joined by commas, the header that
  // ReadCsv reads.
  void SimulateWritingHeader(const std::string& args, const std::string& flag,
                             const std::string& path, const std::vector<std::string>& header,
                             json* j, CsvTable* t) const {
    ASSERT_NO_FATAL_FAILURE(SimulateWriting(args, flag, path, j, t));
    std::string line;
    for (const std::string& name : header) line += (line.empty() ? "" : ",") + name;
    EXPECT_EQ(SplitLines(ReadBytes(path)).at(0), line);
    EXPECT_EQ(t->header, header);
  }
  // The y_d column of SimulateWriting(ARGS, --csv, ts.csv), which must have `rows` rows.
  void SimulateYd(const std::string& args, size_t rows, json* j, std::vector<double>* yd) const {
    CsvTable t;
    ASSERT_NO_FATAL_FAILURE(SimulateWriting(args, "--csv", File("ts.csv"), j, &t));
    ASSERT_EQ(t.rows(), rows);
    *yd = t.Column("y_d");
  }

  // `flapkit simulate ARGS` on bad input with --csv, --psd and --params-csv into an empty
  // folder, with and without --json: the contract's one-line error (exit 2) and no file
  // anywhere.
  void ExpectRejected(const std::string& args, const std::string& prefix,
                      const std::vector<std::string>& words) {
    const std::string out = File("out");
    const std::string outputs = " --csv " + Quote(out + "/ts.csv") + " --psd " +
                                Quote(out + "/psd.csv") + " --params-csv " + Quote(out + "/p.csv");
    ExpectRejectedLeavingNoFiles("simulate " + args, outputs, out, dir_.path(), prefix, words);
  }
  void ExpectCase2Rejected(const std::string& args, const std::string& prefix,
                           const std::vector<std::string>& words) {
    ExpectRejected("--plant " + Quote(AppendixPlantPath()) + " --afc " + Quote(case2_) + " " + args,
                   prefix, words);
  }

  std::string case2_;
};

// ---------------------------------------------------------------------------------------------
// Results.

TEST_F(SimulateCliTest, Case2ConvergesWithoutSaturation) {
  const json j = SimulateJson("--seconds 2");
  ASSERT_TRUE(j.is_object());
  for (const char* k : {"rms_error", "rms_u", "u_saturated_samples", "rms_error_without_control"}) {
    ASSERT_TRUE(j.contains(k)) << "missing key " << k;
  }
  ASSERT_TRUE(j.at("rms_error").is_number());
  ASSERT_TRUE(j.at("rms_error_without_control").is_number());
  const double rms = j.at("rms_error").get<double>();
  const double open = j.at("rms_error_without_control").get<double>();
  // Without control e = r = -sin(theta): RMS 1/sqrt(2) over the window [1, 2] s.
  EXPECT_NEAR(open, std::sqrt(0.5), 1e-3);
  EXPECT_GE(rms, 0.0);
  EXPECT_LT(rms, 1e-2 * open);
  EXPECT_EQ(j.at("u_saturated_samples"), 0);
  EXPECT_GT(j.at("rms_u").get<double>(), 0.0);
  EXPECT_EQ(j.at("samples"), 20000);
  EXPECT_EQ(j.at("window_s"), json::array({1.0, 2.0}));
  EXPECT_EQ(j.at("loop"), "adaptive-law");

  // At steady state the law's amplitude sqrt(alpha^2 + beta^2) is the input amplitude that
  // makes the plant's output the reference: 1 / |P(e^{j 2 pi / N})|.
  const sysid::StateSpace P = sysid::ReadStateSpace(AppendixPlantPath());
  const double want = 1.0 / std::abs(P.Evaluate(kFs / kN));
  ASSERT_EQ(j.at("harmonics").size(), 1u);
  EXPECT_NEAR(j.at("harmonics")[0].at("amplitude_final").get<double>(), want, 1e-2 * want);
  EXPECT_NEAR(j.at("rms_u").get<double>(), want / std::sqrt(2.0), 1e-2 * want);
}

TEST_F(SimulateCliTest, CsvColumnsFollowTheConventions) {
  const std::string csv = File("ts.csv");
  const json j = SimulateJson("--seconds 2 --csv " + Quote(csv));
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("outputs"), json::array({csv}));
  EXPECT_EQ(SplitLines(ReadBytes(csv)).at(0), "t,y_d,r,u,y,e");
  const CsvTable t = ReadCsv(csv);
  ASSERT_TRUE(t.ok);
  EXPECT_EQ(t.header, (std::vector<std::string>{"t", "y_d", "r", "u", "y", "e"}));
  ASSERT_EQ(t.rows(), 20000u);
  const auto &tt = t.Column("t"), &yd = t.Column("y_d"), &r = t.Column("r"), &u = t.Column("u"),
             &y = t.Column("y"), &e = t.Column("e");
  double worst_t = 0, worst_yd = 0, worst_e = 0;
  for (size_t k = 0; k < t.rows(); ++k) {
    worst_t = std::max(worst_t, std::abs(tt[k] - k / kFs));
    worst_yd = std::max(worst_yd, std::abs(yd[k] - std::sin(2 * M_PI * k / kN)));
    EXPECT_EQ(r[k], -yd[k]) << "row " << k + 2;
    worst_e = std::max(worst_e, std::abs(e[k] - (y[k] + r[k])));
  }
  EXPECT_LE(worst_t, 1e-12);
  EXPECT_LE(worst_yd, 1e-12);
  EXPECT_LE(worst_e, 1e-12);
  // Zero plant state and zero alpha, beta at k = 0: nothing moves yet.
  EXPECT_EQ(u[0], 0.0);
  EXPECT_EQ(y[0], 0.0);
  EXPECT_LE(MaxAbs(u), 1.0);
  // The RMS of e over the window [1, 2] s is the reported rms_error.
  double s = 0;
  for (size_t k = 10000; k < 20000; ++k) s += e[k] * e[k];
  EXPECT_NEAR(std::sqrt(s / 10000), j.at("rms_error").get<double>(),
              1e-9 * j.at("rms_error").get<double>());
}

TEST_F(SimulateCliTest, LtiEquivalentGivesTheSameRmsError) {
  const json a = SimulateJson("--seconds 2");
  const json l = SimulateJson("--seconds 2 --lti");
  ASSERT_TRUE(a.is_object() && l.is_object());
  EXPECT_EQ(l.at("loop"), "lti-equivalent");
  const double ra = a.at("rms_error").get<double>(), rl = l.at("rms_error").get<double>();
  EXPECT_GT(ra, 0.0);
  EXPECT_NEAR(rl, ra, 1e-9 * ra);
  EXPECT_NEAR(l.at("rms_u").get<double>(), a.at("rms_u").get<double>(),
              1e-9 * a.at("rms_u").get<double>());
}

TEST_F(SimulateCliTest, PsdPeaksAtTheReference) {
  json j;
  CsvTable t;
  ASSERT_NO_FATAL_FAILURE(
      SimulateWritingHeader("--seconds 2", "--psd", File("psd.csv"), {"hz", "density"}, &j, &t));
  const std::vector<double>& hz = t.Column("hz");
  const std::vector<double>& d = t.Column("density");
  ASSERT_EQ(hz.size(), 8192u / 2 + 1);  // one-sided, default segment 8192
  EXPECT_EQ(hz.front(), 0.0);
  EXPECT_NEAR(hz.back(), kFs / 2, 1e-9);
  size_t kmax = 0;
  for (size_t k = 0; k < d.size(); ++k) {
    EXPECT_GE(d[k], 0.0);
    if (d[k] > d[kmax]) kmax = k;
  }
  EXPECT_NEAR(hz[kmax], 105.0, 2 * kFs / 8192);
  EXPECT_NEAR(j.at("psd_peak_hz").get<double>(), hz[kmax], 1e-9);
  // y tracks a unit sinusoid: the PSD's integral is close to its variance 1/2.
  double integral = 0;
  for (size_t k = 1; k < d.size(); ++k) integral += 0.5 * (d[k] + d[k - 1]) * (hz[k] - hz[k - 1]);
  EXPECT_NEAR(integral, 0.5, 0.05);
}

TEST_F(SimulateCliTest, ParamsCsv) {
  const std::string p = File("p.csv");
  json j;
  CsvTable t;
  ASSERT_NO_FATAL_FAILURE(
      SimulateWritingHeader("--seconds 2", "--params-csv", p, {"t", "alpha_1", "beta_1"}, &j, &t));
  ASSERT_EQ(t.rows(), 2000u);  // every 10th of 20000 samples (default stride)
  for (size_t i = 0; i < t.rows(); ++i) {
    EXPECT_NEAR(t.Column("t")[i], 10.0 * i / kFs, 1e-12) << "row " << i + 2;
  }
  EXPECT_EQ(t.Column("alpha_1")[0], 0.0);
  EXPECT_EQ(t.Column("beta_1")[0], 0.0);
  const double amp = std::hypot(t.Column("alpha_1").back(), t.Column("beta_1").back());
  EXPECT_NEAR(amp, j.at("harmonics")[0].at("amplitude_final").get<double>(), 1e-3 * amp);

  const CommandResult two = Simulate("--seconds 2 --params-stride 1 --params-csv " + Quote(p));
  ASSERT_EQ(two.exit_code, 0) << Show(two);
  EXPECT_EQ(ReadCsv(p).rows(), 20000u);
}

TEST_F(SimulateCliTest, ULimitClipsAndWarns) {
  const std::string csv = File("ts.csv");
  const CommandResult r = Simulate("--seconds 2 --json --u-limit 0.1 --csv " + Quote(csv));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  const json j = JsonOutput(r);
  ASSERT_TRUE(j.is_object());
  EXPECT_GT(j.at("u_saturated_samples").get<long>(), 0);
  EXPECT_EQ(j.at("u_limit").get<double>(), 0.1);
  EXPECT_NE(r.err.find("flapkit: warning: "), std::string::npos) << Show(r);
  EXPECT_NE(r.err.find("clipped"), std::string::npos) << Show(r);
  EXPECT_EQ(r.err.find("error"), std::string::npos) << Show(r);
  const CsvTable t = ReadCsv(csv);
  ASSERT_TRUE(t.ok);
  ASSERT_EQ(t.rows(), 20000u);
  EXPECT_LE(MaxAbs(t.Column("u")), 0.1);
  // The clipped input cannot reach the amplitude 1/|P| ~ 0.62 needed: the error stays large.
  EXPECT_GT(j.at("rms_error").get<double>(), 0.1);

  // "none" lifts the config's limit: no clipping, no warning.
  const json n = SimulateJson("--seconds 2 --u-limit none");
  ASSERT_TRUE(n.is_object());
  EXPECT_EQ(n.at("u_saturated_samples"), 0);
  EXPECT_TRUE(n.at("u_limit").is_null());
}

TEST_F(SimulateCliTest, AmplitudeStep) {
  json j;
  std::vector<double> yd;
  ASSERT_NO_FATAL_FAILURE(SimulateYd("--seconds 1 --amplitude-step 0.5:0.5", 10000u, &j, &yd));
  double worst = 0;
  for (size_t k = 0; k < yd.size(); ++k) {
    const double a = k < 5000 ? 1.0 : 0.5;  // "from T seconds on": t = 0.5 s is sample 5000
    worst = std::max(worst, std::abs(yd[k] - a * std::sin(2 * M_PI * k / kN)));
  }
  EXPECT_LE(worst, 1e-12);
  // The steady-state window restarts at the step: the last half after it, [0.75, 1] s.
  EXPECT_NEAR(j.at("window_s")[0].get<double>(), 0.75, 1e-12);
  EXPECT_NEAR(j.at("rms_error_without_control").get<double>(), 0.5 * std::sqrt(0.5), 1e-3);
}

TEST_F(SimulateCliTest, FrequencyStepIsPhaseContinuous) {
  json j;
  std::vector<double> yd;
  ASSERT_NO_FATAL_FAILURE(SimulateYd("--seconds 2 --frequency-step 1:135", 20000u, &j, &yd));
  // A sinusoid of frequency w satisfies x(k+1) + x(k-1) = 2 cos(w) x(k).
  auto residual = [&](size_t k, double hz) {
    return std::abs(yd[k + 1] + yd[k - 1] - 2 * std::cos(2 * M_PI * hz / kFs) * yd[k]);
  };
  double before = 0, after = 0, after_old = 0;
  for (size_t k = 1; k + 1 <= 9999; ++k) before = std::max(before, residual(k, kFs / kN));
  for (size_t k = 10001; k + 1 < yd.size(); ++k) {
    after = std::max(after, residual(k, 135.0));
    after_old = std::max(after_old, residual(k, kFs / kN));
  }
  EXPECT_LE(before, 1e-9);
  EXPECT_LE(after, 1e-9);
  EXPECT_GT(after_old, 1e-3);  // the check can tell the two frequencies apart
  // Unit amplitude throughout and no jump at the switch (a step of at most one sample's phase).
  EXPECT_NEAR(MaxAbs(std::vector<double>(yd.begin() + 10000, yd.end())), 1.0, 1e-3);
  EXPECT_LE(std::abs(yd[10000] - yd[9999]), 2 * M_PI * 135.0 / kFs + 1e-12);
  // Upward zero crossings after the step come every fs / 135 = 74.07 samples.
  std::vector<double> ups;
  for (size_t k = 10001; k < yd.size(); ++k) {
    if (yd[k - 1] < 0 && yd[k] >= 0) ups.push_back(k - 1 + yd[k - 1] / (yd[k - 1] - yd[k]));
  }
  ASSERT_GT(ups.size(), 100u);
  EXPECT_NEAR((ups.back() - ups.front()) / (ups.size() - 1), kFs / 135.0, 1e-3);
  // The window is the last half after the step: [1.5, 2] s.
  EXPECT_NEAR(j.at("window_s")[0].get<double>(), 1.5, 1e-12);
}

TEST_F(SimulateCliTest, ModelBasedSchemeNeedsAModelAndMatchesAfcWithAnExactModel) {
  json mb = Case2();
  mb["scheme"] = "model-based";
  const std::string cfg = WriteConfig("mb.json", mb);
  ExpectRejected("--plant " + Quote(AppendixPlantPath()) + " --afc " + Quote(cfg) + " --seconds 2",
                 cfg + " has \"scheme\": \"model-based\"", {"--model"});

  const json afc = SimulateJson("--seconds 2");
  const json m = SimulateJson("--seconds 2 --model " + Quote(AppendixPlantPath()), cfg);
  ASSERT_TRUE(afc.is_object() && m.is_object());
  EXPECT_EQ(m.at("scheme"), "model-based");
  const double ra = afc.at("rms_error").get<double>();
  EXPECT_NEAR(m.at("rms_error").get<double>(), ra, 1e-9 * ra);
  EXPECT_NEAR(m.at("rms_u").get<double>(), afc.at("rms_u").get<double>(),
              1e-9 * afc.at("rms_u").get<double>());
  // And --model with a scheme that is not model-based is refused.
  ExpectCase2Rejected("--model " + Quote(AppendixPlantPath()), "--model", {"model-based", "afc"});
  // --lti is not defined for the model-based scheme.
  ExpectRejected("--plant " + Quote(AppendixPlantPath()) + " --afc " + Quote(cfg) + " --model " +
                     Quote(AppendixPlantPath()) + " --lti",
                 "--lti", {"model-based"});
}

TEST_F(SimulateCliTest, DisturbanceRaisesTheErrorWithoutControl) {
  const json base = SimulateJson("--seconds 2");
  const json d = SimulateJson("--seconds 2 --disturbance 2:0.1");
  ASSERT_TRUE(base.is_object() && d.is_object());
  const double b = base.at("rms_error_without_control").get<double>();
  const double w = d.at("rms_error_without_control").get<double>();
  EXPECT_GT(w, b);
  // e = r + v with v = 0.1 sin(2 theta): RMS sqrt(1/2 + 0.01/2).
  EXPECT_NEAR(w, std::sqrt(0.5 + 0.005), 1e-3);
  // AFC acts on the fundamental only: the second harmonic stays in the error.
  EXPECT_GT(d.at("rms_error").get<double>(), base.at("rms_error").get<double>());
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit 2, one line, nothing written.

TEST_F(SimulateCliTest, NegativeSeconds) {
  ExpectCase2Rejected("--seconds -1", case2_ + " with the flags given: ", {"duration", "-1"});
  ExpectCase2Rejected("--seconds 0", case2_ + " with the flags given: ", {"duration"});
}

TEST_F(SimulateCliTest, NegativeAmplitude) {
  ExpectCase2Rejected("--amplitude -0.5",
                      case2_ + " with the flags given: ", {"amplitude", "-0.5"});
}

TEST_F(SimulateCliTest, AmplitudeStepNotANumber) {
  ExpectCase2Rejected("--amplitude-step x:1", "--amplitude-step", {"\"x\"", "not a number"});
  ExpectCase2Rejected("--amplitude-step 0.5", "--amplitude-step", {"T:AMPLITUDE"});
  ExpectCase2Rejected("--amplitude-step 0.5:-1", case2_ + " with the flags given: ", {"A_r = -1"});
}

TEST_F(SimulateCliTest, SteadyWindowEmpty) {
  ExpectCase2Rejected("--seconds 3 --steady-window 2:1",
                      case2_ + " with the flags given: ", {"window", "empty"});
}

TEST_F(SimulateCliTest, SteadyWindowBeyondTheRun) {
  ExpectCase2Rejected("--seconds 1 --steady-window 0.5:1.5", "--steady-window ends at 1.5 s",
                      {"after the run"});
  ExpectCase2Rejected("--seconds 1 --steady-window 2:3", "--steady-window", {"after the run"});
}

TEST_F(SimulateCliTest, PsdShorterThanOneSegment) {
  ExpectCase2Rejected("--seconds 0.5 --psd-segment 8192", "--psd", {"5000 samples", "8192"});
}

// Without --psd-segment the segment halves from 8192 until the run holds one: 5000 samples at
// 10 kHz get 4096, so the bins are 10000 / 4096 Hz apart.
TEST_F(SimulateCliTest, PsdDefaultSegmentHalvesToFitTheRun) {
  const json j = SimulateJson("--seconds 0.5 --psd " + Quote(File("p.csv")));
  EXPECT_DOUBLE_EQ(j.at("psd_resolution_hz").get<double>(), 10000.0 / 4096.0);
}

TEST_F(SimulateCliTest, LtiWithFrequencyStep) {
  ExpectCase2Rejected("--seconds 2 --lti --frequency-step 1:135", "--lti", {"frequency"});
}

TEST_F(SimulateCliTest, LtiWithParamsCsv) {
  ExpectCase2Rejected("--seconds 1 --lti", "--params-csv", {"--lti"});
}

TEST_F(SimulateCliTest, DisturbanceIndexZero) {
  ExpectCase2Rejected("--disturbance 0:1", "--disturbance \"0:1\"", {"whole number >= 1"});
  ExpectCase2Rejected("--disturbance 1.5:1", "--disturbance", {"whole number"});
  ExpectCase2Rejected("--disturbance 1", "--disturbance", {"INDEX:AMPLITUDE"});
}

TEST_F(SimulateCliTest, UnknownFlag) { ExpectCase2Rejected("--frobnicate", "", {"--frobnicate"}); }

TEST_F(SimulateCliTest, MissingPlantAndBadFiles) {
  ExpectRejected("--afc " + Quote(case2_), "", {"--plant", "required"});
  const std::string missing = File("none.json");
  ExpectRejected("--plant " + Quote(missing) + " --afc " + Quote(case2_), missing + ": ",
                 {"cannot read"});
  json p = json::parse(ReadBytes(AppendixPlantPath()));
  p["sample_rate_hz"] = 5000;
  const std::string plant = Write("plant5k.json", p.dump(2));
  ExpectRejected("--plant " + Quote(plant) + " --afc " + Quote(case2_), plant + ": ", {"5000 Hz"});
}

TEST_F(SimulateCliTest, OutputFolderDoesNotExist) {
  const std::string gone = File("missing_folder");
  for (const std::string flag : {"--csv", "--psd", "--params-csv"}) {
    SCOPED_TRACE(flag);
    const CommandResult r = Simulate("--seconds 1 " + flag + " " + Quote(gone + "/x.csv"));
    ExpectOneLineError(r, gone + "/x.csv", {"does not exist"});
    EXPECT_FALSE(fs::exists(gone));
  }
  EXPECT_EQ(ListFolder(dir_.path()), std::vector<std::string>{"case2.json"});
}

// ---------------------------------------------------------------------------------------------
// --plot-prefix (issue 7): Ptime, Pparams and Ppsd, SVG or PNG, checked before any work.

// The plots are real drawings, not empty pages: an empty PLplot page is ~1-2 kB.
constexpr size_t kMinPlotBytes = 10000;

TEST_F(SimulateCliTest, PlotPrefixWritesTimeParamsAndPsdSvg) {
  const std::string prefix = File("case2_");
  const json j = SimulateJson("--seconds 2 --plot-prefix " + Quote(prefix));
  const std::vector<std::string> want = {prefix + "time.svg", prefix + "params.svg",
                                         prefix + "psd.svg"};
  ASSERT_TRUE(j.contains("plots")) << j.dump();
  EXPECT_EQ(j["plots"].get<std::vector<std::string>>(), want);
  EXPECT_EQ(j["outputs"], json::array()) << "plots are not CSV outputs";
  std::vector<std::string> svg;
  for (const std::string& name : want) {
    const std::string bytes = ReadBytes(name);
    EXPECT_TRUE(HasSvgSignature(bytes)) << name;
    EXPECT_GT(bytes.size(), kMinPlotBytes) << name;
    // Decimated: a 2 s run is 20,000 samples per line, drawn as at most 8,000 points.
    EXPECT_LT(bytes.size(), 2000000u) << name;
    svg.push_back(SvgText(bytes));
  }
  // Axis labels with units and the legend entries, as PLplot's svg driver writes them.
  for (const char* text : {"time (s)", "yd (reference)", "y (output)", "Tracking error"})
    EXPECT_NE(svg[0].find(text), std::string::npos) << text;
  for (const char* text : {"time (s)", "harmonic 1 (105 Hz)", "(u units)"})
    EXPECT_NE(svg[1].find(text), std::string::npos) << text;
  for (const char* text : {"frequency (Hz)", "dB", "with controller", "scheme afc",
                           "without controller", "Case 1, u = yd", "105 Hz"})
    EXPECT_NE(svg[2].find(text), std::string::npos) << text;
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"case2.json", "case2_params.svg",
                                                              "case2_psd.svg", "case2_time.svg"}));
}

TEST_F(SimulateCliTest, PlotFormatPngAndHumanOutputNamesTheFiles) {
  fs::create_directory(File("plots"));
  const std::string prefix = File("plots") + "/";
  const CommandResult r =
      Simulate("--seconds 1 --plot-prefix " + Quote(prefix) + " --plot-format png");
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  for (const char* name : {"time.png", "params.png", "psd.png"}) {
    const std::string bytes = ReadBytes(prefix + name);
    EXPECT_TRUE(HasPngSignature(bytes)) << name;
    EXPECT_GT(bytes.size(), kMinPlotBytes) << name;
    EXPECT_NE(r.out.find("wrote " + prefix + name + "\n"), std::string::npos) << Show(r);
  }
  EXPECT_EQ(ListFolder(File("plots")),
            (std::vector<std::string>{"params.png", "psd.png", "time.png"}));
}

TEST_F(SimulateCliTest, PlotPrefixWithLtiHasNoParamsPlot) {
  const std::string prefix = File("lti_");
  const json j = SimulateJson("--seconds 1 --lti --plot-prefix " + Quote(prefix));
  EXPECT_EQ(j["plots"].get<std::vector<std::string>>(),
            (std::vector<std::string>{prefix + "time.svg", prefix + "psd.svg"}));
  EXPECT_FALSE(fs::exists(prefix + "params.svg"));
  EXPECT_NE(SvgText(ReadBytes(prefix + "psd.svg")).find("LTI loop"), std::string::npos);
}

TEST_F(SimulateCliTest, NoPlotsGivesAnEmptyPlotsArray) {
  const json j = SimulateJson("--seconds 1");
  ASSERT_TRUE(j.contains("plots"));
  EXPECT_EQ(j["plots"], json::array());
}

TEST_F(SimulateCliTest, PlotFormatNotSvgOrPng) {
  const std::string prefix = Quote(File("out") + "/p_");
  ExpectCase2Rejected("--seconds 1 --plot-prefix " + prefix + " --plot-format bogus",
                      "--plot-format is 'bogus'", {"svg or png"});
  ExpectCase2Rejected("--seconds 1 --plot-prefix " + prefix + " --plot-format pdf",
                      "--plot-format is 'pdf'", {"svg or png"});
  // --plot-format alone has nothing to format.
  ExpectCase2Rejected("--seconds 1 --plot-format png", "", {"--plot-format", "--plot-prefix"});
}

TEST_F(SimulateCliTest, PlotPrefixFolderDoesNotExist) {
  const std::string gone = File("missing_folder");
  ExpectCase2Rejected("--seconds 1 --plot-prefix " + Quote(gone + "/p_"),
                      gone + "/p_time.svg: folder", {"does not exist"});
  // A file where the folder should be.
  ExpectCase2Rejected("--seconds 1 --plot-prefix " + Quote(case2_ + "/p_"), case2_ + "/p_time.svg",
                      {"does not exist"});
  EXPECT_FALSE(fs::exists(gone));
}

TEST_F(SimulateCliTest, PlotPrefixRunTooShortForThePsd) {
  // The default segment halves to fit the run; a segment given must fit.
  ExpectCase2Rejected("--seconds 0.5 --psd-segment 8192 --plot-prefix " + Quote(File("out") + "/p_"),
                      "--plot-prefix: the PSD plot needs one Welch segment (8192 samples)",
                      {"5000", "--psd-segment"});
}

TEST_F(SimulateCliTest, PlotsAreNotWrittenWhenALaterCheckFails) {
  // --lti with --params-csv (added by ExpectRejected) fails after the simulation; the plot
  // paths were valid, and still nothing may be written.
  ExpectCase2Rejected("--seconds 1 --lti --plot-prefix " + Quote(File("out") + "/p_"),
                      "--params-csv", {"--lti"});
}

}  // namespace
}  // namespace simulate_cli_test
}  // namespace flapkit_test
