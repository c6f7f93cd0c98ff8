// End-to-end tests of the output rules and the input limits of issue 16 (docs/reliability.md):
// devices and FIFOs written through, symbolic links kept, folders refused, an output that is an
// input or another output refused before any work, a full disk one exit code, no output left by
// a failing command, no temporary file or staging folder left by a signal, every error one
// escaped line, and reads bounded.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "util/test_util.h"

namespace flapkit_test {
namespace output_rules_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class OutputRulesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::copy_file(SourcePath("data/reference/appendix_plant_4th_order.json"), Model());
    fs::copy_file(SourcePath("data/afc/case2_afc.json"), dir_.File("afc.json"));
    fs::copy_file(SourcePath("data/lift/lift_lookup.csv"), dir_.File("lift.csv"));
  }
  std::string Model() const { return dir_.File("plant.json"); }
  std::string Bode(const std::string& args) const { return "bode " + Quote(Model()) + " " + args; }
  // A small identification record (white noise through a first-order filter, measured with
  // noise).
  std::string Record(const std::string& name) const {
    std::string csv = "t,u,y\n";
    double y = 0;
    const Eigen::VectorXd u = WhiteNoise(400, 1.0, 3);
    const Eigen::VectorXd e = WhiteNoise(400, 0.05, 4);
    for (Eigen::Index k = 0; k < u.size(); ++k) {
      csv += std::to_string(k * 1e-3) + "," + std::to_string(u(k)) + "," +
             std::to_string(y + e(k)) + "\n";
      y = 0.9 * y + 0.1 * u(k);
    }
    WriteText(dir_.File(name), csv);
    return dir_.File(name);
  }
  TempDir dir_;
};

// Issue 16: "-o /dev/null" replaced /dev/null by a regular file (as root). Devices and FIFOs are
// written through.
TEST_F(OutputRulesTest, DevicesAndFifosAreWrittenThrough) {
  CommandResult r = RunFlapkit(Bode("--csv /dev/null"));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  struct stat st {};
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  // /dev/stdout: the CSV on standard output, at the descriptor's offset.
  r = RunFlapkit(Bode("--csv /dev/stdout --points 16"));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.out.rfind("hz,magnitude_db,phase_deg,re,im\n", 0), 0u) << r.out;
  int rows = 0;
  for (const std::string& line : SplitLines(r.out)) rows += !line.empty() && std::isdigit(line[0]);
  EXPECT_EQ(rows, 16) << r.out;
  // A FIFO (a reader started first: opening it for writing waits for one).
  const std::string fifo = dir_.File("fifo.csv");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  r = flapkit_test::Run("(cat " + Quote(fifo) + " > " + Quote(dir_.File("got.csv")) + " & " +
          Quote(FlapkitBinary()) + " " + Bode("--points 16 --csv " + Quote(fifo)) + "; wait)");
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the FIFO was replaced";
  EXPECT_EQ(SplitLines(ReadBytes(dir_.File("got.csv"))).size(), 17u);
  // A full disk (/dev/full: every write fails with ENOSPC) is exit 2 in every command.
  ExpectOneLineError(RunFlapkit(Bode("--csv /dev/full")), "", {"/dev/full", "No space left"});
  ExpectOneLineError(RunFlapkit("identify " + Quote(Record("rec.csv")) + " --order 1 -o /dev/full"),
                     "", {"/dev/full", "No space left"});
}

// Issue 16: an output that was a symbolic link became a regular file. The link's target is
// replaced and the link kept, also when the target does not exist yet or through two links.
TEST_F(OutputRulesTest, SymbolicLinksAreKeptAndTheirTargetReplaced) {
  fs::create_directory(dir_.File("real"));
  WriteText(dir_.File("real/out.csv"), "old\n");
  fs::create_symlink("real/out.csv", dir_.File("link.csv"));
  fs::create_symlink("link.csv", dir_.File("link2.csv"));
  fs::create_symlink("real/new.csv", dir_.File("dangling.csv"));
  for (const char* name : {"link2.csv", "dangling.csv"}) {
    const CommandResult r = RunFlapkit(Bode("--points 16 --csv " + Quote(dir_.File(name))));
    ASSERT_EQ(r.exit_code, 0) << Show(r);
  }
  EXPECT_TRUE(fs::is_symlink(dir_.File("link.csv")));
  EXPECT_TRUE(fs::is_symlink(dir_.File("link2.csv")));
  EXPECT_TRUE(fs::is_symlink(dir_.File("dangling.csv")));
  EXPECT_EQ(SplitLines(ReadBytes(dir_.File("real/out.csv"))).size(), 17u);
  EXPECT_EQ(SplitLines(ReadBytes(dir_.File("real/new.csv"))).size(), 17u);
  EXPECT_EQ(ListFolder(dir_.File("real")), (std::vector<std::string>{"new.csv", "out.csv"}));
  // A folder is refused, also behind a link.
  fs::create_symlink("real", dir_.File("folder_link"));
  ExpectOneLineError(RunFlapkit(Bode("--csv " + Quote(dir_.File("real")))), "", {"folder"});
  ExpectOneLineError(RunFlapkit(Bode("--csv " + Quote(dir_.File("folder_link")))), "",
                     {"folder"});
}

