// `flapkit lift`: the lift lookup lines of Fig. 17 and the feasibility of Table II of
// [PerezArancibia2011], or eq. (2) on a raw force record: afc/lift.h, docs/lift_and_flight.md.
#include <algorithm>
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
namespace lift_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

struct LiftFlags {
  std::string lift, plant, force, csv, plot;
  std::optional<double> target_mg;
  std::string u_limit = "1";  // --u-limit U|none
  int wings = 2;
  long nl = 1000;
  bool json = false;
};

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json Plots(const std::string& plot) {
  return plot.empty() ? nlohmann::json::array() : nlohmann::json::array({plot});
}

// Fig. 17 of [PerezArancibia2011]: per frequency the measured points and the fitted line over
// the amplitudes measured, in the same colour, and the target lift as a horizontal line.
plot::Figure LiftFigure(const afc::LiftRecord& rec, const afc::LiftLines& lines,
                        double target_mg, double wings) {
  plot::Panel p;
  p.title = "Lift lookup (Fig. 17): measured points and fitted lines";
  p.x_label = "amplitude of y";
  p.y_label = "average lift per wing (mg)";
  for (size_t i = 0; i < lines.lines.size(); ++i) {
    const afc::LiftLine& l = lines.lines[i];
    const int color = 1 + static_cast<int>(i % 8);
    // The points and the line unlabelled, and an empty series in the legend that shows both
    // the symbol and the line in their colour.
    plot::Series pts, fit, key;
    key.label = Fmt(l.frequency_hz) + " Hz";
    key.style = plot::Style::kLinePoints;
    pts.style = plot::Style::kPoints;
    pts.color = fit.color = key.color = color;
    for (const afc::LiftPoint& q : rec.points) {
      if (std::abs(q.frequency_hz - l.frequency_hz) <= 1e-9 * l.frequency_hz) {
        pts.x.push_back(q.amplitude);
        pts.y.push_back(q.lift_mg);
      }
    }
    fit.x = {l.min_amplitude, l.max_amplitude};
    fit.y = {l.Lift(l.min_amplitude), l.Lift(l.max_amplitude)};
    p.series.push_back(pts);
    p.series.push_back(fit);
    p.series.push_back(key);
  }
  p.hlines.push_back({target_mg, "target " + Fmt(target_mg) + " mg per wing (" +
                                     Fmt(target_mg * wings) + " mg robot)", 9});
  // Ranges: 5 % beyond the amplitudes measured, lift from 0 (or below, for a negative point)
  // with the top ~30 % free, where the legend sits (the lines rise to the right).
  double a_lo = INFINITY, a_hi = -INFINITY, f_lo = 0.0, f_hi = target_mg;
  for (const afc::LiftPoint& q : rec.points) {
    a_lo = std::min(a_lo, q.amplitude);
    a_hi = std::max(a_hi, q.amplitude);
    f_lo = std::min(f_lo, q.lift_mg);
    f_hi = std::max(f_hi, q.lift_mg);
  }
  for (const afc::LiftLine& l : lines.lines) {
    f_lo = std::min({f_lo, l.Lift(l.min_amplitude), l.Lift(l.max_amplitude)});
    f_hi = std::max({f_hi, l.Lift(l.min_amplitude), l.Lift(l.max_amplitude)});
  }
  if (a_lo < a_hi) {
    p.x_min = std::max(0.0, a_lo - 0.05 * (a_hi - a_lo));
    p.x_max = a_hi + 0.05 * (a_hi - a_lo);
  }
  if (f_lo < f_hi) {
    p.y_min = f_lo;
    p.y_max = f_hi + 0.45 * (f_hi - f_lo);
  }
  plot::Figure fig;
  fig.panels = {p};
  fig.panel_height_px = 560;
  return fig;
}

// Eq. (2) on a force record: the raw force and its moving average over N_L samples.
plot::Figure ForceFigure(const Eigen::VectorXd& force, const Eigen::VectorXd& avg, long nl) {
  plot::Panel p;
  p.title = "Lift force and its moving average, eq. (2), N#dL#u = " + std::to_string(nl);
  p.x_label = "sample k";
  p.y_label = "lift force (mg)";
  plot::Series raw, mean;
  raw.label = "force record";
  raw.color = 9;
  mean.label = "moving average over N#dL#u samples, eq. (2)";
  mean.color = 2;
  // A long record is drawn from the first, smallest, largest and last sample of each of 2,000
  // slices, which keeps the envelope of the raw force in at most 8,000 points per line.
  const long n = force.size(), buckets = n > 8000 ? 2000 : n;
  auto add = [](plot::Series* s, const Eigen::VectorXd& v, long lo, long hi) {
    long kmin = lo, kmax = lo;
    for (long k = lo; k < hi; ++k) {
      if (v(k) < v(kmin)) kmin = k;
      if (v(k) > v(kmax)) kmax = k;
    }
    const long ks[4] = {lo, std::min(kmin, kmax), std::max(kmin, kmax), hi - 1};
    for (int i = 0; i < 4; ++i) {
      if (i > 0 && ks[i] == ks[i - 1]) continue;
      s->x.push_back(static_cast<double>(ks[i]));
      s->y.push_back(v(ks[i]));
    }
  };
  for (long b = 0; b < buckets; ++b) {
    const long lo = b * n / buckets, hi = (b + 1) * n / buckets;
    add(&raw, force, lo, hi);
    if (hi > nl - 1) add(&mean, avg, std::max(lo, nl - 1), hi);
  }
  p.series = {raw, mean};
  // The top ~25 % left free for the legend.
  const double lo = force.minCoeff(), hi = force.maxCoeff();
  if (lo < hi) {
    p.y_min = lo - 0.04 * (hi - lo);
    p.y_max = hi + 0.35 * (hi - lo);
  }
  plot::Figure fig;
  fig.panels = {p};
  return fig;
}

