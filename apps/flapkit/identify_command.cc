// flapkit identify DATA.csv --order N|MIN:MAX|auto [--method n4sid|moesp|cva|arx] [--horizon I]
//                  [--validate VAL.csv] -o MODEL.json
#include <charconv>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "flapkit/common.h"
#include "flapkit/refine_report.h"
#include "sysid/arx.h"
#include "sysid/bode.h"
#include "sysid/csv.h"
#include "sysid/data_scale.h"
#include "sysid/mat_file.h"
#include "sysid/refine.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"

namespace flapkit {
namespace identify_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

struct IdentifyFlags {
  std::string data;
  std::string order = "";
  std::string method = "cva";
  std::string projection;  // auto (empty), gram or lq
  int horizon = 0;
  int na = -1, nb = -1, nk = 1;
  std::string validate;
  std::string out;
  std::string input_column, output_column, time_column;
  std::string input_var = "u", output_var = "y", time_var;  // MAT files
  double fs = 0;
  bool no_detrend = false;
  bool allow_unstable = false;
  bool json = false;
  bool normalize_dc = false;
  bool refine = false, noise_model = false;  // prediction-error refinement (refine_report.h)
  std::string refine_iterations;
};

int ParseOrder(const std::string& s) {
  if (s == "auto") return 0;
  try {
    size_t pos = 0;
    const long v = std::stol(s, &pos);
    if (pos == s.size() && v >= 1 && v <= 1000) return static_cast<int>(v);
  } catch (const std::exception&) {
  }
  throw UsageError("--order is '" + s +
                   "': give a positive integer (e.g. 48), a range MIN:MAX (e.g. 2:12) or 'auto'");
}

// --order MIN:MAX, an order scan. {0, 0} when `s` is not a range (no ':').
struct OrderRange {
  int min = 0, max = 0;
  bool scan() const { return max > 0; }
};

OrderRange ParseOrderRange(const std::string& s) {
  const size_t colon = s.find(':');
  if (colon == std::string::npos) return {};
  auto whole = [](const std::string& part, int* v) {
    const char* end = part.data() + part.size();
    const auto r = std::from_chars(part.data(), end, *v);
    return !part.empty() && r.ec == std::errc() && r.ptr == end;
  };
  OrderRange r;
  const std::string lo = s.substr(0, colon), hi = s.substr(colon + 1);
  if (!whole(lo, &r.min) || !whole(hi, &r.max)) {
    throw UsageError("--order is '" + s +
                     "': a scan is MIN:MAX with two whole numbers, e.g. --order 2:12");
  }
  if (r.min < 1) {
    throw UsageError("--order is '" + s + "': orders start at 1 (give e.g. --order 1:" +
                     std::to_string(std::max(r.max, 1)) + ")");
  }
  if (r.min > r.max) {
    throw UsageError("--order is '" + s + "': MIN exceeds MAX (give --order " +
                     std::to_string(r.max) + ":" + std::to_string(r.min) + ")");
  }
  if (r.max > 1000) {
    throw UsageError("--order is '" + s + "': the largest order is 1000");
  }
  return r;
}

// One row of an order scan's table.
struct ScanRow {
  int order = 0;
  double fit = 0, fit_x0 = 0;  // on the validation record, else on the identification record
  double mdl = 0;              // on the identification record
  bool stable = false;
  int reflected = 0;
  bool failed = false;
  std::string message;
};

nlohmann::json ScanJson(const std::vector<ScanRow>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const ScanRow& r : rows) {
    nlohmann::json j = {{"order", r.order}};
    if (r.failed) {
      j["error"] = r.message;
    } else {
      j["fit_percent"] = r.fit;
      j["fit_percent_x0"] = r.fit_x0;
      j["mdl"] = r.mdl;
      j["stable"] = r.stable;
      j["reflected_poles"] = r.reflected;
    }
    a.push_back(std::move(j));
  }
  return a;
}

