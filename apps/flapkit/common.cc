#include "flapkit/common.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string>
#include <utility>

#include "internal/number_format.h"
#include "sysid/error.h"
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

void CheckWritable(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  if (path.empty()) throw UsageError(flag + " is empty: give a file name");
  std::error_code ec;
  if (fs::is_directory(fs::path(path), ec)) {
    throw UsageError(Shown(path) + ": is a folder; " + flag + " needs a file name");
  }
  sysid::OutputTarget target;
  try {
    target = sysid::ResolveOutput(path);
  } catch (const sysid::OutputError& e) {
    throw UsageError(flag + " " + e.what());
  }
  if (target.write_through) return;
  fs::path dir = fs::path(target.file).parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec)) {
    throw UsageError(Shown(path) + ": folder " + Shown(dir.string()) +
                     " does not exist (create it first)");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    throw UsageError(Shown(path) + ": folder " + Shown(dir.string()) + " is not writable");
  }
}

namespace {

// Which file `path` names: "i DEV INO" when it exists, "p PATH" (absolute, links resolved) when
// it does not, "" for a character device (exempt from the rules).
std::string FileIdentity(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISCHR(st.st_mode)) return "";
    return "i " + std::to_string(st.st_dev) + " " + std::to_string(st.st_ino);
  }
  std::string file = path;
  try {
    file = sysid::ResolveOutput(path).file;
  } catch (const sysid::OutputError&) {
  }
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(file, ec), ec);
  return "p " + (ec ? file : p.string());
}

}  // namespace

std::vector<std::string> SparseInputs(const std::string& prefix) {
  std::vector<std::string> files;
  for (const char* m : {"E", "A", "B", "C", "D"}) files.push_back(prefix + "_" + m + ".mtx");
  return files;
}

void CheckOutputs(const std::vector<std::string>& inputs,
                  const std::vector<std::pair<std::string, std::string>>& outputs) {
  std::vector<std::pair<std::string, std::string>> input_ids;  // (identity, path)
  for (const std::string& in : inputs) {
    if (in.empty() || in == "-") continue;
    const std::string id = FileIdentity(in);
    if (!id.empty()) input_ids.emplace_back(id, in);
  }
  std::vector<std::pair<std::string, size_t>> output_ids;  // (identity, index in outputs)
  for (size_t k = 0; k < outputs.size(); ++k) {
    const auto& [flag, path] = outputs[k];
    if (path.empty()) continue;
    const std::string id = FileIdentity(path);
    if (id.empty()) continue;
    for (const auto& [in_id, in] : input_ids) {
      if (in_id == id) {
        throw UsageError(flag + " " + Shown(path) + " is the input " + Shown(in) +
                         ": writing it would destroy the input (give another file name)");
      }
    }
    for (const auto& [out_id, j] : output_ids) {
      if (out_id == id) {
        throw UsageError(outputs[j].first + " " + Shown(outputs[j].second) + " and " + flag +
                         " " + Shown(path) + " are the same file (give each output its own name)");
      }
    }
    output_ids.emplace_back(id, k);
  }
}

void CheckPlotPath(const std::string& path, const std::string& flag) {
  try {
    plot::FormatOf(path);
  } catch (const std::invalid_argument& e) {
    throw UsageError(flag + ": " + e.what() + "; give e.g. " + flag + " FILE.svg or " + flag +
                     " FILE.png");
  }
  CheckWritable(path, flag);
}

std::string PlotExtension(const std::string& format, const std::string& flag) {
  if (format == "svg") return ".svg";
  if (format == "png") return ".png";
  throw UsageError(flag + " is '" + format + "': choose svg or png");
}

void RenderPlot(const plot::Figure& figure, const std::string& path) {
  try {
    plot::Render(figure, path);
  } catch (const std::invalid_argument& e) {
    throw NumericalError(std::string("plot: ") + e.what());
  } catch (const sysid::OutputError& e) {
    throw UsageError(e.what());  // it names the reason and the fix
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string(e.what()) + " (check the folder's permissions and free space)");
  }
}

std::string Shortest(double v) { return sysid::internal::FormatShortest(v); }

double ParseULimit(const std::string& text, const std::string& flag) {
  if (text == "none") return std::numeric_limits<double>::infinity();
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ec != std::errc() || r.ptr != text.data() + text.size() ||
      !std::isfinite(v) || !(v > 0)) {
    throw UsageError(flag + " is '" + text + "': give a limit > 0, or none (no limit)");
  }
  return v;
}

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

std::vector<double> ParseNumbers(
    const std::string& s, char separator,
    const std::function<std::string(const std::string&)>& not_a_number) {
  std::vector<double> out;
  size_t pos = 0;
  while (true) {
    const size_t end = s.find(separator, pos);
    const std::string part =
        s.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    double v = 0;
    const auto r = std::from_chars(part.data(), part.data() + part.size(), v);
    if (part.empty() || r.ec != std::errc() || r.ptr != part.data() + part.size() ||
        !std::isfinite(v)) {
      throw UsageError(not_a_number(part));
    }
    out.push_back(v);
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  return out;
}

void CheckDistinct(const std::vector<std::string>& outputs, const std::string& flags) {
  for (size_t a = 0; a < outputs.size(); ++a)
    for (size_t b = a + 1; b < outputs.size(); ++b)
      if (outputs[a] == outputs[b]) {
        throw UsageError(outputs[a] + " is given for two outputs (" + flags +
                         "): give each its own file");
      }
}

std::vector<double> SplitNumbers(const std::string& s, size_t min, size_t max,
                                 const std::string& what) {
  const std::vector<double> out = ParseNumbers(s, ':', [&](const std::string& part) {
    return what + ": \"" + s + "\" has \"" + part + "\", which is not a number";
  });
  if (out.size() < min || out.size() > max) throw UsageError(what + ": \"" + s + "\"");
  return out;
}

void WriteOutputs(const std::vector<std::pair<std::string, std::string>>& files,
                  std::vector<std::string>* written) {
  for (const auto& [name, text] : files) {
    try {
      sysid::WriteFileAtomic(name, text);
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
    }
    written->push_back(name);
  }
}

void AddCsvFlags(CLI::App* sub, std::string* path, const std::string& help) {
  sub->add_option("--csv", *path, help);
  sub->add_option("-o,--out", *path, "Alias of --csv (the result table)");
}

}  // namespace flapkit
