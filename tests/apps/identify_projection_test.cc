// `flapkit identify --projection auto|gram|lq` (sysid/subspace.h) on the short lab-like records
// of scripts/gen_lab_records.py, whose truth is known: a 6-state plant, modes at 20, 55 and
// 110 Hz, fs 1 kHz. The sweep and the low-pass noise (6th-order Butterworth at 10 % of Nyquist)
// have numerically rank-deficient input Hankel matrices: the ill-conditioned cases for which
// the exact (LQ) projections are meant.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sysid/state_space.h"
#include "util/test_util.h"

namespace flapkit_test {
namespace identify_projection_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using nlohmann::json;

// The band each input carries (as in tests/apps/identify_lab_test.cc) and the largest
// |G - G_truth| / max |G_truth| over it allowed for the LQ model (the noise, 30 dB SNR on 1,000
// samples, sets what any model reaches; the lab test measured 0.0068 and 0.0217 for the default
// path).
struct Case {
  const char* name;
  double band_lo, band_hi;
  double response;
};
const Case kCases[] = {
    {"sweep", 5.0, 200.0, 0.02},
    {"lowpass", 5.0, 60.0, 0.04},
};

// "At least as well": the LQ model's error may exceed the Gram model's by rounding only
// (the relative slack), or the two are both far below the noise floor (the absolute one).
constexpr double kRelativeSlack = 1.02;
constexpr double kAbsoluteSlack = 1e-4;

class IdentifyProjectionTest : public flapkit_test::LabRecordsTest {
 protected:
  static sysid::StateSpace Truth() { return sysid::ReadStateSpace(Path("truth.json")); }
};

// Both paths on the ill-conditioned records, compared with the truth's frequency response: the
// LQ path is at least as close as the Gram path, and within the case's bound. The default
// (auto) takes the LQ path on these records (1,000 x 120^2 = 1.2e7 <= 3e8) and says so.
TEST_F(IdentifyProjectionTest, LqHandlesTheIllConditionedLabRecordsAtLeastAsWellAsGram) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const std::string est = Quote(Path(std::string(c.name) + "_est.csv"));
    double err[2] = {0, 0};
    const char* paths[2] = {"gram", "lq"};
    for (int p = 0; p < 2; ++p) {
      const std::string model = Path(std::string(c.name) + "_" + paths[p] + ".json");
      const json j = JsonOutput(RunFlapkit("identify " + est + " --order 6 --projection " +
                                           paths[p] + " --json -o " + Quote(model)));
      ASSERT_TRUE(j.is_object());
      EXPECT_EQ(j.at("projection"), paths[p]);
      const sysid::StateSpace m = sysid::ReadStateSpace(model);
      EXPECT_EQ(m.provenance.at("projection"), paths[p]);
      err[p] = MaxNormalizedResponseError(m, Truth(), c.band_lo, c.band_hi);
    }
    EXPECT_LE(err[1], kRelativeSlack * err[0] + kAbsoluteSlack) << "gram " << err[0];
    EXPECT_LT(err[1], c.response) << "gram " << err[0];
    const json a = JsonOutput(RunFlapkit("identify " + est + " --order 6 --json"));
    EXPECT_EQ(a.at("projection"), "lq");
    const CommandResult text = RunFlapkit("identify " + est + " --order 6");
    EXPECT_NE(text.out.find("order 6, projections lq\n"), std::string::npos) << text.out;
  }
}

// Bad values: exit 2, one line naming the flag, the value and the choices; no model written.
TEST_F(IdentifyProjectionTest, BadProjectionIsAOneLineError) {
  const std::string est = Quote(Path("white_est.csv"));
  const std::string out = Path("bad.json");
  ExpectOneLineError(RunFlapkit("identify " + est + " --order 6 --projection qr -o " + Quote(out)),
                     "--projection is 'qr'", {"choose auto, gram or lq"});
  ExpectOneLineError(
      RunFlapkit("identify " + est + " --method arx --order 6 --projection lq -o " + Quote(out)),
      "--projection is for the subspace methods", {"not arx"});
  EXPECT_TRUE(ReadBytes(out).empty()) << "a model was written on error";
}

}  // namespace
}  // namespace identify_projection_test
}  // namespace flapkit_test