// Issue 16: identify -o DATA.csv, bode --csv MODEL.json, simulate --csv PLANT.json, analyze
// --loop-out PLANT.json, fly --csv LIFT.csv and lift --force F --csv F destroyed their input.
// The same file however spelled (../, a hard link, a symbolic link) is refused before any work.
TEST_F(OutputRulesTest, AnOutputThatIsAnInputIsRefused) {
  const std::string rec = Record("rec.csv");
  const std::string before = ReadBytes(rec);
  fs::create_directory(dir_.File("sub"));
  fs::create_hard_link(Model(), dir_.File("hard.json"));
  fs::create_symlink("plant.json", dir_.File("soft.json"));
  const std::string plant = Quote(Model()), afc = Quote(dir_.File("afc.json"));
  const std::string lift = Quote(dir_.File("lift.csv"));
  const std::vector<std::string> cases = {
      "identify " + Quote(rec) + " --order 1 -o " + Quote(dir_.File("sub/../rec.csv")),
      Bode("--csv " + Quote(dir_.File("hard.json"))),
      Bode("--csv " + Quote(dir_.File("soft.json"))),
      "reduce " + plant + " --order 2 -o " + plant,
      "simulate --plant " + plant + " --afc " + afc + " --seconds 0.01 --csv " + plant,
      "analyze --plant " + plant + " --afc " + afc + " --loop-out " + plant,
      "tune --plant " + plant + " --reference-hz 105 --harmonics 1 -o " + plant,
      "fly --lift " + lift + " --plant " + plant + " --mass-mg 70 --amplitude 0.9 --seconds 0.01 "
      "--csv " + lift,
      "lift --force " + Quote(rec) + " --csv " + Quote(rec),
  };
  for (const std::string& c : cases) {
    SCOPED_TRACE(c);
    ExpectOneLineError(RunFlapkit(c), "", {"is the input", "would destroy the input"});
  }
  EXPECT_EQ(ReadBytes(rec), before);
  EXPECT_EQ(ReadBytes(Model()), ReadBytes(SourcePath("data/reference/appendix_plant_4th_order.json")));
  EXPECT_EQ(ReadBytes(dir_.File("lift.csv")), ReadBytes(SourcePath("data/lift/lift_lookup.csv")));
}

// Issue 16: bode --csv X --plot X and reduce -o X --plot X wrote one file twice; `-o ''` exited
// 0 and wrote nothing.
TEST_F(OutputRulesTest, TwoOutputsOnOneFileAndEmptyNamesAreRefused) {
  const std::string x = Quote(dir_.File("x.svg"));
  const std::string dotted = Quote(dir_.path() + "/./x.svg");
  ExpectOneLineError(RunFlapkit(Bode("--csv " + x + " --plot " + dotted)), "--csv",
                     {"--plot", "same file"});
  ExpectOneLineError(RunFlapkit("reduce " + Quote(Model()) + " --order 2 -o " + x + " --plot " + x),
                     "-o", {"--plot", "same file"});
  ExpectOneLineError(RunFlapkit("reduce " + Quote(Model()) + " --order 2 -o ''"), "-o",
                     {"is empty"});
  ExpectOneLineError(RunFlapkit(Bode("--csv ''")), "--csv", {"is empty"});
  EXPECT_EQ(ListFolder(dir_.path()),
            (std::vector<std::string>{"afc.json", "lift.csv", "plant.json"}));
}

