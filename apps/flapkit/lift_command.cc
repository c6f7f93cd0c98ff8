// `flapkit lift`: the lift lookup lines of Fig. 17 and the feasibility of Table II of
// [PerezArancibia2011], or eq. (2) on a raw force record: afc/lift.h, docs/lift_and_flight.md.
#include <charconv>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "afc/lift.h"
#include "flapkit/common.h"
#include "sysid/csv.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace {

struct LiftFlags {
  std::string lift, plant, force, csv;
  std::optional<double> target_mg;
  double u_limit = 1.0;
  int wings = 2;
  long nl = 1000;
  bool json = false;
};

std::string Shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

int RunForce(const LiftFlags& f) {
  if (!f.lift.empty() || !f.plant.empty() || f.target_mg) {
    throw UsageError("--force computes eq. (2) on a raw force record; give LIFT.csv, --plant and "
                     "--target-mg in a separate run");
  }
  if (f.nl < 1) throw UsageError("--nl is " + std::to_string(f.nl) + ": give a window >= 1");
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  sysid::CsvOptions o;
  o.input_column = "1";
  o.output_column = "2";
  o.fs_hz = 1.0;  // eq. (2) is in samples; no time column is read
  const sysid::IoRecord rec = sysid::ReadIoCsv(f.force, o);
  const long n = rec.size();
  if (n < f.nl) {
    throw UsageError(f.force + ": " + std::to_string(n) + " samples, fewer than --nl " +
                     std::to_string(f.nl) + " (give a longer record or a smaller window)");
  }
  const Eigen::VectorXd avg = afc::MovingAverageLift(rec.y, f.nl);
  const Eigen::VectorXd full = avg.tail(n - f.nl + 1);
  if (!f.csv.empty()) {
    // Eq. (2) is defined once a full window of N_L samples exists: rows k = N_L - 1 .. n - 1
    // (no row is written for the incomplete first windows, so no cell is ever non-finite).
    std::string s = "k,force_mg,average_mg\n";
    for (long k = f.nl - 1; k < n; ++k) {
      s += std::to_string(k) + "," + Shortest(rec.y(k)) + "," + Shortest(avg(k)) + "\n";
    }
    try {
      sysid::WriteFileAtomic(f.csv, s);
    } catch (const std::runtime_error& e) {
      throw UsageError(std::string(e.what()) + " (check the folder's permissions and free space)");
    }
  }
  const double mean = full.mean(), last = full(full.size() - 1);
  if (f.json) {
    PrintJson({{"nl", f.nl},
               {"samples", n},
               {"full_windows", full.size()},
               {"average_lift_mg", mean},
               {"last_average_mg", last},
               {"min_average_mg", full.minCoeff()},
               {"max_average_mg", full.maxCoeff()},
               {"outputs", f.csv.empty() ? nlohmann::json::array()
                                         : nlohmann::json::array({f.csv})}});
    return 0;
  }
  std::cout << "eq. (2) with N_L = " << f.nl << " on " << n << " samples: average lift "
            << Fmt(mean) << " mg (last window " << Fmt(last) << " mg, range " << Fmt(full.minCoeff())
            << " to " << Fmt(full.maxCoeff()) << " mg)\n";
  if (!f.csv.empty()) std::cout << "wrote " << f.csv << "\n";
  return 0;
}

