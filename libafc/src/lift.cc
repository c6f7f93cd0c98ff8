// Lift lookup lines, Table II feasibility and eq. (2) of [PerezArancibia2011]: afc/lift.h.
#include "afc/lift.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include "internal/number_format.h"
#include "internal/text_fields.h"
#include "sysid/bode.h"
#include "sysid/csv.h"
#include "sysid/error.h"
#include "sysid/file_io.h"
#include "sysid/text.h"

namespace afc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Frequencies equal to this relative tolerance are one frequency (values typed as 150 and
// 150.0000000001 by a script mean the same experiment series).
constexpr double kSameFrequency = 1e-9;

std::string Num(double v) { return sysid::internal::FormatG(v, 10); }

bool SameFrequency(double a, double b) {
  return std::abs(a - b) <= kSameFrequency * std::max(std::abs(a), std::abs(b));
}

// One content line of the text (not blank, not a comment), as the CSV reader sees it.
struct TextLine {
  long number = 0;
  std::string_view text;
};

std::vector<TextLine> ContentLines(std::string_view text) {
  std::vector<TextLine> out;
  long number = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++number;
    const size_t first = line.find_first_not_of(" \t");
    if (first != std::string_view::npos && line[first] != '#') out.push_back({number, line});
    pos = end + 1;
  }
  return out;
}

char DetectDelimiter(std::string_view line) {
  if (line.find('\t') != std::string_view::npos) return '\t';
  if (line.find(';') != std::string_view::npos) return ';';
  if (line.find(',') != std::string_view::npos) return ',';
  return ' ';
}

// Fields of a line with their 1-based starting columns (blanks around fields trimmed).
using sysid::internal::TextField;
std::vector<TextField> Fields(std::string_view line, char delimiter) {
  return delimiter == ' ' ? sysid::internal::BlankSeparatedFields(line, " \t")
                          : sysid::internal::DelimitedFields(line, delimiter, " \t");
}

bool IsNumber(std::string_view text) {
  if (text.empty()) return false;
  const std::string s(text);
  char* end = nullptr;
  std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

}  // namespace

