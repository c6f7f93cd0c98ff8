// flapkit bode MODEL.json [--from HZ] [--to HZ] [--points K] [--csv FILE] [--normalize-dc]
//              [--damping-threshold Z] [--json]
// flapkit bode --mtx PREFIX --fs HZ [grid flags] [--csv FILE] [--peak-points K] [--json]
//   (a large sparse descriptor model, issue 8: DC gain and peak by sparse solves, no poles)
// Summary (DC gain, peak, natural frequencies and damping) and, with --csv, the frequency response
// on a log grid: columns hz,magnitude_db,phase_deg,re,im (contract: shared/design/cli.md).
#include <charconv>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "flapkit/common.h"
#include "flapkit/figures.h"
#include "sysid/bode.h"
#include "sysid/file_io.h"
#include "sysid/frequency_response.h"
#include "sysid/sparse_model.h"

namespace flapkit {
namespace bode_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

// --points above this is a mistake, not a request: 10 million rows are ~1 GB of CSV.
constexpr long kMaxPoints = 10000000;
constexpr long kDefaultPoints = 1000;
// Default --from: f_s / 10^4 (1 Hz at the paper's 10 kHz), so the default grid spans four
// decades up to the Nyquist frequency whatever the sample rate.
constexpr double kDefaultFromFraction = 1e-4;

struct BodeFlags {
  std::string model;
  std::string from, to, points;
  std::string csv;
  std::string plot;                  // --plot FILE.svg|.png
  std::vector<std::string> overlay;  // --overlay MODEL.json (repeatable): more curves in the plot
  bool normalize_dc = false;
  double damping_threshold = sysid::BodeSummaryOptions{}.damping_threshold;
  bool json = false, quiet = false;
  // Sparse descriptor models (--mtx PREFIX, issue 8).
  std::string mtx, fs, peak_points;
  bool damping_given = false;
};

// A finite decimal number, or UsageError naming the flag.
double ParseHz(const std::string& flag, const std::string& text) {
  try {
    size_t pos = 0;
    const double v = std::stod(text, &pos);
    if (pos == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw UsageError(flag + " is '" + text + "': give a frequency in Hz (e.g. " + flag + " 100)");
}

long ParsePoints(const std::string& text) {
  try {
    size_t pos = 0;
    const long long v = std::stoll(text, &pos);
    if (pos == text.size() && v >= 2 && v <= kMaxPoints) return static_cast<long>(v);
  } catch (const std::exception&) {
  }
  throw UsageError("--points is '" + text + "': give an integer from 2 to " +
                   std::to_string(kMaxPoints) + " (default " + std::to_string(kDefaultPoints) +
                   ")");
}

nlohmann::json NumberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

// --plot: the model and every --overlay model on the same grid (Fig. 4 of [PerezArancibia2011]
// overlays the 48th-, 12th- and 4th-order models). The overlays are read and checked first, and
// normalized too with --normalize-dc, so the curves compare like with like.
std::vector<LabelledResponse> BodeCurves(const BodeFlags& f, const sysid::StateSpace& model,
                                         double from, double to, long points) {
  const std::vector<double> grid = sysid::LogGrid(from, to, static_cast<int>(points));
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

int RunBode(const BodeFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  // Flags that do not depend on the model first, then the model, then the grid against it.
  const long points = f.points.empty() ? kDefaultPoints : ParsePoints(f.points);
  const bool has_from = !f.from.empty(), has_to = !f.to.empty();
  double from = has_from ? ParseHz("--from", f.from) : 0.0;
  double to = has_to ? ParseHz("--to", f.to) : 0.0;
  if (has_from && !(from > 0.0)) {
    throw UsageError("--from is " + f.from +
                     " Hz: give a positive frequency (the grid is logarithmic)");
  }
  if (has_to && !(to > 0.0)) {
    throw UsageError("--to is " + f.to + " Hz: give a positive frequency");
  }
  sysid::BodeSummaryOptions options;
  options.damping_threshold = f.damping_threshold;
  if (const std::string err = options.Validate(); !err.empty()) {
    throw UsageError("--damping-threshold: " + err);
  }
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  {
    std::vector<std::string> inputs = f.overlay;
    inputs.push_back(f.model);
    CheckOutputs(inputs, {{"--csv", f.csv}, {"--plot", f.plot}});
  }
  if (!f.overlay.empty() && f.plot.empty()) {
    throw UsageError("--overlay draws more models in the --plot figure: give --plot FILE.svg too");
  }

  sysid::StateSpace model = sysid::ReadStateSpace(f.model);
  const double fs = model.sample_rate_hz;
  const double nyquist = 0.5 * fs;
  if (!has_from) from = kDefaultFromFraction * fs;
  if (!has_to) to = nyquist;
  if (to > nyquist) {
    throw UsageError("--to is " + f.to + " Hz, above the Nyquist frequency " + Shortest(nyquist) +
                     " Hz of " + f.model + " (sample rate " + Shortest(fs) + " Hz): give --to " +
                     Shortest(nyquist) + " or less");
  }
  if (!(from < to)) {
    throw UsageError("--from (" + (has_from ? f.from : Shortest(from)) + " Hz" +
                     (has_from ? "" : ", the default") + ") must be below --to (" +
                     (has_to ? f.to : Shortest(to)) + " Hz" +
                     (has_to ? "" : ", the Nyquist frequency") + ")");
  }

  double dc_before = 0.0;
  if (f.normalize_dc) {
    dc_before = model.DcGain();
    try {
      model = sysid::NormalizeDcGain(model);
    } catch (const std::invalid_argument& e) {
      throw UsageError(f.model + ": --normalize-dc: " + e.what());
    }
  }

  const sysid::BodeSummary s = sysid::SummarizeResponse(model, options);
  for (const std::string& w : s.warnings) Warn(w);
  // The plot's curves before any file is written, so a bad --overlay writes nothing.
  const std::vector<LabelledResponse> curves =
      f.plot.empty() ? std::vector<LabelledResponse>() : BodeCurves(f, model, from, to, points);

  if (!f.csv.empty()) {
    const sysid::FrequencyResponseTable table =
        sysid::BodeResponse(model, sysid::LogGrid(from, to, static_cast<int>(points)));
    try {
      sysid::WriteFileAtomic(f.csv, sysid::FrequencyResponseCsv(table));
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
  }
  if (!f.plot.empty()) {
    RenderPlot(BodeFigure(curves, f.normalize_dc ? "Bode plot (normalized to 0 dB DC gain)"
                                                 : "Bode plot"),
               f.plot);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double factor =
      f.normalize_dc ? model.provenance.value("dc_normalization_factor", 1.0) : 1.0;

  if (f.json) {
    nlohmann::json modes = nlohmann::json::array();
    for (const sysid::Mode& m : s.pole_pairs) {
      modes.push_back({{"natural_frequency_hz", m.natural_frequency_hz},
                       {"damping_ratio", m.damping_ratio},
                       {"damped_frequency_hz", m.damped_frequency_hz},
                       {"pole_re", m.pole.real()},
                       {"pole_im", m.pole.imag()},
                       {"pole_radius", m.pole_radius},
                       {"lightly_damped", m.damping_ratio < options.damping_threshold}});
    }
    nlohmann::json fn = nlohmann::json::array(), zeta = nlohmann::json::array();
    for (const sysid::Mode& m : s.modes) {
      fn.push_back(m.natural_frequency_hz);
      zeta.push_back(m.damping_ratio);
    }
    PrintJson(
        {{"model", f.model},
         {"order", model.order()},
         {"sample_rate_hz", fs},
         {"nyquist_hz", nyquist},
         {"dc_gain", NumberOrNull(s.dc_gain)},
         {"dc_gain_db", s.dc_gain_defined ? nlohmann::json(s.dc_gain_db) : nlohmann::json(nullptr)},
         {"dc_gain_note",
          s.dc_gain_defined ? nlohmann::json(nullptr) : nlohmann::json(s.dc_gain_message)},
         {"peak_hz", s.peak_hz},
         {"peak_db", NumberOrNull(s.peak_db)},
         {"peak_gain", NumberOrNull(s.peak_gain)},
         {"peak_at_band_edge", s.peak_at_band_edge},
         {"natural_frequencies_hz", fn},
         {"damping_ratios", zeta},
         {"damping_threshold", options.damping_threshold},
         {"modes", modes},
         {"stable", s.stable},
         {"max_pole_radius", s.max_pole_radius},
         {"normalized_dc", f.normalize_dc},
         {"dc_normalization_factor",
          f.normalize_dc ? nlohmann::json(factor) : nlohmann::json(nullptr)},
         {"evaluation", s.modal ? "modal" : "hessenberg"},
         {"from_hz", from},
         {"to_hz", to},
         {"points", points},
         {"csv", f.csv.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.csv)},
         {"plot", f.plot.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.plot)},
         {"warnings", s.warnings},
         {"seconds", seconds}});
    return 0;
  }

  std::ostringstream o;
  o << "model: " << f.model << ", order " << model.order() << ", sample rate " << Fmt(fs)
    << " Hz (Nyquist " << Fmt(nyquist) << " Hz), " << (s.stable ? "stable" : "UNSTABLE")
    << ", largest pole radius " << Fmt(s.max_pole_radius, 8) << "\n";
  if (f.normalize_dc) {
    o << "normalized to 0 dB DC gain: C and D scaled by " << Fmt(factor, 10) << " (DC gain was "
      << Fmt(dc_before, 10) << ")\n";
  }
  if (s.dc_gain_defined) {
    o << "DC gain: " << Fmt(s.dc_gain_db, 8) << " dB (G(1) = " << Fmt(s.dc_gain, 10) << ")\n";
  } else {
    o << "DC gain: undefined: " << s.dc_gain_message << "\n";
  }
  o << "peak: " << (std::isfinite(s.peak_db) ? Fmt(s.peak_db, 8) + " dB" : std::string("infinite"))
    << " at " << Fmt(s.peak_hz, 12) << " Hz";
  if (s.peak_at_band_edge) {
    o << (s.peak_hz == 0.0 ? " (|G| is largest at DC: no resonance peak)"
                           : " (|G| is largest at the Nyquist frequency)");
  }
  o << "\n";
  if (s.pole_pairs.empty()) {
    o << "pole pairs: none (no complex poles)\n";
  } else {
    o << "pole pairs (s = fs ln z; * = lightly damped, zeta < " << Fmt(options.damping_threshold)
      << "):\n";
    for (const sysid::Mode& m : s.pole_pairs) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "  %s %12.6f Hz  zeta %-10.4g |p| %.8f\n",
                    m.damping_ratio < options.damping_threshold ? "*" : " ", m.natural_frequency_hz,
                    m.damping_ratio, m.pole_radius);
      o << buf;
    }
  }
  if (!f.csv.empty()) {
    o << "wrote " << f.csv << " (" << points << " points, " << Fmt(from, 8) << " to " << Fmt(to, 8)
      << " Hz, log grid; " << (s.modal ? "modal" : "Hessenberg") << " evaluation)\n";
  }
  if (!f.plot.empty()) {
    o << "wrote " << f.plot << " (" << curves.size() << " model" << (curves.size() > 1 ? "s" : "")
      << ")\n";
  }
  std::cout << o.str();
  return 0;
}

// ---------------------------------------------------------------------------------------------
// --mtx PREFIX: large sparse descriptor models (issue 8), G(z) = D + C (zE - A)^{-1} B by sparse
// LU solves (sysid::SparseFrequencyEvaluator). The DC gain and the peak cost one solve per
// frequency; natural frequencies and damping need the eigenvalues of the pencil (zE - A), which
// are not cheap for large n, so they are not reported (reduce the model first).

// The peak of |G| is searched on sysid::SparseSummaryOptions::peak_grid_points log-spaced
// frequencies (--peak-points; default 2000), then refined (sysid/bode.h).
constexpr long kSparsePeakPoints = sysid::SparseSummaryOptions{}.peak_grid_points;

int RunSparseBode(const BodeFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const long points = f.points.empty() ? kDefaultPoints : ParsePoints(f.points);
  const bool has_from = !f.from.empty(), has_to = !f.to.empty();
  double from = has_from ? ParseHz("--from", f.from) : 0.0;
  double to = has_to ? ParseHz("--to", f.to) : 0.0;
  if (has_from && !(from > 0.0)) {
    throw UsageError("--from is " + f.from +
                     " Hz: give a positive frequency (the grid is logarithmic)");
  }
  if (has_to && !(to > 0.0)) {
    throw UsageError("--to is " + f.to + " Hz: give a positive frequency");
  }
  if (f.damping_given) {
    throw UsageError("--damping-threshold needs the poles, which bode --mtx does not compute "
                     "(reduce the model with flapkit reduce --mtx, then run bode on the result)");
  }
  if (!f.overlay.empty()) {
    throw UsageError("--overlay is not available with --mtx (lay models side by side with "
                     "flapkit compare)");
  }
  long peak_points = kSparsePeakPoints;
  if (!f.peak_points.empty()) {
    try {
      size_t pos = 0;
      const long long v = std::stoll(f.peak_points, &pos);
      if (pos != f.peak_points.size() || v < 16 || v > kMaxPoints) throw std::out_of_range("");
      peak_points = static_cast<long>(v);
    } catch (const std::exception&) {
      throw UsageError("--peak-points is '" + f.peak_points + "': give an integer from 16 to " +
                       std::to_string(kMaxPoints) + " (default " +
                       std::to_string(kSparsePeakPoints) + ")");
    }
  }
  if (f.fs.empty()) {
    throw UsageError("--mtx needs --fs HZ (Matrix Market files carry no sample rate)");
  }
  double fs = 0;
  try {
    size_t pos = 0;
    fs = std::stod(f.fs, &pos);
    if (pos != f.fs.size()) fs = 0;
  } catch (const std::exception&) {
  }
  if (!(std::isfinite(fs) && fs > 0.0)) {
    throw UsageError("--fs is '" + f.fs + "': give the sample rate in Hz (e.g. --fs 10000)");
  }
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  if (!f.plot.empty()) CheckPlotPath(f.plot, "--plot");
  CheckOutputs(SparseInputs(f.mtx), {{"--csv", f.csv}, {"--plot", f.plot}});

  const sysid::SparseDescriptor sys = sysid::ReadSparseDescriptor(f.mtx, fs);
  const double nyquist = 0.5 * fs;
  if (!has_from) from = kDefaultFromFraction * fs;
  if (!has_to) to = nyquist;
  if (to > nyquist) {
    throw UsageError("--to is " + f.to + " Hz, above the Nyquist frequency " + Shortest(nyquist) +
                     " Hz of " + f.mtx + " (--fs " + f.fs + "): give --to " + Shortest(nyquist) +
                     " or less");
  }
  if (!(from < to)) {
    throw UsageError("--from (" + (has_from ? f.from : Shortest(from)) + " Hz" +
                     (has_from ? "" : ", the default") + ") must be below --to (" +
                     (has_to ? f.to : Shortest(to)) + " Hz" +
                     (has_to ? "" : ", the Nyquist frequency") + ")");
  }
  if (!f.quiet) {
    Progress("bode: sparse LU solves on " + std::to_string(sys.order()) +
             " states (--quiet hides this) ...");
  }
  const sysid::SparseFrequencyEvaluator ev(sys);

  sysid::SparseSummaryOptions summary_options;
  summary_options.peak_grid_points = peak_points;
  const sysid::SparseResponseSummary summary =
      sysid::SummarizeSparseResponse(ev, fs, summary_options);
  double dc = summary.dc_gain;
  const std::string& dc_message = summary.dc_gain_message;
  const bool dc_defined = summary.dc_gain_defined;
  double factor = 1.0;
  if (f.normalize_dc) {
    if (!dc_defined) {
      throw UsageError(f.mtx + ": --normalize-dc: DC gain undefined: " + dc_message);
    }
    factor = 1.0 / dc;
  }
  const double dc_before = dc;
  if (f.normalize_dc) dc *= factor;

  const double peak_gain = summary.peak_gain * std::abs(factor);
  const double peak_db = 20.0 * std::log10(peak_gain);

  sysid::FrequencyResponseTable table;
  if (!f.csv.empty() || !f.plot.empty()) {
    const std::vector<double> grid = sysid::LogGrid(from, to, static_cast<int>(points));
    table = sysid::ResponseTable(grid, factor * ev.AtHz(grid));
  }
  if (!f.csv.empty()) {
    try {
      sysid::WriteFileAtomic(f.csv, sysid::FrequencyResponseCsv(table));
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
  }
  if (!f.plot.empty()) {
    RenderPlot(BodeFigure({{ModelLabel(f.mtx, sys.order()), table}},
                          f.normalize_dc ? "Bode plot (normalized to 0 dB DC gain)" : "Bode plot"),
               f.plot);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string poles_note =
      "not computed for sparse models (eigenvalues of the " + std::to_string(sys.order()) +
      "-state pencil): reduce with flapkit reduce --mtx and run flapkit bode on the result";

  if (f.json) {
    PrintJson({{"model", f.mtx},
               {"kind", "sparse"},
               {"order", sys.order()},
               {"identity_E", sys.identity_E()},
               {"sample_rate_hz", fs},
               {"nyquist_hz", nyquist},
               {"dc_gain", NumberOrNull(dc)},
               {"dc_gain_db", dc_defined ? nlohmann::json(20.0 * std::log10(std::abs(dc)))
                                         : nlohmann::json(nullptr)},
               {"dc_gain_note", dc_defined ? nlohmann::json(nullptr) : nlohmann::json(dc_message)},
               {"peak_hz", summary.peak_hz},
               {"peak_db", NumberOrNull(peak_db)},
               {"peak_gain", NumberOrNull(peak_gain)},
               {"peak_at_band_edge", summary.peak_at_band_edge},
               {"peak_grid_points", peak_points},
               {"peak_evaluations", summary.peak_evaluations},
               {"natural_frequencies_hz", nullptr},
               {"damping_ratios", nullptr},
               {"modes", nullptr},
               {"stable", nullptr},
               {"max_pole_radius", nullptr},
               {"poles_note", poles_note},
               {"normalized_dc", f.normalize_dc},
               {"dc_normalization_factor",
                f.normalize_dc ? nlohmann::json(factor) : nlohmann::json(nullptr)},
               {"evaluation", "sparse-lu"},
               {"from_hz", from},
               {"to_hz", to},
               {"points", points},
               {"csv", f.csv.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.csv)},
               {"plot", f.plot.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.plot)},
               {"warnings", nlohmann::json::array()},
               {"seconds", seconds}});
    return 0;
  }

  std::ostringstream o;
  o << "model: " << f.mtx << "_*.mtx, " << sys.order() << " states (sparse descriptor"
    << (sys.identity_E() ? ", E = I" : "") << "), sample rate " << Fmt(fs) << " Hz (Nyquist " << Fmt(nyquist) << " Hz)\n";
  if (f.normalize_dc) {
    o << "normalized to 0 dB DC gain: G scaled by " << Fmt(factor, 10) << " (DC gain was "
      << Fmt(dc_before, 10) << ")\n";
  }
  if (dc_defined) {
    o << "DC gain: " << Fmt(20.0 * std::log10(std::abs(dc)), 8) << " dB (G(1) = " << Fmt(dc, 10)
      << ")\n";
  } else {
    o << "DC gain: undefined: " << dc_message << "\n";
  }
  o << "peak: " << (std::isfinite(peak_db) ? Fmt(peak_db, 8) + " dB" : std::string("infinite"))
    << " at " << Fmt(summary.peak_hz, 12) << " Hz";
  if (summary.peak_at_band_edge) {
    o << (summary.peak_hz == 0.0 ? " (|G| is largest at DC: no resonance peak)"
                                 : " (|G| is largest at the Nyquist frequency)");
  }
  o << " (" << peak_points << "-point log grid, refined; " << summary.peak_evaluations
    << " sparse solves)\n";
  o << "poles, natural frequencies, damping: " << poles_note << "\n";
  if (!f.csv.empty()) {
    o << "wrote " << f.csv << " (" << points << " points, " << Fmt(from, 8) << " to " << Fmt(to, 8)
      << " Hz, log grid; sparse LU evaluation)\n";
  }
  if (!f.plot.empty()) o << "wrote " << f.plot << " (1 model)\n";
  std::cout << o.str();
  return 0;
}

// MODEL.json or --mtx PREFIX, exactly one; --fs and --peak-points only with --mtx.
int RunBodeCommand(const BodeFlags& f) {
  if (!f.mtx.empty() && !f.model.empty()) {
    throw UsageError("give a model file " + f.model + " or --mtx " + f.mtx + ", not both");
  }
  if (!f.mtx.empty()) return RunSparseBode(f);
  if (f.model.empty()) {
    throw UsageError("bode needs a model: MODEL.json, or --mtx PREFIX --fs HZ for a sparse "
                     "descriptor model (see 'flapkit help bode')");
  }
  if (!f.fs.empty()) {
    throw UsageError("--fs applies only with --mtx PREFIX (a flapkit.statespace/1 model carries "
                     "its sample rate)");
  }
  if (!f.peak_points.empty()) throw UsageError("--peak-points applies only with --mtx PREFIX");
  return RunBode(f);
}

Command AddBodeCommand(CLI::App& root) {
  auto flags = std::make_shared<BodeFlags>();
  CLI::App* sub = root.add_subcommand(
      "bode", "Frequency response: DC gain, peak, natural frequencies; the response as CSV");
  sub->add_option("model", flags->model, "Model (flapkit.statespace/1 JSON); or give --mtx PREFIX");
  sub->add_option("--from", flags->from,
                  "Lowest frequency of the --csv grid, Hz (default fs/10000)");
  sub->add_option("--to", flags->to, "Highest frequency of the --csv grid, Hz (default fs/2)");
  sub->add_option("--points", flags->points, "Points of the --csv log grid (default 1000)");
  sub->add_option("--csv", flags->csv,
                  "Write the response here: hz,magnitude_db,phase_deg,re,im (phase unwrapped)");
  sub->add_option("-o,--out", flags->csv, "Alias of --csv (the result table)");
  sub->add_option("--plot", flags->plot,
                  "Draw magnitude and phase here (.svg or .png, by the extension)");
  sub->add_option("--overlay", flags->overlay,
                  "More models drawn in the --plot figure (repeat the flag: 12th and 4th order "
                  "over the 48th, as in Fig. 4)");
  sub->add_flag("--normalize-dc", flags->normalize_dc,
                "Scale the model to 0 dB DC gain first (as the paper does)");
  sub->add_option("--damping-threshold", flags->damping_threshold,
                  "Pole pairs with damping ratio below this are lightly damped (default 0.3)")
      ->each([flags](const std::string&) { flags->damping_given = true; });
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  sub->add_flag("--quiet", flags->quiet,
                "No progress lines on stderr (shown only on a terminal, for --mtx)");
  sub->add_option("--mtx", flags->mtx,
                  "Sparse descriptor model E x(k+1) = A x(k) + B u(k), y = C x(k) + D u(k) from "
                  "PREFIX_{E,A,B,C,D}.mtx (E, D optional), evaluated by sparse LU solves");
  sub->add_option("--fs", flags->fs, "Sample rate of the --mtx model, Hz (required with --mtx)");
  sub->add_option("--peak-points", flags->peak_points,
                  "--mtx: log grid points of the peak search (default 2000)");
  return {sub, [flags]() { return RunBodeCommand(*flags); }};
}

static const bool kRegistered = RegisterCommand(30, &AddBodeCommand);

}  // namespace
}  // namespace bode_command
}  // namespace flapkit
