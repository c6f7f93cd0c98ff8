// `flapkit fly`: the options, the typed run and its two renderings (docs/cli.md, "fly";
// docs/lift_and_flight.md): vertical flight (eq. (1) of [PerezArancibia2011]) with the lift
// lookup and the AFC amplitude loop, open loop (an amplitude profile or a planned path, Fig. 21)
// or hovering with an upper-level PID (Fig. 18). fly_command.cc binds the flags into FlyOptions
// and prints FlyText or FlyJson of RunFly; the run is in fly_run.cc.
#ifndef FLAPKIT_FLY_H_
#define FLAPKIT_FLY_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "afc/flight.h"
#include "flapkit/plot.h"

namespace flapkit {

struct FlyOptions {
  std::string lift;       ///< --lift LIFT.csv (frequency_hz,amplitude,lift_mg)
  std::string plant;      ///< --plant MODEL.json
  std::string afc;        ///< --afc CONFIG.json; empty: one harmonic with time constant tau_s
  std::string csv, plot;  ///< --csv / -o, --plot
  std::string path;       ///< --path H:T (planned path)
  std::optional<double> mass_mg, frequency_hz, amplitude, hover_m;
  std::vector<std::string> amplitude_steps;  ///< --amplitude-step T:A (repeatable)
  /// --wings, --drag, --seconds, the PID and sensor flags; the run sets the mode, the mass,
  /// the seed, the lift line, the amplitude limit and the AFC time constant.
  afc::FlightOptions flight;
  std::string u_limit = "1";  ///< --u-limit U|none
  double tau_s = 0.02;        ///< --tau
  long long seed = 1;         ///< --seed
  int csv_stride = 10;        ///< --csv-stride

  /// The checks before any file is read (mass, wings, --u-limit, stride, seed, one mode, the
  /// outputs). Throws UsageError with today's messages.
  void Validate() const;
};

struct FlyOutcome {
  std::string mode;           ///< "hover", "planned-path" or "amplitude-profile"
  afc::FlightOptions flight;  ///< as simulated (line, limits and time constant filled in)
  afc::FlightResult result;
  std::vector<std::string> outputs, plots;  ///< files written
  std::vector<std::string> warnings;        ///< lift lines, plan, then flight warnings
};

/// Validates `options`, reads the inputs, plans the frequency, checks the AFC loop
/// (afc::Analyze), simulates (afc::SimulateFlight) and writes --csv / --plot; prints nothing.
/// Throws UsageError, sysid::InputError, NumericalError (infeasible or unstable: exit 1).
FlyOutcome RunFly(const FlyOptions& options);

/// The --json object and the text of `fly` (docs/cli.md).
nlohmann::json FlyJson(const FlyOutcome& outcome);
std::string FlyText(const FlyOutcome& outcome);

/// The --plot figure (Figs. 21-22 of [PerezArancibia2011]; fly_command.cc): altitude in mm with
/// the a-priori trajectory or the hover setpoint, the drive amplitude A with its limit, and the
/// lift per wing F_L with its command F_L* and the hover lift. `mode` as FlyOutcome::mode.
plot::Figure FlightFigure(const afc::FlightResult& result, const afc::FlightOptions& options,
                          const std::string& mode);

}  // namespace flapkit

#endif  // FLAPKIT_FLY_H_
