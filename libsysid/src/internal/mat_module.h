// The entry points of libflapkit_mat.so (libsysid/module/mat_module.cc), the MAT-file reader and
// writer that sysid/mat_file.h loads on first use (internal/module_loader.h). Built with the
// same compiler and flags as libsysid, so the table uses libsysid's header-only types; errors
// come back as values (no exception crosses the module's boundary).
#ifndef SYSID_INTERNAL_MAT_MODULE_H_
#define SYSID_INTERNAL_MAT_MODULE_H_

#include <string>

#include "sysid/csv.h"
#include "sysid/mat_file.h"
#include "sysid/state_space.h"

namespace sysid::internal {

/// What went wrong in the module: kNone, an InputError (file, line, column, message), a
/// std::runtime_error (message), or std::bad_alloc.
struct MatStatus {
  enum Kind { kNone, kInput, kRuntime, kNoMemory } kind = kNone;
  std::string file;
  long line = 0, column = 0;
  std::string message;
};

struct MatModule {
  int abi;  ///< kMatModuleAbi of the module's build
  /// ReadIoMat's work (options already validated).
  void (*read_io)(const std::string& path, const MatOptions& options, IoRecord* record,
                  MatStatus* status);
  /// WriteStateSpaceMat's work.
  void (*write_state_space)(const StateSpace& sys, const std::string& path, MatStatus* status);
};

/// Changes whenever MatModule or the types it passes change.
constexpr int kMatModuleAbi = 1;
constexpr const char* kMatModuleFile = "libflapkit_mat.so";
constexpr const char* kMatModuleEntry = "flapkit_mat_module_v1";

}  // namespace sysid::internal

/// The module's one exported symbol.
extern "C" const sysid::internal::MatModule* flapkit_mat_module_v1();

#endif  // SYSID_INTERNAL_MAT_MODULE_H_