std::string ScanTable(const std::vector<ScanRow>& rows, int chosen) {
  std::ostringstream o;
  o << "  order    fit %  fit_x0 %          MDL  stable  reflected\n";
  char buf[160];
  for (const ScanRow& r : rows) {
    if (r.failed) {
      std::snprintf(buf, sizeof buf, "  %5d  failed: %s\n", r.order, r.message.c_str());
    } else {
      std::snprintf(buf, sizeof buf, "  %5d %8.3f  %8.3f %12.2f  %6s  %9d%s\n", r.order, r.fit,
                    r.fit_x0, r.mdl, r.stable ? "yes" : "no", r.reflected,
                    r.order == chosen ? "  <- chosen" : "");
    }
    o << buf;
  }
  return o.str();
}

nlohmann::json TestJson(const sysid::CorrelationTest& t) {
  return {{"lags", t.lags.size()},
          {"bound", t.bound},
          {"false_alarm_rate", t.false_alarm_rate},
          {"outside", t.outside},
          {"max_abs", t.max_abs},
          {"passed", t.passed()},
          {"correlation", t.correlation}};
}

std::string SingularValueTable(const Eigen::VectorXd& s, int order) {
  std::ostringstream o;
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    if (k % 6 == 0) o << (k ? "\n" : "") << "  " << (k + 1 < 10 ? " " : "") << k + 1 << ":";
    char buf[32];
    std::snprintf(buf, sizeof buf, " %11.4e%s", s(k), k + 1 == order ? "|" : " ");
    o << buf;
  }
  return o.str() + "\n";
}

sysid::CsvOptions CsvOpts(const IdentifyFlags& f) {
  sysid::CsvOptions o;
  o.input_column = f.input_column;
  o.output_column = f.output_column;
  o.time_column = f.time_column;
  o.fs_hz = f.fs;
  o.check_time_against_fs = true;
  if (const std::string err = o.Validate(); !err.empty()) throw UsageError(err);
  return o;
}

// The identifiers and ValidateModel throw std::invalid_argument for problems of the record itself
// (too few samples for the order and horizon, an input that is not persistently exciting, a
// sample beyond the dynamic range of double precision); the contract's error line names the file
// then: "DATA.csv: the record has 50 samples; ...".
template <typename Identify>
auto NameTheData(const std::string& data, Identify identify) {
  try {
    return identify();
  } catch (const std::invalid_argument& e) {
    throw UsageError(data + ": " + e.what());
  }
}

// With --validate a scan takes the lowest order whose validation fit (from the estimated
// initial state) is within this many percentage points of the best: on the white-noise records
// of scripts/gen_lab_records.py (10 dB SNR, seeds 0-9, each also with its records swapped) the
// orders above the true one fitted within 0.3 points of it, up or down, and the plain largest
// fit chose the true order on 6 of 20 (docs/identification.md, "Order scans").
constexpr double kFitTolerance = 0.5;

