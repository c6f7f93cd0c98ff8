// The flags of `flapkit identify` as the libraries' options (identify_steps.h, MakePlan): every
// check that needs no input, with the command's messages (docs/cli.md).
#include <algorithm>
#include <charconv>
#include <string>
#include <system_error>

#include "flapkit/common.h"
#include "flapkit/identify.h"
#include "flapkit/identify_steps.h"
#include "flapkit/refine_report.h"

namespace flapkit {
namespace identify_plan {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

using identify_steps::OrderRange;
using identify_steps::Plan;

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

}  // namespace
}  // namespace identify_plan

identify_steps::Plan identify_steps::MakePlan(const IdentifyOptions& f) {
  using namespace identify_plan;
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

void IdentifyOptions::Validate() const { (void)identify_steps::MakePlan(*this); }

}  // namespace flapkit
