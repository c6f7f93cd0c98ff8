// The run of `flapkit lift` (flapkit/lift.h): options checked, inputs read, eq. (2) or the
// lookup plan computed, --csv and --plot written. Afc/lift.h holds the numerics.
#include <algorithm>
#include <cmath>

#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "flapkit/lift.h"
#include "sysid/csv.h"
#include "sysid/file_io.h"
#include "sysid/state_space.h"

namespace flapkit {
namespace lift_run {  // one per file, like the command files (unity batches)
namespace {

// Fig. 17 of [PerezArancibia2011]: per frequency the measured points and the fitted line over
// the amplitudes measured, in the same colour, and the target lift as a horizontal line.
plot::Figure LiftFigure(const afc::LiftRecord& rec, const afc::LiftLines& lines, double target_mg,
                        double wings) {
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
  p.hlines.push_back(
      {target_mg,
       "target " + Fmt(target_mg) + " mg per wing (" + Fmt(target_mg * wings) + " mg robot)", 9});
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
    KeepEnvelope(v, lo, hi, [&](long k) {
      s->x.push_back(static_cast<double>(k));
      s->y.push_back(v(k));
    });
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

LiftOutcome RunForce(const LiftOptions& f) {
  LiftOutcome out;
  out.force_mode = true;
  out.nl = f.nl;
  sysid::CsvOptions o;
  o.input_column = "1";
  o.output_column = "2";
  o.fs_hz = 1.0;  // eq. (2) is in samples; no time column is read
  const sysid::IoRecord rec = sysid::ReadIoCsv(f.force, o);
  const long n = rec.size();
  out.samples = n;
  if (n < f.nl) {
    throw UsageError(f.force + ": " + std::to_string(n) + " samples, fewer than --nl " +
                     std::to_string(f.nl) + " (give a longer record or a smaller window)");
  }
  const Eigen::VectorXd avg = afc::MovingAverageLift(rec.y, f.nl);
  out.full_average = avg.tail(n - f.nl + 1);
  if (!f.csv.empty()) {
    // Eq. (2) is defined once a full window of N_L samples exists: rows k = N_L - 1 .. n - 1
    // (no row is written for the incomplete first windows, so no cell is ever non-finite).
    std::string s = "k,force_mg,average_mg\n";
    for (long k = f.nl - 1; k < n; ++k) {
      s += std::to_string(k) + "," + Shortest(rec.y(k)) + "," + Shortest(avg(k)) + "\n";
    }
    WriteOutput(f.csv, s);
    out.outputs.push_back(f.csv);
  }
  if (!f.plot.empty()) {
    RenderPlot(ForceFigure(rec.y, avg, f.nl), f.plot);
    out.plots.push_back(f.plot);
  }
  return out;
}

LiftOutcome RunLookup(const LiftOptions& f) {
  LiftOutcome out;
  WarningsOnError warn_on_error(&out.warnings);
  out.target_mg = *f.target_mg;
  out.u_limit = ParseULimit(f.u_limit, "--u-limit");  // none: no limit, +infinity
  out.wings = f.wings;
  out.record = afc::ReadLiftCsv(f.lift);
  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  out.lines = afc::FitLiftLines(out.record.points);
  try {
    out.plan = afc::PlanLift(out.lines, plant, out.target_mg, out.u_limit);
  } catch (const std::invalid_argument& e) {
    throw UsageError(f.lift + " with " + f.plant + ": " + e.what());
  }
  if (!out.plan.summary.ok()) {
    throw NumericalError("the target of " + Fmt(out.target_mg) +
                         " mg per wing is infeasible at "
                         "every frequency with |u| <= " +
                         Fmt(out.u_limit) + ": the best is " + Fmt(out.plan.best_hz) +
                         " Hz, with at most " + Fmt(out.plan.best_max_lift_mg) +
                         " mg (lower --target-mg or raise --u-limit)");
  }
  out.warnings = out.lines.warnings;
  out.warnings.insert(out.warnings.end(), out.plan.summary.warnings.begin(),
                      out.plan.summary.warnings.end());
  // Drawn only once the plan succeeded (an infeasible target exits 1 and writes nothing).
  if (!f.plot.empty()) {
    RenderPlot(LiftFigure(out.record, out.lines, out.target_mg, f.wings), f.plot);
    out.plots.push_back(f.plot);
  }
  return out;
}

}  // namespace
}  // namespace lift_run

void LiftOptions::Validate() const {
  if (!force.empty()) {
    if (!lift.empty() || !plant.empty() || target_mg) {
      throw UsageError(
          "--force computes eq. (2) on a raw force record; give LIFT.csv, --plant "
          "and --target-mg in a separate run");
    }
    if (nl < 1) throw UsageError("--nl is " + std::to_string(nl) + ": give a window >= 1");
    if (!plot.empty()) CheckPlotPath(plot, "--plot");
    if (!csv.empty()) CheckWritable(csv, "--csv");
    if (!plot.empty() && plot == csv) {
      throw UsageError(plot + " is given for --csv and --plot: give each its own file");
    }
    CheckOutputs({force}, {{"--csv", csv}, {"--plot", plot}});
    return;
  }
  if (lift.empty()) throw UsageError("give LIFT.csv (or --force FORCE.csv for eq. (2))");
  if (plant.empty()) throw UsageError("--plant MODEL.json is required with LIFT.csv");
  if (!target_mg) throw UsageError("--target-mg M is required (average lift per wing, mg)");
  if (!std::isfinite(*target_mg) || !(*target_mg > 0)) {
    throw UsageError("--target-mg is " + Fmt(*target_mg) + ": give a lift > 0 mg per wing");
  }
  ParseULimit(u_limit, "--u-limit");
  if (wings < 1) throw UsageError("--wings is " + std::to_string(wings) + ": give 1 or more");
  if (!plot.empty()) CheckPlotPath(plot, "--plot");
  CheckOutputs({lift, plant}, {{"--plot", plot}});
}

LiftOutcome RunLift(const LiftOptions& options) {
  options.Validate();
  return options.force.empty() ? lift_run::RunLookup(options) : lift_run::RunForce(options);
}

}  // namespace flapkit
