// flapkit/common.h: the command registry (each command file registers its factory at start-up;
// Main in app.cc builds the commands from it, only the one a command line names where that is
// known before parsing) and the messages: the libraries' option fields as the program's flags
// (FlagText), the warning and progress lines, --json's printing, the numbers in messages, and
// the warnings of a run that fails. The output rules are output_files.cc.
#include "flapkit/common.h"

#include <unistd.h>

#include <algorithm>
#include <exception>
#include <iostream>
#include <string>
#include <utility>

#include "internal/number_format.h"
#include "sysid/file_io.h"
#include "sysid/text.h"

namespace flapkit {

namespace {
struct Registration {
  int order;
  std::string name;
  CommandFactory factory;
};
std::vector<Registration>& Registry() {
  static std::vector<Registration> registry;
  return registry;
}
std::vector<Registration> Sorted() {
  auto entries = Registry();
  std::stable_sort(entries.begin(), entries.end(),
                   [](const auto& a, const auto& b) { return a.order < b.order; });
  return entries;
}
}  // namespace

bool RegisterCommand(int order, const char* name, CommandFactory factory) {
  Registry().push_back({order, name, factory});
  return true;
}

std::vector<CommandFactory> RegisteredCommands() {
  std::vector<CommandFactory> out;
  for (const Registration& e : Sorted()) out.push_back(e.factory);
  return out;
}

std::vector<std::string> RegisteredCommandNames() {
  std::vector<std::string> out;
  for (const Registration& e : Sorted()) out.push_back(e.name);
  return out;
}

CommandFactory SoleCommand(int argc, char** argv) {
  if (argc < 2) return nullptr;
  CommandFactory found = nullptr;
  for (const Registration& e : Registry()) {
    if (e.name == argv[1]) found = e.factory;
  }
  if (found == nullptr) return nullptr;
  for (int k = 2; k < argc; ++k) {
    if (std::string(argv[k]) == "help") return nullptr;
    for (const Registration& e : Registry()) {
      if (e.name == argv[k]) return nullptr;
    }
  }
  return found;
}

namespace common {
namespace {

// The one map from the libraries' option fields to the program's flags (issue 17, item 6).
constexpr std::pair<const char*, const char*> kFieldFlags[] = {
    {"'order'", "--order"},                      // sysid::ReduceOptions, SparseReduceOptions,
                                                 // SubspaceOptions
    {"'band'", "--band"},                        // ReduceOptions::band_lo_hz:band_hi_hz
    {"'horizon'", "--horizon"},                  // SubspaceOptions
    {"'tolerance'", "--tolerance"},              // SparseReduceOptions
    {"'max_iterations'", "--max-iterations"},    // SparseReduceOptions
    {"'shifts'", "--shifts"},                    // SparseReduceOptions
    {"'band_hz'", "--band-hz"},                  // afc::AnalyzeOptions, TuneOptions
    {"'max_harmonics'", "--max-harmonics"},      // afc::AnalyzeOptions
    {"'max_evaluations'", "--max-evaluations"},  // afc::TuneOptions
    {"'max_notch_db'", "--max-notch-db"},        // afc::TuneOptions
    {"'na'", "--na"},                            // sysid::ArxOptions
    {"'nb'", "--nb"},                            // ArxOptions
    {"'nk'", "--nk"},                            // ArxOptions
    {"'stabilize' off", "--allow-unstable"},     // ArxOptions, SubspaceOptions (stabilize = false)
    {"'fs_hz'", "--fs"},                         // sysid::CsvOptions, MatOptions
    {"'time_column'", "--time"},                 // CsvOptions
    {"'time_var'", "--time-var"},                // MatOptions
    {"'input_var'", "--input-var"},              // MatOptions
    {"'output_var'", "--output-var"},            // MatOptions
    {"'ReduceSparse'", "reduce --mtx"},          // sysid::ReduceSparse (ReadStateSpace's hint)
};

}  // namespace
}  // namespace common

std::string FlagText(std::string text) {
  for (const auto& [field, flag] : common::kFieldFlags) {
    const size_t n = std::char_traits<char>::length(field);
    for (size_t at = text.find(field); at != std::string::npos; at = text.find(field, at)) {
      text.replace(at, n, flag);
      at += std::char_traits<char>::length(flag);
    }
  }
  return text;
}

void Warn(const std::string& message) {
  std::cerr << "flapkit: warning: " << sysid::Printable(FlagText(message), kMaxMessageChars)
            << "\n";
}

void Progress(const std::string& message) {
  if (::isatty(STDERR_FILENO)) std::cerr << "flapkit: " << message << "\n";
}

void PrintJson(const nlohmann::json& j) { std::cout << sysid::DumpJson(j); }

std::string Shown(const std::string& s) { return sysid::Printable(s, 200); }

std::string Shortest(double v) { return sysid::internal::FormatShortest(v); }

std::string Fmt(double v, int digits) { return sysid::internal::FormatG(v, digits); }

WarningsOnError::WarningsOnError(const std::vector<std::string>* warnings)
    : warnings_(warnings), uncaught_(std::uncaught_exceptions()) {}

WarningsOnError::~WarningsOnError() {
  if (std::uncaught_exceptions() <= uncaught_) return;  // the run returned: the caller prints
  try {
    for (const std::string& w : *warnings_) Warn(w);
  } catch (...) {  // stderr failed: the error that is on its way matters more
  }
}

void AddCsvFlags(CLI::App* sub, std::string* path, const std::string& help) {
  sub->add_option("--csv", *path, help);
  sub->add_option("-o,--out", *path, "Alias of --csv (the result table)");
}

}  // namespace flapkit
