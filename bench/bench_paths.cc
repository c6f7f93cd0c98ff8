#include "bench_paths.h"

namespace flapkit_bench {

std::string SourcePath(const std::string& relative) {
  return std::string(FLAPKIT_SOURCE_DIR) + "/" + relative;
}

}  // namespace flapkit_bench
