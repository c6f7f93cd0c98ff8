// `flapkit identify --allow-unstable` on an unstable plant: the validation and the fit in the
// summary are from the least-squares initial state (a zero-state simulation of an unstable
// model means nothing), and the report says so; without the flag nothing changes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "sysid/state_space.h"
#include "sysid/validation.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace identify_unstable_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

constexpr double kFs = 1000.0;
constexpr long kSamples = 600;

// The truth, in real modal form: a real pole at 1.01 (a divergent mode: 1.01^600 = 391) and a
// lightly damped pair at 50 Hz, radius 0.98 (zeta about 0.064). D = 0.
sysid::StateSpace UnstablePlant() {
  sysid::StateSpace p;
  const double r = 0.98, th = 2.0 * M_PI * 50.0 / kFs;
  p.A = Eigen::MatrixXd::Zero(3, 3);
  p.A(0, 0) = 1.01;
  p.A(1, 1) = p.A(2, 2) = r * std::cos(th);
  p.A(1, 2) = -r * std::sin(th);
  p.A(2, 1) = r * std::sin(th);
  p.B = Eigen::VectorXd(3);
  p.B << 0.02, 1.0, 0.0;
  p.C = Eigen::RowVectorXd(3);
  p.C << 1.0, 0.3, 0.5;
  p.D = 0.0;
  p.sample_rate_hz = kFs;
  return p;
}

// A record cut out of a longer run (it does not start from rest: x0 below), white input of unit
// variance, white output noise of standard deviation 0.01 (the output's RMS is about 30).
std::string WriteRecord(const TempDir& dir, const std::string& name, uint64_t seed,
                        sysid::StateSpace* truth, Eigen::VectorXd* u_out, Eigen::VectorXd* y_out) {
  *truth = UnstablePlant();
  Eigen::VectorXd x0(3);
  x0 << 2.0, -1.0, 1.5;
  const Eigen::VectorXd u = WhiteNoise(kSamples, 1.0, seed);
  const Eigen::VectorXd y = sysid::Simulate(*truth, u, x0) + WhiteNoise(kSamples, 0.01, seed + 1);
  std::string text = "t,u,y\n";
  char buf[96];
  for (long k = 0; k < kSamples; ++k) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g\n", k / kFs, u(k), y(k));
    text += buf;
  }
  WriteText(dir.File(name), text);
  *u_out = u;
  *y_out = y;
  return dir.File(name);
}

// With --allow-unstable (and --no-detrend: the mean of a divergent record is no operating point;
// with it removed even the truth fits 42 % from its estimated state): the JSON's fit_percent is
// the fit from the estimated initial state (fit_basis "x0"), high, and close to the truth's own
// fit on the validation record (computed here from the truth the record was made with);
// measured 99.9945 % against the truth's 99.9946 %. The zero-state fit is reported apart and
// is far lower (-23 %: the record's initial state in the divergent mode is left unexplained);
// the residual tests are on the x0 residual (white, max |r| 0.067 against the band 0.144);
// the summary says which basis.
// Without the flag the model is stabilised and the fit is the zero-state one, as before.
TEST(IdentifyUnstableTest, AllowUnstableValidatesFromTheEstimatedInitialState) {
  TempDir dir;
  sysid::StateSpace truth;
  Eigen::VectorXd ue, ye, uv, yv;
  const std::string est = WriteRecord(dir, "est.csv", 100, &truth, &ue, &ye);
  const std::string val = WriteRecord(dir, "val.csv", 200, &truth, &uv, &yv);
  const sysid::ValidationReport truth_fit =
      sysid::ValidateModel(truth, uv, yv, false, 25, sysid::FitBasis::kInitialState);

  const std::string model = dir.File("m.json");
  const std::string args = "identify " + Quote(est) + " --order 3 --validate " + Quote(val) +
                           " --no-detrend --allow-unstable -o " + Quote(model);
  const json j = JsonOutput(RunFlapkit(args + " --json"));
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("fit_basis"), "x0");
  EXPECT_FALSE(j.at("stable").get<bool>());
  EXPECT_NEAR(j.at("max_pole_radius").get<double>(), 1.01, 1e-4);
  const double fit = j.at("fit_percent").get<double>();
  EXPECT_EQ(fit, j.at("fit_percent_x0").get<double>());
  EXPECT_GT(fit, 99.0);
  EXPECT_GT(fit, truth_fit.fit_percent_x0 - 0.1) << "truth " << truth_fit.fit_percent_x0;
  EXPECT_LT(j.at("fit_percent_zero_state").get<double>(), fit - 20.0);
  const sysid::StateSpace m = sysid::ReadStateSpace(model);
  EXPECT_EQ(m.provenance.at("fit_basis"), "x0");
  EXPECT_EQ(m.provenance.at("fit_percent").get<double>(), fit);
  // The residual tests are on the x0 residual: the reported whiteness is that of the model's
  // x0 residual (recomputed from the written model), and far from the zero-state residual's,
  // which holds the divergent free response (its lag-1 correlation is about 1).
  const double white_x0 = j.at("residual_whiteness").at("max_abs").get<double>();
  EXPECT_NEAR(
      white_x0,
      sysid::ValidateModel(m, uv, yv, false, 25, sysid::FitBasis::kInitialState).whiteness.max_abs,
      1e-9);
  const double white_zero = sysid::ValidateModel(m, uv, yv, false).whiteness.max_abs;
  EXPECT_GT(white_zero, 0.5);
  EXPECT_TRUE(j.at("residual_whiteness").at("passed").get<bool>()) << white_x0;

  const CommandResult text = RunFlapkit(args);
  EXPECT_EQ(text.exit_code, 0) << Show(text);
  EXPECT_NE(text.out.find("model: UNSTABLE"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("(--allow-unstable: the fit and the residual tests below are from the "
                          "estimated initial state"),
            std::string::npos)
      << text.out;

  // Without --allow-unstable: the existing behaviour (a stabilised model, the zero-state fit).
  const std::string stable_model = dir.File("s.json");
  const json s = JsonOutput(RunFlapkit("identify " + Quote(est) + " --order 3 --validate " +
                                       Quote(val) + " --json -o " + Quote(stable_model)));
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s.at("fit_basis"), "zero_state");
  EXPECT_TRUE(s.at("stable").get<bool>());
  EXPECT_EQ(s.at("fit_percent").get<double>(), s.at("fit_percent_zero_state").get<double>());
  // The zero-state fit, recomputed from the written model (the CSV and JSON round-trip exactly;
  // 1e-9 allows for a different evaluation order only).
  EXPECT_NEAR(s.at("fit_percent").get<double>(),
              sysid::ValidateModel(sysid::ReadStateSpace(stable_model), uv, yv).fit_percent, 1e-9);
  const CommandResult stext =
      RunFlapkit("identify " + Quote(est) + " --order 3 --validate " + Quote(val));
  EXPECT_EQ(stext.out.find("--allow-unstable:"), std::string::npos) << stext.out;
}

}  // namespace
}  // namespace identify_unstable_test
}  // namespace flapkit_test
