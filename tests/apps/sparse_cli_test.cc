// End-to-end tests of the sparse descriptor models of issue 8 on the command line:
// `reduce --mtx`, `bode --mtx` and `compare mtx:PREFIX` (docs/cli.md, "Extensions").
//
// Reference models, written by hand below as Matrix Market files, each with its transfer function
// derived by hand (the independent reference) and, where useful, its dense twin as a
// flapkit.statespace/1 model:
//
//  "two": E = [1 1; 0 2], A = [0.5 0.25; 0 0.5], B = [2; 2], C = [1 1], D = 0.5.
//     A = E diag(0.5, 0.25) and B = E [1; 1], so (zE - A)^{-1} B = (z I - diag(0.5, 0.25))^{-1}
//     E^{-1} B = [1/(z - 0.5); 1/(z - 0.25)] and
//         G(z) = 0.5 + 1/(z - 0.5) + 1/(z - 0.25),   G(1) = 0.5 + 2 + 4/3 = 23/6.
//     Both poles are real and positive, so |G(e^{jw})| is largest at w = 0 (a band-edge peak).
//     Dense twin: A = diag(0.5, 0.25), B = [1; 1], same C and D.
//  "res": E = I (no _E file), A = r [cos t  -sin t; sin t  cos t], B = [1; 0], C = [0 1], no _D
//     file (D = 0), r = 0.98, t = 2 pi 100/1000 (fs = 1000 Hz): zI - A = [z-c s; -s z-c] with
//     c = r cos t, s = r sin t, so G(z) = s / ((z - c)^2 + s^2): a resonance near 100 Hz. Dense
//     twin: the same matrices.
//  "three": E = diag(1, 2, 4), A = diag(0.9, 1, -1.2), B = [1; 2; 4], C = [1 0.5 0.1], D = 0.2:
//     E^{-1} A = diag(0.9, 0.5, -0.3), E^{-1} B = [1; 1; 1], so
//         G(z) = 0.2 + 1/(z - 0.9) + 0.5/(z - 0.5) + 0.1/(z + 0.3).
//     Dense twin: A = diag(0.9, 0.5, -0.3), B = [1; 1; 1], same C and D; its exact Hankel
//     singular values (sysid::ReduceModel) are the reference for the LR-ADI approximations.
//  The beam: scripts/gen_beam.py (SYNTHETIC clamped-free Euler-Bernoulli beam, backward Euler,
//     DC gain exactly 1 by construction), 2,000 states.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/balanced_truncation.h"
#include "sysid/frequency_response.h"
#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace sparse_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;
using Complex = std::complex<double>;

// Sparse LU solves of a 2- or 3-state pencil against the hand formula: rounding only.
constexpr double kSolveTol = 1e-13;
// The LR-ADI stops at a relative Gramian residual of 1e-10 (the default --tolerance): the
// approximate Hankel singular values then agree with the exact ones to about that, relative to
// the largest (measured on "three": below 1e-12).
constexpr double kHsvTol = 1e-8;
// The approximate error bound sums only the computed Hankel singular values; the neglected
// ones are below the ADI tolerance times the largest. Slack for that and for rounding.
constexpr double kBoundSlack = 1e-8;

constexpr double kResRadius = 0.98;
constexpr double kResFs = 1000.0;
const double kResTheta = 2 * M_PI * 100.0 / kResFs;

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string Coordinate(int rows, int cols, const std::vector<std::string>& entries) {
  std::string s = "%%MatrixMarket matrix coordinate real general\n% written by hand (test)\n" +
                  std::to_string(rows) + " " + std::to_string(cols) + " " +
                  std::to_string(entries.size()) + "\n";
  for (const std::string& e : entries) s += e + "\n";
  return s;
}

std::string Array(int rows, int cols, const std::vector<double>& column_major) {
  std::string s = "%%MatrixMarket matrix array real general\n" + std::to_string(rows) + " " +
                  std::to_string(cols) + "\n";
  for (double v : column_major) s += Num(v) + "\n";
  return s;
}

Complex ZOf(double hz, double fs) { return std::polar(1.0, 2 * M_PI * hz / fs); }

Complex GTwo(Complex z) { return 0.5 + 1.0 / (z - 0.5) + 1.0 / (z - 0.25); }

