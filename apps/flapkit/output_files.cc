// flapkit/output_files.h: the output rules checked before any work, and the writing of the
// outputs.
#include "flapkit/output_files.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "flapkit/common.h"
#include "sysid/error.h"
#include "sysid/file_io.h"

namespace flapkit {
namespace output_files {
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
  const std::filesystem::path p =
      std::filesystem::weakly_canonical(std::filesystem::absolute(file, ec), ec);
  return "p " + (ec ? file : p.string());
}

}  // namespace
}  // namespace output_files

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
    const std::string id = output_files::FileIdentity(in);
    if (!id.empty()) input_ids.emplace_back(id, in);
  }
  std::vector<std::pair<std::string, size_t>> output_ids;  // (identity, index in outputs)
  for (size_t k = 0; k < outputs.size(); ++k) {
    const auto& [flag, path] = outputs[k];
    if (path.empty()) continue;
    const std::string id = output_files::FileIdentity(path);
    if (id.empty()) continue;
    for (const auto& [in_id, in] : input_ids) {
      if (in_id == id) {
        throw UsageError(flag + " " + Shown(path) + " is the input " + Shown(in) +
                         ": writing it would destroy the input (give another file name)");
      }
    }
    for (const auto& [out_id, j] : output_ids) {
      if (out_id == id) {
        throw UsageError(outputs[j].first + " " + Shown(outputs[j].second) + " and " + flag + " " +
                         Shown(path) + " are the same file (give each output its own name)");
      }
    }
    output_ids.emplace_back(id, k);
  }
}

void CheckDistinct(const std::vector<std::string>& outputs, const std::string& flags) {
  for (size_t a = 0; a < outputs.size(); ++a)
    for (size_t b = a + 1; b < outputs.size(); ++b)
      if (outputs[a] == outputs[b]) {
        throw UsageError(outputs[a] + " is given for two outputs (" + flags +
                         "): give each its own file");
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

void WriteOutput(const std::string& path, const std::string& contents) {
  try {
    sysid::WriteFileAtomic(path, contents);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());  // sysid::OutputError: it names the reason and the fix
  }
}

void WriteOutputs(const std::vector<std::pair<std::string, std::string>>& files,
                  std::vector<std::string>* written) {
  for (const auto& [name, text] : files) {
    WriteOutput(name, text);
    written->push_back(name);
  }
}

}  // namespace flapkit
