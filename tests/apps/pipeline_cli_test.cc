// End-to-end tests of the pipeline on plants other than the sample one (issue 18): a plain
// 4th-order plant with modes at 40 and 180 Hz sampled at 1 kHz, tuned for f_r = 25 Hz with 3
// harmonics, and a second one at another rate and reference (modes at 75 and 320 Hz, 2 kHz,
// f_r = 60 Hz, 2 harmonics). Each goes identify -> bode -> reduce -> tune -> analyze ->
// simulate -> report on the default tuning flags. The records are made here from a known
// truth, so that the identified model can be checked against it: the modes are built from their
// discrete poles z = exp(s T), s = -zeta w_n + j w_n sqrt(1 - zeta^2), whose natural frequency
// |ln z| / (2 pi T) is w_n / (2 pi) exactly. Records are short (3000 samples) and the orders
// small, so that each test costs well under a second in Release.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace pipeline_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Mode {
  double hz, zeta;
};

struct PlantCase {
  double fs;
  std::vector<Mode> modes;
  double reference_hz;
  int harmonics;
};

// The 40/180 Hz plant of the issue (damping 2 %: with it the old absolute notch half-width,
// 0.5 Hz, is infeasible at 25 Hz) and the second case.
PlantCase Plain4th() { return {1000.0, {{40.0, 0.02}, {180.0, 0.02}}, 25.0, 3}; }
PlantCase Other4th() { return {2000.0, {{75.0, 0.04}, {320.0, 0.06}}, 60.0, 2}; }

// Parallel second-order modes in real modal form, each with unit DC gain:
// A_i = rho [[cos th, -sin th], [sin th, cos th]], rho = exp(-zeta w T),
// th = w T sqrt(1 - zeta^2), B_i = [1; 0], C_i scaled so that C_i (I - A_i)^-1 B_i = 1.
sysid::StateSpace Truth(const PlantCase& c) {
  const int n = 2 * static_cast<int>(c.modes.size());
  sysid::StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::VectorXd::Zero(n);
  s.C = Eigen::RowVectorXd::Zero(n);
  s.sample_rate_hz = c.fs;
  for (size_t i = 0; i < c.modes.size(); ++i) {
    const double w = 2 * M_PI * c.modes[i].hz, T = 1.0 / c.fs, z = c.modes[i].zeta;
    const double rho = std::exp(-z * w * T), th = w * T * std::sqrt(1 - z * z);
    Eigen::Matrix2d a;
    a << rho * std::cos(th), -rho * std::sin(th), rho * std::sin(th), rho * std::cos(th);
    const Eigen::Vector2d b(1.0, 0.0);
    const Eigen::RowVector2d c0(0.0, 1.0);
    const double dc = c0 * (Eigen::Matrix2d::Identity() - a).inverse() * b;
    s.A.block<2, 2>(2 * i, 2 * i) = a;
    s.B.segment<2>(2 * i) = b;
    s.C.segment<2>(2 * i) = c0 / dc;
  }
  s.provenance = {{"method", "truth of tests/apps/pipeline_cli_test.cc"}};
  return s;
}

// A record t,u,y of the truth driven by white noise (std 1), with white output noise (std
// 0.01, about 1 % of y's RMS).
void WriteRecord(const sysid::StateSpace& truth, long samples, uint64_t seed,
                 const std::string& path) {
  const Eigen::VectorXd u = WhiteNoise(samples, 1.0, seed);
  const Eigen::VectorXd y = sysid::Simulate(truth, u) + WhiteNoise(samples, 0.01, seed + 1);
  std::string text = "t,u,y\n";
  char buf[128];
  for (long k = 0; k < samples; ++k) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g\n", k / truth.sample_rate_hz, u(k), y(k));
    text += buf;
  }
  WriteText(path, text);
}

