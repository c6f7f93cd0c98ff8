#include "flapkit/app.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <map>
#include <new>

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

// What an option accepts, in words, from its CLI11 type and its help text.
std::string Accepts(const CLI::Option* opt) {
  std::string type = opt->get_type_name();
  std::string what;
  if (type.rfind("INT", 0) == 0) {
    what = "a whole number";
  } else if (type.rfind("UINT", 0) == 0) {
    what = "a whole number >= 0";
  } else if (type.rfind("FLOAT", 0) == 0) {
    what = "a number";
  } else {
    what = "a value";
  }
  const std::string desc = opt->get_description();
  return desc.empty() ? what : what + ": " + desc;
}

// Levenshtein distance (for "did you mean").
size_t Distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The flag of `app` nearest to `word`, when it is near (a typo), else "".
std::string Nearest(const CLI::App* app, const std::string& word) {
  std::string best;
  size_t best_d = std::max<size_t>(3, word.size() / 3) + 1;
  for (const CLI::Option* opt : app->get_options()) {
    for (const std::string& n : opt->get_lnames()) {
      const size_t d = Distance(word, "--" + n);
      if (d < best_d) best_d = d, best = "--" + n;
    }
  }
  return best;
}

// A CLI11 parse error as the contract's one-line error: names the flag and what it accepts
// (CLI11's own wording, "The following arguments were not expected: ...", "Could not convert:
// --order = auto", never reaches the user).
std::string ParseMessage(const CLI::ParseError& e, const CLI::App& root, const CLI::App* sub) {
  const std::string where = sub ? " " + sub->get_name() : std::string();
  const std::string see = "see 'flapkit help" + where + "'";
  const std::string text = e.what();
  auto option = [&](const std::string& name) -> const CLI::Option* {
    return sub ? sub->get_option_no_throw(name) : root.get_option_no_throw(name);
  };
  auto after = [&](const std::string& prefix) {
    return text.rfind(prefix, 0) == 0 ? text.substr(prefix.size()) : std::string();
  };
  if (dynamic_cast<const CLI::ExtrasError*>(&e)) {
    std::string args = after("The following arguments were not expected: ");
    if (args.empty()) args = after("The following argument was not expected: ");
    // CLI11 lists them last first: the first flag on the command line, else the first word.
    std::vector<std::string> words;
    for (size_t at = 0; at <= args.size();) {
      const size_t sp = args.find(' ', at);
      const std::string w = args.substr(at, sp == std::string::npos ? std::string::npos : sp - at);
      if (!w.empty()) words.insert(words.begin(), w);
      if (sp == std::string::npos) break;
      at = sp + 1;
    }
    std::string first = words.empty() ? std::string() : words.front();
    for (const std::string& w : words) {
      if (w.rfind("-", 0) == 0) {
        first = w;
        break;
      }
    }
    if (!sub) return "unknown command '" + first + "' (" + see + " for the commands)";
    if (first.rfind("-", 0) == 0) {
      const std::string flag = first.substr(0, first.find('='));
      const std::string near = Nearest(sub, flag);
      return "'" + sub->get_name() + "' has no flag " + flag + " (" +
             (near.empty() ? "" : "did you mean " + near + "? ") + see + " for its flags)";
    }
    return "'" + sub->get_name() + "' takes no further argument '" + first + "' (" + see + ")";
  }
  if (dynamic_cast<const CLI::ConversionError*>(&e) ||
      dynamic_cast<const CLI::ValidationError*>(&e)) {
    std::string rest = after("Could not convert: ");
    const size_t eq = rest.find(" = ");
    if (eq != std::string::npos) {
      const std::string name = rest.substr(0, eq), value = rest.substr(eq + 3);
      if (const CLI::Option* opt = option(name)) {
        return name + " is '" + value + "': give " + Accepts(opt) + " (" + see + ")";
      }
      return name + " is '" + value + "' (" + see + ")";
    }
  }
  if (dynamic_cast<const CLI::RequiredError*>(&e) && sub != nullptr) {
    // A misspelt flag makes a required one "missing": name the word not understood first.
    for (const std::string& w : sub->remaining()) {
      if (w.rfind("-", 0) == 0) {
        const std::string flag = w.substr(0, w.find('='));
        const std::string near = Nearest(sub, flag);
        return "'" + sub->get_name() + "' has no flag " + flag + " (" +
               (near.empty() ? "" : "did you mean " + near + "? ") + see + " for its flags)";
      }
    }
  }
  if (dynamic_cast<const CLI::RequiredError*>(&e)) {
    const size_t at = text.find(" is required");
    if (at != std::string::npos) {
      const std::string name = text.substr(0, at);
      if (const CLI::Option* opt = option(name)) {
        return name + " is required: give " + Accepts(opt) + " (" + see + ")";
      }
    }
    return text + " (" + see + ")";
  }
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e)) {
    const std::string name = text.substr(0, text.find(':'));
    if (const CLI::Option* opt = option(name)) {
      return name + " needs a value: give " + Accepts(opt) + " (" + see + ")";
    }
  }
  return text + " (" + see + ")";
}

// Whether the command line asks for --json (also when it does not parse).
bool WantsJson(int argc, char** argv) {
  for (int k = 1; k < argc; ++k)
    if (std::string(argv[k]) == "--json") return true;
  return false;
}

}  // namespace

int Main(int argc, char** argv) {
  sysid::InstallSignalCleanup();
  CLI::App root(kAbout, "flapkit");
  root.set_version_flag("--version", kVersion);
  root.require_subcommand(0, 1);
  root.fallthrough(false);

  // Only the command that the line names, when that is known before parsing (SoleCommand): the
  // others' flags would be built for nothing.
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
    if (help_topic.empty()) {
      // Not root.help(): CLI11 delegates that to the parsed subcommand, here `help` itself.
      std::cout << root.get_formatter()->make_help(&root, root.get_name(),
                                                   CLI::AppFormatMode::Normal);
      return root.get_subcommands().empty() && argc > 1 ? 2 : 0;
    }
    if (help_topic == "help") {
      std::cout << "Usage: flapkit help [COMMAND]\n\nShows the commands of flapkit, or the flags "
                   "of COMMAND with what each accepts and its default.\n";
      return 0;
    }
    auto it = commands.find(help_topic);
    if (it == commands.end()) {
      return Fail(2, "unknown command '" + help_topic + "' (see 'flapkit help')");
    }
    std::cout << it->second.app->help(root.get_name());
    return 0;
  }

  CLI::App* sub = root.get_subcommands().front();
  const std::string name = sub->get_name();
  const CLI::Option* json_flag = sub->get_option_no_throw("--json");
  const bool json = json_flag != nullptr && json_flag->count() > 0;
  try {
    CheckNoEmptyValues(*sub);
    // No output is left behind by a command that fails (docs/reliability.md, "Output rules").
    sysid::OutputTransaction outputs;
    const int code = commands.at(name).run();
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

}  // namespace flapkit