LiftRecord ParseLiftCsv(std::string_view text, const std::string& source) {
  static const char* kNames[3] = {"frequency_hz", "amplitude", "lift_mg"};
  text = sysid::WithoutUtf8Bom(text);  // as the CSV records' reader (issue 16)
  const std::vector<TextLine> lines = ContentLines(text);
  if (lines.empty()) {
    throw sysid::InputError(source, 0, 0,
                            "no data: a lift record needs rows frequency_hz,amplitude,lift_mg "
                            "(one experiment each)");
  }
  const char delimiter = DetectDelimiter(lines[0].text);
  const std::vector<TextField> first = Fields(lines[0].text, delimiter);
  const bool header = std::any_of(first.begin(), first.end(), [](const TextField& f) {
    return !f.text.empty() && !IsNumber(f.text);
  });
  int index[3] = {1, 2, 3};
  if (header) {
    std::string available;
    for (const TextField& f : first) {
      if (!available.empty()) available += ", ";
      available += f.text;
    }
    for (int c = 0; c < 3; ++c) {
      index[c] = 0;
      for (size_t i = 0; i < first.size(); ++i) {
        if (first[i].text == kNames[c]) index[c] = static_cast<int>(i) + 1;
      }
      if (index[c] == 0) {
        throw sysid::InputError(source, lines[0].number, 1,
                                std::string("no column named '") + kNames[c] +
                                    "' (available: " + available +
                                    "; a lift record needs columns frequency_hz,amplitude,lift_mg)");
      }
    }
  } else if (first.size() != 3) {
    throw sysid::InputError(source, lines[0].number, 1,
                            "the file has no header and " + std::to_string(first.size()) +
                                " columns (give 3 columns frequency_hz,amplitude,lift_mg, or a "
                                "header naming them)");
  }
  // Values through the project's CSV reader (finite numbers, located errors); fs_hz = 1 so that
  // no time column is looked for.
  auto read = [&](int a, int b) {
    sysid::CsvOptions o;
    o.input_column = std::to_string(a);
    o.output_column = std::to_string(b);
    o.fs_hz = 1.0;
    return sysid::ParseIoCsv(text, source, o);
  };
  const sysid::IoRecord fa = read(index[0], index[1]);
  const sysid::IoRecord fl = read(index[0], index[2]);
  const size_t rows = static_cast<size_t>(fa.size());
  const size_t data_begin = header ? 1 : 0;
  const bool located = lines.size() == rows + data_begin;
  auto where = [&](size_t row, int c) -> std::pair<long, long> {
    if (!located) return {0, 0};
    const TextLine& l = lines[data_begin + row];
    const std::vector<TextField> f = Fields(l.text, delimiter);
    const size_t i = static_cast<size_t>(index[c] - 1);
    return {l.number, i < f.size() ? f[i].column : 1};
  };
  LiftRecord rec;
  rec.source = source;
  for (size_t r = 0; r < rows; ++r) {
    LiftPoint p;
    p.frequency_hz = fa.u(static_cast<long>(r));
    p.amplitude = fa.y(static_cast<long>(r));
    p.lift_mg = fl.y(static_cast<long>(r));
    p.line = where(r, 0).first;
    if (!(p.frequency_hz > 0)) {
      const auto [ln, col] = where(r, 0);
      throw sysid::InputError(source, ln, col,
                              "frequency_hz is " + Num(p.frequency_hz) +
                                  ": a drive frequency must be > 0 Hz");
    }
    if (p.amplitude < 0) {
      const auto [ln, col] = where(r, 1);
      throw sysid::InputError(source, ln, col,
                              "amplitude is " + Num(p.amplitude) +
                                  ": an amplitude of y must be >= 0 (give |A|)");
    }
    rec.points.push_back(p);
  }
  if (rec.points.empty()) {
    throw sysid::InputError(source, 0, 0,
                            "no data rows: a lift record needs rows frequency_hz,amplitude,lift_mg");
  }
  // Every frequency needs two distinct amplitudes for a line. The first row (in the file's
  // order) of a group that has not is reported.
  const std::vector<std::vector<size_t>> groups = FrequencyGroups(rec.points);
  std::vector<size_t> group_of(rows);
  std::vector<char> group_distinct(groups.size(), 0);
  for (size_t g = 0; g < groups.size(); ++g) {
    for (const size_t r : groups[g]) {
      group_of[r] = g;
      if (rec.points[r].amplitude != rec.points[groups[g][0]].amplitude) group_distinct[g] = 1;
    }
  }
  for (size_t r = 0; r < rows; ++r) {
    const size_t n = groups[group_of[r]].size();
    const bool distinct = group_distinct[group_of[r]] != 0;
    if (n == 1) {
      const auto [ln, col] = where(r, 0);
      throw sysid::InputError(source, ln, col,
                              Num(rec.points[r].frequency_hz) +
                                  " Hz has a single point: a line needs at least 2 amplitudes "
                                  "(add experiments at this frequency or remove the row)");
    }
    if (!distinct) {
      const auto [ln, col] = where(r, 1);
      throw sysid::InputError(source, ln, col,
                              Num(rec.points[r].frequency_hz) + " Hz: all " + std::to_string(n) +
                                  " points have the same amplitude, so no line can be fitted "
                                  "(vary the amplitude)");
    }
  }
  return rec;
}

LiftRecord ReadLiftCsv(const std::string& path) {
  const std::string text = sysid::ReadFile(path);
  return ParseLiftCsv(text, path);
}

std::vector<std::vector<size_t>> FrequencyGroups(const std::vector<LiftPoint>& points,
                                                 long* comparisons) {
  std::vector<size_t> order(points.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return points[a].frequency_hz < points[b].frequency_hz;
  });
  std::vector<std::vector<size_t>> groups;
  long count = 0;
  for (const size_t i : order) {
    bool same = false;
    if (!groups.empty()) {
      ++count;
      same = SameFrequency(points[groups.back()[0]].frequency_hz, points[i].frequency_hz);
    }
    if (!same) groups.emplace_back();
    groups.back().push_back(i);
  }
  // Within a group, the file's order (the sort is stable, but a group may start at a point that
  // came later in the file than another of its points with a higher frequency).
  for (std::vector<size_t>& g : groups) std::sort(g.begin(), g.end());
  if (comparisons) *comparisons = count;
  return groups;
}

