// The typed run of `flapkit compare` (flapkit/compare.h): the flags' checks, the two models
// (flapkit.statespace/1 or mtx:PREFIX), their responses on one log grid, the errors and --csv.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <complex>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/compare.h"
#include "flapkit/run_support.h"
#include "sysid/bode.h"
#include "sysid/file_io.h"
#include "sysid/frequency_response.h"
#include "sysid/sparse_model.h"
#include "sysid/state_space.h"

namespace flapkit {
namespace compare_run {
namespace {

using Complex = std::complex<double>;

// Sample rates that differ by less than this (relative) are the same rate: a rate written to
// JSON and read back round-trips exactly, a rate given by --fs may differ in the last digit.
constexpr double kSampleRateRelTol = 1e-12;
constexpr const char* kMtxPrefix = "mtx:";

bool IsSparse(const std::string& name) { return name.rfind(kMtxPrefix, 0) == 0; }

// The flags' values after the checks that need no model.
struct Plan {
  GridHz grid;
  double band_lo = 0, band_hi = 0;
  double fs = 0;
};

Plan MakePlan(const CompareOptions& f) {
  Plan p;
  p.grid = ParseGridFlags(f.from, f.to, f.points);
  if (!f.band.empty()) {
    std::tie(p.band_lo, p.band_hi) = ParseBandHz(f.band);
    if (!(p.band_lo > 0.0 && p.band_lo < p.band_hi)) {
      throw UsageError("--band is '" + f.band +
                       "': need 0 < LO < HI (Hz; the grid is logarithmic)");
    }
  }
  const bool any_sparse = IsSparse(f.model_a) || IsSparse(f.model_b);
  if (!f.fs.empty()) {
    if (!any_sparse) {
      throw UsageError(
          "--fs applies to mtx:PREFIX models only (a flapkit.statespace/1 model "
          "carries its sample rate)");
    }
    p.fs = ParsePositive("--fs", f.fs, "the sample rate in Hz (e.g. --fs 10000)");
  } else if (any_sparse) {
    throw UsageError(
        "an mtx:PREFIX model needs --fs HZ (Matrix Market files carry no sample "
        "rate)");
  }
  if (!f.csv.empty()) CheckWritable(f.csv, "--csv");
  std::vector<std::string> inputs;
  for (const std::string* m : {&f.model_a, &f.model_b}) {
    if (IsSparse(*m)) {
      const std::vector<std::string> files = SparseInputs(m->substr(4));
      inputs.insert(inputs.end(), files.begin(), files.end());
    } else {
      inputs.push_back(*m);
    }
  }
  CheckOutputs(inputs, {{"--csv", f.csv}});
  return p;
}

// A model and how to evaluate it.
struct Loaded {
  CompareModel info;
  std::function<Eigen::VectorXcd(const std::vector<double>&)> at_hz;
};

Loaded LoadModel(const std::string& name, double fs) {
  Loaded m;
  m.info.name = name;
  if (IsSparse(name)) {
    const std::string prefix = name.substr(std::string(kMtxPrefix).size());
    if (prefix.empty()) {
      throw UsageError("'" + name + "': give mtx:PREFIX, the files being PREFIX_A.mtx, ...");
    }
    auto sys = std::make_shared<sysid::SparseDescriptor>(sysid::ReadSparseDescriptor(prefix, fs));
    auto ev = std::make_shared<sysid::SparseFrequencyEvaluator>(*sys);
    m.info.kind = "sparse";
    m.info.order = sys->order();
    m.info.sample_rate_hz = sys->sample_rate_hz;
    m.at_hz = [sys, ev](const std::vector<double>& hz) { return ev->AtHz(hz); };
    return m;
  }
  const sysid::StateSpace sys = sysid::ReadStateSpace(name);
  auto ev = std::make_shared<sysid::FrequencyEvaluator>(sys);
  m.info.kind = "dense";
  m.info.order = sys.order();
  m.info.sample_rate_hz = sys.sample_rate_hz;
  m.info.modal = ev->modal();
  m.info.max_pole_radius = sys.MaxPoleRadius();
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

CompareErrors WorstOf(const std::vector<double>& hz, const Eigen::VectorXcd& a,
                      const Eigen::VectorXcd& b, std::vector<double>* relative = nullptr) {
  CompareErrors w;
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

std::string CompareCsv(const CompareOutcome& o) {
  std::string s = "hz,magnitude_db_a,phase_deg_a,magnitude_db_b,phase_deg_b,relative_error\n";
  s.reserve(s.size() + o.hz.size() * 6 * 25);
  char buf[200];
  for (size_t k = 0; k < o.hz.size(); ++k) {
    char* p = buf;
    char* const end = buf + sizeof buf;
    for (const double v :
         {o.hz[k], o.db_a[k], o.deg_a[k], o.db_b[k], o.deg_b[k], o.relative_error[k]}) {
      if (p != buf) *p++ = ',';
      p = std::to_chars(p, end, v).ptr;  // shortest round-trip form
    }
    *p++ = '\n';
    s.append(buf, p);
  }
  return s;
}

// The models against each other and the grid against them.
void CheckModels(const CompareOptions& f, const Loaded& a, const Loaded& b, Plan* p) {
  const double ra = a.info.sample_rate_hz, rb = b.info.sample_rate_hz;
  if (std::abs(ra - rb) > kSampleRateRelTol * std::max(ra, rb)) {
    throw UsageError(a.info.name + " is sampled at " + Shortest(ra) + " Hz, " + b.info.name +
                     " at " + Shortest(rb) + " Hz: compare models with the same sample rate");
  }
  ResolveGrid(&p->grid, f.from, f.to, ra, " (sample rate " + Shortest(ra) + " Hz)");
  const double nyquist = 0.5 * ra;
  if (!f.band.empty() && p->band_hi > nyquist) {
    throw UsageError("--band is '" + f.band + "': HI must be at most the Nyquist frequency " +
                     Shortest(nyquist) + " Hz");
  }
}

}  // namespace
}  // namespace compare_run

void CompareOptions::Validate() const { (void)compare_run::MakePlan(*this); }

CompareOutcome RunCompare(const CompareOptions& f) {
  using namespace compare_run;
  const Stopwatch clock;
  // Flags that do not depend on the models first, then the models, then the grid against them.
  Plan p = MakePlan(f);
  const Loaded a = LoadModel(f.model_a, p.fs);
  const Loaded b = LoadModel(f.model_b, p.fs);
  CheckModels(f, a, b, &p);
  CompareOutcome o;
  o.a = a.info;
  o.b = b.info;
  o.sample_rate_hz = a.info.sample_rate_hz;
  o.nyquist_hz = 0.5 * o.sample_rate_hz;
  o.from_hz = p.grid.from;
  o.to_hz = p.grid.to;
  o.points = p.grid.points;
  WarningLog log;
  for (const CompareModel* m : {&o.a, &o.b}) {
    if (m->kind == "dense" && !(m->max_pole_radius < 1.0)) {
      log.Add(m->name + " is not stable (largest pole radius " + Fmt(m->max_pole_radius, 8) +
              "): its frequency response is not a steady-state response");
    }
  }
  o.hz = sysid::LogGrid(o.from_hz, o.to_hz, static_cast<int>(o.points));
  if (!f.quiet && (o.a.kind == "sparse" || o.b.kind == "sparse")) {
    Progress("compare: sparse LU solves on " + std::to_string(o.hz.size()) +
             " frequencies (--quiet hides this) ...");
  }
  const Eigen::VectorXcd ga = a.at_hz(o.hz), gb = b.at_hz(o.hz);
  o.all = WorstOf(o.hz, ga, gb, &o.relative_error);
  if (!f.band.empty()) {
    o.band_lo_hz = p.band_lo;
    o.band_hi_hz = p.band_hi;
    const std::vector<double> band_grid =
        sysid::LogGrid(p.band_lo, p.band_hi, static_cast<int>(o.points));
    o.band = WorstOf(band_grid, a.at_hz(band_grid), b.at_hz(band_grid));
  }
  MagnitudePhase(ga, &o.db_a, &o.deg_a);
  MagnitudePhase(gb, &o.db_b, &o.deg_b);
  if (!f.csv.empty()) WriteOutput(f.csv, CompareCsv(o));
  o.csv = f.csv;
  o.warnings = log.Take();
  o.seconds = clock.Seconds();
  return o;
}

}  // namespace flapkit