// The order scan (--order MIN:MAX): every order from one projection, each validated on the
// validation record (else on the identification record) and scored by MDL on the
// identification record; returns the chosen one (the lowest order within kFitTolerance of the
// largest fit_percent_x0 on a validation record, else the smallest MDL, ties to the lower order)
// and fills the table.
sysid::IdentifyResult Scan(const IdentifyFlags& f, const sysid::IoRecord& rec,
                           const sysid::IoRecord& val, const sysid::SubspaceOptions& so,
                           const OrderRange& range, std::vector<ScanRow>* rows,
                           std::optional<sysid::ValidationReport>* chosen_report) {
  std::vector<sysid::IdentifyResult> all = NameTheData(f.data, [&] {
    return sysid::IdentifySubspaceOrders(rec.u, rec.y, rec.sample_rate_hz, so, range.min,
                                         range.max);
  });
  if (all.size() == 1 && all[0].order == 0) return std::move(all[0]);  // the projection failed
  const bool has_val = !f.validate.empty();
  const sysid::IoRecord& check = has_val ? val : rec;
  std::vector<sysid::ValidationReport> reports(all.size());
  int best = -1;
  for (size_t k = 0; k < all.size(); ++k) {
    const sysid::IdentifyResult& r = all[k];
    ScanRow row;
    row.order = r.order;
    if (r.status != sysid::IdentifyStatus::kSuccess) {
      row.failed = true;
      row.message = r.message;
    } else {
      reports[k] = NameTheData(has_val ? f.validate : f.data, [&] {
        return sysid::ValidateModel(r.model, check.u, check.y, !f.no_detrend);
      });
      row.fit = reports[k].fit_percent;
      row.fit_x0 = reports[k].fit_percent_x0;
      // With the initial state estimated every sample enters the B, D fit (no burn-in).
      const double rss = r.rms_residual * r.rms_residual * static_cast<double>(r.samples);
      row.mdl =
          sysid::MinimumDescriptionLength(rss, r.samples, sysid::FittedParameters(r.order, so));
      row.stable = r.model.MaxPoleRadius() < 1.0;
      row.reflected = r.reflected_poles;
      const bool better =
          best < 0 || (has_val ? row.fit_x0 > (*rows)[static_cast<size_t>(best)].fit_x0
                               : row.mdl < (*rows)[static_cast<size_t>(best)].mdl);
      if (better) best = static_cast<int>(k);
    }
    rows->push_back(row);
  }
  if (best >= 0 && has_val) {
    // The lowest order within kFitTolerance of the best validation fit: more states that gain
    // less than that fit the validation record's noise (docs/identification.md, "Order scans").
    const double top = (*rows)[static_cast<size_t>(best)].fit_x0;
    for (size_t k = 0; k < rows->size(); ++k) {
      if (!(*rows)[k].failed && (*rows)[k].fit_x0 >= top - kFitTolerance) {
        best = static_cast<int>(k);
        break;
      }
    }
  }
  if (best < 0) {
    throw NumericalError("identification failed at every order of " + f.order + ": " +
                         all.front().message);
  }
  *chosen_report = std::move(reports[static_cast<size_t>(best)]);
  return std::move(all[static_cast<size_t>(best)]);
}

