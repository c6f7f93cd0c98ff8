// Tests of IdentifySubspaceOrders and the order criterion (sysid/subspace.h; issue 15, item 5).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "sysid/subspace.h"
#include "util/test_util.h"

namespace sysid {
namespace subspace_orders_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::AppendixPlant;
using flapkit_test::MaxNormalizedResponseError;
using flapkit_test::WhiteNoise;

// The scan shares one projection and then does per order exactly what IdentifySubspace does:
// the same numbers, to rounding.
constexpr double kSameModel = 1e-12;

// The Appendix plant (4 states) under white noise with white output noise (about 20 dB).
using Record = flapkit_test::IoSignals;
Record NoisyAppendixRecord(long n) {
  Record r = flapkit_test::WhiteNoiseResponse(AppendixPlant(), n, 11);
  const double noise = std::sqrt(r.y.squaredNorm() / static_cast<double>(n) / 100.0);
  r.y += WhiteNoise(n, noise, 12);
  return r;
}

// Element k is the model IdentifySubspace gives for order lo + k at the scan's horizon, for
// every weighting (CVA's, N4SID's and MOESP's SVDs are all shared).
TEST(SubspaceOrdersTest, EachOrderEqualsADirectIdentificationAtTheSameHorizon) {
  const Record rec = NoisyAppendixRecord(4000);
  for (SubspaceWeighting w :
       {SubspaceWeighting::kCva, SubspaceWeighting::kN4sid, SubspaceWeighting::kMoesp}) {
    SCOPED_TRACE(ToString(w));
    SubspaceOptions opt;
    opt.weighting = w;
    opt.horizon = 12;
    const std::vector<IdentifyResult> scan = IdentifySubspaceOrders(rec.u, rec.y, 1e4, opt, 2, 8);
    ASSERT_EQ(scan.size(), 7u);
    for (int n = 2; n <= 8; ++n) {
      const IdentifyResult& s = scan[static_cast<size_t>(n - 2)];
      ASSERT_EQ(s.status, IdentifyStatus::kSuccess) << s.message;
      EXPECT_EQ(s.order, n);
      EXPECT_EQ(s.horizon, 12);
      SubspaceOptions one = opt;
      one.order = n;
      const IdentifyResult d = IdentifySubspace(rec.u, rec.y, 1e4, one);
      ASSERT_EQ(d.status, IdentifyStatus::kSuccess);
      EXPECT_EQ(s.reflected_poles, d.reflected_poles);
      EXPECT_NEAR(s.rms_residual, d.rms_residual, kSameModel * d.rms_residual);
      EXPECT_LT(MaxNormalizedResponseError(s.model, d.model, 1.0, 4999.0), kSameModel);
    }
  }
}

// MDL on the scan of a 4-state plant at 20 dB SNR is smallest at the true order; the residual
// falls with every order (more parameters) while MDL does not.
TEST(SubspaceOrdersTest, MinimumDescriptionLengthIsSmallestAtTheTrueOrder) {
  const Record rec = NoisyAppendixRecord(4000);
  SubspaceOptions opt;
  const std::vector<IdentifyResult> scan = IdentifySubspaceOrders(rec.u, rec.y, 1e4, opt, 1, 8);
  int best = 0;
  double best_mdl = INFINITY;
  for (const IdentifyResult& r : scan) {
    ASSERT_EQ(r.status, IdentifyStatus::kSuccess);
    const double rss = r.rms_residual * r.rms_residual * static_cast<double>(r.samples);
    const double mdl = MinimumDescriptionLength(rss, r.samples, FittedParameters(r.order, opt));
    if (mdl < best_mdl) best_mdl = mdl, best = r.order;
  }
  EXPECT_EQ(best, 4);
}

// The definition, by hand: N ln(RSS / N) + d ln N; d = 2n + 1 (D) + n (x0).
TEST(SubspaceOrdersTest, MinimumDescriptionLengthByHand) {
  EXPECT_NEAR(MinimumDescriptionLength(2.0, 10, 3), 10 * std::log(0.2) + 3 * std::log(10.0), 1e-12);
  EXPECT_EQ(MinimumDescriptionLength(0.0, 10, 3), -INFINITY);
  EXPECT_THROW(MinimumDescriptionLength(-1.0, 10, 3), std::invalid_argument);
  SubspaceOptions opt;
  EXPECT_EQ(FittedParameters(6, opt), 19);
  opt.estimate_x0 = false;
  opt.estimate_d = false;
  EXPECT_EQ(FittedParameters(6, opt), 12);
}

TEST(SubspaceOrdersTest, BadRangesThrow) {
  const Record rec = NoisyAppendixRecord(2000);
  const SubspaceOptions opt;
  EXPECT_THROW(IdentifySubspaceOrders(rec.u, rec.y, 1e4, opt, 0, 4), std::invalid_argument);
  EXPECT_THROW(IdentifySubspaceOrders(rec.u, rec.y, 1e4, opt, 5, 3), std::invalid_argument);
  SubspaceOptions short_horizon = opt;
  short_horizon.horizon = 6;
  try {
    IdentifySubspaceOrders(rec.u, rec.y, 1e4, short_horizon, 2, 8);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("horizon 6 must exceed the order 8"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace subspace_orders_test
}  // namespace sysid