int RunLift(const LiftFlags& f) {
  if (!f.force.empty()) return RunForce(f);
  if (f.lift.empty()) throw UsageError("give LIFT.csv (or --force FORCE.csv for eq. (2))");
  if (f.plant.empty()) throw UsageError("--plant MODEL.json is required with LIFT.csv");
  if (!f.target_mg) throw UsageError("--target-mg M is required (average lift per wing, mg)");
  if (!std::isfinite(*f.target_mg) || !(*f.target_mg > 0)) {
    throw UsageError("--target-mg is " + Fmt(*f.target_mg) + ": give a lift > 0 mg per wing");
  }
  if (!std::isfinite(f.u_limit) || !(f.u_limit > 0)) {
    throw UsageError("--u-limit is " + Fmt(f.u_limit) + ": give a limit > 0");
  }
  if (f.wings < 1) throw UsageError("--wings is " + std::to_string(f.wings) + ": give 1 or more");
  const afc::LiftRecord rec = afc::ReadLiftCsv(f.lift);
  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  const afc::LiftLines lines = afc::FitLiftLines(rec.points);
  afc::LiftPlan plan;
  try {
    plan = afc::PlanLift(lines, plant, *f.target_mg, f.u_limit);
  } catch (const std::invalid_argument& e) {
    throw UsageError(f.lift + " with " + f.plant + ": " + e.what());
  }
  if (!plan.recommended_hz) {
    throw NumericalError("the target of " + Fmt(*f.target_mg) + " mg per wing is infeasible at "
                         "every frequency with |u| <= " + Fmt(f.u_limit) + ": the best is " +
                         Fmt(plan.best_hz) + " Hz, with at most " + Fmt(plan.best_max_lift_mg) +
                         " mg (lower --target-mg or raise --u-limit)");
  }
  for (const std::string& w : lines.warnings) Warn(w);
  if (f.json) {
    nlohmann::json jl = nlohmann::json::array(), jf = nlohmann::json::array();
    for (const afc::LiftLine& l : lines.lines) {
      jl.push_back({{"frequency_hz", l.frequency_hz}, {"slope", l.slope},
                    {"intercept", l.intercept}, {"r_squared", l.r_squared},
                    {"points", l.points}, {"slope_std_error", Num(l.slope_std_error)},
                    {"intercept_std_error", Num(l.intercept_std_error)},
                    {"amplitude_range", {l.min_amplitude, l.max_amplitude}}});
    }
    for (const afc::LiftFeasibility& fe : plan.feasibility) {
      jf.push_back({{"frequency_hz", fe.frequency_hz}, {"plant_gain", fe.plant_gain},
                    {"max_amplitude", fe.max_amplitude}, {"max_lift_mg", fe.max_lift_mg},
                    {"max_mass_mg", fe.max_lift_mg * f.wings},
                    {"amplitude_for_target", Num(fe.amplitude_for_target)},
                    {"rms_u", fe.rms_u ? nlohmann::json(*fe.rms_u) : nlohmann::json()},
                    {"feasible", fe.feasible}});
    }
    PrintJson({{"lines", jl}, {"feasibility", jf}, {"recommended_hz", *plan.recommended_hz},
               {"runner_up_hz", plan.runner_up_hz ? nlohmann::json(*plan.runner_up_hz)
                                                  : nlohmann::json()},
               {"target_mg", *f.target_mg}, {"u_limit", f.u_limit}, {"wings", f.wings},
               {"warnings", lines.warnings}});
    return 0;
  }
  std::ostringstream o;
  o << "lift lines (" << rec.points.size() << " points), lift = slope * amplitude + intercept:\n";
  for (const afc::LiftLine& l : lines.lines) {
    o << "  " << Fmt(l.frequency_hz) << " Hz: slope " << Fmt(l.slope) << " +- "
      << Fmt(l.slope_std_error, 3) << " mg, intercept " << Fmt(l.intercept) << " +- "
      << Fmt(l.intercept_std_error, 3) << " mg, R^2 " << Fmt(l.r_squared, 5) << ", " << l.points
      << " points\n";
  }
  o << "target " << Fmt(*f.target_mg) << " mg per wing (" << Fmt(*f.target_mg * f.wings)
    << " mg on " << f.wings << " wings), |u| <= " << Fmt(f.u_limit) << ":\n";
  for (const afc::LiftFeasibility& fe : plan.feasibility) {
    o << "  " << Fmt(fe.frequency_hz) << " Hz: |P| " << Fmt(fe.plant_gain, 5) << ", largest amplitude "
      << Fmt(fe.max_amplitude, 5) << " (lift " << Fmt(fe.max_lift_mg, 4) << " mg), ";
    if (fe.feasible) {
      o << "amplitude " << Fmt(fe.amplitude_for_target, 5) << ", RMS of u " << Fmt(*fe.rms_u, 4)
        << "\n";
    } else {
      o << "infeasible\n";
    }
  }
  o << "recommended: " << Fmt(*plan.recommended_hz) << " Hz";
  if (plan.runner_up_hz) o << " (runner-up " << Fmt(*plan.runner_up_hz) << " Hz)";
  o << "\n";
  std::cout << o.str();
  return 0;
}

Command AddLiftCommand(CLI::App& root) {
  auto flags = std::make_shared<LiftFlags>();
  CLI::App* sub = root.add_subcommand(
      "lift",
      "Lift lookup lines per frequency (Fig. 17), feasibility and RMS of u for a target lift "
      "(Table II), or eq. (2) on a raw force record");
  sub->add_option("LIFT.csv", flags->lift, "Rows frequency_hz,amplitude,lift_mg (lift per wing)");
  sub->add_option("--plant", flags->plant, "Plant P (flapkit.statespace/1) for |P(f)|");
  sub->add_option("--target-mg", flags->target_mg, "Target average lift per wing, mg");
  sub->add_option("--u-limit", flags->u_limit, "Input limit |u| <= U (default 1)");
  sub->add_option("--wings", flags->wings, "Wings (for the mass that can be carried; default 2)");
  sub->add_option("--force", flags->force,
                  "Raw force record (columns t,force_mg: force in column 2): eq. (2)");
  sub->add_option("--nl", flags->nl, "N_L of eq. (2), samples (default 1000)");
  sub->add_option("--csv", flags->csv, "With --force: write k,force_mg,average_mg");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunLift(*flags); }};
}

static const bool kRegistered = RegisterCommand(80, &AddLiftCommand);

}  // namespace
}  // namespace flapkit
