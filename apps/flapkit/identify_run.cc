// The typed run of `flapkit identify` (flapkit/identify.h): the flags' checks, the records, the
// identification (one order, an order scan, or ARX), the optional refinement, the validation
// report and the model file with its provenance.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/identify.h"
#include "flapkit/refine_report.h"
#include "flapkit/run_support.h"
#include "sysid/arx.h"
#include "sysid/bode.h"
#include "sysid/data_scale.h"

namespace flapkit {
namespace identify_run {
namespace {

// With --validate a scan takes the lowest order whose validation fit (from the estimated
// initial state) is within this many percentage points of the best: on the white-noise records
// of scripts/gen_lab_records.py (10 dB SNR, seeds 0-9, each also with its records swapped) the
// orders above the true one fitted within 0.3 points of it, up or down, and the plain largest
// fit chose the true order on 6 of 20 (docs/identification.md, "Order scans").
constexpr double kFitTolerance = 0.5;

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

// The flags as the libraries' options, after every check that needs no input.
struct Plan {
  bool arx = false;
  sysid::SubspaceWeighting weighting = sysid::SubspaceWeighting::kCva;
  sysid::SubspaceProjection projection = sysid::SubspaceProjection::kAuto;
  OrderRange range;
  int order = -1;  // subspace methods: the order (a scan's largest), 0 for auto
  sysid::ArxOptions arx_options;
  sysid::RefineOptions refine_options;
  sysid::CsvOptions csv;
  sysid::MatOptions mat;
};

void PlanArx(const IdentifyOptions& f, Plan* p) {
  if ((f.na < 0 || f.nb < 0) && f.order.empty()) {
    throw UsageError(
        "--method arx needs --na and --nb (and optionally --nk, default 1), "
        "or --order N for na = nb = N");
  }
  if (!f.order.empty() && f.order == "auto") {
    throw UsageError("--order auto is for the subspace methods; give --na and --nb for arx");
  }
  if (p->range.scan()) {
    throw UsageError("--order " + f.order +
                     " (an order scan) is for the subspace methods n4sid, moesp and cva; for "
                     "arx give one order, or --na and --nb");
  }
  const int n = f.order.empty() ? 0 : ParseOrder(f.order);
  sysid::ArxOptions& ao = p->arx_options;
  ao.na = f.na >= 0 ? f.na : n;
  ao.nb = f.nb >= 0 ? f.nb : n;
  ao.nk = f.nk;
  ao.detrend = !f.no_detrend;
  ao.stabilize = !f.allow_unstable;
  if (const std::string err = ao.Validate(); !err.empty()) throw UsageError(err);
}

Plan MakePlan(const IdentifyOptions& f) {
  Plan p;
  p.arx = f.method == "arx";
  if (f.method == "n4sid")
    p.weighting = sysid::SubspaceWeighting::kN4sid;
  else if (f.method == "moesp")
    p.weighting = sysid::SubspaceWeighting::kMoesp;
  else if (f.method != "cva" && !p.arx) {
    throw UsageError("--method is '" + f.method + "': choose n4sid, moesp, cva or arx");
  }
  p.range = ParseOrderRange(f.order);
  if (p.arx) {
    PlanArx(f, &p);
  } else {
    if (f.order.empty()) {
      throw UsageError("--order is required: a positive integer, a range MIN:MAX or 'auto'");
    }
    p.order = p.range.scan() ? p.range.max : ParseOrder(f.order);
    if (f.horizon < 0 || (f.horizon > 0 && f.horizon < 2)) {
      throw UsageError("--horizon is " + std::to_string(f.horizon) + ": give at least 2");
    }
  }
  p.refine_options = RefineOptionsFromFlags(f.refine, f.noise_model, f.refine_iterations,
                                            f.allow_unstable, !f.no_detrend);
  if (f.projection == "gram")
    p.projection = sysid::SubspaceProjection::kGram;
  else if (f.projection == "lq")
    p.projection = sysid::SubspaceProjection::kLq;
  else if (!f.projection.empty() && f.projection != "auto") {
    throw UsageError("--projection is '" + f.projection + "': choose auto, gram or lq");
  }
  if (p.arx && !f.projection.empty()) {
    throw UsageError("--projection is for the subspace methods (n4sid, moesp, cva), not arx");
  }
  if (!f.out.empty()) CheckWritable(f.out, "-o");
  CheckOutputs({f.data, f.validate}, {{"-o", f.out}});
  p.csv = f.csv;
  p.csv.fs_hz = f.fs;
  p.csv.check_time_against_fs = true;
  if (const std::string err = p.csv.Validate(); !err.empty()) throw UsageError(err);
  p.mat = f.mat;  // DATA.mat: the record's variables (sysid/mat_file.h)
  p.mat.fs_hz = f.fs;
  if (const std::string err = p.mat.Validate(); !err.empty()) throw UsageError(err);
  return p;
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

// The identification and validation records, checked: the same sample rate, every sample within
// double precision's dynamic range (data_scale.h), said before any work.
struct Records {
  sysid::IoRecord rec, val;
};

Records ReadRecords(const IdentifyOptions& f, const Plan& p, WarningLog* log) {
  auto read = [&](const std::string& path) {
    return sysid::IsMatPath(path) ? sysid::ReadIoMat(path, p.mat) : sysid::ReadIoCsv(path, p.csv);
  };
  Progress("reading " + f.data);
  Records r;
  r.rec = read(f.data);
  if (!f.validate.empty()) {
    r.val = read(f.validate);
    if (std::abs(r.val.sample_rate_hz - r.rec.sample_rate_hz) > 1e-6 * r.rec.sample_rate_hz) {
      throw UsageError(f.validate + ": sample rate " + Fmt(r.val.sample_rate_hz) +
                       " Hz differs from " + f.data + "'s " + Fmt(r.rec.sample_rate_hz) +
                       " Hz (validate with a record taken at the same rate)");
    }
  }
  log->Add(r.rec.warnings);
  log->Add(r.val.warnings);
  const sysid::IoRecord* const records[] = {&r.rec, &r.val};
  for (const sysid::IoRecord* rp : records) {
    if (rp->size() == 0) continue;
    NameTheData(rp == &r.rec ? f.data : f.validate, [&] {
      sysid::CheckDynamicRange(rp->u, "u");
      sysid::CheckDynamicRange(rp->y, "y");
    });
  }
  return r;
}

// The order scan (--order MIN:MAX): every order from one projection, each validated on the
// validation record (else on the identification record) and scored by MDL on the
// identification record; returns the chosen one (the lowest order within kFitTolerance of the
// largest fit_percent_x0 on a validation record, else the smallest MDL, ties to the lower order)
// and fills the table.
sysid::IdentifyResult Scan(const IdentifyOptions& f, const Records& records,
                           const sysid::SubspaceOptions& so, const OrderRange& range,
                           std::vector<IdentifyScanRow>* rows,
                           std::optional<sysid::ValidationReport>* chosen_report) {
  const sysid::IoRecord& rec = records.rec;
  std::vector<sysid::IdentifyResult> all = NameTheData(f.data, [&] {
    return sysid::IdentifySubspaceOrders(rec.u, rec.y, rec.sample_rate_hz, so, range.min,
                                         range.max);
  });
  if (all.size() == 1 && all[0].order == 0) return std::move(all[0]);  // the projection failed
  const bool has_val = !f.validate.empty();
  const sysid::IoRecord& check = has_val ? records.val : rec;
  std::vector<sysid::ValidationReport> reports(all.size());
  int best = -1;
  for (size_t k = 0; k < all.size(); ++k) {
    const sysid::IdentifyResult& r = all[k];
    IdentifyScanRow row;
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

void IdentifyByArx(const Records& records, const Plan& p, const std::string& data,
                   IdentifyOutcome* o) {
  const sysid::IoRecord& rec = records.rec;
  sysid::ArxResult r = NameTheData(
      data, [&] { return sysid::IdentifyArx(rec.u, rec.y, rec.sample_rate_hz, p.arx_options); });
  if (!r.success) throw NumericalError(r.message);
  o->model = std::move(r.model);
  o->identify_warnings = r.warnings;
  o->seconds = r.seconds;
  o->stabilized = r.stabilized;
  o->reflected_poles = r.reflected_poles;
  o->max_pole_radius_before = r.max_pole_radius_before;
  o->order = o->model.order();
  o->na = p.arx_options.na;
  o->nb = p.arx_options.nb;
  o->nk = p.arx_options.nk;
}

// One order, or the scan; returns the scan's report of the chosen order (when it scanned).
std::optional<sysid::ValidationReport> IdentifyBySubspace(const IdentifyOptions& f,
                                                          const Records& records, const Plan& p,
                                                          IdentifyOutcome* o) {
  sysid::SubspaceOptions so;
  so.order = p.order;
  so.horizon = f.horizon;
  so.weighting = p.weighting;
  so.detrend = !f.no_detrend;
  so.stabilize = !f.allow_unstable;
  so.projection = p.projection;
  if (const std::string err = so.Validate(); !err.empty()) throw UsageError(err);
  std::optional<sysid::ValidationReport> scan_report;  // the chosen order's
  sysid::IdentifyResult r;
  if (p.range.scan()) {
    Progress("identifying orders " + f.order);
    r = Scan(f, records, so, p.range, &o->scan_rows, &scan_report);
  } else {
    const sysid::IoRecord& rec = records.rec;
    r = NameTheData(f.data,
                    [&] { return sysid::IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, so); });
  }
  if (r.status != sysid::IdentifyStatus::kSuccess) {
    throw NumericalError("identification failed: " + r.message);
  }
  o->model = std::move(r.model);
  o->identify_warnings = r.warnings;
  o->singular_values = r.singular_values;
  o->seconds = r.seconds;
  o->horizon = r.horizon;
  o->stabilized = r.stabilized;
  o->reflected_poles = r.reflected_poles;
  o->max_pole_radius_before = r.max_pole_radius_before;
  o->projection = r.projection;
  o->order = r.order;
  return scan_report;
}

// The model's provenance (flapkit.statespace/1): how it was made and how well it fits.
nlohmann::json Provenance(const IdentifyOptions& f, const Records& records,
                          const IdentifyOutcome& o) {
  const bool has_val = !f.validate.empty();
  nlohmann::json prov = {{"method", o.method},
                         {"order", o.order},
                         {"samples", records.rec.size()},
                         {"source", f.data},
                         {"detrend", !f.no_detrend},
                         {"input_mean", f.no_detrend ? 0.0 : sysid::ScaledMean(records.rec.u)},
                         {"output_mean", f.no_detrend ? 0.0 : sysid::ScaledMean(records.rec.y)},
                         {"stabilized", o.stabilized},
                         {"fit_percent", o.report.fit()},
                         {"fit_percent_x0", o.report.fit_percent_x0},
                         {"fit_basis", sysid::ToString(o.fit_basis)},
                         {"fit_on", has_val ? f.validate : f.data},
                         {"seconds", o.seconds},
                         {"flapkit_version", kVersion}};
  if (o.arx) {
    prov["na"] = o.na;
    prov["nb"] = o.nb;
    prov["nk"] = o.nk;
  } else {
    prov["horizon"] = o.horizon;
    prov["projection"] = sysid::ToString(o.projection);
  }
  if (o.scan) {
    prov["order_scan"] = f.order;
    prov["order_chosen_by"] = has_val ? "fit_percent_x0" : "mdl";
  }
  if (o.stabilized) prov["reflected_poles"] = o.reflected_poles;
  if (o.refine) prov["refine"] = RefineJson(*o.refine, o.refine_options);
  return prov;
}

// --refine (sysid/refine.h), then the validation report: the scan's own report of the chosen
// order serves when it is of this very model (not refined since) and of the same basis.
void RefineAndValidate(const IdentifyOptions& f, const Records& records,
                       const std::optional<sysid::ValidationReport>& scan_report,
                       IdentifyOutcome* o, WarningLog* log) {
  const sysid::IoRecord& rec = records.rec;
  if (f.refine) {
    Progress("refining");
    sysid::RefineResult rr = NameTheData(
        f.data, [&] { return sysid::RefineModel(o->model, rec.u, rec.y, o->refine_options); });
    log->Add(rr.warnings);
    o->model = rr.model;
    o->refine = std::move(rr);
  }
  const bool has_val = !f.validate.empty();
  const sysid::IoRecord& check = has_val ? records.val : rec;
  // With --allow-unstable the fit and the residual tests are from the estimated initial state:
  // an unstable model's zero-state simulation means nothing (docs/identification.md).
  o->fit_basis = f.allow_unstable ? sysid::FitBasis::kInitialState : sysid::FitBasis::kZeroState;
  const bool scan_report_applies =
      scan_report && !f.refine && o->fit_basis == sysid::FitBasis::kZeroState;
  o->report = scan_report_applies ? *scan_report : NameTheData(has_val ? f.validate : f.data, [&] {
    return sysid::ValidateModel(o->model, check.u, check.y, !f.no_detrend, 25, o->fit_basis);
  });
  o->max_pole_radius = o->model.MaxPoleRadius();
  o->stable = o->max_pole_radius < 1.0;
}

}  // namespace
}  // namespace identify_run

void IdentifyOptions::Validate() const { (void)identify_run::MakePlan(*this); }

IdentifyOutcome RunIdentify(const IdentifyOptions& f) {
  using namespace identify_run;
  const auto t0 = std::chrono::steady_clock::now();
  const Plan p = MakePlan(f);
  WarningLog log;
  const Records records = ReadRecords(f, p, &log);
  IdentifyOutcome o;
  o.data = f.data;
  o.validate = f.validate;
  o.method = f.method;
  o.arx = p.arx;
  o.order_auto = f.order == "auto";
  o.scan = p.range.scan();
  o.scan_min = p.range.min;
  o.scan_max = p.range.max;
  o.fit_tolerance = kFitTolerance;
  o.refine_options = p.refine_options;
  o.samples = records.rec.size();
  o.sample_rate_hz = records.rec.sample_rate_hz;
  o.input_index = records.rec.input_index;
  o.output_index = records.rec.output_index;
  Progress("identifying");
  std::optional<sysid::ValidationReport> scan_report;
  if (p.arx) {
    IdentifyByArx(records, p, f.data, &o);
  } else {
    scan_report = IdentifyBySubspace(f, records, p, &o);
  }
  log.Add(o.identify_warnings);
  for (std::string& w : o.identify_warnings) w = FlagText(w);  // as shown ("warnings" in --json)
  RefineAndValidate(f, records, scan_report, &o, &log);
  o.model.provenance = Provenance(f, records, o);
  o.dc_gain_before = o.model.DcGain();
  o.normalized_dc = f.normalize_dc;
  if (f.normalize_dc) {
    try {
      o.model = sysid::NormalizeDcGain(o.model);  // records dc_normalization_factor in provenance
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--normalize-dc: ") + e.what());
    }
  }
  o.dc_normalization_factor = o.model.provenance.value("dc_normalization_factor", 1.0);
  if (!f.out.empty()) sysid::WriteModel(o.model, f.out);  // MAT file when it ends in .mat
  o.output = f.out;
  o.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.warnings = log.Take();
  return o;
}

}  // namespace flapkit
