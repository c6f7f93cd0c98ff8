// End-to-end tests of MATLAB/Octave MAT files (issue 19, docs/cli.md "MAT files"): identify
// reads v5 and v7.3 records, every model-writing command writes -o/--loop-out FILE.mat, and each
// kind of bad MAT file gets exit 2 with one error line and writes nothing. The fixtures in
// tests/data/mat were written by scripts/gen_mat_fixtures.py with scipy.io and h5py, independently
// of matio; record.csv holds the same numbers, so the CSV and MAT records must identify the same
// model, bit for bit. tests/python/test_mat.py reads the written MAT files back with scipy.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace mat_cli_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

std::string Fixture(const std::string& name) { return Quote(SourcePath("tests/data/mat/" + name)); }

class MatCliTest : public ::testing::Test {
 protected:
  TempDir dir_;
  std::string File(const std::string& name) const { return dir_.File(name); }

  // identify ARGS --order 4 -o model.json; the model.
  sysid::StateSpace Identify(const std::string& args, const std::string& out) {
    const CommandResult r = RunFlapkit("identify " + args + " --order 4 -o " + Quote(File(out)));
    EXPECT_EQ(r.exit_code, 0) << Show(r);
    return sysid::ReadStateSpace(File(out));
  }
};

void ExpectSameModel(const sysid::StateSpace& a, const sysid::StateSpace& b) {
  EXPECT_EQ(a.A, b.A);
  EXPECT_EQ(a.B, b.B);
  EXPECT_EQ(a.C, b.C);
  EXPECT_EQ(a.D, b.D);
  EXPECT_EQ(a.sample_rate_hz, b.sample_rate_hz);
}

TEST_F(MatCliTest, V5AndV73RecordsIdentifyTheModelOfTheCsvRecord) {
  const sysid::StateSpace csv = Identify(Fixture("record.csv"), "csv.json");
  ASSERT_EQ(csv.order(), 4);
  EXPECT_EQ(csv.sample_rate_hz, 10000.0);
  ExpectSameModel(Identify(Fixture("record_v5.mat"), "v5.json"), csv);
  ExpectSameModel(Identify(Fixture("record_v73.mat"), "v73.json"), csv);
  ExpectSameModel(Identify(Fixture("record_names_v5.mat") +
                               " --input-var volts --output-var tip --fs 10000",
                           "names.json"),
                  csv);
  // --time-var names the time vector (t is also the default).
  ExpectSameModel(Identify(Fixture("record_v5.mat") + " --time-var t", "tv.json"), csv);
  // A MAT validation record.
  const CommandResult r = RunFlapkit("identify " + Fixture("record.csv") + " --order 4 --validate " +
                                     Fixture("record_v73.mat") + " --json");
  ASSERT_EQ(r.exit_code, 0) << Show(r);
}

