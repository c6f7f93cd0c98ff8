// libFuzzer target: the AFC controller reader (sysid::ParseJson + afc::AfcConfigFromJson, the
// path of analyze, simulate, fly and tune --compare) and the writer on what it accepts. Bad input
// must be std::invalid_argument; anything else escaping, a crash or a sanitizer report is a
// bug. docs/reliability.md, "Fuzzing".
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "afc/config.h"
#include "sysid/file_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const afc::AfcConfig c = afc::AfcConfigFromJson(sysid::ParseJson(text, "fuzz.json"), "fuzz.json");
    const std::string again = sysid::DumpJson(afc::ToJson(c));
    afc::AfcConfigFromJson(sysid::ParseJson(again, "again.json"), "again.json");
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
