// The order scan of `flapkit identify --order MIN:MAX` (identify_steps.h, Scan): every order from
// one projection, validated and scored, and the rule that chooses one (docs/identification.md,
// "Order scans").
#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/identify.h"
#include "flapkit/identify_steps.h"
#include "sysid/subspace.h"
#include "sysid/validation.h"

namespace flapkit {

sysid::IdentifyResult identify_steps::Scan(const IdentifyOptions& f, const Records& records,
                                           const sysid::SubspaceOptions& so,
                                           const OrderRange& range,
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
    if (!r.summary.ok()) {
      row.failed = true;
      row.message = r.summary.message;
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
                         all.front().summary.message);
  }
  *chosen_report = std::move(reports[static_cast<size_t>(best)]);
  return std::move(all[static_cast<size_t>(best)]);
}

}  // namespace flapkit
