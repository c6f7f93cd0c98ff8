// flapkit simulate --plant MODEL.json --afc CONFIG.json [--model MODEL_HAT.json] [--amplitude A]
//                  [--seconds T] [--csv OUT.csv] [--psd PSD.csv] [--params-csv P.csv]
//                  [--plot-prefix P [--plot-format svg|png]] [--json] ...
//
// The time-domain loops of Fig. 5 (AFC), eqs. (16)-(18) (HRS) and Fig. 6 (model-based) of
// [PerezArancibia2011]: afc/simulate.h, docs/simulation.md.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "afc/simulate.h"
#include "flapkit/common.h"
#include "sysid/file_io.h"
#include "sysid/state_space.h"

namespace flapkit {
namespace simulate_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

struct SimulateFlags {
  std::string plant, afc, model, csv, psd, params_csv, u_limit, steady_window;
  std::string plot_prefix, plot_format = "svg";
  std::optional<double> amplitude, seconds, noise_std;
  std::optional<long long> seed;
  std::vector<std::string> amplitude_steps, frequency_steps, disturbance;
  std::optional<int> psd_segment;  // unset: 8192, or the largest power of 2 the run holds
  std::string scheme;              // --scheme: overrides the config's
  int params_stride = 10;
  long long max_samples = 20000000;  // 2e7 samples, ~2.2 GB (docs/reliability.md)
  bool lti = false;
  bool json = false, quiet = false;
};

// "a:b[:c]" -> numbers; `what` names the flag and the expected form.
std::vector<double> SplitNumbers(const std::string& s, size_t min, size_t max,
                                 const std::string& what) {
  std::vector<double> out;
  size_t pos = 0;
  while (true) {
    const size_t colon = s.find(':', pos);
    const std::string part = s.substr(pos, colon == std::string::npos ? std::string::npos
                                                                       : colon - pos);
    double v = 0;
    const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size() ||
        !std::isfinite(v)) {
      throw UsageError(what + ": \"" + s + "\" has \"" + part + "\", which is not a number");
    }
    out.push_back(v);
    if (colon == std::string::npos) break;
    pos = colon + 1;
  }
  if (out.size() < min || out.size() > max) throw UsageError(what + ": \"" + s + "\"");
  return out;
}

// ---------------------------------------------------------------------------------------------
// Figures of --plot-prefix (plot.h).

// Points per polyline: a run of K samples is drawn as the first, smallest, largest and last
// sample of each of kPlotBuckets equal slices of time (in time order), so a 10 s run at 10 kHz
// keeps its envelope (the band that a 105 Hz sine fills at that width) in ~8,000 points instead
// of 100,000 per line.
constexpr long kPlotBuckets = 2000;

void Decimate(const Eigen::VectorXd& t, const Eigen::VectorXd& y, std::vector<double>* xs,
              std::vector<double>* ys) {
  const long n = std::min(t.size(), y.size());
  xs->clear();
  ys->clear();
  if (n <= 4 * kPlotBuckets) {
    xs->assign(t.data(), t.data() + n);
    ys->assign(y.data(), y.data() + n);
    return;
  }
  for (long b = 0; b < kPlotBuckets; ++b) {
    const long lo = b * n / kPlotBuckets, hi = (b + 1) * n / kPlotBuckets;  // [lo, hi)
    long kmin = lo, kmax = lo;
    for (long k = lo; k < hi; ++k) {
      if (y(k) < y(kmin)) kmin = k;
      if (y(k) > y(kmax)) kmax = k;
    }
    long keep[4] = {lo, std::min(kmin, kmax), std::max(kmin, kmax), hi - 1};
    for (int i = 0; i < 4; ++i) {
      if (i > 0 && keep[i] == keep[i - 1]) continue;
      xs->push_back(t(keep[i]));
      ys->push_back(y(keep[i]));
    }
  }
}

plot::Series TimeSeries(const std::string& label, const Eigen::VectorXd& t,
                        const Eigen::VectorXd& y, int color,
                        plot::Style style = plot::Style::kLine) {
  plot::Series s;
  s.label = label;
  s.color = color;
  s.style = style;
  Decimate(t, y, &s.x, &s.y);
  return s;
}

