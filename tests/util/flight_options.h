// The AFC flight fixture shared by tests/afc/flight_test.cc and bench/fly_bench.cc (header
// only, no GoogleTest: bench/CMakeLists.txt puts tests/ on the benchmarks' include path). Needs
// libafc: the afc tests and the benchmarks link it, the sysid tests do not include this.
#ifndef FLAPKIT_TESTS_UTIL_FLIGHT_OPTIONS_H_
#define FLAPKIT_TESTS_UTIL_FLIGHT_OPTIONS_H_

#include "afc/analyze.h"
#include "afc/config.h"
#include "afc/flight.h"
#include "afc/lift.h"
#include "afc/tune.h"
#include "sysid/state_space.h"

namespace flapkit_test {

/// `fly`'s default loop at f_r = 150 Hz: the lift lines fitted to `rec`, line 3 (150 Hz in
/// data/lift/lift_lookup.csv) with the largest amplitude PlanLift allows for 28 mg under
/// |u| <= `u_limit` on `plant`, and the lift's time constant from afc::Analyze of one harmonic
/// with its pole T_s / 0.02 s inside the circle (StartingHarmonic), at 10 kHz.
inline afc::FlightOptions FlightOptionsAt150(const afc::LiftRecord& rec,
                                             const sysid::StateSpace& plant, double u_limit) {
  const afc::LiftLines lines = afc::FitLiftLines(rec.points);
  const afc::LiftPlan plan = afc::PlanLift(lines, plant, 28.0, u_limit);
  afc::AfcConfig c;
  c.sample_rate_hz = 10000;
  c.samples_per_cycle = 10000 / 150.0;
  c.harmonics = {afc::StartingHarmonic(plant, c.samples_per_cycle, 1, 1e-4 / 0.02)};
  const afc::Analysis an = afc::Analyze(plant, c);
  afc::FlightOptions o;
  o.line = lines.lines[3];
  o.max_amplitude = plan.feasibility[3].max_amplitude;
  o.amplitude_time_constant_s = an.harmonics[0].time_constant_s;
  return o;
}

}  // namespace flapkit_test

#endif  // FLAPKIT_TESTS_UTIL_FLIGHT_OPTIONS_H_
