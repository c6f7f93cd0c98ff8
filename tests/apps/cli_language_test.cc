// The command-line language shared by every command (docs/cli.md, "One command-line
// language"; issue 18): aliases that keep the old spellings, parser errors as the contract's
// one line naming the flag and what it accepts, `flapkit help help`, `--json` on failure, and
// progress on stderr only on a terminal and never with --quiet.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "util/test_util.h"

namespace flapkit_test {
namespace cli_language_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

std::string Plant() { return SourcePath("data/reference/appendix_plant_4th_order.json"); }

// A short record of a first-order plant y(k+1) = 0.9 y(k) + u(k), columns t,u,y.
std::string Record(const TempDir& dir) {
  const Eigen::VectorXd u = WhiteNoise(400, 1.0, 3);
  std::string text = "t,u,y\n";
  double y = 0;
  char buf[96];
  for (long k = 0; k < u.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g\n", k / 100.0, u(k), y);
    text += buf;
    y = 0.9 * y + u(k);
  }
  WriteText(dir.File("r.csv"), text);
  return dir.File("r.csv");
}

TEST(CliLanguageTest, HelpHelpWorks) {
  const CommandResult r = RunFlapkit("help help");
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_NE(r.out.find("flapkit help [COMMAND]"), std::string::npos) << Show(r);
  EXPECT_EQ(r.err, "");
}

TEST(CliLanguageTest, ParserErrorsNameTheFlagAndWhatItAccepts) {
  // An unknown flag: named, with the nearest real one.
  CommandResult r = RunFlapkit("tune --plant " + Quote(Plant()) +
                               " --reference-hz 105 --harmonics 1 --min-gm 6");
  ExpectOneLineError(r, "'tune' has no flag --min-gm", {"did you mean --min-gm-db?",
                                                        "flapkit help tune"});
  EXPECT_EQ(r.err.find("not expected"), std::string::npos) << Show(r);
  // A value of the wrong type.
  r = RunFlapkit("report --data x.csv --order auto --reference-hz 105 --harmonics 1 --out o");
  ExpectOneLineError(r, "--order is 'auto': give a whole number", {"flapkit help report"});
  EXPECT_EQ(r.err.find("Could not convert"), std::string::npos) << Show(r);
  r = RunFlapkit("analyze --plant p.json --afc c.json --band-hz abc");
  ExpectOneLineError(r, "--band-hz is 'abc': give a number", {});
  // A missing value and a missing required flag.
  r = RunFlapkit("tune --plant");
  ExpectOneLineError(r, "--plant needs a value", {});
  r = RunFlapkit("analyze --afc c.json");
  ExpectOneLineError(r, "--plant is required: give a value", {"flapkit help analyze"});
  // An unknown command.
  r = RunFlapkit("tunee");
  ExpectOneLineError(r, "unknown command 'tunee'", {});
}

TEST(CliLanguageTest, JsonOnFailurePrintsOneObjectWithTheError) {
  // Bad input (exit 2) after parsing.
  CommandResult r = RunFlapkit("analyze --plant /nonexistent/p.json --afc c.json --json");
  EXPECT_EQ(r.exit_code, 2) << Show(r);
  json j = json::parse(r.out);
  EXPECT_EQ(j.at("exit_code"), 2);
  EXPECT_NE(j.at("error").get<std::string>().find("p.json"), std::string::npos) << j.dump();
  ExpectErrorStdout(r);
  // A command line that does not parse.
  r = RunFlapkit("tune --plant p.json --bogus --json");
  EXPECT_EQ(r.exit_code, 2) << Show(r);
  j = json::parse(r.out);
  EXPECT_NE(j.at("error").get<std::string>().find("--bogus"), std::string::npos) << j.dump();
  ExpectErrorStdout(r);
  // Without --json: nothing on stdout.
  r = RunFlapkit("tune --bogus");
  EXPECT_EQ(r.out, "");
}

TEST(CliLanguageTest, OldAndNewSpellingsGiveTheSameResult) {
  TempDir dir;
  const std::string data = Record(dir);
  const CommandResult a = RunFlapkit("identify " + Quote(data) +
                                     " --order 1 --input u --output y -o " + Quote(dir.File("a.json")));
  const CommandResult b =
      RunFlapkit("identify " + Quote(data) + " --order 1 --input-column u --output-column y --out " +
                 Quote(dir.File("b.json")));
  ASSERT_EQ(a.exit_code, 0) << Show(a);
  ASSERT_EQ(b.exit_code, 0) << Show(b);
  json ma = json::parse(ReadBytes(dir.File("a.json"))), mb = json::parse(ReadBytes(dir.File("b.json")));
  EXPECT_EQ(ma.at("A"), mb.at("A"));
  EXPECT_EQ(ma.at("C"), mb.at("C"));
  // The pole of y(k+1) = 0.9 y(k) + u(k), noiseless.
  EXPECT_NEAR(ma.at("A")[0][0].get<double>(), 0.9, 1e-4);
  // The notch half-width: --band-hz and --notch-half-width-hz are one flag.
  const std::string cfg = Quote(SourcePath("data/afc/case3_hrs.json"));
  const json x = JsonOutput(RunFlapkit("analyze --plant " + Quote(Plant()) + " --afc " + cfg +
                                       " --band-hz 0.25 --json"));
  const json y = JsonOutput(RunFlapkit("analyze --plant " + Quote(Plant()) + " --afc " + cfg +
                                       " --notch-half-width-hz 0.25 --json"));
  EXPECT_EQ(x.at("notch_depth_db"), y.at("notch_depth_db"));
  EXPECT_EQ(x.at("band_source"), "flag");
  // Without the flag and without a tuned band: the default f_r / 210 (0.5 Hz at 105 Hz).
  const json z = JsonOutput(RunFlapkit("analyze --plant " + Quote(Plant()) + " --afc " + cfg +
                                       " --json"));
  EXPECT_EQ(z.at("band_source"), "default");
  EXPECT_NEAR(z.at("band_hz").get<double>(), z.at("reference_hz").get<double>() / 210.0, 1e-12);
}

// --u-limit none (no input limit) wherever --u-limit is: lift calls every line feasible (the
// largest amplitude is infinite, written null), fly hovers without an amplitude limit, and tune
// and simulate write and run u_limit null.
TEST(CliLanguageTest, ULimitNoneIsAcceptedEverywhere) {
  const std::string lift = Quote(SourcePath("data/lift/lift_lookup.csv"));
  const json l = JsonOutput(RunFlapkit("lift " + lift + " --plant " + Quote(Plant()) +
                                       " --target-mg 28 --u-limit none --json"));
  EXPECT_TRUE(l.at("u_limit").is_null());
  for (const json& fe : l.at("feasibility")) {
    EXPECT_TRUE(fe.at("feasible").get<bool>()) << fe.dump();
    EXPECT_TRUE(fe.at("max_amplitude").is_null()) << fe.dump();
  }
  const json f = JsonOutput(RunFlapkit("fly --lift " + lift + " --plant " + Quote(Plant()) +
                                       " --mass-mg 56 --seconds 1 --u-limit none --json"));
  EXPECT_TRUE(f.at("max_amplitude").is_null());
  EXPECT_EQ(f.at("lift_saturated_samples"), 0);
  const json t = JsonOutput(RunFlapkit("tune --plant " + Quote(Plant()) +
                                       " --samples-per-cycle 95.238 --harmonics 1 --u-limit none "
                                       "--max-evaluations 40 --json"));
  EXPECT_TRUE(t.at("config").at("u_limit").is_null());
  const json s = JsonOutput(RunFlapkit("simulate --plant " + Quote(Plant()) + " --afc " +
                                       Quote(SourcePath("data/afc/case2_afc.json")) +
                                       " --seconds 0.2 --u-limit none --json"));
  EXPECT_TRUE(s.at("u_limit").is_null());
  const CommandResult bad = RunFlapkit("lift " + lift + " --plant " + Quote(Plant()) +
                                       " --target-mg 28 --u-limit nothing");
  ExpectOneLineError(bad, "--u-limit is 'nothing': give a limit > 0, or none", {});
}

TEST(CliLanguageTest, ProgressOnlyOnATerminalAndNotWithQuiet) {
  // `script` runs the command on a pseudo-terminal (its stdout and stderr both go there).
  const std::string tune = "tune --plant " + Quote(Plant()) +
                           " --samples-per-cycle 95.238 --harmonics 1 --max-evaluations 40";
  const std::string bin = Quote(FlapkitBinary());
  CommandResult tty = flapkit_test::Run("script -qec " + Quote(bin + " " + tune) + " /dev/null");
  EXPECT_EQ(tty.exit_code, 0) << Show(tty);
  EXPECT_NE(tty.out.find("flapkit: tune: round 1, search 1"), std::string::npos) << Show(tty);
  tty = flapkit_test::Run("script -qec " + Quote(bin + " " + tune + " --quiet") + " /dev/null");
  EXPECT_EQ(tty.out.find("flapkit: tune: round"), std::string::npos) << Show(tty);
  // Not a terminal: nothing on stderr.
  const CommandResult pipe = RunFlapkit(tune);
  EXPECT_EQ(pipe.exit_code, 0) << Show(pipe);
  EXPECT_EQ(pipe.err, "") << Show(pipe);
  EXPECT_EQ(pipe.out.find("round 1"), std::string::npos);
}

}  // namespace
}  // namespace cli_language_test
}  // namespace flapkit_test