// Issue 16: identify -o 'O\xff.json' --json wrote the model and then failed with nlohmann's
// "[json.exception.type_error.316]". Names that are not UTF-8 are stored and printed escaped.
TEST_F(OutputRulesTest, FileNamesThatAreNotUtf8AreEscapedNotFatal) {
  const std::string rec = Record("D\xff.csv");
  const std::string out = dir_.File("O\xff.json");
  const CommandResult r =
      RunFlapkit("identify " + Quote(rec) + " --order 1 -o " + Quote(out) + " --json");
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(r.err.find("type_error"), std::string::npos) << r.err;
  EXPECT_TRUE(json::parse(r.out).is_object());  // valid UTF-8, or this throws
  const std::string model = ReadBytes(out);
  ASSERT_FALSE(model.empty());
  EXPECT_NE(model.find("D\\\\xff.csv"), std::string::npos) << model;  // the text \xff, escaped
  EXPECT_TRUE(json::parse(model).is_object());
  // bode reads it back.
  EXPECT_EQ(RunFlapkit("bode " + Quote(out)).exit_code, 0);
}

// Issue 16: a command that failed after writing one output left it behind. analyze writes
// --loop-out and then -o; here -o cannot be written (/dev/full), so --loop-out may not be there.
TEST_F(OutputRulesTest, AFailingCommandLeavesNoOutput) {
  const CommandResult r = RunFlapkit("analyze --plant " + Quote(Model()) + " --afc " +
                                     Quote(dir_.File("afc.json")) + " --loop-out " +
                                     Quote(dir_.File("loop.json")) + " -o /dev/full");
  ExpectOneLineError(r, "", {"/dev/full", "No space left"});
  EXPECT_EQ(ListFolder(dir_.path()),
            (std::vector<std::string>{"afc.json", "lift.csv", "plant.json"}));
}

// Every exit-2 message is one line: control characters, newlines and bytes that are not UTF-8
// of a flag value, a header or a file name as \xNN, and a long value cut.
TEST_F(OutputRulesTest, ErrorLinesAreEscapedAndCut) {
  CommandResult r = RunFlapkit(Bode("--points " + Quote("12\n\x1b[2J\xff")));
  ExpectOneLineError(r, "--points", {"\\x0a", "\\x1b[2J", "\\xff"});
  WriteText(dir_.File("h.csv"), "t,u\xfe,y\n0,1,2\n");
  r = RunFlapkit("identify " + Quote(dir_.File("h.csv")) + " --order 1 --input nope");
  ExpectOneLineError(r, "", {"h.csv:1:4: byte \\xfe"});
  r = RunFlapkit("bode " + Quote(dir_.File(std::string("a\nb\x7f.json"))));
  ExpectOneLineError(r, "", {"a\\x0ab\\x7f.json"});
  // A 300,000-character JSON value (the 0.8 MB one, smaller) in an error.
  WriteText(dir_.File("long.json"), "{\"format\": \"" + std::string(300000, 'x') + "\"}");
  r = RunFlapkit("bode " + Quote(dir_.File("long.json")));
  ExpectOneLineError(r, "", {"..."});
  EXPECT_LE(r.err.size(), 2100u);
}

// Issue 16: reading /dev/zero or /dev/urandom grew memory without bound. Every reader stops at
// the bytes-read limit, names it and how to raise it.
TEST_F(OutputRulesTest, ReadsAreBounded) {
  for (const char* dev : {"/dev/zero", "/dev/urandom"}) {
    const CommandResult r =
        flapkit_test::Run("FLAPKIT_MAX_INPUT_BYTES=1000000 " + Quote(FlapkitBinary()) + " bode " + dev);
    ExpectOneLineError(r, dev, {"1000000 bytes", "FLAPKIT_MAX_INPUT_BYTES"});
  }
  CommandResult r = flapkit_test::Run("FLAPKIT_MAX_INPUT_BYTES=1000 " + Quote(FlapkitBinary()) + " identify " +
                        Quote(Record("rec.csv")) + " --order 1");
  ExpectOneLineError(r, "", {"rec.csv", "1000 bytes", "FLAPKIT_MAX_INPUT_BYTES"});
  // The default limit is far above these files.
  r = RunFlapkit("identify " + Quote(Record("rec.csv")) + " --order 1");
  EXPECT_EQ(r.exit_code, 0) << Show(r);
}

