// Helpers shared by the tests: reference systems, deterministic signals, response comparisons.
#ifndef FLAPKIT_TESTS_UTIL_TEST_UTIL_H_
#define FLAPKIT_TESTS_UTIL_TEST_UTIL_H_

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "sysid/state_space.h"

namespace flapkit_test {

/// Repository root (for data/ files) and the flapkit binary under test.
std::string SourcePath(const std::string& relative);
std::string FlapkitBinary();

/// The seed paper's identified 4th-order plant (Appendix of [PerezArancibia2011], matrices as
/// printed to 4 decimals; the same numbers as data/reference/appendix_plant_4th_order.json),
/// sampled at 10 kHz.
sysid::StateSpace AppendixPlant();

/// Gaussian white noise, standard deviation `std`, from a fixed-seed std::mt19937_64.
Eigen::VectorXd WhiteNoise(long n, double std, uint64_t seed);

/// max over a log grid of `points` frequencies in [lo_hz, hi_hz] of |G(f) - H(f)| / |H(f)|.
double MaxRelativeResponseError(const sysid::StateSpace& G, const sysid::StateSpace& H,
                                double lo_hz, double hi_hz, int points = 400);

/// A temporary folder, removed with its contents on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// Writes a text file (test fixtures).
void WriteText(const std::string& path, const std::string& text);

/// Runs a shell command; returns its exit status and captures stdout and stderr.
struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
CommandResult Run(const std::string& command);

/// Checks the contract's error form: exit `code`, nothing on stdout, exactly one line on stderr
/// that starts with "flapkit: error: " and contains `needle`.
void ExpectOneLineError(const CommandResult& r, int code, const std::string& needle);

/// Names of the files in a folder (sorted).
std::vector<std::string> ListFolder(const std::string& path);

}  // namespace flapkit_test

#endif  // FLAPKIT_TESTS_UTIL_TEST_UTIL_H_