Complex GRes(Complex z) {
  const double c = kResRadius * std::cos(kResTheta), s = kResRadius * std::sin(kResTheta);
  return s / ((z - c) * (z - c) + s * s);
}

class SparseCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteText(File("two_E.mtx"), Coordinate(2, 2, {"1 1 1", "1 2 1", "2 2 2"}));
    WriteText(File("two_A.mtx"), Coordinate(2, 2, {"1 1 0.5", "1 2 0.25", "2 2 0.5"}));
    WriteText(File("two_B.mtx"), Array(2, 1, {2, 2}));
    WriteText(File("two_C.mtx"), Coordinate(1, 2, {"1 1 1", "1 2 1"}));
    WriteText(File("two_D.mtx"), Array(1, 1, {0.5}));
    Eigen::MatrixXd A2(2, 2);
    A2 << 0.5, 0, 0, 0.25;
    sysid::WriteStateSpace(
        MakeStateSpace(A2, Eigen::VectorXd::Ones(2), Eigen::RowVectorXd::Ones(2), 0.5, 100.0),
        File("two.json"));

    const double c = kResRadius * std::cos(kResTheta), s = kResRadius * std::sin(kResTheta);
    WriteText(
        File("res_A.mtx"),
        Coordinate(2, 2, {"1 1 " + Num(c), "1 2 " + Num(-s), "2 1 " + Num(s), "2 2 " + Num(c)}));
    WriteText(File("res_B.mtx"), Coordinate(2, 1, {"1 1 1"}));
    WriteText(File("res_C.mtx"), Array(1, 2, {0, 1}));
    Eigen::MatrixXd Ar(2, 2);
    Ar << c, -s, s, c;
    Eigen::RowVectorXd Cr(2);
    Cr << 0, 1;
    sysid::WriteStateSpace(MakeStateSpace(Ar, Eigen::Vector2d(1, 0), Cr, 0.0, kResFs),
                           File("res.json"));

    WriteText(File("three_E.mtx"), Coordinate(3, 3, {"1 1 1", "2 2 2", "3 3 4"}));
    WriteText(File("three_A.mtx"), Coordinate(3, 3, {"1 1 0.9", "2 2 1", "3 3 -1.2"}));
    WriteText(File("three_B.mtx"), Array(3, 1, {1, 2, 4}));
    WriteText(File("three_C.mtx"), Coordinate(1, 3, {"1 1 1", "1 2 0.5", "1 3 0.1"}));
    WriteText(File("three_D.mtx"), Array(1, 1, {0.2}));
  }

  std::string File(const std::string& name) const { return dir_.File(name); }
  std::string Prefix(const std::string& name) const { return Quote(File(name)); }

  sysid::StateSpace ThreeDense() const {
    Eigen::MatrixXd A = Eigen::Vector3d(0.9, 0.5, -0.3).asDiagonal();
    return MakeStateSpace(A, Eigen::VectorXd::Ones(3), Eigen::RowVector3d(1, 0.5, 0.1), 0.2,
                          1000.0);
  }

  // The SYNTHETIC beam of scripts/gen_beam.py with `states` states at 10 kHz, as PREFIX.
  std::string Beam(int states) const {
    const std::string prefix = File("beam" + std::to_string(states));
    const CommandResult r =
        flapkit_test::Run("python3 " + Quote(SourcePath("scripts/gen_beam.py")) + " " +
                          Quote(prefix) + " --states " + std::to_string(states) + " --fs 10000");
    EXPECT_EQ(r.exit_code, 0) << Show(r);
    return prefix;
  }

  // Bad input to `ARGS -o/--csv OUT`: the contract's error, exit `code`, and nothing written in
  // a fresh output folder.
  void ExpectRejected(const std::string& args, const std::string& out_flag, int code,
                      const std::vector<std::string>& words) {
    SCOPED_TRACE(args);
    TempDir out;
    const CommandResult r = RunFlapkit(args + " " + out_flag + " " + Quote(out.File("out")));
    ASSERT_FALSE(r.err.empty()) << Show(r);
    ExpectOneLineError(r, code, words.front());
    for (const std::string& w : words) {
      EXPECT_NE(r.err.find(w), std::string::npos) << "missing '" << w << "'\n" << Show(r);
    }
    EXPECT_EQ(ListFolder(out.path()), std::vector<std::string>{}) << "a file was written";
  }
  void ExpectReduceRejected(const std::string& args, int code,
                            const std::vector<std::string>& words) {
    ExpectRejected("reduce " + args, "-o", code, words);
  }
  void ExpectBodeRejected(const std::string& args, const std::vector<std::string>& words) {
    ExpectRejected("bode " + args, "--csv", 2, words);
  }

  TempDir dir_;
};

