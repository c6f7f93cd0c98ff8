// `flapkit identify` on short records of the kinds laboratories write (issue 15), made by
// scripts/gen_lab_records.py with the truth known: a lightly damped 6-state plant (modes at 20,
// 55 and 110 Hz, fs 1 kHz) under (a) a linear sine sweep, (b) noise through a 6th-order
// Butterworth low-pass at 10 % of Nyquist, (c) a 20-line multisine in steady state, (d) 1,000
// samples of white noise at 10 dB SNR; each with an independent validation record.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sysid/csv.h"
#include "sysid/state_space.h"
#include "sysid/validation.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace identify_lab_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

// What each case is held to. `band` is where the input carries the response (the low-pass
// input has little above its 50 Hz corner: the 110 Hz mode is 41 dB down there). `fit_margin`:
// how far the validation fits (from zero state and from the estimated initial state) may fall
// below the truth's own fits on that record (the noise sets what any model can reach).
// `response`: the largest |G - G_truth| over the band relative to the peak of |G_truth|.
// Measured (fit, fit_x0, response; the truth's fits in brackets):
//   sweep      96.58 (96.67)  96.64 (96.74)  0.0068
//   lowpass    96.31 (96.81)  96.40 (96.85)  0.0217
//   multisine  77.56 (77.66)  96.82 (96.86)  0.083   steady state: only fit_x0 means much
//   white      69.42 (70.00)  69.58 (70.14)  0.134   10 dB SNR, 1,000 samples
struct Case {
  const char* name;
  double band_lo, band_hi;
  double fit_margin;
  double response;
};
const Case kCases[] = {
    {"sweep", 5.0, 200.0, 1.0, 0.02},
    {"lowpass", 5.0, 60.0, 1.0, 0.04},
    {"multisine", 7.0, 156.0, 1.0, 0.15},
    {"white", 5.0, 200.0, 2.0, 0.20},
};

class IdentifyLabTest : public flapkit_test::LabRecordsTest {
 protected:
  static std::string Est(const Case& c) { return Path(std::string(c.name) + "_est.csv"); }
  static std::string Val(const Case& c) { return Path(std::string(c.name) + "_val.csv"); }
  static sysid::StateSpace Truth() { return sysid::ReadStateSpace(Path("truth.json")); }

  // The truth's fits on a record (as flapkit computes fit_percent and fit_percent_x0).
  static sysid::ValidationReport TruthFit(const std::string& record) {
    sysid::CsvOptions o;
    const sysid::IoRecord r = sysid::ReadIoCsv(record, o);
    return sysid::ValidateModel(Truth(), r.u, r.y);
  }
};

// No refusal at the true order, with the default flags; the fit and the response are close to
// the truth's. (Before issue 15 the sweep, the low-pass and the multisine were refused: "the
// input is not persistently exciting of order 20", and the white record at horizon 10 fitted
// 4 %.)
TEST_F(IdentifyLabTest, EachCaseIsIdentifiedAtTheTrueOrderWithoutRefusal) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const std::string model = Path(std::string(c.name) + "_6.json");
    const CommandResult r = RunFlapkit("identify " + Quote(Est(c)) + " --order 6 --validate " +
                                       Quote(Val(c)) + " --json -o " + Quote(model));
    const json j = JsonOutput(r);
    ASSERT_TRUE(j.is_object());
    const double fit = j.at("fit_percent").get<double>();
    const double fit_x0 = j.at("fit_percent_x0").get<double>();
    const sysid::ValidationReport truth = TruthFit(Val(c));
    EXPECT_GT(fit, truth.fit_percent - c.fit_margin) << "truth " << truth.fit_percent;
    EXPECT_GT(fit_x0, truth.fit_percent_x0 - c.fit_margin) << "truth " << truth.fit_percent_x0;
    EXPECT_GE(fit_x0, fit - 1e-9);  // x0 = 0 is one of the candidates
    EXPECT_TRUE(j.at("stable").get<bool>());
    const double err =
        MaxNormalizedResponseError(sysid::ReadStateSpace(model), Truth(), c.band_lo, c.band_hi);
    EXPECT_LT(err, c.response);
  }
}

// Item 6: the same record as labs also write it gives the same model: a delimiter at the end
// of every line, a whitespace .dat file (tabs and spaces, no header) with --fs. --fs that
// disagrees with the time column is an error naming both rates; a time column in us a warning.
TEST_F(IdentifyLabTest, RecordsAsLabsWriteThem) {
  const Case& c = kCases[0];
  const sysid::IoRecord rec = sysid::ReadIoCsv(Est(c));
  std::string trailing = "t;u;y;\n", dat, ms = "t,u,y\n";
  char buf[160];
  for (Eigen::Index k = 0; k < rec.u.size(); ++k) {
    const double tk = static_cast<double>(k) / 1000.0, u = rec.u(k), y = rec.y(k);
    std::snprintf(buf, sizeof buf, "%.17g;%.17g;%.17g;\n", tk, u, y);
    trailing += buf;
    std::snprintf(buf, sizeof buf, "  %.17g\t \t%.17g\n", u, y);
    dat += buf;
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g\n", 1e6 * tk, u, y);  // us
    ms += buf;
  }
  WriteText(Path("trailing.csv"), trailing);
  WriteText(Path("record.dat"), dat);
  WriteText(Path("ms.csv"), ms);
  const json ref = JsonOutput(RunFlapkit("identify " + Quote(Est(c)) + " --order 6 --json"));
  const std::vector<std::string> variants = {Quote(Path("trailing.csv")),
                                             Quote(Path("record.dat")) + " --fs 1000",
                                             Quote(Est(c)) + " --fs 1000"};
  for (const std::string& args : variants) {
    SCOPED_TRACE(args);
    const json j = JsonOutput(RunFlapkit("identify " + args + " --order 6 --json"));
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j.at("samples"), ref.at("samples"));
    EXPECT_NEAR(j.at("fit_percent").get<double>(), ref.at("fit_percent").get<double>(), 1e-9);
  }
  ExpectOneLineError(RunFlapkit("identify " + Quote(Est(c)) + " --order 6 --fs 2000"),
                     Est(c) + ": --fs 2000 Hz disagrees with the time in field 1 ('t')",
                     {"gives 1000 Hz", "leave --fs out"});
  const CommandResult r = RunFlapkit("identify " + Quote(Path("ms.csv")) + " --order 6");
  EXPECT_EQ(r.exit_code, 0) << Show(r);
  EXPECT_NE(r.err.find("flapkit: warning: " + Path("ms.csv") +
                       ": the time in field 1 ('t') gives a sample rate of 0.001 Hz, below 1 Hz"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace identify_lab_test
}  // namespace flapkit_test
