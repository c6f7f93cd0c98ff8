#include "flapkit/version.h"

namespace flapkit {

const char* LibraryVersion() { return FLAPKIT_VERSION; }

}  // namespace flapkit