// ---------------------------------------------------------------------------------------------
// bode --mtx and compare mtx:PREFIX against the hand derivations.

TEST_F(SparseCliTest, BodeMatchesTheHandDerivedTransferFunction) {
  const std::string csv = File("two.csv");
  const json j = QuietJsonOutput(RunFlapkit("bode --mtx " + Prefix("two") +
                                            " --fs 100 --points 50 --json --csv " + Quote(csv)));
  EXPECT_EQ(j.at("order"), 2);
  EXPECT_EQ(j.at("kind"), "sparse");
  EXPECT_EQ(j.at("identity_E"), false);
  EXPECT_EQ(j.at("evaluation"), "sparse-lu");
  EXPECT_NEAR(j.at("dc_gain").get<double>(), 23.0 / 6.0, kSolveTol);
  EXPECT_NEAR(j.at("dc_gain_db").get<double>(), 20 * std::log10(23.0 / 6.0), 1e-12);
  EXPECT_EQ(j.at("peak_at_band_edge"), true);  // real positive poles: largest at DC
  EXPECT_EQ(j.at("peak_hz").get<double>(), 0.0);
  EXPECT_NEAR(j.at("peak_gain").get<double>(), 23.0 / 6.0, kSolveTol);
  EXPECT_EQ(j.at("natural_frequencies_hz"), nullptr);  // poles are not computed
  EXPECT_EQ(j.at("stable"), nullptr);
  EXPECT_NE(j.at("poles_note").get<std::string>().find("not computed"), std::string::npos);
  EXPECT_EQ(j.at("from_hz").get<double>(), 0.01);  // fs/10^4, as for dense models
  EXPECT_EQ(j.at("to_hz").get<double>(), 50.0);

  const CsvTable t = ReadCsv(csv);
  ASSERT_TRUE(t.ok);
  EXPECT_EQ(t.header, (std::vector<std::string>{"hz", "magnitude_db", "phase_deg", "re", "im"}));
  ASSERT_EQ(t.rows(), 50u);
  const std::vector<double> grid = sysid::LogGrid(0.01, 50.0, 50);
  for (size_t k = 0; k < t.rows(); ++k) {
    EXPECT_EQ(t.Column("hz")[k], grid[k]);
    const Complex g = GTwo(ZOf(grid[k], 100.0));
    EXPECT_NEAR(t.Column("re")[k], g.real(), kSolveTol) << grid[k];
    EXPECT_NEAR(t.Column("im")[k], g.imag(), kSolveTol) << grid[k];
    EXPECT_NEAR(t.Column("magnitude_db")[k], 20 * std::log10(std::abs(g)), 1e-12) << grid[k];
  }

  const CommandResult text = RunFlapkit("bode --mtx " + Prefix("two") + " --fs 100");
  ASSERT_EQ(text.exit_code, 0) << Show(text);
  for (const char* w : {"2 states (sparse descriptor)", "DC gain:", "peak:", "not computed"}) {
    EXPECT_NE(text.out.find(w), std::string::npos) << w << "\n" << Show(text);
  }
}

