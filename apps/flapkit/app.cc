// flapkit/app.h: the program's main loop. The command line is parsed with the commands of the
// registry (common.cc); help, a parse error (parse_message.cc) or the command's run,
// whose exceptions become the contract's one-line error and exit code (docs/cli.md).
#include "flapkit/app.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <map>
#include <new>

#include "flapkit/common.h"
#include "flapkit/parse_message.h"
#include "sysid/error.h"
#include "sysid/file_io.h"
#include "sysid/text.h"

namespace flapkit {
namespace app {  // one per file: apps/CMakeLists.txt compiles unity batches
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
        // All of the option's names ("-o/--out"): the user may have typed any of them.
        std::string names = opt->get_name(false, true);
        std::replace(names.begin(), names.end(), ',', '/');
        throw UsageError(names + " is empty: give a value (or leave the flag out)");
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

// The contract's --json on failure: one JSON object on stdout with the error (and the exit
// code, and for a DetailedError its results), beside the one-line error on stderr.
int FailJson(bool json, int code, const std::string& message,
             const nlohmann::json& details = nlohmann::json()) {
  if (json) {
    nlohmann::json j = details.is_object() ? details : nlohmann::json::object();
    // Printable: the message may quote file names or values that are not UTF-8 (JSON must be).
    j["error"] = sysid::Printable(message, kMaxMessageChars);
    j["exit_code"] = code;
    PrintJson(j);
  }
  return Fail(code, message);
}

// The error of a command's run: its message through FlagText (the libraries' option fields as
// the program's flags), then FailJson.
int FailRun(bool json, int code, const std::string& message,
            const nlohmann::json& details = nlohmann::json()) {
  return FailJson(json, code, FlagText(message), details);
}

// Whether the command line asks for --json (also when it does not parse).
bool WantsJson(int argc, char** argv) {
  for (int k = 1; k < argc; ++k)
    if (std::string(argv[k]) == "--json") return true;
  return false;
}

// The commands on `root`: only the one the line names, when that is known before parsing
// (SoleCommand), as the others' flags would be built for nothing; else all of them.
std::map<std::string, Command> BuildCommands(int argc, char** argv, CLI::App& root) {
  std::map<std::string, Command> commands;
  if (const CommandFactory sole = SoleCommand(argc, argv)) {
    const Command c = sole(root);
    commands[c.app->get_name()] = c;
  } else {
    for (CommandFactory factory : RegisteredCommands()) {
      const Command c = factory(root);
      commands[c.app->get_name()] = c;
    }
  }
  return commands;
}

// `flapkit help [COMMAND]`, or no command at all: the commands, or the flags of `topic`.
int ShowHelp(CLI::App& root, const std::map<std::string, Command>& commands,
             const std::string& topic, int argc) {
  if (topic.empty()) {
    // Not root.help(): CLI11 delegates that to the parsed subcommand, here `help` itself.
    std::cout << root.get_formatter()->make_help(&root, root.get_name(),
                                                 CLI::AppFormatMode::Normal);
    return root.get_subcommands().empty() && argc > 1 ? 2 : 0;
  }
  if (topic == "help") {
    std::cout << "Usage: flapkit help [COMMAND]\n\nShows the commands of flapkit, or the flags "
                 "of COMMAND with what each accepts and its default.\n";
    return 0;
  }
  const auto it = commands.find(topic);
  if (it == commands.end()) {
    return Fail(2, "unknown command '" + topic + "' (see 'flapkit help')");
  }
  std::cout << it->second.app->help(root.get_name());
  return 0;
}

// Runs the parsed command `sub`: its outputs kept only when it succeeds, each exception as the
// contract's error line and exit code.
int RunCommand(const Command& command, const CLI::App& sub) {
  const std::string name = sub.get_name();
  const CLI::Option* json_flag = sub.get_option_no_throw("--json");
  const bool json = json_flag != nullptr && json_flag->count() > 0;
  try {
    CheckNoEmptyValues(sub);
    // No output is left behind by a command that fails (docs/reliability.md, "Output rules").
    sysid::OutputTransaction outputs;
    const int code = command.run();
    if (code == 0) outputs.Commit();
    return code;
  } catch (const sysid::OutputError& e) {
    return FailRun(json, 2, e.what());
  } catch (const DetailedError& e) {
    return FailRun(json, e.code(), e.what(), e.details());
  } catch (const sysid::InputError& e) {
    return FailRun(json, 2, e.what());
  } catch (const UsageError& e) {
    return FailRun(json, 2, e.what());
  } catch (const NumericalError& e) {
    return FailRun(json, 1, e.what());
  } catch (const std::invalid_argument& e) {
    return FailRun(json, 2, e.what());
  } catch (const std::bad_alloc&) {
    return FailRun(json, 1, "out of memory (" + OutOfMemoryAdvice(name) + ")");
  } catch (const std::exception& e) {
    return FailRun(json, 1, e.what());
  }
}

}  // namespace
}  // namespace app

int Main(int argc, char** argv) {
  using namespace app;
  sysid::InstallSignalCleanup();
  CLI::App root(kAbout, "flapkit");
  root.set_version_flag("--version", kVersion);
  root.require_subcommand(0, 1);
  root.fallthrough(false);
  const std::map<std::string, Command> commands = BuildCommands(argc, argv, root);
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
    const CLI::App* sub = root.get_subcommands().empty() ? nullptr : root.get_subcommands().back();
    return FailJson(WantsJson(argc, argv), 2, ParseMessage(e, root, sub));
  }
  if (help->parsed() || root.get_subcommands().empty()) {
    return ShowHelp(root, commands, help_topic, argc);
  }
  const CLI::App* sub = root.get_subcommands().front();
  return RunCommand(commands.at(sub->get_name()), *sub);
}

}  // namespace flapkit