// The y range from the data, with the fraction `top` of the height left free above it.
void LeaveRoomAtTop(plot::Panel* p, double top) {
  double lo = INFINITY, hi = -INFINITY;
  for (const plot::Series& s : p->series) {
    for (double v : s.y) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (!(lo < hi)) return;  // flat or empty: plot.cc pads it
  const double span = hi - lo;
  p->y_min = lo - 0.04 * span;
  p->y_max = hi + span * top / (1.0 - top);
}

// The reference frequencies of the run: f_r at t = 0 and after each frequency step.
std::vector<double> ReferenceFrequencies(const afc::AfcConfig& c) {
  std::vector<double> out = {c.reference_hz()};
  for (const afc::FrequencyStep& s : c.simulation.frequency_steps)
    if (s.t_s < c.simulation.seconds) out.push_back(s.reference_hz);
  return out;
}

std::string HarmonicName(const afc::AfcConfig& c, size_t i) {
  const int index = c.harmonics[i].index;
  std::string name = "harmonic " + std::to_string(index) + " (" +
                     Fmt(index * c.reference_hz(), 4) + " Hz";
  if (!c.simulation.frequency_steps.empty()) {
    name += " -> " + Fmt(index * ReferenceFrequencies(c).back(), 4) + " Hz";
  }
  return name + ")";
}

// Three panels (Figs. 7-10, 19 and 23 of [PerezArancibia2011]): y_d and y over the whole run
// (at this width a 105 Hz sine fills a band: its envelope); the last 5 reference cycles, where
// the sine itself reads; and the envelope of the error e = y - y_d, the largest |e| in each
// reference cycle on a log axis, on which the exponential transient is a straight line over
// the whole run instead of a spike in its first tenth of a second.
plot::Figure TimeFigure(const afc::SimulationResult& res, const std::string& loop,
                        double samples_per_cycle) {
  plot::Panel top, zoom, bottom;
  top.title = "Reference y#dd#u and output y (" + loop + ")";
  top.x_label = zoom.x_label = bottom.x_label = "time (s)";
  top.y_label = zoom.y_label = "displacement (y units)";
  // y first, y_d over it in black: where the output departs from the reference (the transient,
  // a clipped input) the blue shows. Both solid: PLplot dashes a line of thousands of points
  // into one SVG element per dash.
  top.series.push_back(TimeSeries("y (output)", res.t, res.y, 1));
  top.series.push_back(TimeSeries("y#dd#u (reference)", res.t, res.y_d, 9));
  const long n = res.t.size();
  const long cycle = std::max<long>(2, static_cast<long>(std::ceil(samples_per_cycle)));
  const long from = std::max<long>(0, n - 5 * cycle);
  if (n - from >= 2) {
    zoom.title = "The last 5 reference cycles";
    zoom.series.push_back(TimeSeries("y (output)", res.t.segment(from, n - from),
                                     res.y.segment(from, n - from), 1));
    zoom.series.push_back(TimeSeries("y#dd#u (reference)", res.t.segment(from, n - from),
                                     res.y_d.segment(from, n - from), 9));
  }
  bottom.title = "Tracking error e = y - y#dd#u: envelope (largest |e| per reference cycle)";
  bottom.y_label = "max |e| (y units)";
  bottom.y_scale = plot::Scale::kLog;
  plot::Series env;
  env.label = "max |e| per cycle";
  env.color = 2;
  env.style = plot::Style::kLinePoints;
  for (long b = 0; b < n; b += cycle) {
    const long e = std::min(n, b + cycle);
    double m = 0.0;
    for (long k = b; k < e; ++k) m = std::max(m, std::abs(res.e(k)));
    if (m > 0.0) {
      env.x.push_back(0.5 * (res.t(b) + res.t(e - 1)));
      env.y.push_back(m);
    }
  }
  if (env.x.size() > 60) env.style = plot::Style::kLine;  // points would merge into a bar
  bottom.series.push_back(env);
  zoom.legend = bottom.legend = false;
  plot::Figure fig;
  fig.panels = {top};
  if (!zoom.series.empty()) fig.panels.push_back(zoom);
  fig.panels.push_back(bottom);
  return fig;
}

// alpha_i (top) and beta_i (bottom) of eqs. (17)-(18) over time, one line per harmonic (Fig. 20).
plot::Figure ParamsFigure(const afc::SimulationResult& res, const afc::AfcConfig& c) {
  plot::Panel a, b;
  a.title = "Adaptive parameters #ga#di#u (eq. 17)";
  b.title = "Adaptive parameters #gb#di#u (eq. 18)";
  a.x_label = b.x_label = "time (s)";
  a.y_label = "#ga#di#u (u units)";
  b.y_label = "#gb#di#u (u units)";
  for (size_t i = 0; i < c.harmonics.size() && static_cast<long>(i) < res.alpha.cols(); ++i) {
    const int color = 1 + static_cast<int>(i % 8);
    const long col = static_cast<long>(i);
    a.series.push_back(TimeSeries(HarmonicName(c, i), res.t, res.alpha.col(col), color));
    b.series.push_back(TimeSeries(HarmonicName(c, i), res.t, res.beta.col(col), color));
  }
  // The legends sit outside the frame (plot.h): only a little room above the data.
  LeaveRoomAtTop(&a, 0.04);
  LeaveRoomAtTop(&b, 0.04);
  b.legend = false;  // the same lines as above
  plot::Figure fig;
  fig.panels = {a, b};
  return fig;
}

// 10 log10 of a density; a floor keeps an exact zero (a noiseless run) finite.
std::vector<double> Decibels(const std::vector<double>& density) {
  std::vector<double> out(density.size());
  for (size_t k = 0; k < density.size(); ++k) {
    out[k] = 10.0 * std::log10(std::max(density[k], 1e-300));
  }
  return out;
}

// Welch PSD of y with the controller and without it (Figs. 7-10), dB against Hz on a log axis,
// with the harmonics of the law marked.
plot::Figure PsdFigure(const afc::Psd& with, const afc::Psd& without, const afc::AfcConfig& c,
                       const std::string& loop) {
  plot::Panel p;
  p.title = "PSD of the error e, " + loop + "; without controller = Case 1, u = y#dd#u; " +
            Fmt(with.hz.size() > 1 ? with.hz[1] : 0.0, 3) + " Hz bins";
  p.x_label = "frequency (Hz)";
  p.y_label = "PSD of e (dB re 1 unit#u2#d/Hz)";
  p.x_scale = plot::Scale::kLog;
  plot::Series open, closed;
  open.label = "without controller";
  open.x = without.hz;
  open.y = Decibels(without.density);
  open.color = 2;
  closed.label = "with controller";
  closed.x = with.hz;
  closed.y = Decibels(with.density);
  closed.color = 1;
  p.series = {open, closed};
  // The y range: the data, but no deeper than 160 dB below the highest peak, so that the
  // rounding floor of a noiseless run (~1e-30) does not squash the spectrum into a line.
  double hi = -INFINITY, lo = INFINITY;
  for (const plot::Series& s : p.series) {
    for (size_t k = 1; k < s.y.size(); ++k) {
      hi = std::max(hi, s.y[k]);
      lo = std::min(lo, s.y[k]);
    }
  }
  if (std::isfinite(hi) && std::isfinite(lo)) {
    lo = std::max(lo, hi - 160.0);
    const double pad = 0.05 * std::max(hi - lo, 10.0);
    p.y_min = lo - pad;
    p.y_max = hi + 3.0 * pad;  // room for the harmonics' labels above the peaks
  }
  if (with.hz.size() > 1) {
    p.x_min = with.hz[1];
    p.x_max = with.hz.back();
  }
  const double nyquist = c.sample_rate_hz / 2;
  std::vector<double> marks;
  for (double fr : ReferenceFrequencies(c)) {
    for (const afc::Harmonic& h : c.harmonics) {
      if (h.index * fr < nyquist) marks.push_back(h.index * fr);
    }
  }
  std::sort(marks.begin(), marks.end());
  marks.erase(std::unique(marks.begin(), marks.end()), marks.end());
  // A label character is ~8 px, 0.035 decade of the ~840 px frame over ~3.6 decades: a line
  // whose label would start inside the previous label joins it ("105, 135 Hz") instead of
  // overprinting it.
  const double kDecadesPerChar = 0.035;
  size_t labelled = 0;
  std::vector<std::string> names;
  auto label_end = [&](size_t k) {
    return std::log10(marks[k]) + kDecadesPerChar * static_cast<double>(names[k].size() + 4);
  };
  for (size_t k = 0; k < marks.size(); ++k) {
    if (k > 0 && std::log10(marks[k]) < label_end(labelled)) {
      names[labelled] += ", " + Fmt(marks[k], 4);
      names.push_back("");
    } else {
      labelled = k;
      names.push_back(Fmt(marks[k], 4));
    }
  }
  for (size_t k = 0; k < marks.size(); ++k) {
    p.vlines.push_back({marks[k], names[k].empty() ? "" : names[k] + " Hz", 9});
  }
  plot::Figure fig;
  fig.panels = {p};
  fig.panel_height_px = 480;
  return fig;
}

int RunSimulate(const SimulateFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  // --plot-prefix P: P + "time", "params" (not with --lti: no alpha, beta), "psd", each with the
  // extension of --plot-format; checked before any work like the CSV outputs.
  const std::string plot_ext = PlotExtension(f.plot_format, "--plot-format");
  std::string plot_time, plot_params, plot_psd;
  std::vector<std::string> plots;
  if (!f.plot_prefix.empty()) {
    plot_time = f.plot_prefix + "time" + plot_ext;
    plot_params = f.lti ? std::string() : f.plot_prefix + "params" + plot_ext;
    plot_psd = f.plot_prefix + "psd" + plot_ext;
    for (const std::string* p : {&plot_time, &plot_params, &plot_psd}) {
      if (p->empty()) continue;
      CheckPlotPath(*p, "--plot-prefix");
      plots.push_back(*p);
    }
  }
  for (const auto& [path, flag] : {std::pair{f.csv, "--csv"}, std::pair{f.psd, "--psd"},
                                   std::pair{f.params_csv, "--params-csv"}}) {
    if (!path.empty()) CheckWritable(path, flag);
  }
  {
    std::vector<std::string> outs = plots;
    for (const std::string* p : {&f.csv, &f.psd, &f.params_csv})
      if (!p->empty()) outs.push_back(*p);
    for (size_t a = 0; a < outs.size(); ++a)
      for (size_t b = a + 1; b < outs.size(); ++b)
        if (outs[a] == outs[b]) {
          throw UsageError(outs[a] + " is given for two outputs (--csv, --psd, --params-csv, "
                           "--plot-prefix): give each its own file");
        }
    std::vector<std::pair<std::string, std::string>> named = {
        {"--csv", f.csv}, {"--psd", f.psd}, {"--params-csv", f.params_csv}};
    for (const std::string& p : plots) named.emplace_back("--plot-prefix", p);
    CheckOutputs({f.plant, f.afc, f.model}, named);
  }
  if (f.psd_segment && (*f.psd_segment < 16 || *f.psd_segment > (1 << 24))) {
    throw UsageError("--psd-segment is " + std::to_string(*f.psd_segment) +
                     ": give 16 to 16777216");
  }
  if (f.params_stride < 1) throw UsageError("--params-stride must be >= 1");
  if (f.max_samples < 1 || f.max_samples > 1000000000) {
    throw UsageError("--max-samples is " + std::to_string(f.max_samples) +
                     ": give 1 to 1000000000 (the config's own limit)");
  }

  const sysid::StateSpace plant = sysid::ReadStateSpace(f.plant);
  afc::AfcConfig config = afc::ReadAfcConfig(f.afc);
  std::optional<sysid::StateSpace> model;
  if (!f.model.empty()) model = sysid::ReadStateSpace(f.model);

  // Flags override the config's "simulation" object.
  afc::Simulation& sim = config.simulation;
  if (f.amplitude) sim.amplitude = *f.amplitude;
  if (f.seconds) sim.seconds = *f.seconds;
  if (f.noise_std) sim.noise_std = *f.noise_std;
  if (f.seed) {
    if (*f.seed < 0) throw UsageError("--seed must be a whole number >= 0");
    sim.seed = static_cast<std::uint64_t>(*f.seed);
  }
  if (!f.amplitude_steps.empty()) {
    sim.amplitude_steps.clear();
    for (const std::string& s : f.amplitude_steps) {
      const auto v = SplitNumbers(s, 2, 2, "--amplitude-step expects T:AMPLITUDE (seconds:A_r)");
      sim.amplitude_steps.push_back({v[0], v[1]});
    }
  }
  if (!f.frequency_steps.empty()) {
    sim.frequency_steps.clear();
    for (const std::string& s : f.frequency_steps) {
      const auto v = SplitNumbers(s, 2, 2, "--frequency-step expects T:HZ (seconds:f_r)");
      sim.frequency_steps.push_back({v[0], v[1]});
    }
  }
  auto by_time = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
  std::stable_sort(sim.amplitude_steps.begin(), sim.amplitude_steps.end(), by_time);
  std::stable_sort(sim.frequency_steps.begin(), sim.frequency_steps.end(), by_time);
  if (!f.disturbance.empty()) {
    sim.disturbance.clear();
    for (const std::string& s : f.disturbance) {
      const auto v =
          SplitNumbers(s, 2, 3, "--disturbance expects INDEX:AMPLITUDE[:PHASE_RAD]");
      if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] > 1e6) {
        throw UsageError("--disturbance \"" + s + "\": the harmonic index must be a whole "
                         "number >= 1");
      }
      sim.disturbance.push_back({static_cast<int>(v[0]), v[1], v.size() > 2 ? v[2] : 0.0});
    }
  }
  if (!f.steady_window.empty()) {
    const auto v = SplitNumbers(f.steady_window, 2, 2, "--steady-window expects FROM:TO (seconds)");
    sim.steady_from_s = v[0];
    sim.steady_to_s = v[1];
  }
  if (!f.u_limit.empty()) {
    if (f.u_limit == "none") {
      config.u_limit.reset();
    } else {
      config.u_limit = SplitNumbers(f.u_limit, 1, 1, "--u-limit expects a number or \"none\"")[0];
    }
  }
  if (!f.scheme.empty()) {
    if (f.scheme == "afc") {
      config.scheme = afc::Scheme::kAfc;
    } else if (f.scheme == "hrs") {
      config.scheme = afc::Scheme::kHrs;
    } else if (f.scheme == "model-based") {
      config.scheme = afc::Scheme::kModelBased;
    } else {
      throw UsageError("--scheme is '" + f.scheme + "': give afc, hrs or model-based");
    }
  }
  if (const std::string problem = config.Validate(); !problem.empty()) {
    throw UsageError(f.afc + " with the flags given: " + problem);
  }
  if (sim.steady_to_s && *sim.steady_to_s > sim.seconds + 1e-12) {
    throw UsageError("--steady-window ends at " + Shortest(*sim.steady_to_s) +
                     " s, after the run (" + Shortest(sim.seconds) + " s)");
  }
  auto check_rate = [&](const sysid::StateSpace& m, const std::string& path) {
    if (!sysid::SameSampleRate(m.sample_rate_hz, config.sample_rate_hz)) {
      throw UsageError(path + ": sampled at " + Shortest(m.sample_rate_hz) + " Hz, but " + f.afc +
                       " runs at " + Shortest(config.sample_rate_hz) +
                       " Hz (use a model identified at the controller's rate)");
    }
  };
  check_rate(plant, f.plant);
  if (model) check_rate(*model, f.model);
  if (config.scheme == afc::Scheme::kModelBased && !model) {
    throw UsageError(f.afc + " has \"scheme\": \"model-based\" (Fig. 6): give the model that "
                     "drives the law with --model MODEL_HAT.json");
  }
  if (config.scheme != afc::Scheme::kModelBased && model) {
    throw UsageError("--model is for the model-based scheme (Fig. 6), but " + f.afc +
                     " has \"scheme\": \"" + afc::ToString(config.scheme) + "\"");
  }
  if (f.lti && config.scheme == afc::Scheme::kModelBased) {
    throw UsageError("--lti simulates the loop with Q(z) on the measured error; it is not "
                     "defined for the model-based scheme");
  }
  if (f.lti && !sim.frequency_steps.empty()) {
    throw UsageError("--lti: the LTI equivalent holds for a constant N; remove the frequency "
                     "steps");
  }

  // The resource limit (docs/reliability.md, "Numerical limits and judgements"): every sample
  // keeps about 110 bytes (the time series, the parameters, the scenario), so a run is held to
  // --max-samples before anything is allocated.
  const double samples = sim.seconds * config.sample_rate_hz;
  if (!(samples <= static_cast<double>(f.max_samples))) {
    throw UsageError("the run is " + Shortest(samples) + " samples (" + Shortest(sim.seconds) +
                     " s at " + Shortest(config.sample_rate_hz) + " Hz), above the limit of " +
                     std::to_string(f.max_samples) +
                     " samples (about 110 bytes each): shorten --seconds or raise --max-samples");
  }
  const long requested = static_cast<long>(std::llround(samples));
  // The Welch segment: given, or 8192 samples, halved until the run holds one (a 2 s run at
  // 1 kHz gets 1024: 1 Hz resolution), not below 16.
  int psd_segment = 8192;
  if (f.psd_segment) {
    psd_segment = *f.psd_segment;
  } else {
    while (psd_segment > 16 && psd_segment > requested) psd_segment /= 2;
  }
  if (!plots.empty() && requested < psd_segment) {
    throw UsageError("--plot-prefix: the PSD plot needs one Welch segment (" +
                     std::to_string(psd_segment) + " samples) but the run has " +
                     std::to_string(requested) + "; lengthen --seconds or lower --psd-segment");
  }

  afc::Scenario scenario;
  try {
    scenario = afc::MakeScenario(config);
  } catch (const std::invalid_argument& e) {
    throw UsageError(f.afc + ": " + e.what());
  }
  // About a second of work: a million samples of a small loop.
  if (!f.quiet && requested * (plant.order() + 2 * static_cast<long>(config.harmonics.size())) >
                      20000000L) {
    Progress("simulate: " + std::to_string(requested) + " samples (--quiet hides this) ...");
  }
  const afc::SimulationResult res =
      f.lti ? afc::SimulateLti(plant, config, scenario)
            : afc::SimulateAdaptive(plant, config, scenario, model ? &*model : nullptr);
  for (const std::string& w : res.warnings) Warn(w);

  const long K = static_cast<long>(res.t.size());
  std::optional<afc::Psd> psd;
  if (!f.psd.empty()) {
    if (K < psd_segment) {
      throw UsageError("--psd: the run has " + std::to_string(K) + " samples, fewer than one "
                       "segment (" + std::to_string(psd_segment) +
                       "); lengthen --seconds or lower --psd-segment");
    }
    psd = afc::WelchPsd(res.y, config.sample_rate_hz, psd_segment);
  }
  std::vector<std::pair<std::string, std::string>> files;
  if (!f.csv.empty()) files.emplace_back(f.csv, afc::TimeSeriesCsv(res));
  if (psd) files.emplace_back(f.psd, afc::PsdCsv(*psd));
  if (!f.params_csv.empty()) {
    if (f.lti) throw UsageError("--params-csv: the LTI loop has no alpha, beta (drop --lti)");
    files.emplace_back(f.params_csv, afc::ParametersCsv(res, config, f.params_stride));
  }
  // The figures are built before anything is written, and drawn after the CSV files, so that
  // a failure leaves no plot behind.
  std::vector<std::pair<std::string, plot::Figure>> figures;
  if (!plots.empty()) {
    const std::string loop = f.lti ? std::string("LTI loop with Q(z)")
                                   : std::string("scheme ") + afc::ToString(config.scheme);
    figures.emplace_back(plot_time, TimeFigure(res, loop, config.samples_per_cycle));
    if (!plot_params.empty()) figures.emplace_back(plot_params, ParamsFigure(res, config));
    // "Without the controller" is the paper's Case 1 (Fig. 7): afc::OpenLoopOutput.
    const Eigen::VectorXd y_open = afc::OpenLoopOutput(plant, scenario);
    // The PSD plot is of the error e = y - y_d (what the controller cancels), with and without.
    const Eigen::VectorXd e_open = y_open - scenario.y_d;
    // A diverged run is shorter than requested: the segment shrinks to fit (K >= 1 always).
    const int segment = static_cast<int>(std::min<long>(psd_segment, std::max<long>(K, 16)));
    if (K >= 16) {
      const afc::Psd with = afc::WelchPsd(res.e, config.sample_rate_hz, segment);
      const afc::Psd without = afc::WelchPsd(e_open, config.sample_rate_hz, segment);
      figures.emplace_back(plot_psd, PsdFigure(with, without, config, loop));
    } else {
      plots.erase(std::remove(plots.begin(), plots.end(), plot_psd), plots.end());
      Warn("--plot-prefix: the loop diverged after " + std::to_string(K) +
           " samples, too few for a PSD: " + plot_psd + " is not drawn");
    }
  }
  for (const auto& [name, text] : files) {
    try {
      sysid::WriteFileAtomic(name, text);
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
  }
  for (const auto& [name, figure] : figures) RenderPlot(figure, name);
  const double fs = config.sample_rate_hz;
  const double rms_open = res.rms_error_without_control;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };

  if (f.json) {
    nlohmann::json hs = nlohmann::json::array();
    for (size_t i = 0; i < config.harmonics.size(); ++i) {
      const bool have = !f.lti && res.alpha.rows() > 0;
      const double a = have ? res.alpha(res.alpha.rows() - 1, static_cast<long>(i)) : NAN;
      const double b = have ? res.beta(res.beta.rows() - 1, static_cast<long>(i)) : NAN;
      hs.push_back({{"index", config.harmonics[i].index},
                    {"alpha_final", num(a)},
                    {"beta_final", num(b)},
                    {"amplitude_final", num(std::hypot(a, b))}});
    }
    nlohmann::json outs = nlohmann::json::array();
    for (const auto& fl : files) outs.push_back(fl.first);
    nlohmann::json j = {
        {"rms_error", num(res.rms_error)},
        {"rms_u", num(res.rms_u)},
        {"u_saturated_samples", res.u_saturated_samples},
        {"rms_error_without_control", rms_open},
        {"max_abs_u", res.max_abs_u},
        {"samples", K},
        {"samples_requested", static_cast<long>(std::llround(sim.seconds * fs))},
        {"window_s", {res.window_begin / fs, res.window_end / fs}},
        {"scheme", afc::ToString(config.scheme)},
        {"loop", f.lti ? "lti-equivalent" : "adaptive-law"},
        {"harmonics", hs},
        {"u_limit", config.u_limit ? nlohmann::json(*config.u_limit) : nullptr},
        {"warnings", res.warnings},
        {"outputs", outs},
        {"plots", plots},
        {"simulation_seconds", res.seconds},
        {"seconds", seconds}};
    if (psd) {
      size_t kmax = 1;
      for (size_t k = 1; k < psd->density.size(); ++k)
        if (psd->density[k] > psd->density[kmax]) kmax = k;
      j["psd_peak_hz"] = psd->hz[kmax];
      j["psd_resolution_hz"] = fs / psd_segment;
    }
    PrintJson(j);
    return 0;
  }
  std::ostringstream o;
  o << "simulated " << Fmt(K / fs, 6) << " s (" << K << " samples at " << Fmt(fs) << " Hz), "
    << (f.lti ? "LTI loop with Q(z)" : std::string("adaptive law, scheme ") +
                                           afc::ToString(config.scheme))
    << ", " << config.harmonics.size() << " harmonic(s), A_r = " << Fmt(sim.amplitude) << ", f_r = "
    << Fmt(config.reference_hz(), 10) << " Hz\n";
  o << "steady-state window: " << Fmt(res.window_begin / fs, 6) << " - "
    << Fmt(res.window_end / fs, 6) << " s\n";
  o << "RMS of e_y: " << Fmt(res.rms_error, 6) << " (without control " << Fmt(rms_open, 6)
    << ")\nRMS of u:   " << Fmt(res.rms_u, 6) << ", max |u| " << Fmt(res.max_abs_u, 6);
  if (config.u_limit) {
    o << ", clipped to +-" << Fmt(*config.u_limit) << " on " << res.u_saturated_samples
      << " samples";
  }
  o << "\n";
  if (!f.lti && res.alpha.rows() > 0) {
    for (size_t i = 0; i < config.harmonics.size(); ++i) {
      const double a = res.alpha(res.alpha.rows() - 1, static_cast<long>(i));
      const double b = res.beta(res.beta.rows() - 1, static_cast<long>(i));
      o << "  harmonic " << config.harmonics[i].index << ": alpha " << Fmt(a, 6) << ", beta "
        << Fmt(b, 6) << " (amplitude " << Fmt(std::hypot(a, b), 6) << ")\n";
    }
  }
  for (const auto& fl : files) o << "wrote " << fl.first << "\n";
  for (const std::string& p : plots) o << "wrote " << p << "\n";
  std::cout << o.str();
  return 0;
}

