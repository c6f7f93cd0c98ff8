// Error types shared by libsysid and everything built on it.
//
// Caller mistakes (wrong dimensions, NaN, invalid options) throw std::invalid_argument with a
// message naming the argument, the value and the fix. Malformed input files throw InputError, a
// std::invalid_argument that also carries where in the file the problem is, so the app can print
// the contract's one-line form `FILE:LINE:COLUMN: what is wrong (what to do)`.
#ifndef SYSID_ERROR_H_
#define SYSID_ERROR_H_

#include <stdexcept>
#include <string>

namespace sysid {

/// A problem in an input file. `line` and `column` are 1-based; 0 means "not applicable".
class InputError : public std::invalid_argument {
 public:
  InputError(std::string file, long line, long column, const std::string& what)
      : std::invalid_argument(Format(file, line, column, what)),
        file_(std::move(file)),
        line_(line),
        column_(column) {}

  const std::string& file() const { return file_; }
  long line() const { return line_; }
  long column() const { return column_; }

  static std::string Format(const std::string& file, long line, long column,
                            const std::string& what) {
    std::string s = file;
    if (line > 0) s += ":" + std::to_string(line);
    if (line > 0 && column > 0) s += ":" + std::to_string(column);
    if (!s.empty()) s += ": ";
    return s + what;
  }

 private:
  std::string file_;
  long line_;
  long column_;
};

/// An output that cannot be written: a folder or special file given as an output, a folder that
/// is not writable, a full disk. Exit 2 in every command, like bad usage (docs/cli.md, "Exit
/// codes"): the fix is a different place or free space, not a different algorithm.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace sysid

#endif  // SYSID_ERROR_H_
