// One-sided power spectral density by Welch's method of averaged modified periodograms
// (P. D. Welch, IEEE Trans. Audio Electroacoust. 15(2), 1967), in the "density" scaling of
// scipy.signal.welch, and its CSV form. Used for the spectra of simulated runs
// (`flapkit simulate --psd`, docs/simulation.md).
//
// Symbols: x(k) the signal, f_s the sample rate, L the segment length, w(j) the window.
//   segments of L samples, hop L - floor(overlap L), the trailing partial segment dropped;
//   each segment's mean removed, multiplied by the periodic Hann window
//   w(j) = 0.5 - 0.5 cos(2 pi j / L), transformed (FFTW, real to complex);
//   P(f_m) = c_m |X_m|^2 / (f_s sum_j w(j)^2), averaged over the segments, with c_m = 2 except
//   at DC and (L even) Nyquist, where c_m = 1; f_m = m f_s / L, m = 0 .. floor(L/2).
// By Parseval, sum_m P(f_m) f_s / L = sum_j (w x)^2 / sum_j w^2 per segment, the windowed mean
// square: the integral of P over [0, f_s/2] estimates the variance, and white noise of variance
// s^2 has the level 2 s^2 / f_s.
#ifndef AFC_PSD_H_
#define AFC_PSD_H_

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace afc {

/// A one-sided PSD: density[m] (units^2/Hz) at hz[m], m = 0 .. floor(L/2).
struct Psd {
  std::vector<double> hz, density;
};

/// One-sided Welch power spectral density (units^2/Hz): Hann window of `segment` samples,
/// `overlap` fraction in [0, 1), each segment's mean removed, averaged periodograms scaled so
/// that the integral over [0, f_s/2] equals the variance (scipy.signal.welch's "density").
/// Computed with FFTW (thread-safe: plans are made under a lock). Throws std::invalid_argument
/// when sample_rate_hz is not finite and positive, segment < 2, overlap is outside [0, 1), x is
/// shorter than one segment or has non-finite samples.
Psd WelchPsd(const Eigen::VectorXd& x, double sample_rate_hz, int segment = 8192,
             double overlap = 0.5);

/// CSV text `hz,density` of a PSD, round-trip numbers. Throws std::invalid_argument when hz
/// and density differ in length.
std::string PsdCsv(const Psd& psd);

}  // namespace afc

#endif  // AFC_PSD_H_
