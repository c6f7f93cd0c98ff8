// The typed run of `flapkit bode` (flapkit/bode.h): the flags' checks, the model (dense or
// sparse), its summary, the --csv table and the --plot figure.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "flapkit/bode.h"
#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "flapkit/run_support.h"
#include "sysid/file_io.h"
#include "sysid/frequency_response.h"
#include "sysid/sparse_model.h"

namespace flapkit {
namespace bode_run {
namespace {

// The peak of |G| is searched on sysid::SparseSummaryOptions::peak_grid_points log-spaced
// frequencies (--peak-points; default 2000), then refined (sysid/bode.h).
constexpr long kSparsePeakPoints = sysid::SparseSummaryOptions{}.peak_grid_points;

// MODEL.json or --mtx PREFIX, exactly one; --fs and --peak-points only with --mtx.
void CheckModelFlags(const BodeOptions& f) {
  if (SparseModelGiven("bode", f.model, f.mtx)) return;
  if (!f.fs.empty()) {
    throw UsageError(
        "--fs applies only with --mtx PREFIX (a flapkit.statespace/1 model carries "
        "its sample rate)");
  }
  if (!f.peak_points.empty()) throw UsageError("--peak-points applies only with --mtx PREFIX");
}

// The dense path's checks that need no model: flags, then outputs.
GridHz PlanDense(const BodeOptions& f) {
  const GridHz grid = ParseGridFlags(f.from, f.to, f.points);
  sysid::BodeSummaryOptions options;
  options.damping_threshold = f.damping_threshold;
  if (const std::string err = options.Validate(); !err.empty()) {
    throw UsageError("--damping-threshold: " + err);
  }
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  std::vector<std::string> inputs = f.overlay;
  inputs.push_back(f.model);
  CheckOutputs(inputs, {{"--csv", f.csv}, {"--plot", f.plot}});
  if (!f.overlay.empty() && f.plot.empty()) {
    throw UsageError("--overlay draws more models in the --plot figure: give --plot FILE.svg too");
  }
  return grid;
}

// The sparse path's checks that need no model.
struct SparsePlan {
  GridHz grid;
  long peak_points = kSparsePeakPoints;
  double fs = 0;
};

SparsePlan PlanSparse(const BodeOptions& f) {
  SparsePlan p;
  p.grid = ParseGridFlags(f.from, f.to, f.points);
  if (f.damping_given) {
    throw UsageError(
        "--damping-threshold needs the poles, which bode --mtx does not compute "
        "(reduce the model with flapkit reduce --mtx, then run bode on the result)");
  }
  if (!f.overlay.empty()) {
    throw UsageError(
        "--overlay is not available with --mtx (lay models side by side with "
        "flapkit compare)");
  }
  if (!f.peak_points.empty()) {
    try {
      size_t pos = 0;
      const long long v = std::stoll(f.peak_points, &pos);
      if (pos != f.peak_points.size() || v < 16 || v > kMaxGridPoints) throw std::out_of_range("");
      p.peak_points = static_cast<long>(v);
    } catch (const std::exception&) {
      throw UsageError("--peak-points is '" + f.peak_points + "': give an integer from 16 to " +
                       std::to_string(kMaxGridPoints) + " (default " +
                       std::to_string(kSparsePeakPoints) + ")");
    }
  }
  if (f.fs.empty()) {
    throw UsageError("--mtx needs --fs HZ (Matrix Market files carry no sample rate)");
  }
  p.fs = ParsePositive("--fs", f.fs, "the sample rate in Hz (e.g. --fs 10000)");
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  CheckOutputs(SparseInputs(f.mtx), {{"--csv", f.csv}, {"--plot", f.plot}});
  return p;
}

const char* PlotTitle(bool normalized) {
  return normalized ? "Bode plot (normalized to 0 dB DC gain)" : "Bode plot";
}

// --plot: the model and every --overlay model on the same grid (Fig. 4 of [PerezArancibia2011]
// overlays the 48th-, 12th- and 4th-order models). The overlays are read and checked first, and
// normalized too with --normalize-dc, so the curves compare like with like.
std::vector<LabelledResponse> BodeCurves(const BodeOptions& f, const sysid::StateSpace& model,
                                         const GridHz& g) {
  const std::vector<double> grid = sysid::LogGrid(g.from, g.to, static_cast<int>(g.points));
  std::vector<LabelledResponse> curves;
  curves.push_back({ModelLabel(f.model, model.order()), sysid::BodeResponse(model, grid)});
  for (const std::string& path : f.overlay) {
    sysid::StateSpace m = sysid::ReadStateSpace(path);
    if (!sysid::SameSampleRate(m.sample_rate_hz, model.sample_rate_hz)) {
      throw UsageError("--overlay " + path + ": sampled at " + Shortest(m.sample_rate_hz) +
                       " Hz, but " + f.model + " at " + Shortest(model.sample_rate_hz) +
                       " Hz: overlay models of the same sample rate");
    }
    if (f.normalize_dc) {
      try {
        m = sysid::NormalizeDcGain(m);
      } catch (const std::invalid_argument& e) {
        throw UsageError(path + ": --normalize-dc: " + e.what());
      }
    }
    curves.push_back({ModelLabel(path, m.order()), sysid::BodeResponse(m, grid)});
  }
  return curves;
}

BodeOutcome RunDense(const BodeOptions& f) {
  GridHz grid = PlanDense(f);
  sysid::StateSpace model = sysid::ReadStateSpace(f.model);
  BodeOutcome o;
  o.sample_rate_hz = model.sample_rate_hz;
  ResolveGrid(&grid, f.from, f.to, o.sample_rate_hz,
              " of " + f.model + " (sample rate " + Shortest(o.sample_rate_hz) + " Hz)");
  if (f.normalize_dc) {
    o.dc_gain_before = model.DcGain();
    try {
      model = sysid::NormalizeDcGain(model);
    } catch (const std::invalid_argument& e) {
      throw UsageError(f.model + ": --normalize-dc: " + e.what());
    }
  }
  sysid::BodeSummaryOptions options;
  options.damping_threshold = f.damping_threshold;
  o.summary = sysid::SummarizeResponse(model, options);
  WarningLog log;
  log.Add(o.summary.warnings);
  // The plot's curves before any file is written, so a bad --overlay writes nothing.
  const std::vector<LabelledResponse> curves =
      f.plot.empty() ? std::vector<LabelledResponse>() : BodeCurves(f, model, grid);
  if (!f.csv.empty()) {
    WriteOutput(f.csv,
                sysid::FrequencyResponseCsv(sysid::BodeResponse(
                    model, sysid::LogGrid(grid.from, grid.to, static_cast<int>(grid.points)))));
  }
  if (!f.plot.empty()) RenderPlot(BodeFigure(curves, PlotTitle(f.normalize_dc)), f.plot);
  o.order = model.order();
  o.from_hz = grid.from;
  o.to_hz = grid.to;
  o.points = grid.points;
  o.damping_threshold = options.damping_threshold;
  o.dc_normalization_factor =
      f.normalize_dc ? model.provenance.value("dc_normalization_factor", 1.0) : 1.0;
  o.plotted_models = static_cast<int>(curves.size());
  o.warnings = log.Take();
  return o;
}

// G(z) = D + C (zE - A)^{-1} B by sparse LU solves (sysid::SparseFrequencyEvaluator). The DC gain
// and the peak cost one solve per frequency; natural frequencies and damping need the eigenvalues
// of the pencil (zE - A), which are not cheap for large n, so they are not reported (reduce the
// model first).
BodeOutcome RunSparse(const BodeOptions& f) {
  SparsePlan p = PlanSparse(f);
  const sysid::SparseDescriptor sys = sysid::ReadSparseDescriptor(f.mtx, p.fs);
  ResolveGrid(&p.grid, f.from, f.to, p.fs, " of " + f.mtx + " (--fs " + f.fs + ")");
  if (!f.quiet) {
    Progress("bode: sparse LU solves on " + std::to_string(sys.order()) +
             " states (--quiet hides this) ...");
  }
  const sysid::SparseFrequencyEvaluator ev(sys);
  sysid::SparseSummaryOptions summary_options;
  summary_options.peak_grid_points = p.peak_points;
  BodeOutcome o;
  o.sparse_summary = sysid::SummarizeSparseResponse(ev, p.fs, summary_options);
  const sysid::SparseResponseSummary& s = o.sparse_summary;
  o.dc_gain = s.dc_gain;
  double factor = 1.0;
  if (f.normalize_dc) {
    if (!s.dc_gain_defined) {
      throw UsageError(f.mtx + ": --normalize-dc: DC gain undefined: " + s.dc_gain_message);
    }
    factor = 1.0 / s.dc_gain;
  }
  o.dc_gain_before = o.dc_gain;
  if (f.normalize_dc) o.dc_gain *= factor;
  o.peak_gain = s.peak_gain * std::abs(factor);
  o.peak_db = 20.0 * std::log10(o.peak_gain);
  sysid::FrequencyResponseTable table;
  if (!f.csv.empty() || !f.plot.empty()) {
    const std::vector<double> grid =
        sysid::LogGrid(p.grid.from, p.grid.to, static_cast<int>(p.grid.points));
    table = sysid::ResponseTable(grid, factor * ev.AtHz(grid));
  }
  if (!f.csv.empty()) WriteOutput(f.csv, sysid::FrequencyResponseCsv(table));
  if (!f.plot.empty()) {
    RenderPlot(BodeFigure({{ModelLabel(f.mtx, sys.order()), table}}, PlotTitle(f.normalize_dc)),
               f.plot);
  }
  o.order = sys.order();
  o.identity_E = sys.identity_E();
  o.sample_rate_hz = p.fs;
  o.from_hz = p.grid.from;
  o.to_hz = p.grid.to;
  o.points = p.grid.points;
  o.peak_grid_points = p.peak_points;
  o.dc_normalization_factor = factor;
  o.plotted_models = f.plot.empty() ? 0 : 1;
  return o;
}

}  // namespace
}  // namespace bode_run

void BodeOptions::Validate() const {
  DenseOrSparse(
      *this, &bode_run::CheckModelFlags, [](const BodeOptions& f) { (void)bode_run::PlanDense(f); },
      [](const BodeOptions& f) { (void)bode_run::PlanSparse(f); });
}

BodeOutcome RunBode(const BodeOptions& f) {
  const Stopwatch clock;
  BodeOutcome o =
      DenseOrSparse(f, &bode_run::CheckModelFlags, &bode_run::RunDense, &bode_run::RunSparse);
  o.sparse = !f.mtx.empty();
  o.model = o.sparse ? f.mtx : f.model;
  o.nyquist_hz = 0.5 * o.sample_rate_hz;
  o.normalized_dc = f.normalize_dc;
  o.csv = f.csv;
  o.plot = f.plot;
  o.seconds = clock.Seconds();
  return o;
}

}  // namespace flapkit
