// The typed run of `flapkit identify` (flapkit/identify.h): the records, the identification (one
// order, an order scan, or ARX), the optional refinement, the validation report and the model
// file with its provenance. The flags' checks are identify_plan.cc, the scan identify_scan.cc.
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/identify.h"
#include "flapkit/identify_steps.h"
#include "flapkit/refine_report.h"
#include "flapkit/run_support.h"
#include "sysid/arx.h"
#include "sysid/bode.h"
#include "sysid/data_scale.h"

namespace flapkit {
namespace identify_run {
namespace {

using identify_steps::kFitTolerance;
using identify_steps::NameTheData;
using identify_steps::Plan;
using identify_steps::Records;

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

// What the two identifiers' results carry into the Outcome alike: the model, the summary's
// warnings and time, and the stabilization; a failure (the summary not ok) is NumericalError
// `failed` followed by the summary's message.
template <typename Result>
void TakeIdentified(Result&& r, const std::string& failed, IdentifyOutcome* o) {
  if (!r.summary.ok()) throw NumericalError(failed + r.summary.message);
  o->model = std::move(r.model);
  o->identify_warnings = r.summary.warnings;
  o->seconds = r.summary.seconds;
  o->stabilized = r.stabilized;
  o->reflected_poles = r.reflected_poles;
  o->max_pole_radius_before = r.max_pole_radius_before;
}

void IdentifyByArx(const Records& records, const Plan& p, const std::string& data,
                   IdentifyOutcome* o) {
  const sysid::IoRecord& rec = records.rec;
  sysid::ArxResult r = NameTheData(
      data, [&] { return sysid::IdentifyArx(rec.u, rec.y, rec.sample_rate_hz, p.arx_options); });
  TakeIdentified(std::move(r), "", o);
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
    r = identify_steps::Scan(f, records, so, p.range, &o->scan_rows, &scan_report);
  } else {
    const sysid::IoRecord& rec = records.rec;
    r = NameTheData(f.data,
                    [&] { return sysid::IdentifySubspace(rec.u, rec.y, rec.sample_rate_hz, so); });
  }
  o->singular_values = r.singular_values;
  o->horizon = r.horizon;
  TakeIdentified(std::move(r), "identification failed: ", o);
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
    log->Add(rr.summary.warnings);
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

IdentifyOutcome RunIdentify(const IdentifyOptions& f) {
  using namespace identify_run;
  const Stopwatch clock;
  const Plan p = identify_steps::MakePlan(f);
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
  o.total_seconds = clock.Seconds();
  o.warnings = log.Take();
  return o;
}

}  // namespace flapkit