std::string LiftFitOptions::Validate() const {
  if (min_points < 0) return "min_points is " + std::to_string(min_points) + ", must be >= 0";
  if (std::isnan(min_r_squared)) return "min_r_squared is NaN, must be a number (at most 1)";
  return "";
}

LiftLines FitLiftLines(const std::vector<LiftPoint>& points, const LiftFitOptions& options) {
  if (const std::string err = options.Validate(); !err.empty()) {
    throw std::invalid_argument("FitLiftLines: " + err);
  }
  if (points.empty()) throw std::invalid_argument("FitLiftLines: no points");
  for (const LiftPoint& p : points) {
    if (!std::isfinite(p.frequency_hz) || !std::isfinite(p.amplitude) || !std::isfinite(p.lift_mg)) {
      throw std::invalid_argument("FitLiftLines: a point is not finite (give finite numbers)");
    }
    if (!(p.frequency_hz > 0) || p.amplitude < 0) {
      throw std::invalid_argument("FitLiftLines: frequency " + Num(p.frequency_hz) +
                                  " Hz, amplitude " + Num(p.amplitude) +
                                  ": need frequency > 0 and amplitude >= 0");
    }
  }
  LiftLines out;
  for (const std::vector<size_t>& group : FrequencyGroups(points)) {
    std::vector<const LiftPoint*> at;
    for (const size_t i : group) at.push_back(&points[i]);
    const double f = points[group[0]].frequency_hz;
    const double n = static_cast<double>(at.size());
    double ma = 0, ml = 0;
    for (const LiftPoint* p : at) {
      ma += p->amplitude;
      ml += p->lift_mg;
    }
    ma /= n;
    ml /= n;
    double sxx = 0, sxy = 0, syy = 0;
    LiftLine line;
    line.frequency_hz = f;
    line.points = static_cast<int>(at.size());
    line.min_amplitude = at[0]->amplitude;
    line.max_amplitude = at[0]->amplitude;
    for (const LiftPoint* p : at) {
      const double dx = p->amplitude - ma, dy = p->lift_mg - ml;
      sxx += dx * dx;
      sxy += dx * dy;
      syy += dy * dy;
      line.min_amplitude = std::min(line.min_amplitude, p->amplitude);
      line.max_amplitude = std::max(line.max_amplitude, p->amplitude);
    }
    if (!(sxx > 0)) {
      throw std::invalid_argument("FitLiftLines: " + Num(f) +
                                  " Hz has no two distinct amplitudes (vary the amplitude)");
    }
    line.slope = sxy / sxx;
    line.intercept = ml - line.slope * ma;
    double sse = 0;
    for (const LiftPoint* p : at) {
      const double r = p->lift_mg - line.Lift(p->amplitude);
      sse += r * r;
    }
    line.r_squared = syy > 0 ? 1.0 - sse / syy : 1.0;
    if (at.size() > 2) {
      const double s2 = sse / (n - 2.0);
      line.slope_std_error = std::sqrt(s2 / sxx);
      line.intercept_std_error = std::sqrt(s2 * (1.0 / n + ma * ma / sxx));
    } else {
      line.slope_std_error = line.intercept_std_error = kNaN;
    }
    if (line.points < options.min_points) {
      out.warnings.push_back(Num(f) + " Hz has " + std::to_string(line.points) +
                             " points, fewer than " + std::to_string(options.min_points) +
                             ": its line is not checked by any residual (measure more amplitudes)");
    }
    if (line.r_squared < options.min_r_squared) {
      out.warnings.push_back(Num(f) + " Hz: R^2 = " + Num(line.r_squared) + " is below " +
                             Num(options.min_r_squared) +
                             ": lift is not linear in the amplitude there (check the data)");
    }
    out.lines.push_back(line);
  }
  return out;
}

