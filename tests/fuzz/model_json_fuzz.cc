// libFuzzer target: the model reader (sysid::ParseJson + StateSpaceFromJson, the path of every
// command that reads MODEL.json) and the writer on what it accepts (the copy and dump that
// overflowed the stack on deep nesting, issue 16). Bad input must be std::invalid_argument;
// anything else escaping, a crash or a sanitizer report is a bug. docs/reliability.md.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "sysid/file_io.h"
#include "sysid/state_space.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json j = sysid::ParseJson(text, "fuzz.json");
    const sysid::StateSpace sys = sysid::StateSpaceFromJson(j, "fuzz.json");
    const std::string again = sysid::DumpJson(sysid::ToJson(sys));
    sysid::StateSpaceFromJson(sysid::ParseJson(again, "again.json"), "again.json");
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
