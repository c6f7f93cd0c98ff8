// Helpers shared by the tests: reference systems, deterministic signals, response comparisons.
#ifndef FLAPKIT_TESTS_UTIL_TEST_UTIL_H_
#define FLAPKIT_TESTS_UTIL_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <complex>
#include <cstdint>
#include <exception>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "sysid/error.h"
#include "sysid/state_space.h"
#include "util/plants.h"

namespace flapkit_test {

/// True in a build with AddressSanitizer (GCC defines __SANITIZE_ADDRESS__, Clang answers
/// __has_feature(address_sanitizer)). A test that is slow only because of the sanitizers, and
/// whose Release run covers it, skips itself there with GTEST_SKIP() and says so
/// (docs/build.md, "Tests slow only under the sanitizers").
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
#else
inline constexpr bool kSanitized = false;
#endif

/// Repository root (for data/ files) and the flapkit binary under test. FlapkitBinary (and
/// RunFlapkit below) are defined in util/flapkit_binary.cc, which only apps_tests links: the
/// library tests never need the program (tests/CMakeLists.txt).
std::string SourcePath(const std::string& relative);
std::string FlapkitBinary();
/// SourcePath("data/reference/appendix_plant_4th_order.json"): AppendixPlant() as a model file.
std::string AppendixPlantPath();

/// The seed paper's identified 4th-order plant (Appendix of [PerezArancibia2011], matrices as
/// printed to 4 decimals; the same numbers as data/reference/appendix_plant_4th_order.json),
/// sampled at 10 kHz.
sysid::StateSpace AppendixPlant();

/// K z^-1 at `fs` (one state: A = 0, B = 1, C = K, D = 0): |G(e^{jw})| = K at every frequency,
/// phase -w (one sample of delay).
sysid::StateSpace GainDelay(double K, double fs = 10000);

// MakeStateSpace, SeriesOf, WithHiddenJordanBlock, RandomStableSystem and BiquadInPlace: in
// util/plants.h (included above), which the benchmarks share.

/// The static gain G(z) = D: no states (A 0 x 0, B and C empty), sampled at `fs`.
sysid::StateSpace StaticGain(double D, double fs = 1.0);

/// The first-order model k (z - b) / (z - a) = k + k (a - b) / (z - a), sampled at `fs`, in
/// that D + C / (z - a) form: A = a, B = 1, C = k (a - b), D = k (feedthrough nonzero, so every
/// D path of a formula is exercised).
sysid::StateSpace FirstOrder(double k, double b, double a, double fs);

/// Gaussian white noise, standard deviation `std`, from a fixed-seed std::mt19937_64.
Eigen::VectorXd WhiteNoise(long n, double std, uint64_t seed);

/// An input and the output it produces (a record without its time column).
struct IoSignals {
  Eigen::VectorXd u, y;
};

/// `plant` driven by unit white noise from zero state: u = WhiteNoise(n, 1.0, seed) and
/// y = sysid::Simulate(plant, u), noise-free.
IoSignals WhiteNoiseResponse(const sysid::StateSpace& plant, long n, uint64_t seed);

/// White Gaussian noise (seed) through a digital Butterworth low-pass of even `order` with its
/// corner at `corner` times the Nyquist frequency (cascaded RBJ biquads: bilinear, prewarped),
/// as a DAQ's anti-aliasing filter makes it; the filter's first 1000 outputs are dropped, and
/// the result is scaled to unit RMS.
Eigen::VectorXd LowPassNoise(long n, double corner, int order, uint64_t seed);

/// max over a log grid of `points` frequencies in [lo_hz, hi_hz] of |G(f) - H(f)|, divided by
/// the largest |H(f)| on the grid: an error that anti-resonances do not blow up.
double MaxNormalizedResponseError(const sysid::StateSpace& G, const sysid::StateSpace& H,
                                  double lo_hz, double hi_hz, int points = 400);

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

/// Runs `python3 scripts/gen_lab_records.py --out OUT` followed by `args` (" --seed 1",
/// " --fs 50000"): the SYNTHETIC lab-like records below, written into the folder `out`. A fatal
/// test failure (with Show) when the script fails.
void GenerateLabRecords(const std::string& out, const std::string& args = "");

/// A test suite over the SYNTHETIC lab-like records of scripts/gen_lab_records.py (a lightly
/// damped 6-state plant, truth.json, and NAME_est.csv / NAME_val.csv for sweep, lowpass,
/// multisine and white), generated once per suite into a temporary folder.
class LabRecordsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite();
  static void TearDownTestSuite();
  /// A file of the generated folder.
  static std::string Path(const std::string& name);

 private:
  static TempDir* dir_;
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

/// The message of the exception of type E that `f()` throws. When it throws nothing: "", and a
/// test failure when `must_throw`; when it throws another exception: its message and a test
/// failure ("threw a non-" + `name`).
template <typename E, typename F>
std::string MessageOf(F&& f, const char* name, bool must_throw = true) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-" << name << ": " << e.what();
    return e.what();
  }
  if (must_throw) ADD_FAILURE() << "did not throw";
  return "";
}

/// The message of the sysid::InputError that `f()` throws ("" and a test failure when it throws
/// nothing or another exception).
template <typename F>
std::string InputErrorOf(F&& f) {
  return MessageOf<sysid::InputError>(f, "InputError");
}

/// The message of the std::invalid_argument that `f()` throws ("" and a test failure when it
/// throws nothing or another exception).
template <typename F>
std::string InvalidArgumentOf(F&& f) {
  return MessageOf<std::invalid_argument>(f, "invalid_argument");
}

