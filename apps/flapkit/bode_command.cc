// flapkit bode MODEL.json [--from HZ] [--to HZ] [--points K] [--csv FILE] [--normalize-dc]
//              [--damping-threshold Z] [--json]
// flapkit bode --mtx PREFIX --fs HZ [grid flags] [--csv FILE] [--peak-points K] [--json]
//   (a large sparse descriptor model, issue 8: DC gain and peak by sparse solves, no poles)
// Summary (DC gain, peak, natural frequencies and damping) and, with --csv, the frequency response
// on a log grid: columns hz,magnitude_db,phase_deg,re,im (contract: shared/design/cli.md).
// The flags and the rendering; the run is bode_run.cc (flapkit/bode.h).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "flapkit/bode.h"
#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/run_support.h"

namespace flapkit {
namespace bode_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<BodeOptions>* flags) {
  BodeOptions& f = flags->options;
  sub->add_option("model", f.model, "Model (flapkit.statespace/1 JSON); or give --mtx PREFIX");
  AddGridFlags(sub, &f.from, &f.to, &f.points, "--csv ");
  AddCsvFlags(sub, &f.csv,
              "Write the response here: hz,magnitude_db,phase_deg,re,im (phase unwrapped)");
  sub->add_option("--plot", f.plot, "Draw magnitude and phase here (.svg or .png, by the extension)");
  sub->add_option("--overlay", f.overlay,
                  "More models drawn in the --plot figure (repeat the flag: 12th and 4th order "
                  "over the 48th, as in Fig. 4)");
  sub->add_flag("--normalize-dc", f.normalize_dc,
                "Scale the model to 0 dB DC gain first (as the paper does)");
  sub->add_option("--damping-threshold", f.damping_threshold,
                  "Pole pairs with damping ratio below this are lightly damped (default 0.3)")
      ->each([flags](const std::string&) { flags->options.damping_given = true; });
  AddJsonFlag(sub, flags);
  sub->add_flag("--quiet", f.quiet, "No progress lines on stderr (shown only on a terminal, for --mtx)");
  sub->add_option("--mtx", f.mtx,
                  "Sparse descriptor model E x(k+1) = A x(k) + B u(k), y = C x(k) + D u(k) from "
                  "PREFIX_{E,A,B,C,D}.mtx (E, D optional), evaluated by sparse LU solves");
  sub->add_option("--fs", f.fs, "Sample rate of the --mtx model, Hz (required with --mtx)");
  sub->add_option("--peak-points", f.peak_points,
                  "--mtx: log grid points of the peak search (default 2000)");
}

const bool kRegistered = RegisterRendered<&Flags, &RunBode, &BodeJson, &BodeText>(
    30, "bode", "Frequency response: DC gain, peak, natural frequencies; the response as CSV");

nlohmann::json DenseJson(const BodeOutcome& o) {
  const sysid::BodeSummary& s = o.summary;
  nlohmann::json modes = nlohmann::json::array();
  for (const sysid::Mode& m : s.pole_pairs) {
    modes.push_back({{"natural_frequency_hz", m.natural_frequency_hz},
                     {"damping_ratio", m.damping_ratio},
                     {"damped_frequency_hz", m.damped_frequency_hz},
                     {"pole_re", m.pole.real()},
                     {"pole_im", m.pole.imag()},
                     {"pole_radius", m.pole_radius},
                     {"lightly_damped", m.damping_ratio < o.damping_threshold}});
  }
  nlohmann::json fn = nlohmann::json::array(), zeta = nlohmann::json::array();
  for (const sysid::Mode& m : s.modes) {
    fn.push_back(m.natural_frequency_hz);
    zeta.push_back(m.damping_ratio);
  }
  return {{"model", o.model},
          {"order", o.order},
          {"sample_rate_hz", o.sample_rate_hz},
          {"nyquist_hz", o.nyquist_hz},
          {"dc_gain", FiniteOrNull(s.dc_gain)},
          {"dc_gain_db", s.dc_gain_defined ? nlohmann::json(s.dc_gain_db) : nlohmann::json(nullptr)},
          {"dc_gain_note",
           s.dc_gain_defined ? nlohmann::json(nullptr) : nlohmann::json(s.dc_gain_message)},
          {"peak_hz", s.peak_hz},
          {"peak_db", FiniteOrNull(s.peak_db)},
          {"peak_gain", FiniteOrNull(s.peak_gain)},
          {"peak_at_band_edge", s.peak_at_band_edge},
          {"natural_frequencies_hz", fn},
          {"damping_ratios", zeta},
          {"damping_threshold", o.damping_threshold},
          {"modes", modes},
          {"stable", s.stable},
          {"max_pole_radius", s.max_pole_radius},
          {"normalized_dc", o.normalized_dc},
          {"dc_normalization_factor",
           o.normalized_dc ? nlohmann::json(o.dc_normalization_factor) : nlohmann::json(nullptr)},
          {"evaluation", s.modal ? "modal" : "hessenberg"},
          {"from_hz", o.from_hz},
          {"to_hz", o.to_hz},
          {"points", o.points},
          {"csv", PathOrNull(o.csv)},
          {"plot", PathOrNull(o.plot)},
          {"warnings", o.warnings},
          {"seconds", o.seconds}};
}

