// The LTI-equivalent analysis of an AFC/HRS design on a plant (Section IV-B of
// [PerezArancibia2011]): Q(z) (eqs. (22)/(25)), L(z) = -P Q (eq. (24)), S_e = 1/(1 + L)
// (eq. (23)), the closed loop, its margins (sysid::ComputeMargins) and, per harmonic, the notch
// depth and the time constant. Definitions (docs/cli.md):
//  - notch depth at harmonic i: the largest |S_e(e^{jw})| in dB over |f - i f_s/N| <= band_hz;
//  - time constant at harmonic i: -T_s / ln|p| for the closed-loop pole p nearest e^{j w_i}
//    (negative when |p| > 1: the e-folding time of a growing mode; infinite when |p| = 1).
// Method and the paper's cases: docs/analysis.md.
#ifndef AFC_ANALYZE_H_
#define AFC_ANALYZE_H_

#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "afc/config.h"
#include "sysid/margins.h"
#include "sysid/state_space.h"

namespace afc {

/// The smallest notch band half-width, rad/sample (docs/reliability.md, "Numerical limits and
/// judgements"): the band's grid leaves out points within 1e-12 rad/sample of the harmonic (a
/// zero of S_e, Q infinite), so a narrower band would have no point left. 1e-9 rad/sample is
/// 1.6e-6 Hz at 10 kHz.
constexpr double kMinBandRadPerSample = 1e-9;

/// The smallest band half-width in Hz at the sample rate fs: kMinBandRadPerSample fs / (2 pi).
inline double MinBandHz(double fs) { return kMinBandRadPerSample * fs / (2 * M_PI); }

/// The default half-width of the notch band at reference frequency f_r (Hz): 0.5 Hz at the
/// paper's 105 Hz drive, proportional to f_r (f_r / 210), so that the band is the same fraction
/// of the harmonic spacing, and the same number of cycles of the error envelope, at every drive
/// frequency. An absolute 0.5 Hz asks a 25 Hz design for a pole 4 times farther from the circle
/// relative to f_r than at 105 Hz, which the margins of a plain plant forbid (docs/tuning.md).
double DefaultBandHz(double reference_hz);

struct AnalyzeOptions {
  /// Half-width of the notch band, Hz, >= MinBandHz(fs). The library's default is the paper's
  /// 0.5 Hz; the flapkit commands default to DefaultBandHz(f_r) (or the band a config was tuned
  /// with).
  double band_hz = 0.5;
  /// Grid points per notch band for the search of the largest |S_e| (then refined). >= 8.
  int band_points = 64;
  /// The most harmonics analyzed (docs/reliability.md, "Numerical limits and judgements"): the
  /// loop has 2 states per harmonic and the margins are cubic in the loop's order (1,000
  /// harmonics took over 300 s). `analyze --max-harmonics` raises it.
  int max_harmonics = 100;
  sysid::MarginsOptions margins;

  /// Empty when valid, else what is wrong, naming the field ('band_hz', ...). The band's lower
  /// limit MinBandHz(fs) depends on the config's sample rate: Analyze checks it.
  std::string Validate() const;
};

struct HarmonicAnalysis {
  int index = 1;
  double hz = 0.0;                  ///< i f_s / N
  std::complex<double> plant;       ///< P(e^{j w_i})
  double notch_depth_db = 0.0;      ///< max |S_e| over the band, dB
  double notch_worst_hz = 0.0;      ///< where that maximum is
  std::complex<double> nearest_pole;  ///< closed-loop pole nearest e^{j w_i}
  double pole_radius = 0.0;         ///< |nearest_pole|
  double time_constant_s = 0.0;     ///< -T_s / ln|p| (may be negative or infinite)
};

struct Analysis {
  sysid::StateSpace q;            ///< Q(z), 2 states per harmonic (afc/lti_equivalent.h)
  sysid::StateSpace loop;         ///< L(z) = -P Q, states [plant; Q]
  sysid::StateSpace sensitivity;  ///< S_e = 1 / (1 + L), r -> e_y, the closed loop
  sysid::Margins margins;         ///< of L (closed-loop stability included)
  std::vector<HarmonicAnalysis> harmonics;  ///< in the order of config.harmonics
  double peak_sensitivity_db = 0.0;  ///< max over w of |S_e| = 1 / modulus margin, dB
  double peak_sensitivity_hz = 0.0;
  std::vector<std::string> warnings;
  double seconds = 0.0;
  /// The common summary (sysid/summary.h): kOk, or kFailed when the margins failed
  /// (margins.status, its message).
  sysid::Summary summary;
};

/// Analyzes `config` on `plant`. Throws std::invalid_argument when the plant is invalid or its
/// sample rate differs from the config's (to 1e-9 relative), or the options are invalid.
///
/// With `model` (the model-based scheme of Fig. 6, which feeds the law with y_hat = P_hat u
/// instead of the measured y): the loop that closes in the controller is L = -P_hat Q, so
/// `loop` and `margins` are those of P_hat; the map from r to e_y is
/// (1 - Q (P_hat - P)) / (1 - Q P_hat) (afc::ModelBasedErrorMap), whose poles are those of the
/// inner loop and of P: `sensitivity`, the notch depths, the time constants and closed-loop
/// stability come from it, so model mismatch shows in the notches.
Analysis Analyze(const sysid::StateSpace& plant, const AfcConfig& config,
                 const AnalyzeOptions& options = {}, const sysid::StateSpace* model = nullptr);

/// The analysis as the contract's `predicted` object of a `flapkit.afc/1` file:
/// closed_loop_stable, max_pole_radius, gain_margin_db, phase_margin_deg, modulus_margin,
/// notch_depth_db [per harmonic], time_constant_s [per harmonic] (null where infinite).
nlohmann::json PredictedJson(const Analysis& analysis);

}  // namespace afc

#endif  // AFC_ANALYZE_H_