// Issue 16: Matrix Market size lines the files cannot hold ran out of memory (exit 1) or ran
// for minutes; sizes that disagree across the files were found after reading them all.
TEST_F(OutputRulesTest, MatrixMarketSizesAreCheckedBeforeAnyAllocation) {
  const std::string p = dir_.File("m");
  const auto write = [&](const std::string& m, const std::string& text) {
    WriteText(p + "_" + m + ".mtx", "%%MatrixMarket matrix coordinate real general\n" + text);
  };
  write("A", "2 2 2000000000\n1 1 0.5\n");
  write("B", "2 1 1\n1 1 1\n");
  write("C", "1 2 1\n1 1 1\n");
  ExpectOneLineError(RunFlapkit("bode --mtx " + Quote(p) + " --fs 1000"), p + "_A.mtx:2:",
                     {"2000000000 entries", "can hold at most"});
  write("A", "2147483647 2147483647 1\n1 1 0.5\n");
  ExpectOneLineError(RunFlapkit("bode --mtx " + Quote(p) + " --fs 1000"), p + "_A.mtx:2:",
                     {"2147483647", "limit", "FLAPKIT_MAX_SPARSE_STATES"});
  write("A", "100000000 100000000 0\n");
  ExpectOneLineError(RunFlapkit("reduce --mtx " + Quote(p) + " --fs 1000 --order 1"),
                     p + "_A.mtx:2:", {"100000000", "limit"});
  // A's entries are broken after line 3, but B's size is wrong: B is reported, from its size
  // line alone.
  write("A", "2 2 2\n1 1 0.5\n2 2 x\n");
  write("B", "3 1 1\n1 1 1\n");
  ExpectOneLineError(RunFlapkit("bode --mtx " + Quote(p) + " --fs 1000"), p + "_B.mtx",
                     {"3 x 1", "B must be 2 x 1"});
}

// --- Signals ---------------------------------------------------------------------------------

// flapkit with FLAPKIT_TEST_PAUSE_BEFORE_RENAME set, started in `cwd`: it stops right before its
// first rename and says so on stderr; the test then sends `sig`. No timing involved.
struct Paused {
  pid_t pid = -1;
  bool reached = false;
};

Paused StartPaused(const std::vector<std::string>& args, const std::string& cwd) {
  int fds[2];
  Paused p;
  if (::pipe(fds) != 0) return p;
  std::vector<std::string> argv_storage = {FlapkitBinary()};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  p.pid = ::fork();
  if (p.pid == 0) {
    ::close(fds[0]);
    ::dup2(fds[1], STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, STDOUT_FILENO);
    if (::chdir(cwd.c_str()) != 0) ::_exit(127);
    ::setenv("FLAPKIT_TEST_PAUSE_BEFORE_RENAME", "1", 1);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  std::string err;
  char buf[256];
  const std::string marker = "flapkit: test: paused before rename\n";
  while (err.find(marker) == std::string::npos) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n <= 0) break;  // the process ended without reaching the point
    err.append(buf, static_cast<size_t>(n));
  }
  ::close(fds[0]);
  p.reached = err.find(marker) != std::string::npos;
  EXPECT_TRUE(p.reached) << err;
  return p;
}

// Sends `sig` and returns whether the process ended by that signal.
bool EndsBy(const Paused& p, int sig) {
  if (p.pid <= 0) return false;
  ::kill(p.pid, sig);
  int status = 0;
  ::waitpid(p.pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == sig;
}

// Issue 16: a one-file command killed at the rename left FILE.tmp.XXXXXX.
TEST_F(OutputRulesTest, ASignalAtTheRenameLeavesNoTemporaryFile) {
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    SCOPED_TRACE(sig);
    const Paused p = StartPaused({"bode", Model(), "--points", "16", "--csv", "out.csv"}, dir_.path());
    ASSERT_TRUE(p.reached);
    EXPECT_TRUE(EndsBy(p, sig));
    EXPECT_EQ(ListFolder(dir_.path()),
              (std::vector<std::string>{"afc.json", "lift.csv", "plant.json"}));
  }
}

// Issue 16: a report ended by SIGINT, SIGTERM or SIGHUP left its hidden staging folder.
TEST_F(OutputRulesTest, ASignalDuringAReportLeavesNoStagingFolder) {
  const std::string rec = Record("rec.csv");
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    SCOPED_TRACE(sig);
    const Paused p = StartPaused({"report", "--data", rec, "--order", "2", "--reduce", "1",
                                  "--reference-hz", "50", "--harmonics", "1", "--quiet", "--out",
                                  "out"},
                                 dir_.path());
    ASSERT_TRUE(p.reached);
    EXPECT_TRUE(EndsBy(p, sig));
    EXPECT_EQ(ListFolder(dir_.path()),
              (std::vector<std::string>{"afc.json", "lift.csv", "plant.json", "rec.csv"}));
  }
}

}  // namespace
}  // namespace output_rules_cli_test
}  // namespace flapkit_test
