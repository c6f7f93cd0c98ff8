// Library messages name option fields, the program names flags (issue 17, item 6): each message
// below is triggered once through the library API, where it must quote the field of the
// library's own struct ('fs_hz', 'time_column', 'time_var', 'input_var', 'na', 'nb', 'stabilize')
// and name no flag ("--"), and once through the flapkit binary, where the user must read the
// text the program printed before the libraries stopped naming flags (the reference: the texts
// asserted by tests/sysid/csv_test.cc, mat_cli_test.cc and docs/cli.md before issue 17; the map
// is apps/flapkit/common.cc, kFieldFlags).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "flapkit/common.h"
#include "sysid/arx.h"
#include "sysid/csv.h"
#include "sysid/error.h"
#include "sysid/mat_file.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace library_messages_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

// A library message: quotes `field` and names no flag.
void ExpectFieldNoFlag(const std::string& message, const std::string& field) {
  EXPECT_NE(message.find("'" + field + "'"), std::string::npos) << message;
  EXPECT_EQ(message.find("--"), std::string::npos) << message;
}

std::string Joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

// y(k) = 1.02 y(k-1) + u(k-1): one pole at 1.02, outside the unit circle (as in arx_test.cc), so
// the default identification reflects it and says how to keep it.
struct UnstableRecord {
  Eigen::VectorXd u, y;
};
UnstableRecord Unstable() {
  UnstableRecord r;
  r.u = WhiteNoise(400, 1.0, 2);
  r.y = Eigen::VectorXd::Zero(r.u.size());
  for (Eigen::Index k = 1; k < r.u.size(); ++k) r.y(k) = 1.02 * r.y(k - 1) + r.u(k - 1);
  return r;
}

// A model file of 2001 states (one number per row of A): above the dense limit of 2000
// (state_space_test.cc, StateCountAboveTheLimitIsAnInputError).
nlohmann::json TooManyStates() {
  sysid::StateSpace s;
  s.A = Eigen::MatrixXd::Constant(1, 1, 0.5);
  s.B = Eigen::VectorXd::Ones(1);
  s.C = Eigen::RowVectorXd::Ones(1);
  s.D = 0;
  s.sample_rate_hz = 100;
  nlohmann::json j = sysid::ToJson(s);
  j["A"] = nlohmann::json::array();
  for (int i = 0; i < 2001; ++i) j["A"].push_back(nlohmann::json::array({0.0}));
  return j;
}

class LibraryMessagesTest : public TempDirTest {};

TEST(LibraryMessages, CsvSampleRateMessagesQuoteTheFields) {
  const std::string e =
      InputErrorOf([] { sysid::ParseIoCsv("u,y\n1,2\n3,4\n", "f.csv", sysid::CsvOptions()); });
  EXPECT_EQ(e,
            "f.csv: no sample rate: give 'fs_hz' HZ or a time column named t or time (or "
            "'time_column' COL)");
  ExpectFieldNoFlag(e, "time_column");
}

TEST(LibraryMessages, MatOptionsAndModuleMessagesQuoteTheFields) {
  sysid::MatOptions o;
  o.fs_hz = -1;
  ExpectFieldNoFlag(o.Validate(), "fs_hz");
  o.fs_hz = 10000;
  o.time_var = "t";
  EXPECT_EQ(o.Validate(), "give either 'fs_hz' or 'time_var', not both");
  sysid::MatOptions names;
  names.input_var = "volts";
  const std::string e =
      InputErrorOf([&] { sysid::ReadIoMat(SourcePath("tests/data/mat/record_v5.mat"), names); });
  EXPECT_NE(e.find("no variable 'volts'"), std::string::npos) << e;
  ExpectFieldNoFlag(e, "input_var");
}

TEST(LibraryMessages, ArxOptionsQuoteTheOrders) {
  sysid::ArxOptions o;
  o.nb = 0;
  EXPECT_EQ(o.Validate(), "'nb' is 0, must be >= 1");
  o.nb = 1;
  o.na = -1;
  EXPECT_EQ(o.Validate(), "'na' is -1, must be >= 0");
  o.na = 1;
  o.nk = -2;
  EXPECT_EQ(o.Validate(), "'nk' is -2, must be >= 0");
}