int RunIdentify(const IdentifyFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool arx = f.method == "arx";
  sysid::SubspaceWeighting weighting = sysid::SubspaceWeighting::kCva;
  if (f.method == "n4sid") weighting = sysid::SubspaceWeighting::kN4sid;
  else if (f.method == "moesp") weighting = sysid::SubspaceWeighting::kMoesp;
  else if (f.method != "cva" && !arx) {
    throw UsageError("--method is '" + f.method + "': choose n4sid, moesp, cva or arx");
  }
  int order = -1;
  const OrderRange range = ParseOrderRange(f.order);
  sysid::ArxOptions ao;
  if (arx) {
    if ((f.na < 0 || f.nb < 0) && f.order.empty()) {
      throw UsageError("--method arx needs --na and --nb (and optionally --nk, default 1), "
                       "or --order N for na = nb = N");
    }
    if (!f.order.empty() && f.order == "auto") {
      throw UsageError("--order auto is for the subspace methods; give --na and --nb for arx");
    }
    if (range.scan()) {
      throw UsageError("--order " + f.order +
                       " (an order scan) is for the subspace methods n4sid, moesp and cva; for "
                       "arx give one order, or --na and --nb");
    }
    const int n = f.order.empty() ? 0 : ParseOrder(f.order);
    ao.na = f.na >= 0 ? f.na : n;
    ao.nb = f.nb >= 0 ? f.nb : n;
    ao.nk = f.nk;
    ao.detrend = !f.no_detrend;
    ao.stabilize = !f.allow_unstable;
    if (const std::string err = ao.Validate(); !err.empty()) throw UsageError("--" + err);
  } else {
    if (f.order.empty()) {
      throw UsageError("--order is required: a positive integer, a range MIN:MAX or 'auto'");
    }
    order = range.scan() ? range.max : ParseOrder(f.order);
    if (f.horizon < 0 || (f.horizon > 0 && f.horizon < 2)) {
      throw UsageError("--horizon is " + std::to_string(f.horizon) + ": give at least 2");
    }
  }
  const sysid::RefineOptions refine_options = RefineOptionsFromFlags(
      f.refine, f.noise_model, f.refine_iterations, f.allow_unstable, !f.no_detrend);
  sysid::SubspaceProjection projection = sysid::SubspaceProjection::kAuto;
  if (f.projection == "gram") projection = sysid::SubspaceProjection::kGram;
  else if (f.projection == "lq") projection = sysid::SubspaceProjection::kLq;
  else if (!f.projection.empty() && f.projection != "auto") {
    throw UsageError("--projection is '" + f.projection + "': choose auto, gram or lq");
  }
  if (arx && !f.projection.empty()) {
    throw UsageError("--projection is for the subspace methods (n4sid, moesp, cva), not arx");
  }
  if (!f.out.empty()) CheckWritable(f.out, "-o");
  CheckOutputs({f.data, f.validate}, {{"-o", f.out}});
  const sysid::CsvOptions csv = CsvOpts(f);
  sysid::MatOptions mat;  // DATA.mat: the record's variables (sysid/mat_file.h)
  mat.input_var = f.input_var;
  mat.output_var = f.output_var;
  mat.time_var = f.time_var;
  mat.fs_hz = f.fs;
  if (const std::string err = mat.Validate(); !err.empty()) throw UsageError(err);
  auto read = [&](const std::string& path) {
    return sysid::IsMatPath(path) ? sysid::ReadIoMat(path, mat) : sysid::ReadIoCsv(path, csv);
  };

  Progress("reading " + f.data);
  const sysid::IoRecord rec = read(f.data);
  sysid::IoRecord val;
  if (!f.validate.empty()) {
    val = read(f.validate);
    if (std::abs(val.sample_rate_hz - rec.sample_rate_hz) > 1e-6 * rec.sample_rate_hz) {
      throw UsageError(f.validate + ": sample rate " + Fmt(val.sample_rate_hz) +
                       " Hz differs from " + f.data + "'s " + Fmt(rec.sample_rate_hz) +
                       " Hz (validate with a record taken at the same rate)");
    }
  }

  for (const std::string& w : rec.warnings) Warn(w);
  for (const std::string& w : val.warnings) Warn(w);
  // A sample beyond double precision's dynamic range (data_scale.h) is bad input: said before
  // any work, for the validation record too.
  const sysid::IoRecord* const records[] = {&rec, &val};
  for (const sysid::IoRecord* r : records) {
    if (r->size() == 0) continue;
    NameTheData(r == &rec ? f.data : f.validate, [&] {
      sysid::CheckDynamicRange(r->u, "u");
      sysid::CheckDynamicRange(r->y, "y");
    });
  }

  Progress("identifying");
  sysid::StateSpace model;
  nlohmann::json result;
  std::vector<std::string> warnings;
  Eigen::VectorXd sv;
  double seconds = 0;
  int horizon = 0;
  bool stabilized = false;
  int reflected = 0;
  double radius_before = 0;
  sysid::SubspaceProjection projection_used = sysid::SubspaceProjection::kGram;
  std::string method_name = f.method;
  std::vector<ScanRow> scan_rows;
  std::optional<sysid::ValidationReport> scan_report;  // the chosen order's
  if (arx) {
    sysid::ArxResult r = NameTheData(f.data, [&] {
      return sysid::IdentifyArx(rec.u, rec.y, rec.sample_rate_hz, ao);
    });
    if (!r.success) throw NumericalError(r.message);
    model = std::move(r.model);
    warnings = r.warnings;
    seconds = r.seconds;
    stabilized = r.stabilized;
    reflected = r.reflected_poles;
    radius_before = r.max_pole_radius_before;
    order = model.order();
  } else {
    sysid::SubspaceOptions so;
    so.order = order;
    so.horizon = f.horizon;
    so.weighting = weighting;
    so.detrend = !f.no_detrend;
    so.stabilize = !f.allow_unstable;
    so.projection = projection;
    if (const std::string err = so.Validate(); !err.empty()) throw UsageError(err);
    sysid::IdentifyResult r;
    if (range.scan()) {
      Progress("identifying orders " + f.order);
      r = Scan(f, rec, val, so, range, &scan_rows, &scan_report);
    } else {
      r = NameTheData(
          f.data, [&] { return sysid::IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, so); });
    }
    if (r.status != sysid::IdentifyStatus::kSuccess) {
      throw NumericalError("identification failed: " + r.message);
    }
    model = std::move(r.model);
    warnings = r.warnings;
    sv = r.singular_values;
    seconds = r.seconds;
    horizon = r.horizon;
    stabilized = r.stabilized;
    reflected = r.reflected_poles;
    radius_before = r.max_pole_radius_before;
    projection_used = r.projection;
    order = r.order;
  }
  for (const std::string& w : warnings) Warn(w);
  nlohmann::json refine_json = nullptr;  // --refine: the prediction-error step (sysid/refine.h)
  std::string refine_text;
  if (f.refine) {
    Progress("refining");
    const sysid::RefineResult rr = NameTheData(
        f.data, [&] { return sysid::RefineModel(model, rec.u, rec.y, refine_options); });
    for (const std::string& w : rr.warnings) Warn(w);
    model = rr.model;
    refine_json = RefineJson(rr, refine_options);
    refine_text = RefineText(rr);
  }

  const bool has_val = !f.validate.empty();
  const sysid::IoRecord& check = has_val ? val : rec;
  // With --allow-unstable the fit and the residual tests are from the estimated initial state:
  // an unstable model's zero-state simulation means nothing (docs/identification.md).
  const sysid::FitBasis basis =
      f.allow_unstable ? sysid::FitBasis::kInitialState : sysid::FitBasis::kZeroState;
  // The scan's own report of the chosen order serves when it is of this very model (not refined
  // since) and of the same basis.
  const bool scan_report_applies =
      scan_report && !f.refine && basis == sysid::FitBasis::kZeroState;
  const sysid::ValidationReport report =
      scan_report_applies ? *scan_report : NameTheData(has_val ? f.validate : f.data, [&] {
        return sysid::ValidateModel(model, check.u, check.y, !f.no_detrend, 25, basis);
      });
  const std::string chosen_by =
      has_val ? "the lowest order within " + Fmt(kFitTolerance, 2) +
                    " points of the largest fit_percent_x0 on the validation record"
              : "the smallest MDL";
  const double radius = model.MaxPoleRadius();
  const bool stable = radius < 1.0;

  nlohmann::json prov = {{"method", method_name},
                         {"order", order},
                         {"samples", rec.size()},
                         {"source", f.data},
                         {"detrend", !f.no_detrend},
                         {"input_mean", f.no_detrend ? 0.0 : sysid::ScaledMean(rec.u)},
                         {"output_mean", f.no_detrend ? 0.0 : sysid::ScaledMean(rec.y)},
                         {"stabilized", stabilized},
                         {"fit_percent", report.fit()},
                         {"fit_percent_x0", report.fit_percent_x0},
                         {"fit_basis", sysid::ToString(basis)},
                         {"fit_on", has_val ? f.validate : f.data},
                         {"seconds", seconds},
                         {"flapkit_version", kVersion}};
  if (arx) {
    prov["na"] = ao.na;
    prov["nb"] = ao.nb;
    prov["nk"] = ao.nk;
  } else {
    prov["horizon"] = horizon;
    prov["projection"] = sysid::ToString(projection_used);
  }
  if (range.scan()) {
    prov["order_scan"] = f.order;
    prov["order_chosen_by"] = has_val ? "fit_percent_x0" : "mdl";
  }
  if (stabilized) prov["reflected_poles"] = reflected;
  if (f.refine) prov["refine"] = refine_json;
  model.provenance = prov;
  const double dc_before = model.DcGain();
  if (f.normalize_dc) {
    try {
      model = sysid::NormalizeDcGain(model);  // records dc_normalization_factor in provenance
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--normalize-dc: ") + e.what());
    }
  }
  const double dc_factor = model.provenance.value("dc_normalization_factor", 1.0);

  if (!f.out.empty()) sysid::WriteModel(model, f.out);  // MAT file when it ends in .mat
  const double total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (f.json) {
    nlohmann::json j = {{"order", order},
                        {"method", method_name},
                        {"singular_values", std::vector<double>(sv.data(), sv.data() + sv.size())},
                        {"stable", stable},
                        {"max_pole_radius", radius},
                        {"fit_percent", report.fit()},
                        {"fit_percent_x0", report.fit_percent_x0},
                        {"fit_percent_zero_state", report.fit_percent},
                        {"fit_basis", sysid::ToString(basis)},
                        {"fit_on", has_val ? "validation" : "identification"},
                        {"samples", rec.size()},
                        {"sample_rate_hz", rec.sample_rate_hz},
                        {"stabilized", stabilized},
                        {"reflected_poles", reflected},
                        {"max_pole_radius_before_stabilization", radius_before},
                        {"residual_whiteness", TestJson(report.whiteness)},
                        {"residual_input_correlation", TestJson(report.input_correlation)},
                        {"warnings", warnings},
                        {"seconds", seconds},
                        {"total_seconds", total},
                        {"output", f.out.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.out)}};
    if (!arx) {
      j["horizon"] = horizon;
      j["projection"] = sysid::ToString(projection_used);
    }
    j["refine"] = refine_json;
    if (range.scan()) {
      j["order_scan"] = ScanJson(scan_rows);
      j["order_chosen_by"] = has_val ? "fit_percent_x0" : "mdl";
    }
    j["normalized_dc"] = f.normalize_dc;
    if (f.normalize_dc) j["dc_normalization_factor"] = dc_factor;
    PrintJson(j);
    return 0;
  }

  std::ostringstream o;
  o << "data: " << f.data << ", " << rec.size() << " samples at " << Fmt(rec.sample_rate_hz)
    << " Hz (u = column " << rec.input_index << ", y = column " << rec.output_index << ")\n";
  if (arx) {
    o << "method: arx, na " << ao.na << ", nb " << ao.nb << ", nk " << ao.nk << " -> order "
      << order << "\n";
  } else {
    if (range.scan()) {
      o << "order scan " << range.min << "-" << range.max << " (" << method_name << ", horizon "
        << horizon << ", one projection): fit on "
        << (has_val ? "validation record " + f.validate : "identification data")
        << " from zero state and from the estimated initial state; MDL = N ln(RSS/N) + d ln N "
           "on the identification data, d = 3n + 1 (poles, residues, D, initial state)\n"
        << ScanTable(scan_rows, order) << "chosen: order " << order << ", " << chosen_by << "\n";
    }
    o << "method: " << method_name << ", horizon " << horizon << ", order " << order
      << (f.order == "auto" ? " (largest singular-value gap)" : "") << ", projections "
      << sysid::ToString(projection_used) << "\n";
    o << "singular values (| marks the order):\n" << SingularValueTable(sv, order);
  }
  o << "model: " << (stable ? "stable" : "UNSTABLE") << ", largest pole radius " << Fmt(radius, 8)
    << (stabilized ? " (after reflecting " + std::to_string(reflected) + " pole(s))" : "")
    << "\n";
  o << refine_text;
  o << "fit on " << (has_val ? "validation record " + f.validate : "identification data") << ": "
    << Fmt(report.fit_percent, 5) << " % from zero state, " << Fmt(report.fit_percent_x0, 5)
    << " % from the estimated initial state\n";
  if (basis == sysid::FitBasis::kInitialState) {
    o << "  (--allow-unstable: the fit and the residual tests below are from the estimated "
         "initial state; a zero-state simulation of an unstable model means nothing)\n";
  }
  const auto& w = report.whiteness;
  o << "residual whiteness (lags 1-25, band +-" << Fmt(w.bound, 3) << ": "
    << Fmt(100 * w.false_alarm_rate, 2) << "% false alarms over all lags): "
    << (w.passed() ? "white" : "not white") << ", " << w.outside << " of 25 lags outside, max |r| "
    << Fmt(w.max_abs, 3) << "\n";
  const auto& c = report.input_correlation;
  o << "residual-input correlation (lags -25..25, band +-" << Fmt(c.bound, 3) << ": "
    << Fmt(100 * c.false_alarm_rate, 2) << "% false alarms over all lags): "
    << (c.passed() ? "independent" : "correlated") << ", " << c.outside << " of 51 outside, max |r| "
    << Fmt(c.max_abs, 3) << "\n";
  if (!w.passed() && c.passed()) {
    o << "  (coloured residuals uncorrelated with u: the output noise is coloured; the plant "
         "dynamics are captured)\n";
  }
  o << "time: " << Fmt(seconds, 3) << " s identification, " << Fmt(total, 3) << " s in all\n";
  if (f.normalize_dc) {
    o << "normalized to 0 dB DC gain: C and D scaled by " << Fmt(dc_factor, 10) << " (DC gain was "
      << Fmt(dc_before, 10) << "; the fit above is of the model before scaling)\n";
  }
  if (!f.out.empty()) o << "wrote " << f.out << "\n";
  std::cout << o.str();
  return 0;
}

}  // namespace