TEST_F(SparseCliTest, BodePeakAgreesWithTheDenseTwin) {
  const json s = JsonOutput(RunFlapkit("bode --mtx " + Prefix("res") + " --fs 1000 --json"));
  const json d = JsonOutput(RunFlapkit("bode " + Quote(File("res.json")) + " --json"));
  EXPECT_EQ(s.at("identity_E"), true);  // no res_E.mtx
  EXPECT_EQ(s.at("peak_at_band_edge"), false);
  const double peak_hz = d.at("peak_hz").get<double>();
  EXPECT_GT(peak_hz, 90.0);
  EXPECT_LT(peak_hz, 110.0);
  // Golden section on |G| locates a maximum to ~sqrt(eps) of the resonance width.
  EXPECT_NEAR(s.at("peak_hz").get<double>(), peak_hz, 1e-6 * peak_hz);
  EXPECT_NEAR(s.at("peak_db").get<double>(), d.at("peak_db").get<double>(), 1e-9);
  EXPECT_NEAR(s.at("peak_gain").get<double>(), std::abs(GRes(ZOf(peak_hz, kResFs))), 1e-9);
  EXPECT_NEAR(s.at("dc_gain").get<double>(), GRes(1.0).real(), kSolveTol);
  EXPECT_NEAR(s.at("dc_gain").get<double>(), d.at("dc_gain").get<double>(), kSolveTol);
}

