// Where the benchmarks find the repository's data files.
#ifndef FLAPKIT_BENCH_BENCH_PATHS_H_
#define FLAPKIT_BENCH_BENCH_PATHS_H_

#include <string>

namespace flapkit_bench {

/// The repository root joined with `relative` ("data/ident.csv"). Only bench_paths.cc is compiled
/// with the checkout's path (bench/CMakeLists.txt says why).
std::string SourcePath(const std::string& relative);

}  // namespace flapkit_bench

#endif  // FLAPKIT_BENCH_BENCH_PATHS_H_