int RunForce(const LiftFlags& f) {
  if (!f.lift.empty() || !f.plant.empty() || f.target_mg) {
    throw UsageError("--force computes eq. (2) on a raw force record; give LIFT.csv, --plant and "
                     "--target-mg in a separate run");
  }
  if (f.nl < 1) throw UsageError("--nl is " + std::to_string(f.nl) + ": give a window >= 1");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  if (!f.plot.empty() && f.plot == f.csv) {
    throw UsageError(f.plot + " is given for --csv and --plot: give each its own file");
  }
  CheckOutputs({f.force}, {{"--csv", f.csv}, {"--plot", f.plot}});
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
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
  }
  if (!f.plot.empty()) RenderPlot(ForceFigure(rec.y, avg, f.nl), f.plot);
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
                                         : nlohmann::json::array({f.csv})},
               {"plots", Plots(f.plot)}});
    return 0;
  }
  std::cout << "eq. (2) with N_L = " << f.nl << " on " << n << " samples: average lift "
            << Fmt(mean) << " mg (last window " << Fmt(last) << " mg, range " << Fmt(full.minCoeff())
            << " to " << Fmt(full.maxCoeff()) << " mg)\n";
  if (!f.csv.empty()) std::cout << "wrote " << f.csv << "\n";
  if (!f.plot.empty()) std::cout << "wrote " << f.plot << "\n";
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
  // "none": no input limit, so every line is feasible as far as it reaches.
  const double u_limit = ParseULimit(f.u_limit, "--u-limit");
  if (f.wings < 1) throw UsageError("--wings is " + std::to_string(f.wings) + ": give 1 or more");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  CheckOutputs({f.lift, f.plant}, {{"--plot", f.plot}});
  const afc::LiftRecord rec = afc::ReadLiftCsv(f.lift);
  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  const afc::LiftLines lines = afc::FitLiftLines(rec.points);
  afc::LiftPlan plan;
  try {
    plan = afc::PlanLift(lines, plant, *f.target_mg, u_limit);
  } catch (const std::invalid_argument& e) {
    throw UsageError(f.lift + " with " + f.plant + ": " + e.what());
  }
  if (!plan.recommended_hz) {
    throw NumericalError("the target of " + Fmt(*f.target_mg) + " mg per wing is infeasible at "
                         "every frequency with |u| <= " + Fmt(u_limit) + ": the best is " +
                         Fmt(plan.best_hz) + " Hz, with at most " + Fmt(plan.best_max_lift_mg) +
                         " mg (lower --target-mg or raise --u-limit)");
  }
  for (const std::string& w : lines.warnings) Warn(w);
  for (const std::string& w : plan.warnings) Warn(w);
  // Drawn only once the plan succeeded (an infeasible target exits 1 and writes nothing).
  if (!f.plot.empty()) RenderPlot(LiftFigure(rec, lines, *f.target_mg, f.wings), f.plot);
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
               {"target_mg", *f.target_mg}, {"u_limit", std::isfinite(u_limit) ? nlohmann::json(u_limit) : nlohmann::json(nullptr)},
               {"wings", f.wings},
               {"warnings", lines.warnings}, {"plots", Plots(f.plot)}});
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
    << " mg on " << f.wings << " wings), "
    << (std::isfinite(u_limit) ? "|u| <= " + Fmt(u_limit) : std::string("no input limit")) << ":\n";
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
  if (!f.plot.empty()) o << "wrote " << f.plot << "\n";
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
  sub->add_option("--u-limit", flags->u_limit, "Input limit |u| <= U (default 1; none: no limit)");
  sub->add_option("--wings", flags->wings, "Wings (for the mass that can be carried; default 2)");
  sub->add_option("--force", flags->force,
                  "Raw force record (columns t,force_mg: force in column 2): eq. (2)");
  sub->add_option("--nl", flags->nl, "N_L of eq. (2), samples (default 1000)");
  sub->add_option("--csv", flags->csv, "With --force: write k,force_mg,average_mg");
  sub->add_option("-o,--out", flags->csv, "Alias of --csv (the result table)");
  sub->add_option("--plot", flags->plot,
                  "Draw FILE.svg or FILE.png: the points and fitted lines per frequency with the "
                  "target (Fig. 17); with --force the record and its moving average");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunLift(*flags); }};
}

static const bool kRegistered = RegisterCommand(80, &AddLiftCommand);

}  // namespace
}  // namespace lift_command
}  // namespace flapkit
