// The steps of RunIdentify (identify_run.cc, flapkit/identify.h) that have files of their own:
// the flags as the libraries' options (MakePlan, identify_plan.cc) and the order scan (Scan,
// identify_scan.cc), with what they share. Internal to the three identify files.
#ifndef FLAPKIT_IDENTIFY_STEPS_H_
#define FLAPKIT_IDENTIFY_STEPS_H_

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/identify.h"
#include "sysid/arx.h"
#include "sysid/csv.h"
#include "sysid/mat_file.h"
#include "sysid/refine.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"

namespace flapkit {
namespace identify_steps {

// With --validate a scan takes the lowest order whose validation fit (from the estimated
// initial state) is within this many percentage points of the best: on the white-noise records
// of scripts/gen_lab_records.py (10 dB SNR, seeds 0-9, each also with its records swapped) the
// orders above the true one fitted within 0.3 points of it, up or down, and the plain largest
// fit chose the true order on 6 of 20 (docs/identification.md, "Order scans").
constexpr double kFitTolerance = 0.5;

// --order MIN:MAX, an order scan. {0, 0} when `s` is not a range (no ':').
struct OrderRange {
  int min = 0, max = 0;
  bool scan() const { return max > 0; }
};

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

/// The flags as the libraries' options: UsageError (with the command's message) for any flag
/// value wrong before the records are read (IdentifyOptions::Validate).
Plan MakePlan(const IdentifyOptions& f);

// The identification and validation records, checked: the same sample rate, every sample within
// double precision's dynamic range (data_scale.h), said before any work.
struct Records {
  sysid::IoRecord rec, val;
};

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

// The order scan (--order MIN:MAX): every order from one projection, each validated on the
// validation record (else on the identification record) and scored by MDL on the
// identification record; returns the chosen one (the lowest order within kFitTolerance of the
// largest fit_percent_x0 on a validation record, else the smallest MDL, ties to the lower order)
// and fills the table.
sysid::IdentifyResult Scan(const IdentifyOptions& f, const Records& records,
                           const sysid::SubspaceOptions& so, const OrderRange& range,
                           std::vector<IdentifyScanRow>* rows,
                           std::optional<sysid::ValidationReport>* chosen_report);

}  // namespace identify_steps
}  // namespace flapkit

#endif  // FLAPKIT_IDENTIFY_STEPS_H_
