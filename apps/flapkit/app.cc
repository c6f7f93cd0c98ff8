#include "flapkit/app.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <map>
#include <new>
#include <sstream>

#include "flapkit/common.h"
#include "sysid/error.h"

namespace flapkit {
namespace {

constexpr const char* kAbout =
    "flapkit: system identification and adaptive feedforward cancellation (AFC) tuning for\n"
    "flapping-wing microrobots and other plants with periodic disturbances.\n"
    "Run 'flapkit help COMMAND' for a command's flags.";

int Fail(int code, const std::string& message) {
  std::cerr << "flapkit: error: " << message << "\n";
  return code;
}

}  // namespace

void RunInProcess(const std::vector<std::string>& args, std::string* out) {
  CLI::App root(kAbout, "flapkit");
  root.require_subcommand(1, 1);
  root.fallthrough(false);
  std::map<std::string, Command> commands;
  for (CommandFactory factory : RegisteredCommands()) {
    const Command c = factory(root);
    commands[c.app->get_name()] = c;
  }
  std::vector<std::string> argv_storage = {"flapkit"};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_storage) argv.push_back(a.data());
  try {
    root.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    throw UsageError(e.what());
  }
  // The command's stdout goes to `out`; restored however the command ends.
  std::ostringstream captured;
  struct Restore {
    std::streambuf* old;
    ~Restore() { std::cout.rdbuf(old); }
  } restore{std::cout.rdbuf(captured.rdbuf())};
  const int code = commands.at(root.get_subcommands().front()->get_name()).run();
  std::cout.flush();
  *out = captured.str();
  if (code != 0) throw NumericalError("exit status " + std::to_string(code));
}

int Main(int argc, char** argv) {
  CLI::App root(kAbout, "flapkit");
  root.set_version_flag("--version", kVersion);
  root.require_subcommand(0, 1);
  root.fallthrough(false);

  std::map<std::string, Command> commands;
  for (CommandFactory factory : RegisteredCommands()) {
    const Command c = factory(root);
    commands[c.app->get_name()] = c;
  }

  std::string help_topic;
  CLI::App* help = root.add_subcommand("help", "Show help for flapkit or one of its commands");
  help->add_option("command", help_topic, "Command to describe");

  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << root.help();
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << root.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::CallForVersion&) {
    std::cout << kVersion << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    std::string where;
    for (const auto* sub : root.get_subcommands()) where = sub->get_name();
    return Fail(2, std::string(e.what()) + " (see 'flapkit help" +
                       (where.empty() ? std::string() : " " + where) + "')");
  }

  if (help->parsed() || root.get_subcommands().empty()) {
    if (help_topic.empty()) {
      // Not root.help(): CLI11 delegates that to the parsed subcommand, here `help` itself.
      std::cout << root.get_formatter()->make_help(&root, root.get_name(),
                                                   CLI::AppFormatMode::Normal);
      return root.get_subcommands().empty() && argc > 1 ? 2 : 0;
    }
    auto it = commands.find(help_topic);
    if (it == commands.end()) {
      return Fail(2, "unknown command '" + help_topic + "' (see 'flapkit help')");
    }
    std::cout << it->second.app->help(root.get_name());
    return 0;
  }

  const std::string name = root.get_subcommands().front()->get_name();
  try {
    return commands.at(name).run();
  } catch (const sysid::InputError& e) {
    return Fail(2, e.what());
  } catch (const UsageError& e) {
    return Fail(2, e.what());
  } catch (const NumericalError& e) {
    return Fail(1, e.what());
  } catch (const std::invalid_argument& e) {
    return Fail(2, e.what());
  } catch (const std::bad_alloc&) {
    return Fail(1, "out of memory (try a smaller --order or --horizon, or a shorter record)");
  } catch (const std::exception& e) {
    return Fail(1, e.what());
  }
}

}  // namespace flapkit
