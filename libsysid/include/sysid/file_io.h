// Small file helpers used by the readers and writers: whole-file reads with clear errors and
// atomic writes (temporary file in the same folder + rename), so that on error no output file
// is created or changed (contract: "Output files are written atomically").
#ifndef SYSID_FILE_IO_H_
#define SYSID_FILE_IO_H_

#include <string>

#include <nlohmann/json.hpp>

namespace sysid {

/// Reads a whole file. Throws InputError("cannot read ...") when it cannot.
std::string ReadFile(const std::string& path);

/// Writes `contents` to `path` atomically. Throws std::runtime_error naming the path and the
/// system's reason when the folder is not writable or the write fails; `path` is then untouched.
void WriteFileAtomic(const std::string& path, const std::string& contents);

/// Parses JSON text; syntax errors become InputError with the line and column of the problem.
nlohmann::json ParseJson(const std::string& text, const std::string& source);

/// Dumps JSON with 2-space indentation and round-trip precision for numbers (nlohmann writes the
/// shortest representation that reads back to the same double).
std::string DumpJson(const nlohmann::json& j);

}  // namespace sysid

#endif  // SYSID_FILE_IO_H_
