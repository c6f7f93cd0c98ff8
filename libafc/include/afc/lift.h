// The lift lookup of Section IV-C of [PerezArancibia2011] (Fig. 17, Table II): per drive
// frequency f_r a least-squares line
//   F_L = slope * A + intercept            (average lift per wing F_L in mg, A the amplitude of y)
// and, with the plant P(z) and the input limit |u| <= u_limit, the feasibility of a target lift M
// (mg per wing; a 70 mg fly with two wings needs M = 35). Definitions (docs/lift_and_flight.md):
//   largest steady amplitude of y at f:  A_max = u_limit |P(e^{j 2 pi f / f_s})|
//                                        (u_limit = +infinity: no limit, A_max infinite)
//   largest lift:                         F_max = slope A_max + intercept
//   amplitude needed for the target:      A_M = (M - intercept) / slope
//   feasible:                             0 < A_M <= A_max
//   RMS of u then:                        A_M / (|P| sqrt 2)    (a sinusoid of amplitude A_M/|P|)
// Recommendation: among feasible frequencies the one with the smallest RMS of u (ties: the larger
// F_max, the paper's "maneuverability"), and the runner-up.
// Also eq. (2): the moving average F_L^(N_L)(k) = (1/N_L) sum_{i=0}^{N_L-1} f_L(k - i).
#ifndef AFC_LIFT_H_
#define AFC_LIFT_H_

#include <Eigen/Dense>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sysid/state_space.h"
#include "sysid/summary.h"

namespace afc {

/// One experiment of a lookup record: drive frequency, amplitude of y, average lift per wing.
struct LiftPoint {
  double frequency_hz = 0.0;
  double amplitude = 0.0;
  double lift_mg = 0.0;
  long line = 0;  ///< 1-based line in the file (0 when not from a file)
};

/// A lookup record: rows `frequency_hz,amplitude,lift_mg` (header with these names, in any
/// order, or no header and exactly 3 columns in this order).
struct LiftRecord {
  std::vector<LiftPoint> points;
  std::string source;
};

/// Parses LIFT.csv text with sysid's CSV reader (docs/cli.md "Data records"). Throws
/// sysid::InputError with file, line and column for: a missing column, a non-finite cell,
/// a frequency <= 0, a negative amplitude, a frequency with a single point (no line can be
/// fitted) or with all its amplitudes equal.
LiftRecord ParseLiftCsv(std::string_view text, const std::string& source);
LiftRecord ReadLiftCsv(const std::string& path);

/// The least-squares line at one frequency, with its statistics.
struct LiftLine {
  double frequency_hz = 0.0;
  double slope = 0.0;      ///< mg per unit amplitude
  double intercept = 0.0;  ///< mg
  double r_squared = 0.0;  ///< 1 - SSE / S_yy (1 when S_yy = 0)
  /// Standard errors sqrt(s^2 / S_xx) and sqrt(s^2 (1/n + mean(A)^2 / S_xx)), s^2 = SSE/(n-2);
  /// NaN for n = 2 (no degrees of freedom left).
  double slope_std_error = 0.0;
  double intercept_std_error = 0.0;
  int points = 0;
  double min_amplitude = 0.0, max_amplitude = 0.0;  ///< range of the data

  double Lift(double amplitude) const { return slope * amplitude + intercept; }
};

/// Options of the line fits. Warnings for a frequency with fewer than `min_points` points or
/// R^2 below `min_r_squared`.
struct LiftFitOptions {
  int min_points = 3;
  double min_r_squared = 0.9;
  /// Empty when valid, else what is wrong, naming the field ('min_points' >= 1, 'min_r_squared'
  /// finite).
  std::string Validate() const;
};

struct LiftLines {
  std::vector<LiftLine> lines;  ///< by increasing frequency
  std::vector<std::string> warnings;
};

/// The frequency groups of `points` (frequencies equal to 1e-9 relative are one, compared with
/// the group's lowest frequency): the indices of each group's points in input order, groups by
/// increasing frequency. One sort and one comparison per point (`*comparisons`, when given,
/// counts the comparisons, so that tests can check the cost is linear after the sort: lift was
/// quadratic in the rows, 100,000 rows took 19.7 s).
std::vector<std::vector<size_t>> FrequencyGroups(const std::vector<LiftPoint>& points,
                                                 long* comparisons = nullptr);

/// Fits one line per distinct frequency (frequencies equal to 1e-9 relative are one).
/// Throws std::invalid_argument for points that ParseLiftCsv would reject.
LiftLines FitLiftLines(const std::vector<LiftPoint>& points, const LiftFitOptions& options = {});

/// Feasibility of the target at one frequency (definitions at the top of this file).
struct LiftFeasibility {
  double frequency_hz = 0.0;
  double plant_gain = 0.0;      ///< |P(e^{j 2 pi f / f_s})|
  double max_amplitude = 0.0;   ///< A_max = u_limit |P|
  double max_lift_mg = 0.0;     ///< F_max = slope A_max + intercept
  double amplitude_for_target = 0.0;  ///< A_M; NaN when slope = 0
  std::optional<double> rms_u;  ///< A_M / (|P| sqrt 2) when feasible
  bool feasible = false;
};

struct LiftPlan {
  double target_mg = 0.0;
  double u_limit = 1.0;
  std::vector<LiftFeasibility> feasibility;  ///< in the order of the lines
  std::optional<double> recommended_hz, runner_up_hz;
  /// The frequency with the largest F_max (whether or not anything is feasible) and F_max there.
  double best_hz = 0.0, best_max_lift_mg = 0.0;
  /// An unstable plant (sysid::JudgeStability, the judgement `bode` makes): its |P(e^{jw})|
  /// is not a steady-state gain, which the plan assumes. The plan is still made; lift and fly
  /// print the warning (docs/reliability.md, "Numerical limits and judgements").
  std::vector<std::string> warnings;
  /// The common summary (sysid/summary.h): kOk when a frequency is recommended, else
  /// kInfeasible (no frequency reaches the target within u_limit).
  sysid::Summary summary;
};

/// Table II for `lines` on `plant`. Throws std::invalid_argument when target_mg or u_limit is not
/// finite and positive, the plant is invalid, or a frequency is at or above Nyquist.
LiftPlan PlanLift(const LiftLines& lines, const sysid::StateSpace& plant, double target_mg,
                  double u_limit = 1.0);

/// Eq. (2): out(k) = (1/N_L) sum_{i=0}^{N_L-1} f(k - i) for k >= N_L - 1; NaN for k < N_L - 1
/// (the window is not full). A running sum, re-summed every N_L samples to bound round-off.
/// Throws std::invalid_argument when n_l < 1.
Eigen::VectorXd MovingAverageLift(const Eigen::VectorXd& force, long n_l);

}  // namespace afc

#endif  // AFC_LIFT_H_
