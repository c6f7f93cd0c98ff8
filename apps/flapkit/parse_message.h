// The contract's one-line error for a command line that does not parse (docs/cli.md): CLI11's
// own wording ("The following arguments were not expected: ...", "Could not convert: --order =
// auto") never reaches the user. Used by Main (app.cc).
#ifndef FLAPKIT_PARSE_MESSAGE_H_
#define FLAPKIT_PARSE_MESSAGE_H_

#include <CLI/CLI.hpp>
#include <string>

namespace flapkit {

/// The message (after "flapkit: error: ") for CLI11's parse error `e` of the command line under
/// `root`, `sub` being the subcommand it reached (nullptr: none): the flag or word not
/// understood, what an option accepts (from its type and help text), the nearest flag of a
/// typo, and "see 'flapkit help [COMMAND]'".
std::string ParseMessage(const CLI::ParseError& e, const CLI::App& root, const CLI::App* sub);

}  // namespace flapkit

#endif  // FLAPKIT_PARSE_MESSAGE_H_
