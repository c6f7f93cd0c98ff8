// Small pieces shared by the typed runs of identify, reduce, bode, compare and tune (each command
// in three parts: Options with Validate(), a typed Run returning an Outcome, and its rendering as
// text or JSON; README "Layout"): the warnings a run gathers, JSON's nulls, the frequency-grid
// flags' parsers (the other number parsers: number_flags.h), and the table of singular values
// that identify and reduce print. Header-only: each
// piece is a few lines.
#ifndef FLAPKIT_RUN_SUPPORT_H_
#define FLAPKIT_RUN_SUPPORT_H_

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "flapkit/common.h"

namespace flapkit {

/// The warnings of one typed run, in the order they arose. A run that succeeds hands them to its
/// Outcome (Take), and its caller prints them with Warn(); a run that fails after gathering some
/// prints them (stderr) as the exception leaves it, so a user sees them before the error line,
/// as before the commands were split.
class WarningLog {
 public:
  WarningLog() : exceptions_(std::uncaught_exceptions()) {}
  ~WarningLog() {
    if (std::uncaught_exceptions() > exceptions_) {
      for (const std::string& w : warnings_) Warn(w);
    }
  }
  WarningLog(const WarningLog&) = delete;
  WarningLog& operator=(const WarningLog&) = delete;
  /// Library warnings name option fields; the Outcome's name the flags (FlagText).
  void Add(const std::string& w) { warnings_.push_back(FlagText(w)); }
  void Add(const std::vector<std::string>& ws) {
    for (const std::string& w : ws) Add(w);
  }
  /// The warnings for the Outcome; the log is empty afterwards.
  std::vector<std::string> Take() { return std::exchange(warnings_, {}); }

