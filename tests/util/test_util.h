// Helpers shared by the tests: reference systems, deterministic signals, response comparisons.
#ifndef FLAPKIT_TESTS_UTIL_TEST_UTIL_H_
#define FLAPKIT_TESTS_UTIL_TEST_UTIL_H_

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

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

/// stdout of a failed run: empty, or (with --json) one JSON object whose "error" is the stderr
/// line's message and whose "exit_code" is the exit code (docs/cli.md).
void ExpectErrorStdout(const CommandResult& r);
/// Checks the contract's error form: exit `code`, nothing on stdout (or with --json the one
/// JSON object of ExpectErrorStdout), exactly one line on stderr
/// that starts with "flapkit: error: " and contains `needle`.
void ExpectOneLineError(const CommandResult& r, int code, const std::string& needle);

/// Names of the files in a folder (sorted).
std::vector<std::string> ListFolder(const std::string& path);

// ---------------------------------------------------------------------------------------------
// End-to-end helpers shared by the CLI tests (tests/apps/*_cli_test.cc).

/// `s` in single quotes for the shell.
std::string Quote(const std::string& s);

/// `flapkit ARGS` through the shell (the binary under test). A free function: inside a test
/// fixture, plain `Run` names testing::Test::Run.
CommandResult RunFlapkit(const std::string& args);

/// Exit code, stdout and stderr of a run, for failure messages.
std::string Show(const CommandResult& r);

/// The contract's error form for bad input: exit 2 (not a crash), nothing on stdout, exactly one
/// line on stderr (no CR) starting with "flapkit: error: " + `prefix` and containing every one of
/// `words`.
void ExpectOneLineError(const CommandResult& r, const std::string& prefix,
                        const std::vector<std::string>& words);

/// The whole file as bytes ("" when it cannot be read).
std::string ReadBytes(const std::string& path);

/// Lines of a text (without their '\n'; a trailing '\r' is kept).
std::vector<std::string> SplitLines(const std::string& text);

/// A CSV file with a header line and numeric cells, by column. ReadCsv records a test failure
/// (and leaves `ok` false) when the file is missing or empty, a row has a different number of
/// cells than the header, or a cell is not a finite number.
struct CsvTable {
  bool ok = false;
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;  ///< columns[c][row]
  size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  /// The column named `name` (a test failure and an empty column when absent).
  const std::vector<double>& Column(const std::string& name) const;
};
CsvTable ReadCsv(const std::string& path);

/// stdout of a successful `--json` run as one JSON object: records a test failure (with Show)
/// when the exit code is not 0 or stdout is not one JSON object.
nlohmann::json JsonOutput(const CommandResult& r);

/// The strings of an SVG written by PLplot's svg driver: the content of each <text> element,
/// inner tags (tspan for sub/superscripts) removed and character references (&#x31;) decoded.
std::vector<std::string> SvgStrings(const std::string& svg);

/// All the text of such an SVG as one string: character references decoded (ASCII only; others
/// become '?') and tags dropped, so that each label reads as one substring.
std::string SvgText(const std::string& svg);

/// True when one of SvgStrings(svg) contains `text`.
bool SvgHasText(const std::string& svg, const std::string& text);

}  // namespace flapkit_test

#endif  // FLAPKIT_TESTS_UTIL_TEST_UTIL_H_