/// Names of the files in a folder (sorted).
std::vector<std::string> ListFolder(const std::string& path);

// ---------------------------------------------------------------------------------------------
// End-to-end helpers shared by the CLI tests (tests/apps/*_cli_test.cc).

/// `s` in single quotes for the shell.
std::string Quote(const std::string& s);

/// `v` in printf's %.*g with `digits` significant digits, as the report prints its numbers.
std::string Fmt(double v, int digits);

/// Writes an identification record as the CLI reads it: a "t,u,y" header, then t (k / fs, 10
/// significant digits), u and y (17 digits, exact) per row.
void WriteIoCsv(const std::string& path, const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                double fs);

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

/// JsonOutput of a run that also printed nothing on stderr (no warnings).
nlohmann::json QuietJsonOutput(const CommandResult& r);

/// A CLI test's fixture base: a temporary folder `dir_` per test, File() naming a file in it and
/// Write() writing one (returning its path).
class TempDirTest : public ::testing::Test {
 protected:
  std::string File(const std::string& name) const { return dir_.File(name); }
  std::string Write(const std::string& name, const std::string& text) const {
    WriteText(File(name), text);
    return File(name);
  }

  TempDir dir_;
};

/// `flapkit COMMAND ARGS OUT_FLAG OUT` on bad input, three ways, each checked with
/// ExpectOneLineError(r, prefix, words): (a) OUT in the empty folder `folder`_a: no file may
/// appear there (not even a temporary one); (b) OUT exists in `folder`_b, holding `sentinel`: it
/// stays byte-for-byte the same and is the only file there; (c) as (a) in `folder`_c with
/// --json before OUT_FLAG: still nothing on stdout. OUT is the file `name` of each folder, and
/// the traces read "fresh output: ", "existing output: ", "--json: " + COMMAND + " " + ARGS.
/// Returns stderr of (a).
struct BadInputRun {
  std::string command;   ///< "bode"
  std::string args;      ///< what the test gives
  std::string out_flag;  ///< "--csv" or "-o"
  std::string folder;    ///< prefix of the three folders (created, emptied)
  std::string name;      ///< the output file's name in each folder
  std::string sentinel;  ///< the existing output's bytes in (b)
};
std::string ExpectBadInputThreeWays(const BadInputRun& run, const std::string& prefix,
                                    const std::vector<std::string>& words);

/// `flapkit RUN` (a command and its arguments) on bad input, then again with --json, each with
/// `outputs` (flags naming files in the folder `out`, emptied first) appended: each run must be
/// the contract's one-line error (ExpectOneLineError(r, prefix, words)), and neither may create
/// a file in `out` or in the test folder `dir`. The trace reads RUN and the --json.
void ExpectRejectedLeavingNoFiles(const std::string& run, const std::string& outputs,
                                  const std::string& out, const std::string& dir,
                                  const std::string& prefix, const std::vector<std::string>& words);

/// The strings of an SVG written by PLplot's svg driver: the content of each <text> element,
/// inner tags (tspan for sub/superscripts) removed and character references (&#x31;) decoded.
std::vector<std::string> SvgStrings(const std::string& svg);

/// All the text of such an SVG as one string: character references decoded (ASCII only; others
/// become '?') and tags dropped, so that each label reads as one substring.
std::string SvgText(const std::string& svg);

/// True when `bytes` start like an SVG file (an XML declaration) or hold an <svg> element.
bool HasSvgSignature(const std::string& bytes);

/// True when `bytes` start with the 8-byte PNG signature (and hold more than it).
bool HasPngSignature(const std::string& bytes);

/// True when one of SvgStrings(svg) contains `text`.
bool SvgHasText(const std::string& svg, const std::string& text);

/// The two-mode plant of issue 16: modes at 60 Hz (damping zeta1) and 300 Hz (zeta2), unit DC
/// gain, P(s) = w1^2 w2^2 / ((s^2 + 2 zeta1 w1 s + w1^2)(s^2 + 2 zeta2 w2 s + w2^2)),
/// discretised with a zero-order hold at fs, in two realisations of the same G(z):
///  - `companion`: scipy.signal.tf2ss's controllable canonical form of P(s),
///      A = [-a1 -a2 -a3 -a4; 1 0 0 0; 0 1 0 0; 0 0 1 0], B = e1, C = [0 0 0 a4], D = 0,
///    discretised as scipy.signal.cont2discrete(method="zoh") does, expm([A B; 0 0] T). At
///    2 kHz its entries span 1e-11 (B) to 6e8 (A).
///  - `reference`: the same state basis scaled by T = diag(w0^3, w0^2, w0, 1), w0 = sqrt(w1 w2)
///    (x = T x_hat): entries of order one. The companion form's A, B and C are T A_hat T^-1,
///    T B_hat and C_hat T^-1, exactly the ZOH of the tf2ss form (ZOH commutes with a change of
///    state basis); the exponential is taken of the well-scaled matrix, where it is accurate
///    (scaling and squaring with a 30-term Taylor series, written in the test utilities).
struct TwoModePlant {
  sysid::StateSpace companion, reference;
  double largest_radius = 0;  ///< the poles' largest radius, max(exp(-zeta_i w_i T)) (analytic)
};
TwoModePlant TwoModePlantAt(double fs, double zeta1 = 0.05, double zeta2 = 0.03);

/// G(z) of a model by Gaussian elimination with partial pivoting on zI - A (plain complex
/// arithmetic, none of the library's code).
std::complex<double> DirectResponseAt(const sysid::StateSpace& s, std::complex<double> z);

}  // namespace flapkit_test

#endif  // FLAPKIT_TESTS_UTIL_TEST_UTIL_H_