 private:
  int exceptions_;
  std::vector<std::string> warnings_;
};

/// The wall time of a run (the Outcomes' "seconds"), from construction.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

/// A path given (a JSON string), or null when empty: the "output", "csv" and "plot" keys.
inline nlohmann::json PathOrNull(const std::string& path) {
  return path.empty() ? nlohmann::json(nullptr) : nlohmann::json(path);
}

/// A finite number, or null.
inline nlohmann::json FiniteOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

/// The log-grid flags of bode and compare: --points above this is a mistake, not a request
/// (10 million rows are ~1 GB of CSV).
inline constexpr long kMaxGridPoints = 10000000;
inline constexpr long kDefaultGridPoints = 1000;
/// Default --from: f_s / 10^4 (1 Hz at the paper's 10 kHz), so the default grid spans four
/// decades up to the Nyquist frequency whatever the sample rate.
inline constexpr double kDefaultFromFraction = 1e-4;

/// The two kinds of model of bode and reduce: a flapkit.statespace/1 file (MODEL.json) or a
/// sparse descriptor model (--mtx PREFIX). UsageError unless exactly one is given, naming
/// `command` ("give a model file M or --mtx P, not both"; "CMD needs a model: ..."); returns
/// whether it is --mtx.
inline bool SparseModelGiven(const std::string& command, const std::string& model,
                             const std::string& mtx) {
  if (!mtx.empty() && !model.empty()) {
    throw UsageError("give a model file " + model + " or --mtx " + mtx + ", not both");
  }
  if (!mtx.empty()) return true;
  if (model.empty()) {
    throw UsageError(command +
                     " needs a model: MODEL.json, or --mtx PREFIX --fs HZ for a sparse "
                     "descriptor model (see 'flapkit help " +
                     command + "')");
  }
  return false;
}

/// bode's and reduce's Validate and typed run, for either kind of model: `check` (the model
/// flags: SparseModelGiven, and no flag of the other kind), then `dense(f)` or, with --mtx,
/// `sparse(f)` (the kind's plan, or its run).
template <class Options, class Dense, class Sparse>
auto DenseOrSparse(const Options& f, void (*check)(const Options&), Dense dense, Sparse sparse)
    -> decltype(dense(f)) {
  check(f);
  if (f.mtx.empty()) return dense(f);
  return sparse(f);
}

/// The log grid of --from, --to and --points (bode, compare).
struct GridHz {
  double from = 0, to = 0;  ///< 0 until known: the defaults depend on the sample rate
  long points = kDefaultGridPoints;
};

/// The grid flags' checks that need no model, in this order: --points, --from, --to (numbers),
/// then --from and --to positive.
inline GridHz ParseGridFlags(const std::string& from, const std::string& to,
                             const std::string& points) {
  GridHz g;
  if (!points.empty()) {
    bool ok = false;
    try {
      size_t pos = 0;
      const long long v = std::stoll(points, &pos);
      ok = pos == points.size() && v >= 2 && v <= kMaxGridPoints;
      if (ok) g.points = static_cast<long>(v);
    } catch (const std::exception&) {
    }
    if (!ok) {
      throw UsageError("--points is '" + points + "': give an integer from 2 to " +
                       std::to_string(kMaxGridPoints) + " (default " +
                       std::to_string(kDefaultGridPoints) + ")");
    }
  }
  auto hz = [](const std::string& flag, const std::string& text) {
    double v = 0;
    if (ParseFinite(text, &v)) return v;
    throw UsageError(flag + " is '" + text + "': give a frequency in Hz (e.g. " + flag + " 100)");
  };
  if (!from.empty()) g.from = hz("--from", from);
  if (!to.empty()) g.to = hz("--to", to);
  if (!from.empty() && !(g.from > 0.0)) {
    throw UsageError("--from is " + from +
                     " Hz: give a positive frequency (the grid is logarithmic)");
  }
  if (!to.empty() && !(g.to > 0.0)) {
    throw UsageError("--to is " + to + " Hz: give a positive frequency");
  }
  return g;
}

/// The grid against the model's sample rate `fs`: the defaults (fs/10^4 to Nyquist), then
/// UsageError for --to above the Nyquist frequency (`of_model` follows "N Hz" in the message,
/// e.g. " of MODEL (sample rate F Hz)") or --from not below --to.
inline void ResolveGrid(GridHz* g, const std::string& from, const std::string& to, double fs,
                        const std::string& of_model) {
  const double nyquist = 0.5 * fs;
  if (from.empty()) g->from = kDefaultFromFraction * fs;
  if (to.empty()) g->to = nyquist;
  if (g->to > nyquist) {
    throw UsageError("--to is " + to + " Hz, above the Nyquist frequency " + Shortest(nyquist) +
                     " Hz" + of_model + ": give --to " + Shortest(nyquist) + " or less");
  }
  if (!(g->from < g->to)) {
    throw UsageError("--from (" + (!from.empty() ? from : Shortest(g->from)) + " Hz" +
                     (!from.empty() ? "" : ", the default") + ") must be below --to (" +
                     (!to.empty() ? to : Shortest(g->to)) + " Hz" +
                     (!to.empty() ? "" : ", the Nyquist frequency") + ")");
  }
}

/// `values` six a line, each numbered ("  1: 1.2345e+00 ..."), with "|" after the `mark`-th:
/// identify's singular values with the order, reduce's Hankel singular values with the cut.
inline std::string MarkedValueTable(const Eigen::VectorXd& values, int mark) {
  std::ostringstream o;
  for (Eigen::Index k = 0; k < values.size(); ++k) {
    if (k % 6 == 0) o << (k ? "\n" : "") << "  " << (k + 1 < 10 ? " " : "") << k + 1 << ":";
    char buf[40];
    std::snprintf(buf, sizeof buf, " %11.4e%s", values(k), k + 1 == mark ? "|" : " ");
    o << buf;
  }
  return o.str() + "\n";
}

}  // namespace flapkit

#endif  // FLAPKIT_RUN_SUPPORT_H_
