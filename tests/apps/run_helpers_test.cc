// The program's shared helpers, by their direct contract (issue 17, item 2): the flags' number
// parsers (apps/flapkit/number_flags.h), bode's and reduce's choice of the model's kind
// (SparseModelGiven, DenseOrSparse in run_support.h) and the writing of one output
// (WriteOutput, output_files.h). The references are the messages the commands printed before
// these pieces were shared (docs/cli.md; the same texts the *_cli_test files assert through the
// program), and for the numbers the defining rules (a positive finite number, or "none" for no
// limit: +infinity).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "flapkit/number_flags.h"
#include "flapkit/output_files.h"
#include "flapkit/run_support.h"

namespace run_helpers_test {
namespace {

// The UsageError message of `f()`, or "" when it returns.
template <typename F>
std::string UsageMessage(F f) {
  try {
    f();
  } catch (const flapkit::UsageError& e) {
    return e.what();
  }
  return "";
}

// A stand-in for bode's and reduce's options: the two model fields DenseOrSparse reads.
struct ModelFlags {
  std::string model, mtx;
};

std::vector<std::string> g_calls;  // what DenseOrSparse called, in order

void Check(const ModelFlags& f) {
  g_calls.push_back("check");
  (void)flapkit::SparseModelGiven("bode", f.model, f.mtx);
}

TEST(NumberFlagsTest, ULimitIsAPositiveNumberOrNoneForInfinity) {
  EXPECT_EQ(flapkit::ParseULimit("none", "--u-limit"), std::numeric_limits<double>::infinity());
  EXPECT_EQ(flapkit::ParseULimit("1.4", "--u-limit"), 1.4);
  EXPECT_EQ(flapkit::ParseULimit("2e-3", "--u-limit"), 2e-3);
  for (const char* bad : {"0", "-1", "x", "", "1.4x", "1e999", "nan"}) {
    EXPECT_EQ(UsageMessage([&] { flapkit::ParseULimit(bad, "--u-limit"); }),
              "--u-limit is '" + std::string(bad) + "': give a limit > 0, or none (no limit)")
        << bad;
  }
}

TEST(NumberFlagsTest, SplitNumbersNamesThePartThatIsNotANumberAndTheCount) {
  EXPECT_EQ(flapkit::SplitNumbers("0.025:6", 2, 3, "--path expects HEIGHT_M:SECONDS"),
            (std::vector<double>{0.025, 6.0}));
  EXPECT_EQ(UsageMessage([] { flapkit::SplitNumbers("1:x", 2, 3, "--path expects A:B"); }),
            "--path expects A:B: \"1:x\" has \"x\", which is not a number");
  EXPECT_EQ(UsageMessage([] { flapkit::SplitNumbers("1::2", 2, 3, "--path expects A:B"); }),
            "--path expects A:B: \"1::2\" has \"\", which is not a number");
  EXPECT_EQ(UsageMessage([] { flapkit::SplitNumbers("1", 2, 3, "--path expects A:B"); }),
            "--path expects A:B: \"1\"");
  EXPECT_EQ(UsageMessage([] { flapkit::SplitNumbers("1:2:3:4", 2, 3, "--path expects A:B"); }),
            "--path expects A:B: \"1:2:3:4\"");
}

TEST(NumberFlagsTest, ParsePositiveAndBandTakeTheWholeText) {
  EXPECT_EQ(flapkit::ParsePositive("--fs", "10000", "the sample rate in Hz"), 10000.0);
  EXPECT_EQ(UsageMessage([] { flapkit::ParsePositive("--fs", "0", "the sample rate in Hz"); }),
            "--fs is '0': give the sample rate in Hz");
  EXPECT_EQ(UsageMessage([] { flapkit::ParsePositive("--fs", "10k", "the sample rate in Hz"); }),
            "--fs is '10k': give the sample rate in Hz");
  const auto [lo, hi] = flapkit::ParseBandHz("50:500");
  EXPECT_EQ(lo, 50.0);
  EXPECT_EQ(hi, 500.0);
  EXPECT_EQ(UsageMessage([] { flapkit::ParseBandHz("50-500"); }),
            "--band is '50-500': give LO:HI in Hz, e.g. --band 50:500");
}

TEST(ModelKindTest, ExactlyOneOfModelAndMtx) {
  EXPECT_FALSE(flapkit::SparseModelGiven("bode", "m.json", ""));
  EXPECT_TRUE(flapkit::SparseModelGiven("bode", "", "rail"));
  EXPECT_EQ(UsageMessage([] { flapkit::SparseModelGiven("reduce", "m.json", "rail"); }),
            "give a model file m.json or --mtx rail, not both");
  EXPECT_EQ(UsageMessage([] { flapkit::SparseModelGiven("reduce", "", ""); }),
            "reduce needs a model: MODEL.json, or --mtx PREFIX --fs HZ for a sparse descriptor "
            "model (see 'flapkit help reduce')");
}

TEST(ModelKindTest, DenseOrSparseChecksFirstThenRunsTheKindGiven) {
  auto dense = [](const ModelFlags&) {
    g_calls.push_back("dense");
    return 1;
  };
  auto sparse = [](const ModelFlags&) {
    g_calls.push_back("sparse");
    return 2;
  };
  g_calls.clear();
  EXPECT_EQ(flapkit::DenseOrSparse(ModelFlags{"m.json", ""}, &Check, dense, sparse), 1);
  EXPECT_EQ(g_calls, (std::vector<std::string>{"check", "dense"}));
  g_calls.clear();
  EXPECT_EQ(flapkit::DenseOrSparse(ModelFlags{"", "rail"}, &Check, dense, sparse), 2);
  EXPECT_EQ(g_calls, (std::vector<std::string>{"check", "sparse"}));
  g_calls.clear();
  EXPECT_EQ(UsageMessage([&] {
              flapkit::DenseOrSparse(ModelFlags{"m.json", "rail"}, &Check, dense, sparse);
            }),
            "give a model file m.json or --mtx rail, not both");
  EXPECT_EQ(g_calls, (std::vector<std::string>{"check"}));  // neither path ran
}

TEST(WriteOutputTest, WritesTheWholeTextOrSaysWhyAsUsageError) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("flapkit_run_helpers_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "out.csv").string();
  flapkit::WriteOutput(path, "a,b\n1,2\n");
  std::ifstream in(path);
  std::stringstream read;
  read << in.rdbuf();
  EXPECT_EQ(read.str(), "a,b\n1,2\n");
  const std::string missing = (dir / "no_such_folder" / "out.csv").string();
  const std::string message = UsageMessage([&] { flapkit::WriteOutput(missing, "x"); });
  EXPECT_NE(message.find("no_such_folder"), std::string::npos) << message;
  EXPECT_FALSE(std::filesystem::exists(missing));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace run_helpers_test