TEST_F(SparseCliTest, NormalizeDc) {
  const json j =
      JsonOutput(RunFlapkit("bode --mtx " + Prefix("two") + " --fs 100 --normalize-dc --json"));
  EXPECT_NEAR(j.at("dc_gain_db").get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(j.at("dc_normalization_factor").get<double>(), 6.0 / 23.0, 1e-15);
  EXPECT_NEAR(j.at("peak_gain").get<double>(), 1.0, 1e-12);
}

TEST_F(SparseCliTest, CompareWithTheDenseTwinAgrees) {
  const std::string csv = File("c.csv");
  const json j =
      JsonOutput(RunFlapkit("compare mtx:" + Prefix("two") + " " + Quote(File("two.json")) +
                            " --fs 100 --points 200 --json" + " --csv " + Quote(csv)));
  EXPECT_EQ(j.at("model_a").at("kind"), "sparse");
  EXPECT_EQ(j.at("model_a").at("evaluation"), "sparse-lu");
  EXPECT_EQ(j.at("model_b").at("kind"), "dense");
  EXPECT_LT(j.at("max_relative_error").get<double>(), kSolveTol);
  EXPECT_EQ(ReadCsv(csv).rows(), 200u);
  // Two sparse models: "three" with itself, exactly 0.
  const json k = JsonOutput(RunFlapkit("compare mtx:" + Prefix("three") +
                                       " mtx:" + Prefix("three") + " --fs 1000 --json"));
  EXPECT_EQ(k.at("max_relative_error").get<double>(), 0.0);
  // Different sample rates: --fs gives every mtx: model the same rate, the JSON model has 100.
  const CommandResult r =
      RunFlapkit("compare mtx:" + Prefix("two") + " " + Quote(File("two.json")) + " --fs 200");
  ExpectOneLineError(r, 2, "same sample rate");
}

// ---------------------------------------------------------------------------------------------
// reduce --mtx

TEST_F(SparseCliTest, ReduceSmallModelMatchesTheDenseReduction) {
  const std::string out = File("r.json");
  const json j = QuietJsonOutput(RunFlapkit("reduce --mtx " + Prefix("three") +
                                            " --fs 1000 --order 1 --json -o " + Quote(out)));
  for (const char* key :
       {"hankel_singular_values", "error_bound", "order", "iterations", "residuals", "ranks",
        "shifts", "factorizations", "seconds", "output", "source", "states", "converged"}) {
    EXPECT_TRUE(j.contains(key)) << key << "\n" << j.dump();
  }
  // A factorization per distinct shift at most, and at least one.
  EXPECT_GE(j.at("factorizations").get<int>(), 1);
  EXPECT_LE(j.at("factorizations").get<int>(), j.at("shifts").get<int>());
  EXPECT_EQ(j.at("order"), 1);
  EXPECT_EQ(j.at("states"), 3);
  EXPECT_EQ(j.at("output"), out);
  EXPECT_EQ(j.at("converged"), true);
  EXPECT_LT(j.at("residuals").at("controllability").get<double>(), 1e-10);
  EXPECT_LT(j.at("residuals").at("observability").get<double>(), 1e-10);
  EXPECT_TRUE(j.at("iterations").at("controllability").is_number_integer()) << j.dump();
  EXPECT_GE(j.at("iterations").at("controllability").get<int>(), 1);
  EXPECT_TRUE(j.at("ranks").at("observability").is_number_integer()) << j.dump();
  EXPECT_GE(j.at("ranks").at("observability").get<int>(), 1);

  // The approximate Hankel singular values against the exact ones of the dense twin.
  sysid::ReduceOptions opt;
  opt.order = 1;
  const sysid::ReduceResult exact = sysid::ReduceModel(ThreeDense(), opt);
  const Eigen::VectorXd& exact_hsv = exact.hankel_singular_values;
  ASSERT_EQ(exact_hsv.size(), 3);
  const auto h = j.at("hankel_singular_values").get<std::vector<double>>();
  ASSERT_GE(h.size(), 3u);
  for (size_t k = 0; k < h.size(); ++k) {
    // As many values as the low-rank factors have columns; beyond the 3 states they are 0 up
    // to rounding.
    const double want = k < 3 ? exact_hsv(static_cast<Eigen::Index>(k)) : 0.0;
    EXPECT_NEAR(h[k], want, kHsvTol * exact_hsv(0)) << k;
  }
  double discarded = 0;
  for (size_t k = 1; k < h.size(); ++k) discarded += h[k];
  EXPECT_NEAR(j.at("error_bound").get<double>(), 2 * discarded, 1e-15);

  // The written model: valid, first order, provenance, and within the bound of the full model
  // (the hand formula, and the full model's `bode --mtx`).
  const sysid::StateSpace red = sysid::ReadStateSpace(out);
  EXPECT_EQ(red.order(), 1);
  EXPECT_EQ(red.sample_rate_hz, 1000.0);
  EXPECT_LT(red.MaxPoleRadius(), 1.0);
  EXPECT_EQ(red.provenance.at("method"), "low-rank square-root balanced truncation (LR-ADI)");
  EXPECT_EQ(red.provenance.at("source"), File("three"));
  EXPECT_EQ(red.provenance.at("states"), 3);
  EXPECT_EQ(red.provenance.at("reduction").at("error_bound"), j.at("error_bound"));
  const double bound = j.at("error_bound").get<double>();
  const std::string csv = File("full.csv");
  ASSERT_EQ(
      RunFlapkit("bode --mtx " + Prefix("three") + " --fs 1000 --points 400 --csv " + Quote(csv))
          .exit_code,
      0);
  const CsvTable t = ReadCsv(csv);
  ASSERT_EQ(t.rows(), 400u);
  const sysid::FrequencyEvaluator ev(red);
  const sysid::FrequencyEvaluator twin(ThreeDense());
  double worst = 0;
  for (size_t k = 0; k < t.rows(); ++k) {
    const double f = t.Column("hz")[k];
    const Complex full(t.Column("re")[k], t.Column("im")[k]);
    EXPECT_NEAR(std::abs(full - twin.AtHz(f)), 0.0, kSolveTol) << f;
    worst = std::max(worst, std::abs(full - ev.AtHz(f)));
  }
  EXPECT_LE(worst, bound * (1 + kBoundSlack)) << "bound " << bound;
  // A balanced truncation's error is at least its first discarded Hankel singular value
  // somewhere on the circle ([Enns1984]: sigma_{r+1} <= ||G - G_r||_inf); on a grid, close.
  EXPECT_GT(worst, 0.5 * h[1]);

  const CommandResult text = RunFlapkit("reduce --mtx " + Prefix("three") + " --fs 1000 --order 1");
  ASSERT_EQ(text.exit_code, 0) << Show(text);
  for (const char* w : {"3 states", "LR-ADI", "approximate Hankel singular values", "error bound",
                        "relative residual"}) {
    EXPECT_NE(text.out.find(w), std::string::npos) << w << "\n" << Show(text);
  }
}

TEST_F(SparseCliTest, ReduceBeamWithinTheErrorBound) {
  const std::string beam = Beam(2000);
  const std::string out = File("beam_r.json");
  const CommandResult r =
      RunFlapkit("reduce --mtx " + Quote(beam) + " --fs 10000 --order 6 --json -o " + Quote(out));
  const json j = JsonOutput(r);
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.err, "") << Show(r);
  EXPECT_EQ(j.at("warnings"), json::array());
  EXPECT_EQ(j.at("states"), 2000);
  const double bound = j.at("error_bound").get<double>();
  const auto h = j.at("hankel_singular_values").get<std::vector<double>>();
  ASSERT_GT(h.size(), 6u);
  EXPECT_TRUE(std::is_sorted(h.rbegin(), h.rend())) << "largest first";
  // The beam's DC gain is exactly 1 by construction (scripts/gen_beam.py). In double precision
  // the static solve of a 500-element beam loses about log10(cond K) ~ log10(500^4) = 10.8
  // digits, so 1e-5 (measured: 3.8e-7).
  constexpr double kDcTol = 1e-5;
  EXPECT_NEAR(j.at("dc_gain_full").get<double>(), 1.0, kDcTol);
  const sysid::StateSpace red = sysid::ReadStateSpace(out);
  EXPECT_EQ(red.order(), 6);
  EXPECT_LT(red.MaxPoleRadius(), 1.0);
  EXPECT_EQ(red.provenance.at("states"), 2000);

  // Against the full model's response by sparse solves (`bode --mtx`).
  const std::string csv = File("beam.csv");
  const json b = JsonOutput(RunFlapkit("bode --mtx " + Quote(beam) +
                                       " --fs 10000 --points 400 --json --csv " + Quote(csv)));
  EXPECT_NEAR(b.at("dc_gain").get<double>(), 1.0, kDcTol);
  EXPECT_GT(b.at("peak_hz").get<double>(), 100.0);  // first bending mode near 120 Hz
  EXPECT_LT(b.at("peak_hz").get<double>(), 140.0);
  const CsvTable t = ReadCsv(csv);
  ASSERT_EQ(t.rows(), 400u);
  const sysid::FrequencyEvaluator ev(red);
  double worst = 0;
  for (size_t k = 0; k < t.rows(); ++k) {
    const Complex full(t.Column("re")[k], t.Column("im")[k]);
    worst = std::max(worst, std::abs(full - ev.AtHz(t.Column("hz")[k])));
  }
  EXPECT_LE(worst, bound + kBoundSlack * h[0]) << "bound " << bound;
  // And the same through compare (absolute error, B the full model).
  const json c = JsonOutput(RunFlapkit("compare " + Quote(out) + " mtx:" + Quote(beam) +
                                       " --fs 10000 --points 400 --json"));
  EXPECT_NEAR(c.at("max_abs_error").get<double>(), worst, 1e-12 + 1e-9 * worst);
  EXPECT_LE(c.at("max_abs_error").get<double>(), bound + kBoundSlack * h[0]);
}

