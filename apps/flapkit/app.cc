#include "flapkit/app.h"

#include <CLI/CLI.hpp>
#include <iostream>
#include <map>
#include <new>
#include <sstream>

#include "flapkit/common.h"
#include "sysid/error.h"
#include "sysid/file_io.h"
#include "sysid/text.h"

namespace flapkit {
namespace {

constexpr const char* kAbout =
    "flapkit: system identification and adaptive feedforward cancellation (AFC) tuning for\n"
    "flapping-wing microrobots and other plants with periodic disturbances.\n"
    "Run 'flapkit help COMMAND' for a command's flags.";

// One line whatever the message holds (docs/cli.md: every error is exactly one line).
int Fail(int code, const std::string& message) {
  std::cerr << "flapkit: error: " << sysid::Printable(message, kMaxMessageChars) << "\n";
  return code;
}

// An empty value (-o '', --csv '') is refused for every option: "not given" is spelled by leaving
// the flag out, and an empty file name would otherwise be skipped silently.
void CheckNoEmptyValues(const CLI::App& sub) {
  for (const CLI::Option* opt : sub.get_options()) {
    if (opt->count() == 0 || opt->get_items_expected_min() == 0) continue;
    for (const std::string& v : opt->results()) {
      if (v.empty()) {
        throw UsageError(opt->get_name() + " is empty: give a value (or leave the flag out)");
      }
    }
  }
}

// The out-of-memory advice names the command's own size flags.
std::string OutOfMemoryAdvice(const std::string& command) {
  static const std::map<std::string, std::string> kAdvice = {
      {"identify", "try a smaller --order or --horizon, or a shorter record"},
      {"reduce", "try a smaller model or --order"},
      {"bode", "try fewer --points or a smaller model"},
      {"compare", "try fewer --points or smaller models"},
      {"margins", "try a smaller loop model"},
      {"tune", "try fewer --harmonics or a smaller --plant"},
      {"analyze", "try fewer --points or a smaller --plant"},
      {"simulate", "try a shorter --seconds or a smaller --plant"},
      {"lift", "try a shorter lift record"},
      {"fly", "try a shorter --seconds"},
      {"report", "try a smaller --order, a shorter --seconds or a shorter --data record"},
  };
  const auto it = kAdvice.find(command);
  return it != kAdvice.end() ? it->second : "try a smaller input";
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
  CheckNoEmptyValues(*root.get_subcommands().front());
  sysid::OutputTransaction outputs;  // the stage's files, in place only when it succeeds
  const int code = commands.at(root.get_subcommands().front()->get_name()).run();
  std::cout.flush();
  *out = captured.str();
  if (code != 0) throw NumericalError("exit status " + std::to_string(code));
  outputs.Commit();
}

int Main(int argc, char** argv) {
  sysid::InstallSignalCleanup();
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
    CheckNoEmptyValues(*root.get_subcommands().front());
    // No output is left behind by a command that fails (docs/reliability.md, "Output rules").
    sysid::OutputTransaction outputs;
    const int code = commands.at(name).run();
    if (code == 0) outputs.Commit();
    return code;
  } catch (const sysid::OutputError& e) {
    return Fail(2, e.what());
  } catch (const sysid::InputError& e) {
    return Fail(2, e.what());
  } catch (const UsageError& e) {
    return Fail(2, e.what());
  } catch (const NumericalError& e) {
    return Fail(1, e.what());
  } catch (const std::invalid_argument& e) {
    return Fail(2, e.what());
  } catch (const std::bad_alloc&) {
    return Fail(1, "out of memory (" + OutOfMemoryAdvice(name) + ")");
  } catch (const std::exception& e) {
    return Fail(1, e.what());
  }
}

}  // namespace flapkit
