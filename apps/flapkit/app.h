// The flapkit command-line application: subcommand registry and the error/exit-code contract.
#ifndef FLAPKIT_APP_H_
#define FLAPKIT_APP_H_

#include <string>
#include <vector>

namespace flapkit {

/// Runs the command line; returns the process exit code (0 ok, 1 numerical failure, 2 usage or
/// input error). Never throws.
int Main(int argc, char** argv);

}  // namespace flapkit

#endif  // FLAPKIT_APP_H_
