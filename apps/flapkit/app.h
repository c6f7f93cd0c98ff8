// The flapkit command-line application: subcommand registry and the error/exit-code contract.
#ifndef FLAPKIT_APP_H_
#define FLAPKIT_APP_H_

#include <string>
#include <vector>

namespace flapkit {

/// Runs the command line; returns the process exit code (0 ok, 1 numerical failure, 2 usage or
/// input error). Never throws.
int Main(int argc, char** argv);

/// Runs one command line in this process (`args` without the program name, e.g. {"identify",
/// "data.csv", "--order", "48", "--json"}), with its standard output captured in `*out` (the
/// report runs the pipeline's stages this way and reads their --json). Throws what the command
/// throws (UsageError, sysid::InputError, NumericalError, ...), and UsageError for a command
/// line that does not parse.
void RunInProcess(const std::vector<std::string>& args, std::string* out);

}  // namespace flapkit

#endif  // FLAPKIT_APP_H_
