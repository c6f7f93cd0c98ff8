// flapkit compare MODEL_A MODEL_B [--band LO:HI] [--from HZ] [--to HZ] [--points K] [--fs HZ]
//                 [--csv FILE] [--json]
// The frequency responses of two models side by side on one log grid, and how far apart they are:
// the relative error e(f) = |G_A(f) - G_B(f)| / |G_B(f)| (B is the reference) and the absolute
// error |G_A - G_B| (the quantity the balanced-truncation bound ||G - G_r||_inf <= 2 sum sigma_i
// bounds), their largest values on the grid and, with --band, on a grid of the same density
// over the band alone. A model is a flapkit.statespace/1 file, or `mtx:PREFIX` for a sparse
// descriptor model read from PREFIX_{E,A,B,C,D}.mtx at --fs HZ (issue 8), evaluated by sparse
// LU solves. CSV columns: hz,magnitude_db_a,phase_deg_a,magnitude_db_b,phase_deg_b,
// relative_error (phases unwrapped along the grid as in `flapkit bode`).
// The flags and the rendering; the run is compare_run.cc (flapkit/compare.h).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"
#include "flapkit/compare.h"
#include "flapkit/run_support.h"

namespace flapkit {
namespace compare_command {  // one per file: apps/CMakeLists.txt compiles unity batches
namespace {

void Flags(CLI::App* sub, CommandFlags<CompareOptions>* flags) {
  CompareOptions& f = flags->options;
  sub->add_option("model_a", f.model_a,
                  "Model A (flapkit.statespace/1 JSON, or mtx:PREFIX for PREFIX_{E,A,B,C,D}.mtx)")
      ->required();
  sub->add_option("model_b", f.model_b,
                  "Model B, the reference: errors are relative to |G_B| (same forms as A)")
      ->required();
  sub->add_option("--band", f.band,
                  "LO:HI in Hz: also report the largest errors on a grid over this band");
  AddGridFlags(sub, &f.from, &f.to, &f.points, "");
  sub->add_option("--fs", f.fs, "Sample rate of the mtx:PREFIX models, Hz");
  AddCsvFlags(sub, &f.csv,
              "Write hz,magnitude_db_a,phase_deg_a,magnitude_db_b,phase_deg_b,relative_error");
  AddJsonFlag(sub, flags);
  sub->add_flag("--quiet", f.quiet,
                "No progress lines on stderr (shown only on a terminal, for mtx: models)");
}

const bool kRegistered = RegisterRendered<&Flags, &RunCompare, &CompareJson, &CompareText>(
    35, "compare",
    "Two models' frequency responses side by side: relative error, worst band error");

// Rows of the side-by-side table in the text output (the CSV has every point).
constexpr int kTextRows = 9;

nlohmann::json ModelJson(const CompareModel& m) {
  return {{"source", m.name},
          {"kind", m.kind},
          {"order", m.order},
          {"sample_rate_hz", m.sample_rate_hz},
          {"evaluation", m.kind == "sparse" ? "sparse-lu" : (m.modal ? "modal" : "hessenberg")},
          {"max_pole_radius", FiniteOrNull(m.max_pole_radius)}};
}

nlohmann::json ErrorsJson(const CompareErrors& w) {
  return {{"max_relative_error", FiniteOrNull(w.relative)},
          {"max_relative_error_hz", w.relative_hz},
          {"max_abs_error", FiniteOrNull(w.absolute)},
          {"max_abs_error_hz", w.absolute_hz},
          {"rms_relative_error", w.rms_relative}};
}

std::string ErrorText(double v) { return std::isfinite(v) ? Fmt(v, 6) : std::string("infinite"); }

std::string Describe(const CompareModel& m) {
  return m.name + " (" + m.kind + ", order " + std::to_string(m.order) + ")";
}

}  // namespace
}  // namespace compare_command

nlohmann::json CompareJson(const CompareOutcome& o) {
  using compare_command::ErrorsJson;
  nlohmann::json j = {{"model_a", compare_command::ModelJson(o.a)},
                      {"model_b", compare_command::ModelJson(o.b)},
                      {"sample_rate_hz", o.sample_rate_hz},
                      {"nyquist_hz", o.nyquist_hz},
                      {"from_hz", o.from_hz},
                      {"to_hz", o.to_hz},
                      {"points", o.points}};
  j.update(ErrorsJson(o.all));
  j["band_hz"] = o.band ? nlohmann::json({o.band_lo_hz, o.band_hi_hz}) : nlohmann::json(nullptr);
  j["band"] = o.band ? ErrorsJson(*o.band) : nlohmann::json(nullptr);
  if (o.band) j["band"]["points"] = o.points;
  j["csv"] = PathOrNull(o.csv);
  j["warnings"] = o.warnings;
  j["seconds"] = o.seconds;
  return j;
}

std::string CompareText(const CompareOutcome& o) {
  using compare_command::ErrorText;
  std::ostringstream t;
  t << "A: " << compare_command::Describe(o.a) << "\nB: " << compare_command::Describe(o.b)
    << " (the reference)\n"
    << "sample rate " << Fmt(o.sample_rate_hz) << " Hz; " << o.points << " points, "
    << Fmt(o.from_hz, 8) << " to " << Fmt(o.to_hz, 8) << " Hz, log grid\n";
  t << "        hz   |A| dB  phase A   |B| dB  phase B   |A-B|/|B|\n";
  constexpr int kRows = compare_command::kTextRows;
  for (int r = 0; r < kRows; ++r) {
    const size_t k = static_cast<size_t>(
        std::llround(static_cast<double>(r) * static_cast<double>(o.points - 1) / (kRows - 1)));
    char buf[160];
    std::snprintf(buf, sizeof buf, "%10.4g %8.3f %8.2f %8.3f %8.2f %11.4e\n", o.hz[k], o.db_a[k],
                  o.deg_a[k], o.db_b[k], o.deg_b[k], o.relative_error[k]);
    t << buf;
  }
  t << "largest relative error |G_A - G_B| / |G_B|: " << ErrorText(o.all.relative) << " at "
    << Fmt(o.all.relative_hz, 8) << " Hz (rms " << Fmt(o.all.rms_relative, 4) << ")\n";
  t << "largest absolute error |G_A - G_B|: " << ErrorText(o.all.absolute) << " at "
    << Fmt(o.all.absolute_hz, 8) << " Hz\n";
  if (o.band) {
    t << "band " << Fmt(o.band_lo_hz, 8) << " to " << Fmt(o.band_hi_hz, 8) << " Hz (" << o.points
      << " points): largest relative error " << ErrorText(o.band->relative) << " at "
      << Fmt(o.band->relative_hz, 8) << " Hz, largest absolute error "
      << ErrorText(o.band->absolute) << " at " << Fmt(o.band->absolute_hz, 8) << " Hz\n";
  }
  if (!o.csv.empty()) t << "wrote " << o.csv << "\n";
  return t.str();
}

}  // namespace flapkit
