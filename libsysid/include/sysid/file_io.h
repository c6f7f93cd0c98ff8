// Small file helpers used by the readers and writers: whole-file reads with clear errors and
// atomic writes (temporary file in the same folder + rename), so that on error no output file
// is created or changed (contract: "Output files are written atomically").
#ifndef SYSID_FILE_IO_H_
#define SYSID_FILE_IO_H_

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace sysid {

/// Reads a whole file. Throws InputError("cannot read ...") when it cannot.
std::string ReadFile(const std::string& path);

/// A whole file, read-only, memory-mapped when it is a regular file (no copy and no zero-fill:
/// a 7 MB record maps in well under a millisecond, where reading it into a string costs ~40 ms
/// of page faults and copying), read into memory otherwise (pipes). Throws like ReadFile.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view view() const { return view_; }

 private:
  void* map_ = nullptr;
  size_t map_size_ = 0;
  std::string buffer_;
  std::string_view view_;
};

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
