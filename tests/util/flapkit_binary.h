// How util/flapkit_binary.cc's RunFlapkit reads a command line (apps_tests only).
#ifndef FLAPKIT_TESTS_UTIL_FLAPKIT_BINARY_H_
#define FLAPKIT_TESTS_UTIL_FLAPKIT_BINARY_H_

#include <optional>
#include <string>
#include <vector>

namespace flapkit_test {

/// The words that `sh -c LINE` would pass to a program, when LINE uses nothing of the shell but
/// blanks, single quotes and backslashes over plain characters (letters, digits, `-_./:,=+@%^`);
/// std::nullopt for anything else (redirections, pipes, `$`, globs, double quotes, `~`, `#`, an
/// unclosed quote), which only the shell can run.
std::optional<std::vector<std::string>> PlainWords(const std::string& line);

}  // namespace flapkit_test

#endif  // FLAPKIT_TESTS_UTIL_FLAPKIT_BINARY_H_
