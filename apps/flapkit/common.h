// Shared plumbing for the subcommands: the messages (the libraries' option fields as flags,
// warnings, progress, --json, numbers in messages), the command registry and the rendering of a
// typed run's Outcome. The error types (errors.h), the output rules (output_files.h) and the
// flags' number parsers (number_flags.h) have their own headers, included here for the command
// files. Implemented in common.cc.
#ifndef FLAPKIT_COMMON_H_
#define FLAPKIT_COMMON_H_

#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "flapkit/errors.h"
#include "flapkit/number_flags.h"
#include "flapkit/output_files.h"
#include "flapkit/version.h"  // kVersion, generated from project(VERSION) in CMakeLists.txt

namespace flapkit {

/// A subcommand: its CLI11 node and the function that runs it after parsing.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// A function that adds one subcommand to the root app.
using CommandFactory = Command (*)(CLI::App& root);

/// Each subcommand file registers its factory with a file-scope
///   const bool kRegistered = RegisterCommand(order, "foo", &AddFooCommand);
/// (a rendered command through RegisterRendered, command_flags.h).
/// `order` sorts the commands in `flapkit help` (the pipeline order: identify 10, reduce 20,
/// bode 30, margins 40, ...); `name` is the subcommand's name, as its factory declares it, so
/// that a command line naming one command builds only that one (SoleCommand; the full set is
/// 5,000 allocations, a third of the program's start-up under the sanitizers).
bool RegisterCommand(int order, const char* name, CommandFactory factory);

/// The factory of the command that `argv` runs when it can be known before parsing: argv[1]
/// names a registered command and no later argument is a command name or "help" (where the
/// full set decides how CLI11 reads it). nullptr otherwise: build them all.
CommandFactory SoleCommand(int argc, char** argv);

/// The registered names, sorted by order (tests check each against its factory's).
std::vector<std::string> RegisteredCommandNames();

/// The registered factories, sorted by order.
std::vector<CommandFactory> RegisteredCommands();

/// The libraries' messages name option fields in quotes ('order', 'band_hz'), never flags
/// (docs/architecture.md, "One result shape"): `text` with each field of the program's table
/// (common.cc, kFieldFlags: 'order' -> --order, 'band' -> --band, 'band_hz' -> --band-hz, ...)
/// replaced by its flag. Applied where the program shows a message: Warn, WarningLog::Add and
/// a command's error line (FailRun, app.cc).
std::string FlagText(std::string text);

/// "flapkit: warning: ..." on stderr (the message through FlagText).
void Warn(const std::string& message);

/// Progress line on stderr, only when stderr is a terminal.
void Progress(const std::string& message);

/// Prints one JSON object on stdout (the `--json` contract).
void PrintJson(const nlohmann::json& j);

/// `s` as it may appear in a one-line message: control characters, newlines and bytes that are
/// not UTF-8 as \xNN, cut after 200 characters (sysid/text.h).
std::string Shown(const std::string& s);

/// The shortest decimal that reads back to v (round trip; for numbers in messages: 0.1, not
/// 0.10000000000000001).
std::string Shortest(double v);

/// Formats with %.*g.
std::string Fmt(double v, int digits = 6);

/// The typed runs (simulate.h, analyze.h, lift.h, fly.h, margins.h) return their warnings in
/// their Outcome for the caller to print. A run that fails after some warnings arose prints
/// those with Warn() as the exception leaves it, so that stderr reads as it always did (the
/// warnings, then the error): construct one over the Outcome's warnings at the run's start.
class WarningsOnError {
 public:
  explicit WarningsOnError(const std::vector<std::string>* warnings);
  ~WarningsOnError();
  WarningsOnError(const WarningsOnError&) = delete;
  WarningsOnError& operator=(const WarningsOnError&) = delete;

 private:
  const std::vector<std::string>* warnings_;
  int uncaught_;
};


/// --csv FILE and its alias -o,--out (the result table), both bound to `*path`.
void AddCsvFlags(CLI::App* sub, std::string* path, const std::string& help);

}  // namespace flapkit

#endif  // FLAPKIT_COMMON_H_
