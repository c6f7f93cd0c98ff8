#include "flapkit/plot.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>
#include <unistd.h>

#include "flapkit/plot_module.h"
#include "internal/module_loader.h"
#include "sysid/error.h"
#include "sysid/file_io.h"

namespace flapkit::plot {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

Format FormatOf(const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  if (ext == ".svg") return Format::kSvg;
  if (ext == ".png") return Format::kPng;
  throw std::invalid_argument("plot file '" + path + "' must end in .svg or .png (" +
                              (ext.empty() ? std::string("no extension") : "not " + ext) + ")");
}

std::string BandColor() {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", kBandTint.r, kBandTint.g, kBandTint.b);
  return buf;
}

double PhaseTick(double lo, double hi) {
  double step = 90.0;
  while ((hi - lo) / step > 8.0) step *= 2.0;
  return step;
}

std::string PaletteColor(int index) {
  const Rgb c = kPalette[std::clamp(index, 0, 9)];
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
  return buf;
}

void Render(const Figure& figure, const std::string& path) {
  const Format format = FormatOf(path);
  if (figure.panels.empty()) throw std::invalid_argument("plot '" + path + "' has no panels");
  namespace fs = std::filesystem;
  // PLplot draws into a file of its own; its bytes then go out by the output rules
  // (sysid::WriteFileAtomic: a symlink's target replaced, a FIFO written through). The drawing
  // file sits next to a regular target (same file system, like the final temporary) or in the
  // temporary folder for a write-through one.
  const sysid::OutputTarget out = sysid::ResolveOutput(path);
  const fs::path target(out.file);
  fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (out.write_through) {
    const char* tmpdir = std::getenv("TMPDIR");
    folder = tmpdir != nullptr && *tmpdir != '\0' ? fs::path(tmpdir) : fs::path("/tmp");
  }
  const fs::path tmp =
      folder / ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()) +
                target.extension().string());
  const sysid::SignalCleanup cleanup(tmp.string());

  std::string why;
  using Entry = const PlotModule* (*)();
  void* symbol = sysid::internal::ModuleSymbol(kPlotModuleFile, kPlotModuleEntry, &why);
  const PlotModule* module = symbol ? reinterpret_cast<Entry>(symbol)() : nullptr;
  if (symbol != nullptr && (module == nullptr || module->abi != kPlotModuleAbi)) {
    why = std::string(kPlotModuleFile) + " is from another version of flapkit";
    module = nullptr;
  }
  if (module == nullptr) {
    throw sysid::OutputError("cannot write '" + path + "': plots need the module " + why +
                             " (reinstall flapkit, or build the CMake target flapkit_plot)");
  }
  std::string plplot_error;
  module->draw(figure, format, tmp.string(), &plplot_error);
  std::error_code ec;
  if (!plplot_error.empty()) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot draw '" + path + "': PLplot: " + plplot_error);
  }
  if (!fs::exists(tmp, ec) || fs::file_size(tmp, ec) == 0) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write '" + path + "': PLplot produced no output");
  }
  std::string bytes;
  try {
    bytes = sysid::ReadFile(tmp.string());
  } catch (const std::exception& e) {
    fs::remove(tmp, ec);
    throw std::runtime_error("cannot write '" + path + "': " + e.what());
  }
  fs::remove(tmp, ec);
  sysid::WriteFileAtomic(path, bytes);
}

}  // namespace flapkit::plot
