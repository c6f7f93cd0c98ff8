// The flapkit binary under test (util/test_util.h): linked into apps_tests only
// (tests/CMakeLists.txt), so that sysid_tests and afc_tests neither need the program nor can
// call it.
#include <string>

#include "util/test_util.h"

namespace flapkit_test {

std::string FlapkitBinary() { return FLAPKIT_BINARY; }

CommandResult RunFlapkit(const std::string& args) {
  return Run(Quote(FlapkitBinary()) + " " + args);
}

}  // namespace flapkit_test