std::string F(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

json RunJson(const std::string& args) {
  const CommandResult r = RunFlapkit(args + " --json");
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << Show(r);
  return JsonOutput(r);
}

void RunPipeline(const PlantCase& c, bool report_with_tune_options) {
  TempDir dir;
  const sysid::StateSpace truth = Truth(c);
  const std::string truth_path = dir.File("truth.json");
  sysid::WriteStateSpace(truth, truth_path);
  WriteRecord(truth, 3000, 11, dir.File("ident.csv"));
  WriteRecord(truth, 3000, 21, dir.File("validate.csv"));
  const std::string model = dir.File("model.json"), reduced = dir.File("model_2.json"),
                    controller = dir.File("controller.json");

  // identify: a 4th-order model that fits the validation record (1 % noise: about 99.99 % of
  // the output's energy is the plant's, so the fit is above 95 %).
  const json ident = RunJson("identify " + Quote(dir.File("ident.csv")) + " --order 4 --validate " +
                             Quote(dir.File("validate.csv")) + " -o " + Quote(model));
  EXPECT_GT(ident.at("fit_percent").get<double>(), 95.0) << ident.dump(2);
  // The residual tests state their false-alarm rate over all lags (Bonferroni, 1 %).
  EXPECT_DOUBLE_EQ(ident.at("residual_input_correlation").at("false_alarm_rate").get<double>() +
                       1.0,
                   1.01);

  // bode: the identified modes are the truth's, to 1 %.
  const json bode = RunJson("bode " + Quote(model));
  std::vector<double> nat = bode.at("natural_frequencies_hz").get<std::vector<double>>();
  ASSERT_EQ(nat.size(), c.modes.size()) << bode.dump(2);
  std::sort(nat.begin(), nat.end());
  for (size_t i = 0; i < nat.size(); ++i) EXPECT_NEAR(nat[i], c.modes[i].hz, 0.01 * c.modes[i].hz);

  // reduce: to 2 states.
  const json red = RunJson("reduce " + Quote(model) + " --order 2 -o " + Quote(reduced));
  EXPECT_EQ(red.at("order").get<int>(), 2);

  // tune on default flags: feasible, the margins and the notch requirement met, the band the
  // default that scales with f_r (0.5 Hz at 105 Hz).
  const std::string ref = F(c.reference_hz), nh = std::to_string(c.harmonics);
  const json tune = RunJson("tune --plant " + Quote(model) + " --reference-hz " + ref +
                            " --harmonics " + nh + " -o " + Quote(controller));
  EXPECT_TRUE(tune.at("feasible").get<bool>());
  const double band = 0.5 * c.reference_hz / 105.0;
  EXPECT_NEAR(tune.at("config").at("predicted").at("tuned").at("band_hz").get<double>(), band,
              1e-12);
  EXPECT_TRUE(tune.at("closed_loop_stable").get<bool>());
  EXPECT_GE(tune.at("gain_margin_db").is_null() ? 1e9 : tune.at("gain_margin_db").get<double>(),
            6.0);
  EXPECT_GE(tune.at("phase_margin_deg").get<double>(), 45.0);
  const std::vector<double> tuned_notch = tune.at("notch_depth_db").get<std::vector<double>>();
  ASSERT_EQ(tuned_notch.size(), static_cast<size_t>(c.harmonics));
  for (double d : tuned_notch) EXPECT_LE(d, -3.0);

  // analyze on the model it was tuned on: the band tune used, and tune's notches exactly.
  const json an = RunJson("analyze --plant " + Quote(model) + " --afc " + Quote(controller));
  EXPECT_EQ(an.at("band_source"), "tuned");
  EXPECT_NEAR(an.at("band_hz").get<double>(), band, 1e-12);
  for (int i = 0; i < c.harmonics; ++i) {
    EXPECT_NEAR(an.at("notch_depth_db")[i].get<double>(), tuned_notch[i], 1e-6) << i;
  }
  // ... and on the truth: stable, with notches (the model is 1 % off at most).
  const json an_truth = RunJson("analyze --plant " + Quote(truth_path) + " --afc " +
                                Quote(controller));
  EXPECT_TRUE(an_truth.at("closed_loop_stable").get<bool>()) << an_truth.dump(2);
  for (int i = 0; i < c.harmonics; ++i) {
    EXPECT_LE(an_truth.at("notch_depth_db")[i].get<double>(), 0.0) << i;
  }

  // simulate on the truth for 3 s: the error is well below the error without control.
  const json sim = RunJson("simulate --plant " + Quote(truth_path) + " --afc " +
                           Quote(controller) + " --seconds 3");
  ASSERT_TRUE(sim.at("rms_error").is_number()) << sim.dump(2);
  EXPECT_LT(sim.at("rms_error").get<double>(),
            0.3 * sim.at("rms_error_without_control").get<double>())
      << sim.dump(2);
  // The model-based scheme from the flags alone (no hand-edited config), driven by the model.
  const json mb = RunJson("simulate --plant " + Quote(truth_path) + " --afc " +
                          Quote(controller) + " --scheme model-based --model " + Quote(model) +
                          " --seconds 3");
  EXPECT_EQ(mb.at("scheme"), "model-based");
  ASSERT_TRUE(mb.at("rms_error").is_number()) << mb.dump(2);
  EXPECT_LT(mb.at("rms_error").get<double>(),
            0.3 * mb.at("rms_error_without_control").get<double>())
      << mb.dump(2);

  // report on default flags, with the plots.
  const std::string out = dir.File("report");
  const json rep = RunJson("report --data " + Quote(dir.File("ident.csv")) + " --validate " +
                           Quote(dir.File("validate.csv")) + " --order 4 --reduce 2 " +
                           "--reference-hz " + ref + " --harmonics " + nh + " --out " +
                           Quote(out) + " --quiet");
  EXPECT_TRUE(fs::exists(out + "/index.html"));
  ASSERT_TRUE(rep.at("rms_error").is_number()) << rep.dump(2);
  EXPECT_LT(rep.at("rms_error").get<double>(),
            0.5 * rep.at("rms_error_without_control").get<double>());
  // The files name their final paths, not the staging folder they were written in.
  for (const char* name : {"model_4.json", "model_2.json", "controller.json",
                           "controller_analyzed.json", "afc_controller.h"}) {
    const std::string text = ReadBytes(out + "/" + name);
    EXPECT_FALSE(text.empty()) << name;
    EXPECT_EQ(text.find(".report-tmp"), std::string::npos) << name;
  }
  const json ctl = json::parse(ReadBytes(out + "/controller.json"));
  EXPECT_EQ(ctl.at("predicted").at("tuned").at("plants")[0].get<std::string>(),
            fs::path(out + "/model_4.json").lexically_normal().string());
  if (!report_with_tune_options) return;

  // report passes tune's options on: the band, the notch requirement, a modulus margin.
  const std::string out2 = dir.File("report2");
  RunJson("report --data " + Quote(dir.File("ident.csv")) + " --order 4 --reduce 2 " +
          "--reference-hz " + ref + " --harmonics " + nh + " --band-hz 0.2 --max-notch-db -6 " +
          "--min-modulus-margin 0.3 --out " + Quote(out2) + " --quiet");
  const json tuned = json::parse(ReadBytes(out2 + "/controller.json")).at("predicted");
  EXPECT_DOUBLE_EQ(tuned.at("tuned").at("band_hz").get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(tuned.at("tuned").at("min_modulus_margin").get<double>(), 0.3);
  EXPECT_GE(tuned.at("modulus_margin").get<double>(), 0.3);
  for (const json& d : tuned.at("notch_depth_db")) EXPECT_LE(d.get<double>(), -6.0);
}

TEST(PipelineCliTest, PlainPlantModesAt40And180HzAt1kHzWith25HzReference) {
  RunPipeline(Plain4th(), false);
}

TEST(PipelineCliTest, SecondPlantModesAt75And320HzAt2kHzWith60HzReference) {
  RunPipeline(Other4th(), true);
}

// A notch half-width far too wide for the 25 Hz plant (+-1 Hz, 8 times the default f_r / 210):
// infeasible, and the message names what binds, the half-width among them, with a value that
// accepts the best design found; tune with that value succeeds.
TEST(PipelineCliTest, InfeasibleBandIsNamedWithAHalfWidthThatWorks) {
  TempDir dir;
  const PlantCase c = Plain4th();
  const std::string plant = dir.File("truth.json");
  sysid::WriteStateSpace(Truth(c), plant);
  const std::string base = "tune --plant " + Quote(plant) + " --reference-hz 25 --harmonics 3";
  const CommandResult r = RunFlapkit(base + " --band-hz 1");
  ExpectOneLineError(r, 1, "no design meets the constraints");
  EXPECT_NE(r.err.find("over +-1 Hz"), std::string::npos) << Show(r);
  EXPECT_NE(r.err.find("binding: "), std::string::npos) << Show(r);
  const std::string key = "--notch-half-width-hz ";
  const size_t at = r.err.find(key);
  ASSERT_NE(at, std::string::npos) << Show(r);
  const double b = std::stod(r.err.substr(at + key.size()));
  EXPECT_GT(b, 0.0);
  EXPECT_LT(b, 1.0);
  const CommandResult ok = RunFlapkit(base + " --notch-half-width-hz " + F(b) + " --json");
  EXPECT_EQ(ok.exit_code, 0) << Show(ok);
}

}  // namespace
}  // namespace pipeline_cli_test
}  // namespace flapkit_test
