// The flapkit binary under test (util/test_util.h): linked into apps_tests only
// (tests/CMakeLists.txt), so that sysid_tests and afc_tests neither need the program nor can
// call it.
#include <filesystem>
#include <string>
#include <vector>

#include "util/test_util.h"

namespace flapkit_test {

std::string FlapkitBinary() { return FLAPKIT_BINARY; }

CommandResult RunFlapkit(const std::string& args) {
  return Run(Quote(FlapkitBinary()) + " " + args);
}

nlohmann::json QuietJsonOutput(const CommandResult& r) {
  EXPECT_EQ(r.err, "") << Show(r);
  return JsonOutput(r);
}

std::string ExpectBadInputThreeWays(const BadInputRun& run, const std::string& prefix,
                                    const std::vector<std::string>& words) {
  namespace fs = std::filesystem;
  const std::string out_a = run.folder + "_a", out_b = run.folder + "_b", out_c = run.folder + "_c";
  for (const std::string& d : {out_a, out_b, out_c}) {
    fs::remove_all(d);
    fs::create_directory(d);
  }
  const std::string file = "/" + run.name, flag = " " + run.out_flag + " ";
  const std::string line = run.command + " " + run.args;
  WriteText(out_b + file, run.sentinel);

  std::string first_err;
  {
    SCOPED_TRACE("fresh output: " + line);
    const CommandResult r = RunFlapkit(line + flag + Quote(out_a + file));
    ExpectOneLineError(r, prefix, words);
    EXPECT_EQ(ListFolder(out_a), std::vector<std::string>{}) << "output created on error";
    first_err = r.err;
  }
  {
    SCOPED_TRACE("existing output: " + line);
    const CommandResult r = RunFlapkit(line + flag + Quote(out_b + file));
    ExpectOneLineError(r, prefix, words);
    EXPECT_EQ(ReadBytes(out_b + file), run.sentinel) << "existing output changed on error";
    EXPECT_EQ(ListFolder(out_b), std::vector<std::string>{run.name});
  }
  {
    SCOPED_TRACE("--json: " + line);
    const CommandResult r = RunFlapkit(line + " --json" + flag + Quote(out_c + file));
    ExpectOneLineError(r, prefix, words);
    EXPECT_EQ(ListFolder(out_c), std::vector<std::string>{}) << "output created on error";
  }
  return first_err;
}

void ExpectRejectedLeavingNoFiles(const std::string& run, const std::string& outputs,
                                  const std::string& out, const std::string& dir,
                                  const std::string& prefix,
                                  const std::vector<std::string>& words) {
  std::filesystem::remove_all(out);
  std::filesystem::create_directory(out);
  const std::vector<std::string> before = ListFolder(dir);
  for (const std::string& extra : {std::string(), std::string(" --json")}) {
    SCOPED_TRACE(run + extra);
    const CommandResult r = RunFlapkit(run + extra + outputs);
    ExpectOneLineError(r, prefix, words);
    EXPECT_EQ(ListFolder(out), std::vector<std::string>{}) << "output created on error";
    EXPECT_EQ(ListFolder(dir), before) << "a file appeared in the test folder";
  }
}

}  // namespace flapkit_test