std::string PolesNote(const BodeOutcome& o) {
  return "not computed for sparse models (eigenvalues of the " + std::to_string(o.order) +
         "-state pencil): reduce with flapkit reduce --mtx and run flapkit bode on the result";
}

nlohmann::json SparseJson(const BodeOutcome& o) {
  const sysid::SparseResponseSummary& s = o.sparse_summary;
  const bool dc_defined = s.dc_gain_defined;
  return {{"model", o.model},
          {"kind", "sparse"},
          {"order", o.order},
          {"identity_E", o.identity_E},
          {"sample_rate_hz", o.sample_rate_hz},
          {"nyquist_hz", o.nyquist_hz},
          {"dc_gain", FiniteOrNull(o.dc_gain)},
          {"dc_gain_db", dc_defined ? nlohmann::json(20.0 * std::log10(std::abs(o.dc_gain)))
                                    : nlohmann::json(nullptr)},
          {"dc_gain_note", dc_defined ? nlohmann::json(nullptr) : nlohmann::json(s.dc_gain_message)},
          {"peak_hz", s.peak_hz},
          {"peak_db", FiniteOrNull(o.peak_db)},
          {"peak_gain", FiniteOrNull(o.peak_gain)},
          {"peak_at_band_edge", s.peak_at_band_edge},
          {"peak_grid_points", o.peak_grid_points},
          {"peak_evaluations", s.peak_evaluations},
          {"natural_frequencies_hz", nullptr},
          {"damping_ratios", nullptr},
          {"modes", nullptr},
          {"stable", nullptr},
          {"max_pole_radius", nullptr},
          {"poles_note", PolesNote(o)},
          {"normalized_dc", o.normalized_dc},
          {"dc_normalization_factor",
           o.normalized_dc ? nlohmann::json(o.dc_normalization_factor) : nlohmann::json(nullptr)},
          {"evaluation", "sparse-lu"},
          {"from_hz", o.from_hz},
          {"to_hz", o.to_hz},
          {"points", o.points},
          {"csv", PathOrNull(o.csv)},
          {"plot", PathOrNull(o.plot)},
          {"warnings", nlohmann::json::array()},
          {"seconds", o.seconds}};
}

// "peak: ... at ... Hz" and why it sits at a band edge (no '\n').
std::string PeakText(double peak_db, double peak_hz, bool at_band_edge) {
  std::string t = "peak: " +
                  (std::isfinite(peak_db) ? Fmt(peak_db, 8) + " dB" : std::string("infinite")) +
                  " at " + Fmt(peak_hz, 12) + " Hz";
  if (at_band_edge) {
    t += peak_hz == 0.0 ? " (|G| is largest at DC: no resonance peak)"
                        : " (|G| is largest at the Nyquist frequency)";
  }
  return t;
}