// A bound below what Gramians with relative residual `--tolerance` resolve (about
// sqrt(tolerance) * sigma_1) is not trusted: a warning says so. The 200-state beam at order 10
// has an approximate bound of ~4e-11 against that level of ~4.5e-5.
TEST_F(SparseCliTest, ReduceWarnsWhenTheBoundIsBelowTheResolution) {
  const std::string beam = Beam(200);
  const CommandResult r =
      RunFlapkit("reduce --mtx " + Quote(beam) + " --fs 10000 --order 10 --json");
  const json j = JsonOutput(r);
  const auto h = j.at("hankel_singular_values").get<std::vector<double>>();
  ASSERT_FALSE(h.empty());
  ASSERT_LT(j.at("error_bound").get<double>(), std::sqrt(1e-10) * h[0]) << j.dump();
  ASSERT_EQ(j.at("warnings").size(), 1u) << j.dump();
  EXPECT_NE(j.at("warnings")[0].get<std::string>().find("resolution"), std::string::npos);
  EXPECT_NE(r.err.find("flapkit: warning: the error bound"), std::string::npos) << Show(r);
  // The warning is ReduceSparse's, naming the field 'tolerance'; the program names its flag
  // (FlagText, issue 17, items 1 and 6), in the JSON and on stderr alike.
  for (const std::string& text : {j.at("warnings")[0].get<std::string>(), r.err}) {
    EXPECT_NE(text.find("(about sqrt(--tolerance) * sigma_1 = "), std::string::npos) << text;
    EXPECT_NE(text.find("(check with flapkit compare, or lower --tolerance)"), std::string::npos)
        << text;
    EXPECT_EQ(text.find("'tolerance'"), std::string::npos) << text;
  }
}

