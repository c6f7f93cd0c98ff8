// libFuzzer target: the lift record reader (afc::ParseLiftCsv, afc/lift.h) of lift and fly, and
// the line fit on what it accepts. Bad input must be std::invalid_argument; anything else
// escaping, a crash or a sanitizer report is a bug. docs/reliability.md, "Fuzzing".
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "afc/lift.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const afc::LiftRecord rec = afc::ParseLiftCsv(text, "fuzz.csv");
    afc::FitLiftLines(rec.points);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
