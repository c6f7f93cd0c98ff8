// The test programs' main (tests/CMakeLists.txt): GoogleTest's, plus one exit code. ctest runs
// one process per suite (cmake/gtest_suites.cmake) and sets FLAPKIT_SKIPPED_EXIT_CODE; when
// every test that ran skipped itself (GTEST_SKIP, e.g. a Release-only reference under the
// sanitizers), the program exits with that code, which ctest reports as skipped instead of
// passed. Any failure keeps GoogleTest's exit code (1).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  const char* code = std::getenv("FLAPKIT_SKIPPED_EXIT_CODE");
  const testing::UnitTest& u = *testing::UnitTest::GetInstance();
  if (rc == 0 && code != nullptr && u.skipped_test_count() > 0 &&
      u.successful_test_count() == 0 && u.failed_test_count() == 0) {
    return std::atoi(code);
  }
  return rc;
}