TEST_F(SparseCliTest, ReduceNonConvergenceExitsOneWithTheResidual) {
  const std::string beam = Beam(2000);
  ExpectReduceRejected("--mtx " + Quote(beam) + " --fs 10000 --order 12 --max-iterations 2", 1,
                       {"did not converge", "residual", "--max-iterations 2"});
  // An existing output stays as it was.
  WriteText(File("keep.json"), "keep me");
  const CommandResult r =
      RunFlapkit("reduce --mtx " + Quote(beam) +
                 " --fs 10000 --order 12 --max-iterations 2 --json -o " + Quote(File("keep.json")));
  ExpectOneLineError(r, 1, "residual");
  EXPECT_EQ(ReadBytes(File("keep.json")), "keep me");
}

TEST_F(SparseCliTest, ReduceRejectsAnUnstableModel) {
  WriteText(File("unst_A.mtx"), Coordinate(2, 2, {"1 1 1.5", "2 2 0.5"}));
  WriteText(File("unst_B.mtx"), Array(2, 1, {1, 1}));
  WriteText(File("unst_C.mtx"), Array(1, 2, {1, 1}));
  ExpectReduceRejected("--mtx " + Prefix("unst") + " --fs 100 --order 1", 2, {"not stable"});
}

// ---------------------------------------------------------------------------------------------
// Bad files: exit 2, one line naming the file (and line), nothing written.

