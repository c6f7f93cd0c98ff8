// The checks of `flapkit report`'s flags before any record is read, and the tune stage's options
// from the flags report passes on (flapkit/report.h).
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "flapkit/common.h"
#include "flapkit/report.h"
#include "flapkit/report_folder.h"

namespace flapkit {
namespace report_options {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

// The help text of tune's flag `flag` (tune_command.cc), for the message of a value it refuses.
std::string TuneFlagHelp(const std::string& flag) {
  CLI::App root;
  for (CommandFactory factory : RegisteredCommands()) {
    const Command c = factory(root);
    if (c.app->get_name() != "tune") continue;
    const CLI::Option* o = c.app->get_option_no_throw(flag);
    return o != nullptr ? o->get_description() : std::string();
  }
  return "";
}

// A flag report passes on to tune, read as tune's parser reads it (CLI11's conversion into the
// type of tune's field). A text that does not convert is refused with the message tune gives
// for it (app.cc's, for a value that is not a number), so the message is as it was when report
// ran tune as a command line.
template <typename T>
void TuneFlag(const std::string& flag, const std::string& text, T* value) {
  if (text.empty()) return;
  if (CLI::detail::lexical_conversion<T, T>({text}, *value)) return;
  throw UsageError(flag + " is '" + text + "': give a number: " + TuneFlagHelp(flag) +
                   " (see 'flapkit help tune')");
}

}  // namespace
}  // namespace report_options

TuneOptions ReportOptions::TuneStageOptions(const std::string& plant, const std::string& controller,
                                            const std::string& header) const {
  using report_options::TuneFlag;
  TuneOptions o;
  o.plants = {plant};
  o.reference_hz = reference_hz;
  o.harmonics = harmonics;
  o.output = controller;
  o.header = header;
  o.quiet = quiet;  // tune's own progress lines, per search
  // In the order tune's parser reads them (the order of its flags' declarations).
  TuneFlag("--min-gm-db", min_gm_db, &o.search.min_gm_db);
  TuneFlag("--min-pm-deg", min_pm_deg, &o.search.min_pm_deg);
  TuneFlag("--min-modulus-margin", min_modulus_margin, &o.search.min_modulus_margin);
  if (!max_notch_db.empty()) o.max_notch_db = max_notch_db;
  TuneFlag("--notch-half-width-hz", notch_half_width_hz, &o.band_hz);
  TuneFlag("--max-pole-radius", max_pole_radius, &o.max_pole_radius);
  return o;
}

std::vector<int> ReportOptions::ReducedOrders() const {
  std::vector<int> orders;
  std::stringstream ss(reduce);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t pos = 0;
      const int v = std::stoi(item, &pos);
      if (pos == item.size() && v >= 1) {
        orders.push_back(v);
        continue;
      }
    } catch (const std::exception&) {
    }
    throw UsageError("--reduce is '" + reduce +
                     "': give the reduced orders as a comma-separated list, e.g. --reduce 12,4");
  }
  if (orders.empty()) throw UsageError("--reduce is empty: give e.g. --reduce 12,4");
  return orders;
}

void ReportOptions::Validate() const {
  if (data.empty()) throw UsageError("--data is required (the identification record, CSV)");
  if (out.empty()) throw UsageError("--out is required (the report folder)");
  if (!(reference_hz > 0) || !std::isfinite(reference_hz)) {
    throw UsageError(
        "--reference-hz is required: give the drive frequency f_r in Hz, e.g. "
        "--reference-hz 105");
  }
  if (harmonics < 1) throw UsageError("--harmonics is required: give n >= 1, e.g. --harmonics 4");
  if (order < 2) throw UsageError("--order is " + std::to_string(order) + ": give 2 or more");
  if (!(seconds > 0) || !std::isfinite(seconds)) {
    throw UsageError("--seconds is " + Fmt(seconds) + ": give a positive duration");
  }
  for (int r : ReducedOrders()) {
    if (r >= order) {
      throw UsageError("--reduce " + std::to_string(r) + " is not below --order " +
                       std::to_string(order));
    }
  }
  if (!lift.empty() && !(mass_mg > 0)) {
    throw UsageError("--lift needs --mass-mg (the robot's mass for the flight simulation)");
  }
  // The output folder: not the working folder nor holding an input; its parent must exist and
  // be writable; an existing non-empty folder needs --force and must be a report's own.
  report_folder::CheckReportFolder(*this);
}

}  // namespace flapkit
