// The dependency-free C99 controller (libafc/rt/afc_rt.{h,c}) against the simulator
// (afc::SimulateAdaptive): the issue asks that it reproduce the simulator sample for sample to
// 1e-12 in double. The test runs afc_rt in closed loop with the plant, stepping the plant with
// plain dense matrices here, and compares u and e with the simulator's.
#include "afc_rt.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "afc/controller_header.h"
#include "afc/simulate.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace afc_rt_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

afc::AfcConfig Hrs(double seconds) {
  afc::AfcConfig c;
  c.sample_rate_hz = 10000;
  c.samples_per_cycle = 95.238;
  c.scheme = afc::Scheme::kHrs;
  // A stable 4-harmonic design on the Appendix plant (found by `flapkit tune`; any stable
  // design would do): gains of both signs' worth of phase.
  c.harmonics = {{1, 0.0056522, -2.0545}, {2, 0.011353, 2.6684}, {3, 0.018818, 1.4227},
                 {4, 0.022274, 0.6903}};
  c.simulation.seconds = seconds;
  c.simulation.disturbance = {{2, 0.1, 0.3}, {3, 0.05, -1.0}};
  c.simulation.noise_std = 0.01;
  return c;
}

afc_rt_params Params(const afc::AfcConfig& c) {
  afc_rt_params p{};
  p.harmonics = static_cast<int>(c.harmonics.size());
  p.samples_per_cycle = c.samples_per_cycle;
  p.u_limit = c.u_limit.value_or(0.0);
  double phi[AFC_RT_MAX_HARMONICS];
  for (int h = 0; h < p.harmonics; ++h) {
    p.index[h] = c.harmonics[h].index;
    p.gamma[h] = c.harmonics[h].gamma;
    phi[h] = c.harmonics[h].phi_rad;
  }
  afc_rt_set_phases(&p, phi);
  return p;
}

struct RtRun {
  Eigen::VectorXd u, e;
  long saturated = 0;
};

// The real-time loop: per sample, u = afc_rt_update(e_prev); y = P u + v; e = y - y_d.
RtRun RunRt(const sysid::StateSpace& plant, const afc::AfcConfig& c, const afc::Scenario& s) {
  const afc_rt_params p = Params(c);
  afc_rt_state st;
  afc_rt_init(&st);
  const long K = s.y_d.size();
  RtRun r;
  r.u.resize(K);
  r.e.resize(K);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(plant.order());
  double e_prev = 0;
  for (long k = 0; k < K; ++k) {
    const double u = afc_rt_update(&st, &p, e_prev);
    const double y = plant.C.dot(x) + plant.D * u + s.v(k);
    x = plant.A * x + plant.B * u;
    const double e = y + s.r(k);
    r.u(k) = u;
    r.e(k) = e;
    e_prev = e;
  }
  r.saturated = st.saturated;
  return r;
}

double MaxRel(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1e-300, b.cwiseAbs().maxCoeff());
}

TEST(AfcRt, ReproducesTheSimulatorSampleForSample) {
  const sysid::StateSpace plant = AppendixPlant();
  const afc::AfcConfig c = Hrs(3.0);
  const afc::Scenario s = afc::MakeScenario(c);
  const afc::SimulationResult sim = afc::SimulateAdaptive(plant, c, s);
  const RtRun rt = RunRt(plant, c, s);
  ASSERT_EQ(rt.u.size(), sim.u.size());
  EXPECT_LE(MaxRel(rt.u, sim.u), 1e-12);
  EXPECT_LE(MaxRel(rt.e, sim.e), 1e-12);
}

TEST(AfcRt, ClipsAndCountsLikeTheSimulator) {
  const sysid::StateSpace plant = AppendixPlant();
  afc::AfcConfig c = Hrs(1.0);
  c.u_limit = 0.3;  // the design needs |u| ~ 0.6: clipped on many samples
  const afc::Scenario s = afc::MakeScenario(c);
  const afc::SimulationResult sim = afc::SimulateAdaptive(plant, c, s);
  const RtRun rt = RunRt(plant, c, s);
  EXPECT_GT(rt.saturated, 100);
  EXPECT_EQ(rt.saturated, sim.u_saturated_samples);
  EXPECT_LE(rt.u.cwiseAbs().maxCoeff(), 0.3);
  EXPECT_LE(MaxRel(rt.u, sim.u), 1e-12);
}

// The header `flapkit tune --header` writes: every number reads back to the same double, and
// the file compiles as strict C99 together with afc_rt.h, in a program that runs it.
TEST(ControllerHeader, CompilesAsC99AndHoldsTheExactParameters) {
  afc::AfcConfig c = Hrs(1.0);
  c.u_limit = 1.0;
  const std::string text = afc::ControllerHeader(c, "demo_afc", "test");
  for (const afc::Harmonic& h : c.harmonics) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", h.gamma);
    EXPECT_NE(text.find(buf), std::string::npos) << buf;
    EXPECT_EQ(std::strtod(buf, nullptr), h.gamma);
  }
  TempDir dir;
  WriteText(dir.path() + "/demo_afc.h", text);
  // A program that drives the controller with a fixed error sequence and prints u.
  WriteText(dir.path() + "/main.c",
            "#include <stdio.h>\n#include \"demo_afc.h\"\n"
            "int main(void) {\n  afc_rt_state s;\n  int k;\n  double e = 0.0, u = 0.0;\n"
            "  afc_rt_init(&s);\n  for (k = 0; k < 1000; ++k) {\n"
            "    u = afc_rt_update(&s, &demo_afc_params, e);\n    e = 0.5 - 0.001 * k;\n  }\n"
            "  printf(\"%.17g %d\\n\", u, DEMO_AFC_HARMONICS);\n  return 0;\n}\n");
  const std::string exe = dir.path() + "/demo";
  const std::string cmd = std::string(FLAPKIT_C_COMPILER) + " -std=c99 -pedantic -Wall -Wextra -Werror -I" +
                          Quote(dir.path()) + " -I" + Quote(SourcePath("libafc/rt")) + " " +
                          Quote(dir.path() + "/main.c") + " " +
                          Quote(SourcePath("libafc/rt/afc_rt.c")) + " -lm -o " + Quote(exe);
  const CommandResult build = flapkit_test::Run(cmd);
  ASSERT_EQ(build.exit_code, 0) << cmd << "\n" << build.err << build.out;
  const CommandResult out = flapkit_test::Run(Quote(exe));
  ASSERT_EQ(out.exit_code, 0) << out.err;
  // The same sequence through the library's afc_rt, linked into this test.
  const afc_rt_params p = Params(c);
  afc_rt_state s;
  afc_rt_init(&s);
  double e = 0.0, u = 0.0;
  for (int k = 0; k < 1000; ++k) {
    u = afc_rt_update(&s, &p, e);
    e = 0.5 - 0.001 * k;
  }
  double u_c = 0;
  int n_c = 0;
  ASSERT_EQ(std::sscanf(out.out.c_str(), "%lf %d", &u_c, &n_c), 2) << out.out;
  EXPECT_EQ(n_c, 4);
  // Same source, same inputs; the compilers may differ in flags, so allow rounding.
  EXPECT_NEAR(u_c, u, 1e-12 * std::max(1.0, std::abs(u)));
}

}  // namespace
}  // namespace afc_rt_test
}  // namespace flapkit_test
