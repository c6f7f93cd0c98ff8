// The flapkit binary under test (util/test_util.h): linked into apps_tests only
// (tests/CMakeLists.txt), so that sysid_tests and afc_tests neither need the program nor can
// call it.
#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "flapkit/app.h"
#include "util/flapkit_binary.h"
#include "util/test_util.h"

namespace flapkit_test {

std::string FlapkitBinary() { return FLAPKIT_BINARY; }

std::optional<std::vector<std::string>> PlainWords(const std::string& line) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  for (size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (c == ' ' || c == '\t' || c == '\n') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else if (c == '\'') {  // literal up to the next single quote
      const size_t end = line.find('\'', k + 1);
      if (end == std::string::npos) return std::nullopt;
      word += line.substr(k + 1, end - k - 1);
      in_word = true;
      k = end;
    } else if (c == '\\') {  // the next character, literally
      if (k + 1 == line.size() || line[k + 1] == '\n') return std::nullopt;
      word += line[++k];
      in_word = true;
    } else if (std::isalnum(static_cast<unsigned char>(c)) ||
               std::string("-_./:,=+@%^").find(c) != std::string::npos) {
      word += c;
      in_word = true;
    } else {
      return std::nullopt;  // a redirection, pipe, variable, glob, double quote, ...: the shell's
    }
  }
  if (in_word) words.push_back(word);
  return words;
}

namespace flapkit_binary {
namespace {

// A file descriptor pointed elsewhere for the lifetime of the object.
class Redirect {
 public:
  Redirect(int fd, const std::string& path, int flags) : fd_(fd), saved_(::dup(fd)) {
    const int to = ::open(path.c_str(), flags, 0644);
    if (saved_ < 0 || to < 0 || ::dup2(to, fd) < 0) {
      ADD_FAILURE() << "cannot redirect fd " << fd << " to " << path;
    }
    if (to >= 0) ::close(to);
  }
  ~Redirect() {
    if (saved_ >= 0) {
      ::dup2(saved_, fd_);
      ::close(saved_);
    }
  }
  Redirect(const Redirect&) = delete;
  Redirect& operator=(const Redirect&) = delete;

 private:
  int fd_;
  int saved_;
};

// flapkit::Main in this process, with fds 0, 1 and 2 as the shell would give the program
// (/dev/null, two files), and the standard streams' state as a fresh process has it.
CommandResult RunInThisProcess(const std::vector<std::string>& words) {
  TempDir dir;
  const std::string out = dir.File("out"), err = dir.File("err");
  std::vector<std::string> args{FlapkitBinary()};
  args.insert(args.end(), words.begin(), words.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::ios fresh(nullptr);  // a stream's default format state
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  CommandResult r;
  {
    const Redirect in(STDIN_FILENO, "/dev/null", O_RDONLY);
    const Redirect o(STDOUT_FILENO, out, O_WRONLY | O_CREAT | O_TRUNC);
    const Redirect e(STDERR_FILENO, err, O_WRONLY | O_CREAT | O_TRUNC);
    for (std::ios* s : {static_cast<std::ios*>(&std::cout), static_cast<std::ios*>(&std::cerr),
                        static_cast<std::ios*>(&std::cin)}) {
      s->copyfmt(fresh);
      s->clear();
    }
    r.exit_code = flapkit::Main(static_cast<int>(args.size()), argv.data());
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    for (std::ios* s : {static_cast<std::ios*>(&std::cout), static_cast<std::ios*>(&std::cerr),
                        static_cast<std::ios*>(&std::cin)}) {
      s->copyfmt(fresh);
      s->clear();
    }
  }
  r.out = ReadBytes(out);
  r.err = ReadBytes(err);
  return r;
}

}  // namespace
}  // namespace flapkit_binary

// In the sanitizer build (FLAPKIT_TEST_IN_PROCESS, tests/CMakeLists.txt) a line that the shell
// would only split into words runs flapkit::Main in this process instead of starting the
// program: an instrumented process costs about 110 ms of start-up and leak scan, most of a
// bad-input test's run (docs/build.md, "Fifth round"). The same lines start the real program in
// the Release suite, so both the process and the sanitizers see every line; a line with
// redirections, pipes, variables or other shell syntax starts the program in both.
// FLAPKIT_TEST_SPAWN=1 starts the program for every line, FLAPKIT_TEST_SPAWN=0 runs every plain
// line in this process (in either build).
CommandResult RunFlapkit(const std::string& args) {
#ifdef FLAPKIT_TEST_IN_PROCESS
  bool in_process = true;
#else
  bool in_process = false;
#endif
  if (const char* spawn = std::getenv("FLAPKIT_TEST_SPAWN")) {
    if (std::string(spawn) == "1") in_process = false;
    if (std::string(spawn) == "0") in_process = true;
  }
  if (in_process) {
    if (const auto words = PlainWords(args)) return flapkit_binary::RunInThisProcess(*words);
  }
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