TEST(LibraryMessages, StabilizationWarningsNameTheStabilizeField) {
  const UnstableRecord r = Unstable();
  sysid::ArxOptions ao;
  ao.na = 1;
  ao.nb = 1;
  ao.detrend = false;
  const sysid::ArxResult arx = sysid::IdentifyArx(r.u, r.y, 1.0, ao);
  ASSERT_TRUE(arx.stabilized);
  ExpectFieldNoFlag(Joined(arx.warnings), "stabilize");
  EXPECT_NE(Joined(arx.warnings).find("'stabilize' off keeps them"), std::string::npos);
  sysid::SubspaceOptions so;
  so.order = 1;
  so.detrend = false;
  const sysid::IdentifyResult sub = sysid::IdentifySubspace(r.u, r.y, 1.0, so);
  ASSERT_TRUE(sub.stabilized) << sub.message;
  ExpectFieldNoFlag(Joined(sub.warnings), "stabilize");
  EXPECT_NE(Joined(sub.warnings).find("'stabilize' off keeps them"), std::string::npos);
}

TEST(LibraryMessages, StateLimitNamesTheSparseReduction) {
  const std::string e = InputErrorOf([] { sysid::StateSpaceFromJson(TooManyStates(), "b.json"); });
  EXPECT_NE(e.find("as Matrix Market files: 'ReduceSparse')"), std::string::npos) << e;
  EXPECT_EQ(e.find("--"), std::string::npos) << e;
}

// The map itself: each new field as the flag the program has always printed.
TEST(LibraryMessages, FlagTextMapsTheFieldsToTheFlags) {
  EXPECT_EQ(flapkit::FlagText("give 'fs_hz' HZ or (or 'time_column' COL)"),
            "give --fs HZ or (or --time COL)");
  EXPECT_EQ(flapkit::FlagText("give either 'fs_hz' or 'time_var', not both"),
            "give either --fs or --time-var, not both");
  EXPECT_EQ(flapkit::FlagText("choose one with 'input_var'; 'output_var'"),
            "choose one with --input-var; --output-var");
  EXPECT_EQ(flapkit::FlagText("'na' 'nb' 'nk'"), "--na --nb --nk");
  EXPECT_EQ(flapkit::FlagText("re-fitted; 'stabilize' off keeps them"),
            "re-fitted; --allow-unstable keeps them");
  EXPECT_EQ(flapkit::FlagText("Matrix Market files: 'ReduceSparse')"),
            "Matrix Market files: reduce --mtx)");
}

// Through the program: the texts users have always read.
TEST_F(LibraryMessagesTest, TheProgramShowsTheFlags) {
  const std::string no_rate = Write("no_rate.csv", "u,y\n1,2\n3,4\n5,6\n");
  ExpectOneLineError(RunFlapkit("identify " + Quote(no_rate) + " --order 1"), 2,
                     "no sample rate: give --fs HZ or a time column named t or time (or --time "
                     "COL)");
  const std::string mat = Quote(SourcePath("tests/data/mat/record_v5.mat"));
  ExpectOneLineError(RunFlapkit("identify " + mat + " --order 1 --fs 10000 --time-var t"), 2,
                     "give either --fs or --time-var, not both");
  ExpectOneLineError(RunFlapkit("identify " + mat + " --order 1 --input-var volts"), 2,
                     "choose one with --input-var)");
  const std::string big = Write("big.json", TooManyStates().dump());
  ExpectOneLineError(RunFlapkit("margins " + Quote(big)), 2,
                     "as Matrix Market files: reduce --mtx)");
}

TEST_F(LibraryMessagesTest, TheProgramShowsTheArxOrderFlags) {
  const UnstableRecord r = Unstable();
  const std::string data = File("unstable.csv");
  WriteIoCsv(data, r.u, r.y, 1000.0);
  ExpectOneLineError(RunFlapkit("identify " + Quote(data) + " --method arx --order 1 --nb 0"), 2,
                     "--nb is 0, must be >= 1");
  // The warning on stderr and in --json's "warnings" (identify's and the stderr line agree).
  const CommandResult run =
      RunFlapkit("identify " + Quote(data) + " --method arx --order 1 --json");
  EXPECT_NE(run.err.find("flapkit: warning: the ARX estimate had 1 pole(s)"), std::string::npos)
      << Show(run);
  EXPECT_NE(run.err.find("; --allow-unstable keeps them\n"), std::string::npos) << Show(run);
  const nlohmann::json j = JsonOutput(run);
  ASSERT_TRUE(j.contains("warnings")) << run.out;
  const std::string warnings = Joined(j["warnings"].get<std::vector<std::string>>());
  EXPECT_NE(warnings.find("; --allow-unstable keeps them"), std::string::npos) << warnings;
  EXPECT_EQ(warnings.find("'stabilize'"), std::string::npos) << warnings;
}

}  // namespace
}  // namespace library_messages_test
}  // namespace flapkit_test
