#include "sysid/mat_file.h"

#include <cctype>
#include <cmath>
#include <new>
#include <stdexcept>

#include "internal/mat_module.h"
#include "internal/module_loader.h"
#include "sysid/error.h"

// The reading and writing itself is in libflapkit_mat.so (libsysid/module/mat_module.cc, matio),
// loaded on the first MAT file (internal/module_loader.h).

namespace sysid {

namespace {

// The module's table, or nullptr with *error saying why not (not found, another version).
const internal::MatModule* Module(std::string* error) {
  using Entry = const internal::MatModule* (*)();
  void* symbol = internal::ModuleSymbol(internal::kMatModuleFile, internal::kMatModuleEntry, error);
  if (symbol == nullptr) return nullptr;
  const internal::MatModule* m = reinterpret_cast<Entry>(symbol)();
  if (m == nullptr || m->abi != internal::kMatModuleAbi) {
    *error = std::string(internal::kMatModuleFile) + " is from another version of flapkit";
    return nullptr;
  }
  return m;
}

std::string MissingAdvice(const std::string& why, const std::string& instead) {
  return "MAT files need the module " + why +
         " (reinstall flapkit, or build the CMake target flapkit_mat; or " + instead + ")";
}

void Rethrow(const internal::MatStatus& s) {
  switch (s.kind) {
    case internal::MatStatus::kNone: return;
    case internal::MatStatus::kInput: throw InputError(s.file, s.line, s.column, s.message);
    case internal::MatStatus::kNoMemory: throw std::bad_alloc();
    case internal::MatStatus::kRuntime: throw std::runtime_error(s.message);
  }
}

}  // namespace

std::string MatOptions::Validate() const {
  if (!std::isfinite(fs_hz) || fs_hz < 0) return "'fs_hz' must be a positive number of Hz";
  if (fs_hz > 0 && !time_var.empty()) return "give either 'fs_hz' or 'time_var', not both";
  if (input_var.empty() || output_var.empty()) return "the variable names must not be empty";
  return "";
}

bool IsMatPath(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext == ".mat";
}

IoRecord ReadIoMat(const std::string& path, const MatOptions& options) {
  if (const std::string err = options.Validate(); !err.empty()) throw std::invalid_argument(err);
  std::string why;
  const internal::MatModule* m = Module(&why);
  if (m == nullptr) {
    throw InputError(path, 0, 0, "cannot read: " + MissingAdvice(why, "give a CSV record"));
  }
  IoRecord record;
  internal::MatStatus status;
  m->read_io(path, options, &record, &status);
  Rethrow(status);
  return record;
}

void WriteStateSpaceMat(const StateSpace& sys, const std::string& path) {
  std::string why;
  const internal::MatModule* m = Module(&why);
  if (m == nullptr) {
    throw OutputError("cannot write " + path + ": " + MissingAdvice(why, "write a .json model"));
  }
  internal::MatStatus status;
  m->write_state_space(sys, path, &status);
  Rethrow(status);
}

void WriteModel(const StateSpace& sys, const std::string& path) {
  if (IsMatPath(path)) {
    WriteStateSpaceMat(sys, path);
  } else {
    WriteStateSpace(sys, path);
  }
}

}  // namespace sysid
