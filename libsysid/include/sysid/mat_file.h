// MATLAB/Octave MAT files (issue 19, docs/cli.md "MAT files"), through matio (Debian
// libmatio-dev, built with HDF5, so that v7.3 files are read as well as v4/v5/v7):
//  - ReadIoMat: an input/output record from two real numeric vectors of one length, the sample
//    rate from `fs_hz` or a time vector (uniform to 1e-6 relative, as for CSV records);
//  - WriteStateSpaceMat: a model as the variables A, B, C, D, Ts (double) and provenance (a
//    struct: numbers as doubles, strings as char, anything else as its JSON text), so that
//    `load model.mat; sys = ss(A, B, C, D, Ts)` works in MATLAB and Octave. Written as a v5 file
//    (what every MATLAB since 5 and Octave read), atomically.
// Any problem of the file (missing, not a MAT file, truncated, no such variable, a variable of
// the wrong class, shape or complexity) throws InputError naming the file and the variable.
#ifndef SYSID_MAT_FILE_H_
#define SYSID_MAT_FILE_H_

#include <string>

#include "sysid/csv.h"
#include "sysid/state_space.h"

namespace sysid {

struct MatOptions {
  std::string input_var = "u";   ///< name of the input vector
  std::string output_var = "y";  ///< name of the output vector
  /// Name of a time vector; empty: `t` or `time` when the file has one and fs_hz is 0.
  std::string time_var;
  double fs_hz = 0.0;            ///< > 0: the sample rate (no time vector is read)
  double time_tolerance = 1e-6;  ///< relative tolerance on the time vector's spacing

  /// Empty when valid, else what is wrong (fs_hz negative or not finite, both fs_hz and
  /// time_var given, an empty variable name).
  std::string Validate() const;
};

/// True when `path` ends in ".mat" (any case): the commands read and write MAT files then.
bool IsMatPath(const std::string& path);

/// Reads a record from a MAT file. IoRecord::header holds the variable names read.
IoRecord ReadIoMat(const std::string& path, const MatOptions& options = {});

/// Writes A, B, C, D, Ts and provenance to a v5 MAT file, atomically (temporary file in the
/// same folder + rename). Throws std::runtime_error naming the path when it cannot.
void WriteStateSpaceMat(const StateSpace& sys, const std::string& path);

/// Writes `sys` as flapkit.statespace/1 JSON, or as a MAT file when IsMatPath(path).
void WriteModel(const StateSpace& sys, const std::string& path);

}  // namespace sysid

#endif  // SYSID_MAT_FILE_H_
