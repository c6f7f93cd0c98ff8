#include "flapkit/common.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <cmath>

namespace flapkit {

namespace {
std::vector<std::pair<int, CommandFactory>>& Registry() {
  static std::vector<std::pair<int, CommandFactory>> registry;
  return registry;
}
}  // namespace

bool RegisterCommand(int order, CommandFactory factory) {
  Registry().emplace_back(order, factory);
  return true;
}

std::vector<CommandFactory> RegisteredCommands() {
  auto entries = Registry();
  std::stable_sort(entries.begin(), entries.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<CommandFactory> out;
  for (const auto& e : entries) out.push_back(e.second);
  return out;
}

void Warn(const std::string& message) { std::cerr << "flapkit: warning: " << message << "\n"; }

void Progress(const std::string& message) {
  if (::isatty(STDERR_FILENO)) std::cerr << "flapkit: " << message << "\n";
}

void PrintJson(const nlohmann::json& j) { std::cout << j.dump(2) << "\n"; }

void CheckWritable(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    throw UsageError(path + ": is a folder; " + flag + " needs a file name");
  }
  fs::path dir = p.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec)) {
    throw UsageError(path + ": folder " + dir.string() + " does not exist (create it first)");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    throw UsageError(path + ": folder " + dir.string() + " is not writable");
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
  } catch (const std::runtime_error& e) {
    throw UsageError(std::string(e.what()) + " (check the folder's permissions and free space)");
  }
}

std::string Shortest(double v) {
  char buf[64];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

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

std::string Fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace flapkit
