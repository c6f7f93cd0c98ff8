// Shared by the direct tests of the commands' typed runs (tests/apps/typed_runs_*_test.cc).
#ifndef FLAPKIT_TESTS_APPS_TYPED_RUNS_H_
#define FLAPKIT_TESTS_APPS_TYPED_RUNS_H_

#include <string>

#include "flapkit/common.h"
#include "util/test_util.h"

namespace flapkit_test {

/// The message of the flapkit::UsageError that `f()` throws ("" when it throws none; another
/// exception is a test failure).
template <typename F>
std::string UsageErrorOf(F&& f) {
  return MessageOf<flapkit::UsageError>(f, "UsageError", /*must_throw=*/false);
}

}  // namespace flapkit_test

#endif  // FLAPKIT_TESTS_APPS_TYPED_RUNS_H_
