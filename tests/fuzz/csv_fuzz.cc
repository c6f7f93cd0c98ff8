// libFuzzer target: the CSV record reader (sysid::ParseIoCsv, sysid/csv.h) used by identify,
// lift --force and report. The first byte picks the reader's options, the rest is the
// file. Bad input must be an InputError (std::invalid_argument); anything else escaping, a crash
// or a sanitizer report is a bug. docs/reliability.md, "Fuzzing".
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "sysid/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  sysid::CsvOptions options;
  switch (data[0] % 4) {
    case 0:
      break;  // the defaults (named columns u, y and t, or the first two)
    case 1:
      options.input_column = "1";
      options.output_column = "2";
      options.fs_hz = 1000;
      break;
    case 2:
      options.input_column = "u";
      options.output_column = "y";
      options.time_column = "t";
      break;
    default:
      options.fs_hz = 10000;
      break;
  }
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    const sysid::IoRecord r = sysid::ParseIoCsv(text, "fuzz.csv", options);
    // What the reader promises on success.
    if (r.u.size() != r.y.size() || !(r.sample_rate_hz > 0)) __builtin_trap();
    for (Eigen::Index k = 0; k < r.u.size(); ++k) {
      if (!std::isfinite(r.u(k)) || !std::isfinite(r.y(k))) __builtin_trap();
    }
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
