// libFuzzer target: the Matrix Market reader (sysid::ParseMatrixMarket, sysid/matrix_market.h) of
// bode, reduce and compare with --mtx. Bad input must be std::invalid_argument; anything else
// escaping (std::bad_alloc from a size line the file cannot hold, issue 16), a crash or a
// sanitizer report is a bug. docs/reliability.md, "Fuzzing".
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "sysid/matrix_market.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    sysid::ParseMatrixMarket(text, "fuzz.mtx");
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
