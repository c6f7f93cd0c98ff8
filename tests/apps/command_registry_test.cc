// The program's command registry (apps/flapkit/common.h): the name each command registers
// under is the name its factory gives its CLI11 subcommand, and SoleCommand builds one command
// only where the full set could not read the line differently (app.cc, Main).
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <set>
#include <string>
#include <vector>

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

}  // namespace
}  // namespace command_registry_test
