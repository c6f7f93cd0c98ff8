// Tuning the adaptive gains gamma_i and phases phi_i of the AFC/HRS law of [PerezArancibia2011]
// under margin constraints, with NLopt. Method and the start's derivation: docs/tuning.md.
//
// Problem: minimise t subject to
//   w_i * notch_i(x) <= t            (notch depth at harmonic i, dB, weighted; every plant)
//   max closed-loop pole radius <= max_pole_radius                             (every plant)
//   GM >= min_gm_db, PM >= min_pm_deg, modulus margin >= min_modulus_margin   (every plant)
// over x = (log10 gamma_i, phi_i). gamma_i > 0 loses nothing: (-gamma, phi + pi) is the same
// term of Q(z) as (gamma, phi) (eq. (25)), and the tuner writes gamma_i > 0.
//
// Inside the optimiser the margins are read off a fixed frequency grid (P precomputed on it,
// Q in closed form), dense near each harmonic and each lightly damped plant pole; stability
// from the closed-loop eigenvalues. Every returned design is then re-checked by the analyzer
// (afc::Analyze with the certified margins engine) on every plant; if the grid estimate was
// optimistic the constraints are tightened by the shortfall and the search repeated.
#ifndef AFC_TUNE_H_
#define AFC_TUNE_H_

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "afc/analyze.h"
#include "afc/config.h"
#include "sysid/state_space.h"

namespace afc {

struct TuneOptions {
  double sample_rate_hz = 10000.0;
  double samples_per_cycle = 0.0;  ///< N
  std::vector<int> harmonics;      ///< indices i (1 = fundamental), distinct, below Nyquist
  std::vector<double> weights;     ///< per harmonic, > 0; empty: all 1
  double min_gm_db = 6.0;
  double min_pm_deg = 45.0;
  std::optional<double> min_modulus_margin;
  /// Performance requirement: every notch depth at or below this (dB). Margins alone are always
  /// met by tiny gains (each well-phased harmonic gives PM near 90 degrees) with notches that
  /// reject nothing; the default -3 dB (the error amplitude at least 1/sqrt 2 smaller over the
  /// whole band) makes such a "design" infeasible. Unset: no requirement (Tune then warns when
  /// the worst notch is above -3 dB).
  std::optional<double> max_notch_db = -3.0;
  double band_hz = 0.5;
  /// Closed-loop poles must satisfy |p| <= max_pole_radius (a stability margin).
  double max_pole_radius = 1.0 - 1e-6;
  double gamma_min = 1e-7, gamma_max = 1.0;  ///< bounds on gamma_i
  /// Deterministic multi-start: the start's closed-loop pole distance from the circle, as
  /// multiples of the band's half-width in rad/sample (docs/tuning.md).
  std::vector<double> start_scales = {3.0, 10.0, 30.0};
  /// Per start and round, 10 to kMaxTuneEvaluations.
  int max_evaluations = 400;
  std::string scheme;         ///< "afc" or "hrs"; empty: afc for one harmonic, hrs otherwise
  std::optional<double> u_limit = 1.0;
  /// Called after each local search with a one-line note (which start or round, the best
  /// notch so far); empty: nothing. The library never prints: the app shows these as progress.
  std::function<void(const std::string&)> progress;

  /// Empty when valid; otherwise what is wrong.
  std::string Validate() const;
};

/// The most evaluations per start and round (docs/reliability.md, "Numerical limits and
/// judgements"): each costs a grid estimate of the margins and a closed-loop eigenvalue problem;
/// the default is 400 and the optimiser stalls after a few hundred (docs/tuning.md).
/// `--max-evaluations` above it is bad input (1e8 ran unbounded).
constexpr int kMaxTuneEvaluations = 20000;

struct TuneResult {
  AfcConfig config;                ///< the design; `predicted` from the first plant
  std::vector<Analysis> analyses;  ///< the analyzer's check, one per plant
  bool feasible = false;           ///< every constraint met on every plant (by the analyzer)
  std::vector<std::string> violations;  ///< what is not met, when infeasible
  double worst_notch_db = 0.0;     ///< max over plants and harmonics of the notch depth
  int evaluations = 0;
  int rounds = 0;
  std::vector<std::string> warnings;
  double seconds = 0.0;
  /// The common summary (sysid/summary.h): kOk when feasible, else kInfeasible with the
  /// violations joined by "; " as its message.
  sysid::Summary summary;
};

/// The closed-form start of docs/tuning.md for harmonic `index` on `plant`: for small gamma the
/// closed-loop pole leaves e^{j w} by -gamma P(e^{jw}) e^{-j phi} / 2, straight inwards when
/// phi = arg P(e^{jw}) - w with gamma > 0; gamma = 2 d / |P| puts it at distance d.
Harmonic StartingHarmonic(const sysid::StateSpace& plant, double samples_per_cycle, int index,
                          double distance);

/// Tunes for all `plants` at once (robust tuning). Throws std::invalid_argument for invalid
/// options or plants (empty list, sample rates differing from options.sample_rate_hz).
TuneResult Tune(const std::vector<sysid::StateSpace>& plants, const TuneOptions& options);

/// The constraint violations of `analysis` against `options` (empty when all are met).
std::vector<std::string> Violations(const Analysis& analysis, const TuneOptions& options);

/// The largest notch half-width b <= band_hz (Hz) for which every notch of `config` on every
/// plant, max |S_e(e^{jw})| over |f - i f_r| <= b, is at or below `max_notch_db`: the band at
/// which a design that misses the notch requirement would meet it. Searched on 400 offsets
/// spaced geometrically from 1e-4 band_hz to band_hz (2.3 % apart; the value returned is the
/// largest offset that passes, so it errs on the safe side). nullopt when even the smallest
/// offset fails (a pole on or outside the circle next to the harmonic). Throws
/// std::invalid_argument for an empty plant list or band_hz <= 0.
std::optional<double> LargestBandMeeting(const std::vector<sysid::StateSpace>& plants,
                                         const AfcConfig& config, double max_notch_db,
                                         double band_hz);

}  // namespace afc

#endif  // AFC_TUNE_H_
