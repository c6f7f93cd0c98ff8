// The program's error types, which map to the contract's exit codes (docs/cli.md: 0 ok,
// 1 numerical failure, 2 usage/input), and the longest message line. Every command's error
// leaves its typed run as one of these (or as the libraries' sysid::InputError, sysid::OutputError
// and std::invalid_argument); app.cc turns it into the one-line error and the exit code.
#ifndef FLAPKIT_ERRORS_H_
#define FLAPKIT_ERRORS_H_

#include <cstddef>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>

namespace flapkit {

/// Longest error or warning line, in characters after escaping (docs/reliability.md): longer
/// messages are cut with "...".
inline constexpr std::size_t kMaxMessageChars = 2000;

/// Bad usage or bad input: exit 2. The message is the part after "flapkit: error: ".
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A numerical failure the user cannot fix by changing the input format: exit 1.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A failure (exit `code`: 1 numerical, 2 usage) that also has results to show: with --json,
/// the error object on stdout carries `details`' keys beside "error" (tune: the best design
/// found). The message is the part after "flapkit: error: ".
class DetailedError : public std::runtime_error {
 public:
  DetailedError(int code, const std::string& message, nlohmann::json details)
      : std::runtime_error(message), code_(code), details_(std::move(details)) {}
  int code() const { return code_; }
  const nlohmann::json& details() const { return details_; }

 private:
  int code_;
  nlohmann::json details_;
};

}  // namespace flapkit

#endif  // FLAPKIT_ERRORS_H_
