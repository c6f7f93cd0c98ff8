// `flapkit tune` in three parts (README "Layout"): its flags' values (TuneOptions, with the
// search's own options in afc::TuneOptions), the typed run (RunTune: reads the plants, tunes,
// writes -o and --header; prints nothing on stdout) and the rendering of its Outcome as the
// --json object or the text (docs/cli.md, docs/tuning.md).
#ifndef FLAPKIT_TUNE_H_
#define FLAPKIT_TUNE_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "afc/analyze.h"
#include "afc/config.h"
#include "afc/tune.h"
#include "sysid/state_space.h"

namespace flapkit {

/// The flags of `tune` (docs/cli.md), as given.
struct TuneOptions {
  std::vector<std::string> plants;                        ///< --plant, one or more
  std::optional<double> reference_hz, samples_per_cycle;  ///< exactly one
  std::optional<int> harmonics;                           ///< or `indices`
  std::string indices, weights;                           ///< comma-separated lists, "" not given
  std::string output, header;                             ///< -o, --header ("" none)
  std::string compare;                                    ///< --compare CONFIG.json, "" none
  std::string header_prefix = "flapkit_afc";
  /// The search's options: --min-gm-db, --min-pm-deg, --min-modulus-margin, --max-evaluations
  /// and --scheme bind here; the run sets sample_rate_hz, samples_per_cycle, harmonics, weights,
  /// max_notch_db, band_hz, u_limit and progress from the other flags, and max_pole_radius,
  /// gamma_min and gamma_max when those are given.
  afc::TuneOptions search;
  std::optional<double> band_hz;  ///< --notch-half-width-hz; unset: f_r / 210
  std::optional<double> max_pole_radius, gamma_min, gamma_max;
  std::string max_notch_db = "-3";  ///< dB or "none"
  std::string u_limit = "1";        ///< a number or "none"
  bool quiet = false;               ///< no progress lines

  /// UsageError for flag values wrong before the plants are read (--plant, --reference-hz or
  /// --samples-per-cycle, --harmonics or --indices, --header-prefix, the output rules for -o
  /// and --header).
  void Validate() const;
};

/// What `tune` found and wrote (a design that meets the constraints; one that does not is a
/// DetailedError, exit 1, with the best found).
struct TuneOutcome {
  std::vector<std::string> plants;        ///< the --plant paths
  afc::TuneOptions options;               ///< as searched
  std::string band_origin;                ///< "given" or "the default f_r / 210"
  afc::TuneResult result;                 ///< the search and the analyzer's check on each plant
  afc::AfcConfig config;                  ///< as written: result.config with predicted["tuned"]
  std::optional<afc::AfcConfig> compare;  ///< --compare, and its analyses on each plant
  std::string compare_file;
  std::vector<afc::Analysis> compare_analyses;
  std::vector<std::string> outputs;   ///< files written, in order
  std::vector<std::string> warnings;  ///< for the caller to print ("warnings" in --json)
};

/// Reads the plants, tunes and writes the outputs. Throws UsageError, sysid::InputError
/// (exit 2), NumericalError and DetailedError (no design meets the constraints: exit 1, the
/// best found in its details) with the command's messages.
TuneOutcome RunTune(const TuneOptions& options);

/// No design meets the constraints (`result` not feasible): throws DetailedError (exit 1) whose
/// message names what the best design found misses and what binds there, each with the value of
/// its flag that would accept that design where one is known (tune_infeasible.cc), and whose
/// details (--json) carry the best design, the violations and the search's counts.
[[noreturn]] void ThrowInfeasible(const TuneOptions& options, const afc::TuneResult& result,
                                  const afc::TuneOptions& search,
                                  const std::vector<sysid::StateSpace>& plants,
                                  const std::string& band_origin);

/// A design's harmonics (index, hz, gamma, phi, notch depth, time constant) and its margins on
/// each plant: the "design", "compare" and "best" objects of the JSON.
nlohmann::json TuneDesignJson(const afc::AfcConfig& config,
                              const std::vector<afc::Analysis>& analyses,
                              const std::vector<std::string>& plants);

/// The --json object (docs/cli.md, "tune").
nlohmann::json TuneJson(const TuneOutcome& outcome);

/// The text report.
std::string TuneText(const TuneOutcome& outcome);

}  // namespace flapkit

#endif  // FLAPKIT_TUNE_H_
