// Small file helpers used by the readers and writers: whole-file reads with clear errors and
// atomic writes (temporary file in the same folder + rename), so that on error no output file
// is created or changed (contract: "Output files are written atomically").
#ifndef SYSID_FILE_IO_H_
#define SYSID_FILE_IO_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace sysid {

/// Most bytes a reader takes from one input file (docs/reliability.md, "Reader limits"): 256 MiB,
/// or the environment variable FLAPKIT_MAX_INPUT_BYTES when it is set to a positive integer. A
/// larger file, or a device such as /dev/zero that never ends, is an InputError that names the
/// limit and how to raise it, raised before (regular files) or as soon as (pipes, devices) the
/// limit is passed.
std::size_t MaxInputBytes();

/// The value of the environment variable `name` when it is a positive integer, `fallback`
/// otherwise (the documented limits' way to be raised).
std::size_t EnvLimit(const char* name, std::size_t fallback);

/// Reads a whole file. Throws InputError("cannot read ...") when it cannot, and past
/// MaxInputBytes().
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

/// Where an output named `path` goes (docs/reliability.md, "Output rules"):
///  - a character device or a FIFO (/dev/null, a pipe) is written through, as are /dev/stdout,
///    /dev/stderr and /dev/fd/N (the process's own descriptor, at its offset);
///  - a symbolic link is followed: its final target is replaced and the link kept;
///  - anything else is a regular file (existing or not), replaced atomically;
/// a folder or another special file (socket, block device) is refused with OutputError.
struct OutputTarget {
  bool write_through = false;  // no temporary file, no rename
  int fd = -1;                 // >= 0: write to this descriptor of the process (/dev/stdout)
  std::string file;            // the file to create or replace (links resolved)
};
OutputTarget ResolveOutput(const std::string& path);

/// Writes `contents` to `path` by the output rules above: a regular file through a temporary
/// file FILE.tmp.XXXXXX in its folder and a rename (removed again on error and on SIGINT,
/// SIGTERM and SIGHUP once InstallSignalCleanup ran), keeping an existing file's permissions.
/// Throws OutputError naming the path and the system's reason (a full disk, a folder that is
/// not writable); `path` is then untouched. While an OutputTransaction is open, a regular file is
/// only prepared, and moved into place by the transaction's Commit (write-through outputs are
/// written at once: bytes sent to a device cannot be taken back).
void WriteFileAtomic(const std::string& path, const std::string& contents);

/// The outputs of one command, moved into place together: a command that fails after writing
/// one of its files leaves none of them (contract: no half-written output). Transactions nest
/// (the innermost one receives the writes); the destructor removes what was not committed.
class OutputTransaction {
 public:
  OutputTransaction();
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;
  /// Renames each prepared file into place, in the order they were written. Throws OutputError
  /// when one cannot be.
  void Commit();

  struct Pending {
    OutputTarget target;
    std::string path;      // as the user gave it, for messages
    std::string tmp;  // the prepared temporary file
    int slot = -1;    // signal-cleanup registration of `tmp`
  };

 private:
  friend void WriteFileAtomic(const std::string& path, const std::string& contents);
  std::vector<Pending> pending_;
  OutputTransaction* previous_;
};

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove the files and folders registered
/// with SignalCleanup (async-signal-safe: unlink, and for a folder a getdents64 walk) and then
/// end the process by the same signal. Idempotent.
void InstallSignalCleanup();

/// Registers `path` (a file, or with `tree` a folder and everything in it) for removal if the
/// process is ended by one of those signals while this object lives.
class SignalCleanup {
 public:
  explicit SignalCleanup(const std::string& path, bool tree = false);
  ~SignalCleanup();
  SignalCleanup(const SignalCleanup&) = delete;
  SignalCleanup& operator=(const SignalCleanup&) = delete;
  /// Stops the registration early (the file was renamed into place).
  void Release();

 private:
  int slot_;
};

/// Deepest nesting of arrays and objects ParseJson accepts (the top-level value is level 1).
inline constexpr int kMaxJsonDepth = 64;

/// Parses JSON text; syntax errors become InputError with the line and column of the problem, and
/// so do two checks made while parsing (docs/reliability.md, "Reader limits"): nesting deeper
/// than kMaxJsonDepth, and a key that appears twice in one object (nlohmann would keep the last
/// one silently, as unknown keys would be ignored if they were not rejected).
nlohmann::json ParseJson(const std::string& text, const std::string& source);

/// Dumps JSON with 2-space indentation and round-trip precision for numbers (nlohmann writes the
/// shortest representation that reads back to the same double). Bytes of strings and keys that
/// are not valid UTF-8 (a file name such as "O\xff.json") are written as the text \xNN
/// (sysid::ValidUtf8): such names are stored escaped, not refused.
std::string DumpJson(const nlohmann::json& j);

}  // namespace sysid

#endif  // SYSID_FILE_IO_H_
