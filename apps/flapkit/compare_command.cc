// flapkit compare MODEL_A MODEL_B [--band LO:HI] [--from HZ] [--to HZ] [--points K] [--fs HZ]
//                 [--csv FILE] [--json]
// The frequency responses of two models side by side on one log grid, and how far apart they are:
// the relative error e(f) = |G_A(f) - G_B(f)| / |G_B(f)| (B is the reference) and the absolute
// error |G_A - G_B| (the quantity the balanced-truncation bound ||G - G_r||_inf <= 2 sum sigma_i
// bounds), their largest values on the grid and, with --band, on a grid of the same density
// over the band alone. A model is a flapkit.statespace/1 file, or `mtx:PREFIX` for a sparse
// descriptor model read from PREFIX_{E,A,B,C,D}.mtx at --fs HZ (issue 8), evaluated by sparse
// LU solves. CSV columns: hz,magnitude_db_a,phase_deg_a,magnitude_db_b,phase_deg_b,
// relative_error (phases unwrapped along the grid as in `flapkit bode`).
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "sysid/bode.h"
#include "sysid/file_io.h"
#include "sysid/frequency_response.h"
#include "sysid/sparse_model.h"
#include "sysid/state_space.h"

namespace flapkit {
namespace compare_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

using Complex = std::complex<double>;

// The grid flags mean what they mean for `flapkit bode`.
constexpr long kMaxPoints = 10000000;
constexpr long kDefaultPoints = 1000;
constexpr double kDefaultFromFraction = 1e-4;
// Sample rates that differ by less than this (relative) are the same rate: a rate written to
// JSON and read back round-trips exactly, a rate given by --fs may differ in the last digit.
constexpr double kSampleRateRelTol = 1e-12;
// Rows of the side-by-side table in the text output (the CSV has every point).
constexpr int kTextRows = 9;
constexpr const char* kMtxPrefix = "mtx:";

struct CompareFlags {
  std::string model_a, model_b;
  std::string band;
  std::string from, to, points;
  std::string fs;
  std::string csv;
  bool json = false, quiet = false;
};

// One side of the comparison: where it came from and how to evaluate it.
struct Model {
  std::string name;  // as given on the command line
  std::string kind;  // "dense" or "sparse"
  int order = 0;
  double sample_rate_hz = 0;
  bool modal = false;  // dense only: FrequencyEvaluator chose the modal path
  double max_pole_radius = std::numeric_limits<double>::quiet_NaN();  // dense only
  std::function<Eigen::VectorXcd(const std::vector<double>&)> at_hz;
};

nlohmann::json NumberOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

bool ParseNumber(const std::string& s, double* v) {
  try {
    size_t pos = 0;
    *v = std::stod(s, &pos);
    return pos == s.size() && std::isfinite(*v);
  } catch (const std::exception&) {
    return false;
  }
}

double ParseHz(const std::string& flag, const std::string& text) {
  double v = 0;
  if (ParseNumber(text, &v)) return v;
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

// "LO:HI" in Hz.
void ParseBand(const std::string& text, double* lo, double* hi) {
  const auto colon = text.find(':');
  if (colon == std::string::npos || !ParseNumber(text.substr(0, colon), lo) ||
      !ParseNumber(text.substr(colon + 1), hi)) {
    throw UsageError("--band is '" + text + "': give LO:HI in Hz, e.g. --band 50:500");
  }
  if (!(*lo > 0.0 && *lo < *hi)) {
    throw UsageError("--band is '" + text + "': need 0 < LO < HI (Hz; the grid is logarithmic)");
  }
}

bool IsSparse(const std::string& name) { return name.rfind(kMtxPrefix, 0) == 0; }

Model LoadModel(const std::string& name, double fs) {
  Model m;
  m.name = name;
  if (IsSparse(name)) {
    const std::string prefix = name.substr(std::string(kMtxPrefix).size());
    if (prefix.empty()) {
      throw UsageError("'" + name + "': give mtx:PREFIX, the files being PREFIX_A.mtx, ...");
    }
    auto sys = std::make_shared<sysid::SparseDescriptor>(sysid::ReadSparseDescriptor(prefix, fs));
    auto ev = std::make_shared<sysid::SparseFrequencyEvaluator>(*sys);
    m.kind = "sparse";
    m.order = sys->order();
    m.sample_rate_hz = sys->sample_rate_hz;
    m.at_hz = [sys, ev](const std::vector<double>& hz) { return ev->AtHz(hz); };
    return m;
  }
  const sysid::StateSpace sys = sysid::ReadStateSpace(name);
  auto ev = std::make_shared<sysid::FrequencyEvaluator>(sys);
  m.kind = "dense";
  m.order = sys.order();
  m.sample_rate_hz = sys.sample_rate_hz;
  m.modal = ev->modal();
  m.max_pole_radius = sys.MaxPoleRadius();
  m.at_hz = [ev](const std::vector<double>& hz) { return ev->AtHz(hz); };
  return m;
}

// 20 log10 |g| and the phase in degrees unwrapped along the grid: the columns of
// sysid::ResponseTable (sysid/bode.h), the rule of every Bode table.
void MagnitudePhase(const Eigen::VectorXcd& g, std::vector<double>* db, std::vector<double>* deg) {
  sysid::FrequencyResponseTable t =
      sysid::ResponseTable(std::vector<double>(static_cast<size_t>(g.size()), 0.0), g);
  *db = std::move(t.magnitude_db);
  *deg = std::move(t.phase_deg);
}

// |a - b| / |b|; 0 where both are 0, +inf where only b is.
double RelativeError(Complex a, Complex b) {
  const double d = std::abs(a - b);
  if (d == 0.0) return 0.0;
  return d / std::abs(b);  // +inf when b == 0
}

struct Worst {
  double relative = 0, relative_hz = 0;
  double absolute = 0, absolute_hz = 0;
  double rms_relative = 0;  // over the grid's points (finite errors only)
};

Worst WorstOf(const std::vector<double>& hz, const Eigen::VectorXcd& a, const Eigen::VectorXcd& b,
              std::vector<double>* relative = nullptr) {
  Worst w;
  w.relative_hz = w.absolute_hz = hz.empty() ? 0.0 : hz.front();
  double sum = 0;
  long finite = 0;
  if (relative) relative->resize(hz.size());
  for (size_t k = 0; k < hz.size(); ++k) {
    const Eigen::Index i = static_cast<Eigen::Index>(k);
    const double e = RelativeError(a(i), b(i));
    const double d = std::abs(a(i) - b(i));
    if (relative) (*relative)[k] = e;
    if (e > w.relative) {
      w.relative = e;
      w.relative_hz = hz[k];
    }
    if (d > w.absolute) {
      w.absolute = d;
      w.absolute_hz = hz[k];
    }
    if (std::isfinite(e)) {
      sum += e * e;
      ++finite;
    }
  }
  w.rms_relative = finite ? std::sqrt(sum / static_cast<double>(finite)) : 0.0;
  return w;
}

std::string CompareCsv(const std::vector<double>& hz, const std::vector<double>& db_a,
                       const std::vector<double>& deg_a, const std::vector<double>& db_b,
                       const std::vector<double>& deg_b, const std::vector<double>& rel) {
  std::string s = "hz,magnitude_db_a,phase_deg_a,magnitude_db_b,phase_deg_b,relative_error\n";
  s.reserve(s.size() + hz.size() * 6 * 25);
  char buf[200];
  for (size_t k = 0; k < hz.size(); ++k) {
    char* p = buf;
    char* const end = buf + sizeof buf;
    for (const double v : {hz[k], db_a[k], deg_a[k], db_b[k], deg_b[k], rel[k]}) {
      if (p != buf) *p++ = ',';
      p = std::to_chars(p, end, v).ptr;  // shortest round-trip form
    }
    *p++ = '\n';
    s.append(buf, p);
  }
  return s;
}

nlohmann::json ModelJson(const Model& m) {
  return {{"source", m.name},
          {"kind", m.kind},
          {"order", m.order},
          {"sample_rate_hz", m.sample_rate_hz},
          {"evaluation", m.kind == "sparse" ? "sparse-lu" : (m.modal ? "modal" : "hessenberg")},
          {"max_pole_radius", NumberOrNull(m.max_pole_radius)}};
}

nlohmann::json WorstJson(const Worst& w) {
  return {{"max_relative_error", NumberOrNull(w.relative)},
          {"max_relative_error_hz", w.relative_hz},
          {"max_abs_error", NumberOrNull(w.absolute)},
          {"max_abs_error_hz", w.absolute_hz},
          {"rms_relative_error", w.rms_relative}};
}

std::string ErrorText(double v) { return std::isfinite(v) ? Fmt(v, 6) : std::string("infinite"); }

int RunCompare(const CompareFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  // Flags that do not depend on the models first, then the models, then the grid against them.
  const long points = f.points.empty() ? kDefaultPoints : ParsePoints(f.points);
  const bool has_from = !f.from.empty(), has_to = !f.to.empty(), has_band = !f.band.empty();
  double from = has_from ? ParseHz("--from", f.from) : 0.0;
  double to = has_to ? ParseHz("--to", f.to) : 0.0;
  if (has_from && !(from > 0.0)) {
    throw UsageError("--from is " + f.from +
                     " Hz: give a positive frequency (the grid is logarithmic)");
  }
  if (has_to && !(to > 0.0)) throw UsageError("--to is " + f.to + " Hz: give a positive frequency");
  double band_lo = 0, band_hi = 0;
  if (has_band) ParseBand(f.band, &band_lo, &band_hi);
  const bool any_sparse = IsSparse(f.model_a) || IsSparse(f.model_b);
  double fs = 0;
  if (!f.fs.empty()) {
    if (!any_sparse) {
      throw UsageError(
          "--fs applies to mtx:PREFIX models only (a flapkit.statespace/1 model "
          "carries its sample rate)");
    }
    if (!ParseNumber(f.fs, &fs) || !(fs > 0.0)) {
      throw UsageError("--fs is '" + f.fs + "': give the sample rate in Hz (e.g. --fs 10000)");
    }
  } else if (any_sparse) {
    throw UsageError(
        "an mtx:PREFIX model needs --fs HZ (Matrix Market files carry no sample "
        "rate)");
  }
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  {
    std::vector<std::string> inputs;
    for (const std::string* m : {&f.model_a, &f.model_b}) {
      if (m->rfind("mtx:", 0) == 0) {
        const std::vector<std::string> files = SparseInputs(m->substr(4));
        inputs.insert(inputs.end(), files.begin(), files.end());
      } else {
        inputs.push_back(*m);
      }
    }
    CheckOutputs(inputs, {{"--csv", f.csv}});
  }

  const Model a = LoadModel(f.model_a, fs);
  const Model b = LoadModel(f.model_b, fs);
  if (std::abs(a.sample_rate_hz - b.sample_rate_hz) >
      kSampleRateRelTol * std::max(a.sample_rate_hz, b.sample_rate_hz)) {
    throw UsageError(a.name + " is sampled at " + Shortest(a.sample_rate_hz) + " Hz, " + b.name +
                     " at " + Shortest(b.sample_rate_hz) +
                     " Hz: compare models with the same sample rate");
  }
  const double rate = a.sample_rate_hz;
  const double nyquist = 0.5 * rate;
  if (!has_from) from = kDefaultFromFraction * rate;
  if (!has_to) to = nyquist;
  if (to > nyquist) {
    throw UsageError("--to is " + f.to + " Hz, above the Nyquist frequency " + Shortest(nyquist) +
                     " Hz (sample rate " + Shortest(rate) + " Hz): give --to " + Shortest(nyquist) +
                     " or less");
  }
  if (!(from < to)) {
    throw UsageError("--from (" + (has_from ? f.from : Shortest(from)) + " Hz" +
                     (has_from ? "" : ", the default") + ") must be below --to (" +
                     (has_to ? f.to : Shortest(to)) + " Hz" +
                     (has_to ? "" : ", the Nyquist frequency") + ")");
  }
  if (has_band && band_hi > nyquist) {
    throw UsageError("--band is '" + f.band + "': HI must be at most the Nyquist frequency " +
                     Shortest(nyquist) + " Hz");
  }

  std::vector<std::string> warnings;
  for (const Model* m : {&a, &b}) {
    if (m->kind == "dense" && !(m->max_pole_radius < 1.0)) {
      warnings.push_back(m->name + " is not stable (largest pole radius " +
                         Fmt(m->max_pole_radius, 8) +
                         "): its frequency response is not a steady-state response");
    }
  }
  for (const std::string& w : warnings) Warn(w);

  const std::vector<double> grid = sysid::LogGrid(from, to, static_cast<int>(points));
  if (!f.quiet && (a.kind == "sparse" || b.kind == "sparse")) {
    Progress("compare: sparse LU solves on " + std::to_string(grid.size()) +
             " frequencies (--quiet hides this) ...");
  }
  const Eigen::VectorXcd ga = a.at_hz(grid), gb = b.at_hz(grid);
  std::vector<double> rel;
  const Worst all = WorstOf(grid, ga, gb, &rel);
  Worst band;
  std::vector<double> band_grid;
  if (has_band) {
    band_grid = sysid::LogGrid(band_lo, band_hi, static_cast<int>(points));
    band = WorstOf(band_grid, a.at_hz(band_grid), b.at_hz(band_grid));
  }
  std::vector<double> db_a, deg_a, db_b, deg_b;
  MagnitudePhase(ga, &db_a, &deg_a);
  MagnitudePhase(gb, &db_b, &deg_b);

  if (!f.csv.empty()) {
    try {
      sysid::WriteFileAtomic(f.csv, CompareCsv(grid, db_a, deg_a, db_b, deg_b, rel));
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (f.json) {
    nlohmann::json j = {{"model_a", ModelJson(a)}, {"model_b", ModelJson(b)},
                        {"sample_rate_hz", rate},  {"nyquist_hz", nyquist},
                        {"from_hz", from},         {"to_hz", to},
                        {"points", points}};
    j.update(WorstJson(all));
    j["band_hz"] = has_band ? nlohmann::json({band_lo, band_hi}) : nlohmann::json(nullptr);
    j["band"] = has_band ? WorstJson(band) : nlohmann::json(nullptr);
    if (has_band) j["band"]["points"] = points;
    j["csv"] = f.csv.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.csv);
    j["warnings"] = warnings;
    j["seconds"] = seconds;
    PrintJson(j);
    return 0;
  }

  std::ostringstream o;
  auto describe = [](const Model& m) {
    return m.name + " (" + m.kind + ", order " + std::to_string(m.order) + ")";
  };
  o << "A: " << describe(a) << "\nB: " << describe(b) << " (the reference)\n"
    << "sample rate " << Fmt(rate) << " Hz; " << points << " points, " << Fmt(from, 8) << " to "
    << Fmt(to, 8) << " Hz, log grid\n";
  o << "        hz   |A| dB  phase A   |B| dB  phase B   |A-B|/|B|\n";
  for (int r = 0; r < kTextRows; ++r) {
    const size_t k = static_cast<size_t>(
        std::llround(static_cast<double>(r) * static_cast<double>(points - 1) / (kTextRows - 1)));
    char buf[160];
    std::snprintf(buf, sizeof buf, "%10.4g %8.3f %8.2f %8.3f %8.2f %11.4e\n", grid[k], db_a[k],
                  deg_a[k], db_b[k], deg_b[k], rel[k]);
    o << buf;
  }
  o << "largest relative error |G_A - G_B| / |G_B|: " << ErrorText(all.relative) << " at "
    << Fmt(all.relative_hz, 8) << " Hz (rms " << Fmt(all.rms_relative, 4) << ")\n";
  o << "largest absolute error |G_A - G_B|: " << ErrorText(all.absolute) << " at "
    << Fmt(all.absolute_hz, 8) << " Hz\n";
  if (has_band) {
    o << "band " << Fmt(band_lo, 8) << " to " << Fmt(band_hi, 8) << " Hz (" << points
      << " points): largest relative error " << ErrorText(band.relative) << " at "
      << Fmt(band.relative_hz, 8) << " Hz, largest absolute error " << ErrorText(band.absolute)
      << " at " << Fmt(band.absolute_hz, 8) << " Hz\n";
  }
  if (!f.csv.empty()) o << "wrote " << f.csv << "\n";
  std::cout << o.str();
  return 0;
}

Command AddCompareCommand(CLI::App& root) {
  auto flags = std::make_shared<CompareFlags>();
  CLI::App* sub = root.add_subcommand(
      "compare", "Two models' frequency responses side by side: relative error, worst band error");
  sub->add_option("model_a", flags->model_a,
                  "Model A (flapkit.statespace/1 JSON, or mtx:PREFIX for PREFIX_{E,A,B,C,D}.mtx)")
      ->required();
  sub->add_option("model_b", flags->model_b,
                  "Model B, the reference: errors are relative to |G_B| (same forms as A)")
      ->required();
  sub->add_option("--band", flags->band,
                  "LO:HI in Hz: also report the largest errors on a grid over this band");
  sub->add_option("--from", flags->from, "Lowest frequency of the grid, Hz (default fs/10000)");
  sub->add_option("--to", flags->to, "Highest frequency of the grid, Hz (default fs/2)");
  sub->add_option("--points", flags->points, "Points of the log grid (default 1000)");
  sub->add_option("--fs", flags->fs, "Sample rate of the mtx:PREFIX models, Hz");
  sub->add_option("--csv", flags->csv,
                  "Write hz,magnitude_db_a,phase_deg_a,magnitude_db_b,phase_deg_b,relative_error");
  sub->add_option("-o,--out", flags->csv, "Alias of --csv (the result table)");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  sub->add_flag("--quiet", flags->quiet,
                "No progress lines on stderr (shown only on a terminal, for mtx: models)");
  return {sub, [flags]() { return RunCompare(*flags); }};
}

const bool kRegistered = RegisterCommand(35, &AddCompareCommand);

}  // namespace
}  // namespace compare_command
}  // namespace flapkit