LiftPlan PlanLift(const LiftLines& lines, const sysid::StateSpace& plant, double target_mg,
                  double u_limit) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!std::isfinite(target_mg) || !(target_mg > 0)) {
    throw std::invalid_argument("target lift is " + Num(target_mg) + " mg: give a value > 0");
  }
  if (std::isnan(u_limit) || !(u_limit > 0)) {  // +infinity: no input limit
    throw std::invalid_argument("u_limit is " + Num(u_limit) + ": give a value > 0");
  }
  plant.Validate();
  LiftPlan plan;
  plan.target_mg = target_mg;
  plan.u_limit = u_limit;
  const sysid::StabilityJudgement judgement = sysid::JudgeStability(
      plant, "|P(e^{jw})| is not its steady-state gain, which the lift plan (Table II) assumes");
  if (!judgement.stable) plan.warnings.push_back("the plant " + judgement.warning.substr(10));
  bool first = true;
  for (const LiftLine& l : lines.lines) {
    if (l.frequency_hz >= plant.sample_rate_hz / 2) {
      throw std::invalid_argument(Num(l.frequency_hz) + " Hz is at or above the plant's Nyquist "
                                  "frequency (" + Num(plant.sample_rate_hz / 2) + " Hz)");
    }
    LiftFeasibility fe;
    fe.frequency_hz = l.frequency_hz;
    fe.plant_gain = std::abs(plant.Evaluate(l.frequency_hz));
    fe.max_amplitude = u_limit * fe.plant_gain;
    fe.max_lift_mg = l.Lift(fe.max_amplitude);
    fe.amplitude_for_target = l.slope != 0 ? (target_mg - l.intercept) / l.slope : kNaN;
    fe.feasible = fe.amplitude_for_target > 0 && fe.amplitude_for_target <= fe.max_amplitude;
    if (fe.feasible) fe.rms_u = fe.amplitude_for_target / (fe.plant_gain * std::sqrt(2.0));
    if (first || fe.max_lift_mg > plan.best_max_lift_mg) {
      plan.best_hz = fe.frequency_hz;
      plan.best_max_lift_mg = fe.max_lift_mg;
      first = false;
    }
    plan.feasibility.push_back(fe);
  }
  std::vector<const LiftFeasibility*> ok;
  for (const LiftFeasibility& fe : plan.feasibility)
    if (fe.feasible) ok.push_back(&fe);
  std::stable_sort(ok.begin(), ok.end(), [](const LiftFeasibility* a, const LiftFeasibility* b) {
    if (*a->rms_u != *b->rms_u) return *a->rms_u < *b->rms_u;
    return a->max_lift_mg > b->max_lift_mg;
  });
  if (!ok.empty()) plan.recommended_hz = ok[0]->frequency_hz;
  if (ok.size() > 1) plan.runner_up_hz = ok[1]->frequency_hz;
  plan.summary = sysid::MakeSummary(
      ok.empty() ? sysid::SummaryStatus::kInfeasible : sysid::SummaryStatus::kOk,
      "no frequency reaches " + Num(plan.target_mg) + " mg within u_limit " + Num(plan.u_limit) +
          " (the most is " + Num(plan.best_max_lift_mg) + " mg, at " + Num(plan.best_hz) + " Hz)",
      plan.warnings, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return plan;
}

Eigen::VectorXd MovingAverageLift(const Eigen::VectorXd& force, long n_l) {
  if (n_l < 1) {
    throw std::invalid_argument("N_L is " + std::to_string(n_l) + ": give a window of >= 1 samples");
  }
  const long n = force.size();
  Eigen::VectorXd out = Eigen::VectorXd::Constant(n, kNaN);
  double sum = 0;
  for (long k = 0; k < n; ++k) {
    sum += force(k);
    if (k >= n_l) sum -= force(k - n_l);
    if (k >= n_l - 1 && (k + 1) % n_l == 0) sum = force.segment(k - n_l + 1, n_l).sum();
    if (k >= n_l - 1) out(k) = sum / static_cast<double>(n_l);
  }
  return out;
}

}  // namespace afc