TEST_F(MatCliTest, ModelWritingCommandsWriteMatFiles) {
  const std::string header = "MATLAB 5.0 MAT-file";
  CommandResult r = RunFlapkit("identify " + Fixture("record_v5.mat") + " --order 4 -o " +
                               Quote(File("model.mat")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(ReadBytes(File("model.mat")).substr(0, header.size()), header);
  r = RunFlapkit("identify " + Fixture("record_v5.mat") + " --order 4 -o " + Quote(File("m.json")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  r = RunFlapkit("reduce " + Quote(File("m.json")) + " --order 2 -o " + Quote(File("r.mat")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(ReadBytes(File("r.mat")).substr(0, header.size()), header);
  r = RunFlapkit("analyze --plant " + Quote(SourcePath("data/reference/appendix_plant_4th_order.json")) +
                 " --afc " + Quote(SourcePath("data/afc/case2_afc.json")) + " --loop-out " +
                 Quote(File("loop.mat")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_EQ(ReadBytes(File("loop.mat")).substr(0, header.size()), header);
  // Nothing but the outputs (no temporary files left).
  EXPECT_EQ(ListFolder(dir_.path()), (std::vector<std::string>{"loop.mat", "m.json", "model.mat",
                                                                "r.mat"}));
}

// A MAT model given where a model is read (bode, margins, reduce read flapkit.statespace/1 JSON
// only): exit 2 with one line that says it is a MAT file and what to give instead, not a JSON
// syntax error about its binary header.
TEST_F(MatCliTest, MatModelAsAnInputIsNamedAsSuch) {
  CommandResult r = RunFlapkit("identify " + Fixture("record_v5.mat") + " --order 4 -o " +
                               Quote(File("model.mat")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);
  for (const char* cmd : {"bode ", "margins "}) {
    r = RunFlapkit(std::string(cmd) + Quote(File("model.mat")));
    EXPECT_EQ(r.exit_code, 2) << Show(r);
    EXPECT_NE(r.err.find("model.mat: a MAT file: models are read from flapkit.statespace/1 JSON"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(r.err.find("invalid JSON"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

struct BadCase {
  std::string file, extra;
  std::vector<std::string> words;
};

TEST_F(MatCliTest, BadMatFilesExitTwoWithOneLineAndWriteNothing) {
  const std::vector<BadCase> cases = {
      {"bad_truncated.mat", "", {"bad_truncated.mat", "truncated"}},
      {"bad_not_mat.mat", "", {"bad_not_mat.mat", "not a MAT file"}},
      {"missing.mat", "", {"missing.mat", "cannot read"}},
      {"record_v5.mat", "--input-var volts", {"no variable 'volts'", "it has", "--input-var"}},
      {"record_v5.mat", "--output-var tip", {"no variable 'tip'", "--output-var"}},
      {"record_v5.mat", "--time-var clock", {"no variable 'clock'", "--time-var"}},
      {"record_names_v5.mat", "--input-var volts --output-var tip", {"no sample rate", "--fs"}},
      {"record_v5.mat", "--fs 10000 --time-var t", {"--fs", "--time-var"}},
      {"bad_complex.mat", "", {"'u' is complex"}},
      {"bad_char.mat", "", {"'u' is a char array"}},
      {"bad_int.mat", "", {"'u' is an integer array"}},
      {"bad_matrix.mat", "", {"'u' is 2 x 50", "vector"}},
      {"bad_lengths.mat", "", {"50 samples", "49"}},
      {"bad_time.mat", "", {"not uniform", "sample 26"}},
      {"bad_nan.mat", "", {"sample 8", "not finite"}},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.file + " " + c.extra);
    const CommandResult r = RunFlapkit("identify " + Fixture(c.file) + " --order 2 " + c.extra +
                                       " -o " + Quote(File("out.mat")));
    ExpectOneLineError(r, "", c.words);
    EXPECT_TRUE(ListFolder(dir_.path()).empty());
  }
}

}  // namespace
}  // namespace mat_cli_test
}  // namespace flapkit_test

// The modules loaded on first use (issue 15, item 8; libsysid/src/internal/module_loader.h):
// libflapkit_mat.so (MAT files, matio) and libflapkit_plot.so (plots, PLplot). The program links
// neither library; a copy of the program in a folder without the modules still runs every
// command that needs neither, and a command that needs one fails with the contract's one-line
// error (exit 2) naming the missing file and what to do, writing nothing. With the modules copied
// beside it, the same commands work.
namespace flapkit_test {
namespace mat_cli_test {
namespace modules {
namespace {

std::string Folder(const std::string& file) { return file.substr(0, file.rfind('/')); }

TEST(ModulesCliTest, WithoutItsModulesTheProgramNamesTheMissingFile) {
  TempDir dir;
  const std::string prog = dir.File("flapkit");
  ASSERT_EQ(flapkit_test::Run("cp " + Quote(FlapkitBinary()) + " " + Quote(prog)).exit_code, 0);
  const std::string run = Quote(prog) + " ";
  const std::string csv = Quote(SourcePath("tests/data/mat/record.csv"));
  const std::string mat = Quote(SourcePath("tests/data/mat/record_v5.mat"));
  const std::string plant = Quote(SourcePath("data/reference/appendix_plant_4th_order.json"));

  // The program's own ldd: neither library is linked (the reason for the modules).
  const CommandResult ldd = flapkit_test::Run("ldd " + Quote(prog));
  ASSERT_EQ(ldd.exit_code, 0) << Show(ldd);
  EXPECT_EQ(ldd.out.find("libmatio"), std::string::npos) << ldd.out;
  EXPECT_EQ(ldd.out.find("libplplot"), std::string::npos) << ldd.out;

  // Needing no module: runs.
  CommandResult r =
      flapkit_test::Run(run + "identify " + csv + " --order 4 -o " + Quote(dir.File("m.json")));
  ASSERT_EQ(r.exit_code, 0) << Show(r);

  // Reading a MAT record, writing a MAT model, drawing a plot: exit 2, one line, nothing written.
  r = flapkit_test::Run(run + "identify " + mat + " --order 4 -o " + Quote(dir.File("a.json")));
  ExpectOneLineError(r, 2, "MAT files need the module libflapkit_mat.so, not found in ");
  EXPECT_NE(r.err.find("reinstall flapkit, or build the CMake target flapkit_mat"),
            std::string::npos)
      << r.err;
  r = flapkit_test::Run(run + "reduce " + plant + " --order 2 -o " + Quote(dir.File("m.mat")));
  ExpectOneLineError(r, 2, "cannot write " + dir.File("m.mat") + ": MAT files need the module");
  EXPECT_NE(r.err.find("or write a .json model)"), std::string::npos) << r.err;
  r = flapkit_test::Run(run + "bode " + plant + " --plot " + Quote(dir.File("p.svg")));
  ExpectOneLineError(r, 2, "plots need the module libflapkit_plot.so, not found in " + dir.path());
  EXPECT_NE(r.err.find("build the CMake target flapkit_plot"), std::string::npos) << r.err;
  EXPECT_EQ(ListFolder(dir.path()), (std::vector<std::string>{"flapkit", "m.json"}));

  // The modules beside the program (the build's layout): the same commands work.
  const std::string built = Folder(FlapkitBinary());
  ASSERT_EQ(flapkit_test::Run("cp " + Quote(built + "/libflapkit_mat.so") + " " +
                              Quote(built + "/libflapkit_plot.so") + " " + Quote(dir.path()))
                .exit_code,
            0);
  r = flapkit_test::Run(run + "identify " + mat + " --order 4 -o " + Quote(dir.File("m.mat")));
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  r = flapkit_test::Run(run + "bode " + plant + " --plot " + Quote(dir.File("p.svg")));
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_NE(ReadBytes(dir.File("p.svg")).find("<svg"), std::string::npos);
}

}  // namespace
}  // namespace modules
}  // namespace mat_cli_test
}  // namespace flapkit_test
