// Optional parts of flapkit loaded on first use (issue 15, item 8): the MAT-file reader/writer
// (libflapkit_mat.so: matio, with HDF5 and curl) and the plot renderer (libflapkit_plot.so:
// PLplot, with Cairo, Pango and fontconfig). The program and the libraries link neither, so
// that a command that needs no plot and no MAT file does not load the ~50 shared libraries they
// bring (docs/identification.md, "Start-up"). Each module exports one C function that returns
// its table of entry points; a module is built with the same compiler and flags as the program
// (CMake builds both), so the table may use C++ types.
//
// Where a module is looked for, in this order, from each of two folders: the folder of the
// running program (/proc/self/exe) and, when this code is in a shared library, that library's
// folder:
//   FOLDER/                        the build tree (build/bin/ holds the program and the modules)
//   FOLDER/<bin-to-modules>/       the install layout seen from bin/ (lib/<arch>/flapkit/)
//   FOLDER/flapkit/                the install layout seen from the shared library's lib/<arch>/
#ifndef SYSID_INTERNAL_MODULE_LOADER_H_
#define SYSID_INTERNAL_MODULE_LOADER_H_

#include <string>

namespace sysid::internal {

/// The address of `symbol` in the module `file` (e.g. "libflapkit_mat.so"), loaded once (later
/// calls return the same address). nullptr when the module is not found or cannot be loaded,
/// and then *error says which folders were searched or what dlopen reported.
void* ModuleSymbol(const std::string& file, const char* symbol, std::string* error);

/// The folders ModuleSymbol searches, in order (for messages and tests).
std::string ModuleSearchPath();

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_MODULE_LOADER_H_