Command AddSimulateCommand(CLI::App& root) {
  auto flags = std::make_shared<SimulateFlags>();
  CLI::App* sub = root.add_subcommand(
      "simulate",
      "Time-domain simulation of the AFC loop (Fig. 5), HRS (eqs. 16-18) or the model-based "
      "scheme (Fig. 6): RMS of e_y, RMS of u, time series, PSD");
  sub->add_option("--plant", flags->plant, "Plant P the loop runs on (flapkit.statespace/1)")
      ->required();
  sub->add_option("--afc", flags->afc, "Controller (flapkit.afc/1)")->required();
  sub->add_option("--model", flags->model,
                  "Model P_hat whose output drives the law (scheme model-based, Fig. 6)");
  sub->add_option("--amplitude", flags->amplitude, "Reference amplitude A_r (default 1)");
  sub->add_option("--seconds", flags->seconds, "Duration in seconds (default 1)");
  sub->add_option("--amplitude-step", flags->amplitude_steps,
                  "T:A: from T seconds on A_r = A (repeatable; e.g. 0.347:0.95)");
  sub->add_option("--frequency-step", flags->frequency_steps,
                  "T:HZ: from T seconds on f_r = HZ, phase continuous (repeatable; e.g. 5:135)");
  sub->add_option("--disturbance", flags->disturbance,
                  "I:AMP[:PHASE]: output disturbance AMP sin(I theta + PHASE) (repeatable)");
  sub->add_option("--noise-std", flags->noise_std, "White noise added to the output (std)");
  sub->add_option("--seed", flags->seed, "Seed of the noise (default 1)");
  sub->add_option("--u-limit", flags->u_limit,
                  "Clip |u| to this (overrides the config's u_limit; \"none\" for no limit)");
  sub->add_option("--steady-window", flags->steady_window,
                  "FROM:TO seconds for the RMS values (default: the last half after the last "
                  "schedule change)");
  sub->add_option("--csv", flags->csv, "Write the time series (columns t,y_d,r,u,y,e)");
  sub->add_option("-o,--out", flags->csv, "Alias of --csv (the result table)");
  sub->add_option("--psd", flags->psd, "Write the Welch PSD of y (columns hz,density)");
  sub->add_option("--psd-segment", flags->psd_segment,
                  "Welch segment length in samples (default 8192, halved until the run holds "
                  "one; Hann, 50 % overlap)");
  sub->add_option("--scheme", flags->scheme,
                  "afc, hrs or model-based (Fig. 6, with --model): overrides the config's scheme");
  sub->add_option("--params-csv", flags->params_csv,
                  "Write alpha_i, beta_i (columns t,alpha_1,beta_1,...)");
  sub->add_option("--params-stride", flags->params_stride,
                  "Keep every STRIDE-th sample in --params-csv (default 10)");
  CLI::Option* prefix = sub->add_option(
      "--plot-prefix", flags->plot_prefix,
      "Draw Ptime.svg (y_d, y and e over time), Pparams.svg (alpha_i, beta_i; not with --lti) "
      "and Ppsd.svg (PSD of y with and without the controller); P is prepended as given");
  sub->add_option("--plot-format", flags->plot_format,
                  "Format of the --plot-prefix files: svg (default) or png")
      ->needs(prefix);
  sub->add_option("--max-samples", flags->max_samples,
                  "Refuse runs longer than this many samples (default 2e7, ~2.2 GB; at most 1e9)");
  sub->add_flag("--lti", flags->lti,
                "Simulate the LTI equivalent loop with Q(z) instead of the adaptive law");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  sub->add_flag("--quiet", flags->quiet,
                "No progress lines on stderr (shown only on a terminal, for long runs)");
  return {sub, [flags]() { return RunSimulate(*flags); }};
}

static const bool kRegistered = RegisterCommand(60, &AddSimulateCommand);

}  // namespace
}  // namespace simulate_command
}  // namespace flapkit