namespace {
Command AddIdentifyCommand(CLI::App& root);
const bool kRegistered = RegisterCommand(10, &AddIdentifyCommand);

Command AddIdentifyCommand(CLI::App& root) {
  auto flags = std::make_shared<IdentifyFlags>();
  CLI::App* sub = root.add_subcommand(
      "identify", "Fit a discrete SISO state-space model to an input/output record (CSV)");
  sub->add_option("data", flags->data, "Identification record (CSV, or a MAT file: .mat)")->required();
  sub->add_option("--order", flags->order,
                  "Model order N, a scan MIN:MAX (one table, the best order written), or 'auto' "
                  "(largest singular-value gap)");
  sub->add_option("--method", flags->method, "n4sid, moesp, cva (default) or arx");
  sub->add_option("--projection", flags->projection,
                  "auto (default: lq for short records), gram or lq (docs/identification.md)");
  sub->add_option("--horizon", flags->horizon,
                  "Block rows i of past and future (default max(N+1, 1.25 N, 30), shorter for short records)");
  sub->add_option("--na", flags->na, "ARX: number of poles");
  sub->add_option("--nb", flags->nb, "ARX: number of numerator coefficients");
  sub->add_option("--nk", flags->nk, "ARX: input delay in samples (default 1)");
  sub->add_option("--validate", flags->validate, "Validation record: fit percent and residual tests");
  sub->add_option("-o,--out", flags->out,
                  "Write the model here (flapkit.statespace/1 JSON, a MAT file if it ends in .mat)");
  sub->add_option("--input-column", flags->input_column,
                  "Input column: name or 1-based index (default u)");
  sub->add_option("--input", flags->input_column, "Alias of --input-column");
  sub->add_option("--output-column", flags->output_column,
                  "Output column: name or 1-based index (default y)");
  sub->add_option("--output", flags->output_column,
                  "Alias of --output-column (the output *column*; the model file is -o/--out)");
  sub->add_option("--time", flags->time_column, "Time column: name or 1-based index (default t/time)");
  sub->add_option("--fs", flags->fs, "Sample rate in Hz (instead of a time column)");
  sub->add_option("--input-var", flags->input_var, "MAT file: the input vector (default u)");
  sub->add_option("--output-var", flags->output_var, "MAT file: the output vector (default y)");
  sub->add_option("--time-var", flags->time_var, "MAT file: a time vector (default t/time)");
  sub->add_flag("--no-detrend", flags->no_detrend, "Keep the means of u and y");
  sub->add_flag("--allow-unstable", flags->allow_unstable,
                "Keep poles on or outside the unit circle (the fit is then from the estimated "
                "initial state)");
  sub->add_flag("--normalize-dc", flags->normalize_dc,
                "Scale the model to 0 dB DC gain (C and D divided by G(1)), as the paper does");
  sub->add_flag("--refine", flags->refine,
                "Refine by the simulation error over A, B, C, D and x0 (Levenberg-Marquardt)");
  sub->add_flag("--noise-model", flags->noise_model,
                "With --refine: then estimate a Kalman gain K by one-step prediction errors");
  sub->add_option("--refine-iterations", flags->refine_iterations,
                  "With --refine: iterations per stage, 1 to 10000 (default 20)");
  sub->add_flag("--json", flags->json, "Print the results as one JSON object");
  return {sub, [flags]() { return RunIdentify(*flags); }};
}

}  // namespace
}  // namespace identify_command

}  // namespace flapkit