std::string DenseText(const BodeOutcome& o) {
  const sysid::BodeSummary& s = o.summary;
  std::ostringstream t;
  t << "model: " << o.model << ", order " << o.order << ", sample rate " << Fmt(o.sample_rate_hz)
    << " Hz (Nyquist " << Fmt(o.nyquist_hz) << " Hz), " << (s.stable ? "stable" : "UNSTABLE")
    << ", largest pole radius " << Fmt(s.max_pole_radius, 8) << "\n";
  if (o.normalized_dc) {
    t << "normalized to 0 dB DC gain: C and D scaled by " << Fmt(o.dc_normalization_factor, 10)
      << " (DC gain was " << Fmt(o.dc_gain_before, 10) << ")\n";
  }
  if (s.dc_gain_defined) {
    t << "DC gain: " << Fmt(s.dc_gain_db, 8) << " dB (G(1) = " << Fmt(s.dc_gain, 10) << ")\n";
  } else {
    t << "DC gain: undefined: " << s.dc_gain_message << "\n";
  }
  t << PeakText(s.peak_db, s.peak_hz, s.peak_at_band_edge) << "\n";
  if (s.pole_pairs.empty()) {
    t << "pole pairs: none (no complex poles)\n";
  } else {
    t << "pole pairs (s = fs ln z; * = lightly damped, zeta < " << Fmt(o.damping_threshold)
      << "):\n";
    for (const sysid::Mode& m : s.pole_pairs) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "  %s %12.6f Hz  zeta %-10.4g |p| %.8f\n",
                    m.damping_ratio < o.damping_threshold ? "*" : " ", m.natural_frequency_hz,
                    m.damping_ratio, m.pole_radius);
      t << buf;
    }
  }
  if (!o.csv.empty()) {
    t << "wrote " << o.csv << " (" << o.points << " points, " << Fmt(o.from_hz, 8) << " to "
      << Fmt(o.to_hz, 8) << " Hz, log grid; " << (s.modal ? "modal" : "Hessenberg")
      << " evaluation)\n";
  }
  if (!o.plot.empty()) {
    t << "wrote " << o.plot << " (" << o.plotted_models << " model"
      << (o.plotted_models > 1 ? "s" : "") << ")\n";
  }
  return t.str();
}

std::string SparseText(const BodeOutcome& o) {
  const sysid::SparseResponseSummary& s = o.sparse_summary;
  std::ostringstream t;
  t << "model: " << o.model << "_*.mtx, " << o.order << " states (sparse descriptor"
    << (o.identity_E ? ", E = I" : "") << "), sample rate " << Fmt(o.sample_rate_hz)
    << " Hz (Nyquist " << Fmt(o.nyquist_hz) << " Hz)\n";
  if (o.normalized_dc) {
    t << "normalized to 0 dB DC gain: G scaled by " << Fmt(o.dc_normalization_factor, 10)
      << " (DC gain was " << Fmt(o.dc_gain_before, 10) << ")\n";
  }
  if (s.dc_gain_defined) {
    t << "DC gain: " << Fmt(20.0 * std::log10(std::abs(o.dc_gain)), 8)
      << " dB (G(1) = " << Fmt(o.dc_gain, 10) << ")\n";
  } else {
    t << "DC gain: undefined: " << s.dc_gain_message << "\n";
  }
  t << PeakText(o.peak_db, s.peak_hz, s.peak_at_band_edge) << " (" << o.peak_grid_points
    << "-point log grid, refined; " << s.peak_evaluations << " sparse solves)\n";
  t << "poles, natural frequencies, damping: " << PolesNote(o) << "\n";
  if (!o.csv.empty()) {
    t << "wrote " << o.csv << " (" << o.points << " points, " << Fmt(o.from_hz, 8) << " to "
      << Fmt(o.to_hz, 8) << " Hz, log grid; sparse LU evaluation)\n";
  }
  if (!o.plot.empty()) t << "wrote " << o.plot << " (1 model)\n";
  return t.str();
}

}  // namespace
}  // namespace bode_command

nlohmann::json BodeJson(const BodeOutcome& o) {
  return o.sparse ? bode_command::SparseJson(o) : bode_command::DenseJson(o);
}

std::string BodeText(const BodeOutcome& o) {
  return o.sparse ? bode_command::SparseText(o) : bode_command::DenseText(o);
}

}  // namespace flapkit
