// The program's command registry (apps/flapkit/common.h): the name each command registers
// under is the name its factory gives its CLI11 subcommand, and SoleCommand builds one command
// only where the full set could not read the line differently (app.cc, Main); the flag groups
// that the commands declare through command_flags.h.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "flapkit/command_flags.h"
#include "flapkit/common.h"

namespace command_registry_test {
namespace {

using flapkit::Command;
using flapkit::CommandFactory;

CommandFactory Sole(std::vector<std::string> args) {
  args.insert(args.begin(), "flapkit");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return flapkit::SoleCommand(static_cast<int>(argv.size()), argv.data());
}

// The eleven commands of docs/cli.md, in the pipeline order of `flapkit help`.
const std::vector<std::string> kCommands = {"identify", "reduce",  "bode",     "compare",
                                            "margins",  "analyze", "simulate", "tune",
                                            "lift",     "fly",     "report"};

TEST(CommandRegistryTest, EachRegisteredNameIsItsFactorysSubcommand) {
  const std::vector<std::string> names = flapkit::RegisteredCommandNames();
  const std::vector<CommandFactory> factories = flapkit::RegisteredCommands();
  ASSERT_EQ(names, kCommands);
  ASSERT_EQ(factories.size(), names.size());
  for (size_t k = 0; k < names.size(); ++k) {
    CLI::App root;
    const Command c = factories[k](root);
    ASSERT_NE(c.app, nullptr);
    EXPECT_EQ(c.app->get_name(), names[k]);
    // SoleCommand finds the same factory by that name.
    EXPECT_EQ(Sole({names[k], "x.csv"}), factories[k]) << names[k];
  }
}

TEST(CommandRegistryTest, AnythingElseBuildsTheWholeSet) {
  EXPECT_EQ(Sole({}), nullptr);             // `flapkit`: the help
  EXPECT_EQ(Sole({"--version"}), nullptr);  // a root flag first
  EXPECT_EQ(Sole({"--json", "identify", "x.csv"}), nullptr);
  EXPECT_EQ(Sole({"help", "identify"}), nullptr);  // `help` is not a registered command
  EXPECT_EQ(Sole({"identif", "x.csv"}), nullptr);  // CLI11 names the unknown command
  // A later argument that is a command's name or "help": how CLI11 reads it depends on the
  // other commands being there (it is a subcommand of the root, not a positional).
  EXPECT_EQ(Sole({"identify", "x.csv", "bode"}), nullptr);
  EXPECT_EQ(Sole({"reduce", "m.json", "help"}), nullptr);
  EXPECT_NE(Sole({"identify", "x.csv", "--order", "4", "-o", "m.json"}), nullptr);
}

// The flag groups of apps/flapkit/command_flags.h and the commands declared through them: the
// flags a user sees in `flapkit <cmd> --help` keep their names, order and help texts (issue 17:
// no behaviour change). The references are the help texts of main at 192b273, before the groups
// were written once (`flapkit bode --help` and so on, copied below), and docs/cli.md.

struct WithWarnings {
  std::vector<std::string> warnings;
};
struct WithoutWarnings {
  double seconds = 0;
};
static_assert(flapkit::HasWarnings<WithWarnings>::value);
static_assert(!flapkit::HasWarnings<WithoutWarnings>::value);

// "name: description" of each option of `app`, in the order of its --help (CLI11 lists them in
// the order they were added), -h,--help first.
std::vector<std::string> HelpLines(const CLI::App& app) {
  std::vector<std::string> out;
  for (const CLI::Option* o : app.get_options()) {
    if (o->nonpositional()) out.push_back(o->get_name(false, true) + ": " + o->get_description());
  }
  return out;
}

// The names of the options of the subcommand `name` as the program builds it (its registered
// factory), in the order of its --help, space-separated as --help's first column lists them.
std::string CommandFlagNames(const std::string& name) {
  const std::vector<std::string> names = flapkit::RegisteredCommandNames();
  const std::vector<CommandFactory> factories = flapkit::RegisteredCommands();
  for (size_t k = 0; k < names.size(); ++k) {
    if (names[k] != name) continue;
    CLI::App root;
    std::string out;
    for (const CLI::Option* o : factories[k](root).app->get_options()) {
      if (o->nonpositional()) out += (out.empty() ? "" : " ") + o->get_name(false, true);
    }
    return out;
  }
  ADD_FAILURE() << "no command " << name;
  return "";
}

// bode's and compare's grid flags, as their --help on main printed them.
TEST(CommandFlagsTest, GridFlagsNameTheirGridAsBodeAndCompareDid) {
  CLI::App bode, compare;
  std::string from, to, points;
  flapkit::AddGridFlags(&bode, &from, &to, &points, "--csv ");
  flapkit::AddGridFlags(&compare, &from, &to, &points, "");
  EXPECT_EQ(
      HelpLines(bode),
      (std::vector<std::string>{"-h,--help: Print this help message and exit",
                                "--from: Lowest frequency of the --csv grid, Hz (default fs/10000)",
                                "--to: Highest frequency of the --csv grid, Hz (default fs/2)",
                                "--points: Points of the --csv log grid (default 1000)"}));
  EXPECT_EQ(HelpLines(compare),
            (std::vector<std::string>{"-h,--help: Print this help message and exit",
                                      "--from: Lowest frequency of the grid, Hz (default fs/10000)",
                                      "--to: Highest frequency of the grid, Hz (default fs/2)",
                                      "--points: Points of the log grid (default 1000)"}));
  compare.parse(std::vector<std::string>{"2000", "--to", "10", "--from"});  // CLI11: reversed
  EXPECT_EQ(from, "10");
  EXPECT_EQ(to, "2000");
}

// --band-hz is an alias of --notch-half-width-hz (docs/cli.md, analyze and tune): both set one
// value, and the alias's help says so.
TEST(CommandFlagsTest, NotchBandAliasSetsTheSameValue) {
  for (const char* flag : {"--notch-half-width-hz", "--band-hz"}) {
    CLI::App app;
    std::optional<double> band;
    flapkit::AddNotchBandFlags(&app, &band, "Half-width B");
    app.parse(std::vector<std::string>{"0.7", flag});  // CLI11 takes the arguments reversed
    ASSERT_TRUE(band.has_value()) << flag;
    EXPECT_EQ(*band, 0.7) << flag;
    EXPECT_EQ(HelpLines(app),
              (std::vector<std::string>{"-h,--help: Print this help message and exit",
                                        "--notch-half-width-hz: Half-width B",
                                        "--band-hz: Alias of --notch-half-width-hz"}));
  }
}

TEST(CommandFlagsTest, JsonFlagBindsItsBool) {
  CLI::App app;
  flapkit::CommandFlags<int> flags;
  flapkit::AddJsonFlag(&app, &flags, "Print a summary as one JSON object");
  app.parse(std::vector<std::string>{"--json"});
  EXPECT_TRUE(flags.json);
  EXPECT_EQ(HelpLines(app).back(), "--json: Print a summary as one JSON object");
}

// The flags of the commands that declare the groups, in the order of main's `flapkit <cmd>
// --help` (192b273, copied from its Options: column).
TEST(CommandFlagsTest, CommandsKeepTheirFlagsInMainsOrder) {
  EXPECT_EQ(CommandFlagNames("bode"),
            "-h,--help --from --to --points --csv -o,--out --plot --overlay --normalize-dc "
            "--damping-threshold --json --quiet --mtx --fs --peak-points");
  EXPECT_EQ(CommandFlagNames("compare"),
            "-h,--help --band --from --to --points --fs --csv -o,--out --json --quiet");
  EXPECT_EQ(CommandFlagNames("analyze"),
            "-h,--help --plant --afc --model --max-harmonics --notch-half-width-hz --band-hz "
            "--csv-prefix --points --loop-out -o,--out --plot-prefix --plot-format --json");
  EXPECT_EQ(CommandFlagNames("tune"),
            "-h,--help --plant --reference-hz --samples-per-cycle --harmonics --indices "
            "--min-gm-db --min-pm-deg --min-modulus-margin --max-notch-db --notch-half-width-hz "
            "--band-hz --weights --max-pole-radius --gamma-min --gamma-max --scheme --u-limit "
            "--max-evaluations -o,--out --header --header-prefix --compare --json --quiet");
  EXPECT_EQ(CommandFlagNames("report"),
            "-h,--help --data --validate --order --reduce --band --reference-hz --harmonics "
            "--min-gm-db --min-pm-deg --min-modulus-margin --max-notch-db --notch-half-width-hz "
            "--band-hz --max-pole-radius --seconds --lift --mass-mg --lift-plant --u-limit --out "
            "--force --quiet --json");
}

}  // namespace
}  // namespace command_registry_test
