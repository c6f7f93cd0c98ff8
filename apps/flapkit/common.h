// Shared plumbing for the subcommands: the registry, output helpers and the error types that
// map to the contract's exit codes (docs/cli.md: 0 ok, 1 numerical failure, 2 usage/input).
#ifndef FLAPKIT_COMMON_H_
#define FLAPKIT_COMMON_H_

#include <CLI/CLI.hpp>
#include <cstddef>
#include <functional>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "flapkit/plot.h"
#include "flapkit/version.h"  // kVersion, generated from project(VERSION) in CMakeLists.txt

namespace flapkit {

/// Longest error or warning line, in characters after escaping (docs/reliability.md): longer
/// messages are cut with "...".
inline constexpr std::size_t kMaxMessageChars = 2000;

/// Bad usage or bad input: exit 2. The message is the part after "flapkit: error: ".
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A numerical failure the user cannot fix by changing the input format: exit 1.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A failure (exit `code`: 1 numerical, 2 usage) that also has results to show: with --json,
/// the error object on stdout carries `details`' keys beside "error" (tune: the best design
/// found). The message is the part after "flapkit: error: ".
class DetailedError : public std::runtime_error {
 public:
  DetailedError(int code, const std::string& message, nlohmann::json details)
      : std::runtime_error(message), code_(code), details_(std::move(details)) {}
  int code() const { return code_; }
  const nlohmann::json& details() const { return details_; }

 private:
  int code_;
  nlohmann::json details_;
};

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

/// Throws UsageError unless `path` can be an output by the output rules (docs/reliability.md:
/// not empty, not a folder or special file; a regular file's folder, a symbolic link's target's
/// folder, exists and is writable), so that commands fail before doing their work, not after.
void CheckWritable(const std::string& path, const std::string& flag);

/// The output rules across a command's files, checked before any work: UsageError when an output
/// is one of the `inputs` (the same file by device and inode, so hard links, symbolic links and
/// "../" spellings are caught) or two outputs name one file. `outputs` are (flag, path) pairs;
/// empty paths (flags not given) are skipped. Character devices (/dev/null, /dev/stdout on a
/// terminal) are exempt: writing one destroys nothing.
void CheckOutputs(const std::vector<std::string>& inputs,
                  const std::vector<std::pair<std::string, std::string>>& outputs);

/// The files of a Matrix Market descriptor PREFIX (PREFIX_{E,A,B,C,D}.mtx), for CheckOutputs.
std::vector<std::string> SparseInputs(const std::string& prefix);

/// `s` as it may appear in a one-line message: control characters, newlines and bytes that are
/// not UTF-8 as \xNN, cut after 200 characters (sysid/text.h).
std::string Shown(const std::string& s);

/// The check of a --plot FILE before any work: UsageError unless the name ends in .svg or .png
/// (the format follows the extension) and its folder exists and is writable.
void CheckPlotPath(const std::string& path, const std::string& flag);

/// --plot-format: "svg" or "png" -> ".svg" or ".png"; UsageError naming `flag` otherwise.
std::string PlotExtension(const std::string& format, const std::string& flag);

/// Draws a figure (plot.h) to `path`: std::runtime_error from the plotting library or the file
/// system becomes UsageError (the usual cause is the output folder), a bad figure NumericalError.
void RenderPlot(const plot::Figure& figure, const std::string& path);

/// The shortest decimal that reads back to v (round trip; for numbers in messages: 0.1, not
/// 0.10000000000000001).
std::string Shortest(double v);

/// --u-limit U|none: a positive number, or "none" (no input limit: +infinity). UsageError
/// naming `flag` otherwise.
double ParseULimit(const std::string& text, const std::string& flag);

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

/// `s` split at `separator` into numbers, each finite and the whole of its part
/// (std::from_chars); UsageError(not_a_number(part)) for the first part that is not one.
std::vector<double> ParseNumbers(
    const std::string& s, char separator,
    const std::function<std::string(const std::string&)>& not_a_number);

/// UsageError "PATH is given for two outputs (FLAGS): give each its own file" for the first
/// path of `outputs` that stands twice in it (as given; CheckOutputs compares the files).
void CheckDistinct(const std::vector<std::string>& outputs, const std::string& flags);

/// "a:b[:c]" -> the numbers, between `min` and `max` of them, each finite; UsageError otherwise,
/// starting with `what` (the flag and its expected form, e.g. "--path expects HEIGHT_M:SECONDS").
std::vector<double> SplitNumbers(const std::string& s, size_t min, size_t max,
                                 const std::string& what);

/// Writes each (path, contents) of `files` in order (sysid::WriteFileAtomic), appending each path
/// to `*written` once it is in place; the file system's error (sysid::OutputError, which names
/// the reason and the fix) becomes UsageError.
void WriteOutputs(const std::vector<std::pair<std::string, std::string>>& files,
                  std::vector<std::string>* written);

/// --csv FILE and its alias -o,--out (the result table), both bound to `*path`.
void AddCsvFlags(CLI::App* sub, std::string* path, const std::string& help);

}  // namespace flapkit

#endif  // FLAPKIT_COMMON_H_