TEST_F(SparseCliTest, BadMtxFilesAreNamed) {
  struct Case {
    const char* what;
    const char* file;  // the two_ file replaced (or removed when text is null)
    const char* text;
    std::vector<std::string> words;  // beyond the prefix
  };
  const std::string p = File("bad");
  const std::vector<Case> cases = {
      {"missing A", "A", nullptr, {p + "_A.mtx", "cannot read"}},
      {"missing B", "B", nullptr, {p + "_B.mtx"}},
      {"missing C", "C", nullptr, {p + "_C.mtx"}},
      {"malformed entry",
       "A",
       "%%MatrixMarket matrix coordinate real general\n2 2 3\n1 1 0.5\n1 x 0.25\n2 2 0.5\n",
       {p + "_A.mtx:4:", "not an integer"}},
      {"non-finite entry",
       "A",
       "%%MatrixMarket matrix coordinate real general\n2 2 3\n1 1 0.5\n1 2 nan\n2 2 0.5\n",
       {p + "_A.mtx:4:", "finite"}},
      {"bad banner", "C", "1 2\n1 1\n", {p + "_C.mtx:1:", "%%MatrixMarket"}},
      {"index out of range",
       "E",
       "%%MatrixMarket matrix coordinate real general\n2 2 1\n3 1 1\n",
       {p + "_E.mtx:3:", "out of range"}},
      {"too few entries",
       "E",
       "%%MatrixMarket matrix coordinate real general\n2 2 3\n1 1 1\n",
       {p + "_E.mtx"}},
      {"B does not fit A",
       "B",
       "%%MatrixMarket matrix array real general\n3 1\n1\n2\n3\n",
       {p + "_B.mtx", p + "_A.mtx", "3 x 1"}},
      {"E does not fit A",
       "E",
       "%%MatrixMarket matrix coordinate real general\n3 3 1\n1 1 1\n",
       {p + "_E.mtx", p + "_A.mtx"}},
      {"C does not fit A",
       "C",
       "%%MatrixMarket matrix array real general\n1 3\n1\n1\n1\n",
       {p + "_C.mtx", p + "_A.mtx"}},
      {"singular E",
       "E",
       "%%MatrixMarket matrix coordinate real general\n2 2 4\n1 1 1\n1 2 1\n2 1 1\n2 2 1\n",
       {p + "_E.mtx", "singular"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    for (const char* m : {"E", "A", "B", "C", "D"}) {
      WriteText(p + "_" + m + ".mtx", ReadBytes(File(std::string("two_") + m + ".mtx")));
    }
    const std::string target = p + "_" + c.file + ".mtx";
    if (c.text == nullptr) {
      std::remove(target.c_str());
    } else {
      WriteText(target, c.text);
    }
    ExpectReduceRejected("--mtx " + Quote(p) + " --fs 100 --order 1", 2, c.words);
    ExpectBodeRejected("--mtx " + Quote(p) + " --fs 100", c.words);
    const CommandResult r =
        RunFlapkit("compare mtx:" + Quote(p) + " " + Quote(File("two.json")) + " --fs 100");
    ExpectOneLineError(r, 2, c.words.front());
  }
}

// ---------------------------------------------------------------------------------------------
// Flags: exactly one of MODEL.json and --mtx; --fs with --mtx; sparse-only flags.

TEST_F(SparseCliTest, FlagCombinations) {
  const std::string two = Prefix("two"), json_model = Quote(File("two.json"));
  ExpectReduceRejected(json_model + " --mtx " + two + " --fs 100 --order 1", 2, {"not both"});
  ExpectReduceRejected("--mtx " + two + " --order 1", 2, {"--mtx needs --fs"});
  ExpectReduceRejected("--order 1", 2, {"needs a model", "--mtx PREFIX"});
  ExpectReduceRejected(json_model + " --order 1 --fs 100", 2, {"--fs applies only with --mtx"});
  ExpectReduceRejected(json_model + " --order 1 --tolerance 1e-8", 2,
                       {"--tolerance applies only with --mtx"});
  ExpectReduceRejected(json_model + " --order 1 --max-iterations 5", 2,
                       {"--max-iterations applies only with --mtx"});
  ExpectReduceRejected("--mtx " + two + " --fs 100", 2, {"--order is required"});
  ExpectReduceRejected("--mtx " + two + " --fs 100 --order 2", 2,
                       {"must be below the model's order 2"});
  ExpectReduceRejected("--mtx " + two + " --fs 100 --order 0", 2, {"must be at least 1"});
  ExpectReduceRejected("--mtx " + two + " --fs 0 --order 1", 2, {"--fs is '0'"});
  ExpectReduceRejected("--mtx " + two + " --fs abc --order 1", 2, {"--fs is 'abc'"});
  ExpectReduceRejected("--mtx " + two + " --fs 100 --order 1 --tolerance 2", 2, {"(0, 1)"});
  ExpectReduceRejected("--mtx " + two + " --fs 100 --order 1 --tolerance x", 2,
                       {"--tolerance is 'x'"});
  ExpectReduceRejected("--mtx " + two + " --fs 100 --order 1 --max-iterations 0", 2,
                       {"--max-iterations is '0'"});
  ExpectReduceRejected("--mtx " + two + " --fs 100 --order 1 --method matchdc", 2,
                       {"not available with --mtx"});
  ExpectReduceRejected("--mtx " + two + " --fs 100 --order 1 --band 1:10", 2,
                       {"--band is not available with --mtx"});

  ExpectBodeRejected(json_model + " --mtx " + two + " --fs 100", {"not both"});
  ExpectBodeRejected("--mtx " + two, {"--mtx needs --fs"});
  ExpectBodeRejected("", {"needs a model"});
  ExpectBodeRejected(json_model + " --fs 100", {"--fs applies only with --mtx"});
  ExpectBodeRejected("--mtx " + two + " --fs 100 --damping-threshold 0.1", {"poles"});
  ExpectBodeRejected("--mtx " + two + " --fs 100 --to 60", {"above the Nyquist frequency 50 Hz"});
  ExpectBodeRejected("--mtx " + two + " --fs 100 --peak-points 3", {"--peak-points is '3'"});
  ExpectBodeRejected(json_model + " --peak-points 100", {"--peak-points applies only"});
}

TEST_F(SparseCliTest, HelpListsTheSparseFlags) {
  const CommandResult reduce = RunFlapkit("help reduce");
  ASSERT_EQ(reduce.exit_code, 0) << Show(reduce);
  for (const char* flag : {"--mtx", "--fs", "--tolerance", "--max-iterations", "--shifts"}) {
    EXPECT_NE(reduce.out.find(flag), std::string::npos) << flag << "\n" << Show(reduce);
  }
  const CommandResult bode = RunFlapkit("help bode");
  ASSERT_EQ(bode.exit_code, 0) << Show(bode);
  for (const char* flag : {"--mtx", "--fs", "--peak-points"}) {
    EXPECT_NE(bode.out.find(flag), std::string::npos) << flag << "\n" << Show(bode);
  }
}

}  // namespace
}  // namespace sparse_cli_test
}  // namespace flapkit_test
