// End-to-end tests of MATLAB/Octave MAT files (issue 19, docs/cli.md "MAT files"): identify
// reads v5 and v7.3 records, every model-writing command writes -o/--loop-out FILE.mat, and each
// kind of bad MAT file gets exit 2 with one error line and writes nothing. The fixtures in
// tests/data/mat were written by scripts/gen_mat_fixtures.py with scipy.io and h5py, independently
// of matio; record.csv holds the same numbers, so the CSV and MAT records must identify the same
// model, bit for bit. tests/python/test_mat.py reads the written MAT files back with scipy.
#include <gtest/gtest.h>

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
