// The version comes from one place, project(VERSION) in the top-level CMakeLists.txt (issue 19):
// the generated flapkit/version.h, the library (flapkit::LibraryVersion) and `flapkit --version`
// must all say what that line says. The reference is read from CMakeLists.txt itself.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "flapkit/version.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace version_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

std::string ProjectVersion() {
  std::ifstream in(SourcePath("CMakeLists.txt"));
  std::stringstream text;
  text << in.rdbuf();
  std::smatch m;
  const std::string s = text.str();
  if (!std::regex_search(s, m, std::regex(R"(project\(flapkit VERSION ([0-9]+\.[0-9]+\.[0-9]+))"))) {
    return "";
  }
  return m[1];
}

TEST(VersionCliTest, OneVersionEverywhere) {
  const std::string version = ProjectVersion();
  ASSERT_FALSE(version.empty()) << "no project(flapkit VERSION x.y.z) in CMakeLists.txt";
  EXPECT_EQ(FLAPKIT_VERSION, version);
  EXPECT_EQ(std::string(flapkit::kVersion), version);
  EXPECT_EQ(std::string(flapkit::LibraryVersion()), version);
  EXPECT_EQ(std::to_string(FLAPKIT_VERSION_MAJOR) + "." + std::to_string(FLAPKIT_VERSION_MINOR) +
                "." + std::to_string(FLAPKIT_VERSION_PATCH),
            version);
  const CommandResult r = RunFlapkit("--version");
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.out, version + "\n");
  EXPECT_EQ(r.err, "");
}

}  // namespace
}  // namespace version_cli_test
}  // namespace flapkit_test
