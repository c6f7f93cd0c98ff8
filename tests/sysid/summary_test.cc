// Tests of the common result summary (sysid/summary.h; issue 17, item 6): each library result's
// `summary` agrees with the result's own status field (status enum, `success`, `converged`), its
// message, warnings and seconds, in a successful and, where it is cheap to provoke, in a failed
// or unconverged case; and the option messages name the option fields ('order', 'band',
// 'tolerance'), never a program's flags (the CLI's flags are checked in tests/apps).
//
// References: the mapping of each older status to the summary's is the one documented next to
// each `summary` member (balanced_truncation.h, sparse_model.h, subspace.h, refine.h, arx.h,
// margins.h); the resolution rule of ReduceSparse's warning is its defining inequality
// error_bound < sqrt(tolerance) * sigma_1 (sparse_model.cc), evaluated here on the result's own
// numbers.
#include "sysid/summary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "sysid/arx.h"
#include "sysid/balanced_truncation.h"
#include "sysid/margins.h"
#include "sysid/refine.h"
#include "sysid/sparse_model.h"
#include "sysid/subspace.h"
#include "util/test_util.h"

namespace summary_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using sysid::StateSpace;
using sysid::Summary;
using sysid::SummaryStatus;

constexpr double kFs = 100.0;

// x(k+1) = diag(poles) x(k) + b u(k), y = 1^T x: distinct real poles, each mode's gain b_i.
StateSpace Diagonal(const std::vector<double>& poles, const std::vector<double>& b = {}) {
  const Eigen::Index n = static_cast<Eigen::Index>(poles.size());
  StateSpace s;
  s.sample_rate_hz = kFs;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::VectorXd::Ones(n);
  s.C = Eigen::RowVectorXd::Ones(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    s.A(i, i) = poles[static_cast<size_t>(i)];
    if (!b.empty()) s.B(i) = b[static_cast<size_t>(i)];
  }
  return s;
}

sysid::SparseDescriptor SparseOf(const StateSpace& s) {
  sysid::SparseDescriptor d;
  d.A = s.A.sparseView();
  d.B = s.B;
  d.C = s.C;
  d.D = s.D;
  d.sample_rate_hz = s.sample_rate_hz;
  d.source = "diagonal";
  return d;
}

// The summary carries the result's own message (only when not kOk), warnings and seconds.
void ExpectCopies(const Summary& s, SummaryStatus status, const std::string& message,
                  const std::vector<std::string>& warnings, double seconds) {
  EXPECT_EQ(s.status, status) << sysid::ToString(s.status) << ": " << s.message;
  EXPECT_EQ(s.ok(), status == SummaryStatus::kOk);
  EXPECT_EQ(s.message, status == SummaryStatus::kOk ? std::string() : message);
  if (status != SummaryStatus::kOk) {
    EXPECT_FALSE(s.message.empty());
  }
  EXPECT_EQ(s.warnings, warnings);
  EXPECT_EQ(s.seconds, seconds);
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no std::invalid_argument)";
}

// A library message names the option field in quotes and no flag ("--order").
void ExpectNamesTheField(const std::string& message, const std::string& field) {
  EXPECT_NE(message.find("'" + field + "'"), std::string::npos) << message;
  EXPECT_EQ(message.find("--"), std::string::npos) << message;
}

}  // namespace
}  // namespace summary_test

namespace summary_test {

TEST(SummaryTest, StatusNames) {
  EXPECT_STREQ(sysid::ToString(SummaryStatus::kOk), "ok");
  EXPECT_STREQ(sysid::ToString(SummaryStatus::kNotConverged), "not_converged");
  EXPECT_STREQ(sysid::ToString(SummaryStatus::kInfeasible), "infeasible");
  EXPECT_STREQ(sysid::ToString(SummaryStatus::kFailed), "failed");
}

TEST(SummaryTest, ReduceModelOkAndNumericalFailure) {
  sysid::ReduceOptions o;
  o.order = 2;
  const sysid::ReduceResult ok = sysid::ReduceModel(Diagonal({0.9, 0.5, 0.2, 0.1}), o);
  ASSERT_EQ(ok.status, sysid::ReduceStatus::kSuccess) << ok.message;
  ExpectCopies(ok.summary, SummaryStatus::kOk, ok.message, ok.warnings, ok.seconds);
  // Modes 3 and 4 are not driven (b = 0): the Hankel singular values 3 and 4 are zero (a
  // Gramian of rank 2), so 3 states are not a minimal realisation: kNumericalFailure.
  o.order = 3;
  const sysid::ReduceResult bad =
      sysid::ReduceModel(Diagonal({0.9, 0.5, 0.2, 0.1}, {1, 1, 0, 0}), o);
  ASSERT_EQ(bad.status, sysid::ReduceStatus::kNumericalFailure);
  ExpectCopies(bad.summary, SummaryStatus::kFailed, bad.message, bad.warnings, bad.seconds);
  EXPECT_NE(bad.summary.message.find("numerically zero"), std::string::npos);
  ExpectNamesTheField(bad.summary.message, "order");  // "(give a smaller 'order')"
}

TEST(SummaryTest, ReduceOptionMessagesNameTheFields) {
  const StateSpace g = Diagonal({0.9, 0.5, 0.2, 0.1});
  sysid::ReduceOptions o;
  o.order = 0;
  EXPECT_EQ(o.Validate(), "'order' is 0, must be at least 1");
  EXPECT_EQ(ErrorOf([&] { sysid::ReduceModel(g, o); }), "'order' is 0, must be at least 1");
  o.order = 4;
  EXPECT_EQ(ErrorOf([&] { sysid::ReduceModel(g, o); }),
            "'order' 4 must be below the model's 4 states");
  o.order = 2;
  o.band_lo_hz = 5;
  o.band_hi_hz = 3;
  EXPECT_EQ(o.Validate(), "'band' 5:3 must satisfy 0 < LO < HI (in Hz)");
  // The Nyquist limit depends on the model's rate (50 Hz at kFs): ReduceModel checks it.
  o.band_hi_hz = 60;
  EXPECT_EQ(o.Validate(), "");
  EXPECT_EQ(ErrorOf([&] { sysid::ReduceModel(g, o); }),
            "'band' upper edge 60 Hz must be below the Nyquist frequency 50 Hz");
}

TEST(SummaryTest, ReduceSparseConvergedAndNotConverged) {
  const sysid::SparseDescriptor d = SparseOf(Diagonal({0.9, 0.7, 0.5, 0.3, 0.2, 0.1}));
  sysid::SparseReduceOptions o;
  o.order = 2;
  const sysid::SparseReduceResult ok = sysid::ReduceSparse(d, o);
  ASSERT_TRUE(ok.converged) << ok.message;
  ExpectCopies(ok.summary, SummaryStatus::kOk, ok.message, ok.warnings, ok.seconds);
  // One ADI step cannot reach a relative residual of 1e-14 on six distinct poles.
  o.max_iterations = 1;
  o.tolerance = 1e-14;
  const sysid::SparseReduceResult short_budget = sysid::ReduceSparse(d, o);
  ASSERT_FALSE(short_budget.converged);
  ExpectCopies(short_budget.summary, SummaryStatus::kNotConverged, short_budget.message,
               short_budget.warnings, short_budget.seconds);
}

// Issue 17, item 1: the judgement that the error bound is below the resolution of the approximate
// Hankel singular values is ReduceSparse's (it was the app's): a warning exactly when
// error_bound < sqrt(tolerance) * sigma_1, naming the field 'tolerance'.
TEST(SummaryTest, ReduceSparseWarnsWhenTheBoundIsBelowTheResolution) {
  const sysid::SparseDescriptor d = SparseOf(Diagonal({0.9, 0.7, 0.5, 0.3, 0.2, 0.1}));
  sysid::SparseReduceOptions o;
  o.tolerance = 1e-4;  // resolution 1e-2 sigma_1
  int below = 0, above = 0;
  for (int order : {1, 5}) {
    o.order = order;
    const sysid::SparseReduceResult r = sysid::ReduceSparse(d, o);
    ASSERT_TRUE(r.converged) << r.message;
    const bool unresolved = r.error_bound < std::sqrt(o.tolerance) * r.hankel_singular_values(0);
    (unresolved ? below : above) += 1;
    bool warned = false;
    for (const std::string& w : r.summary.warnings) {
      if (w.find("is below the resolution of the approximate Hankel singular values") ==
          std::string::npos) {
        continue;
      }
      warned = true;
      EXPECT_EQ(w.rfind("the error bound ", 0), 0u) << w;
      EXPECT_NE(w.find("(about sqrt('tolerance') * sigma_1 = "), std::string::npos) << w;
      EXPECT_NE(w.find("or lower 'tolerance')"), std::string::npos) << w;
      ExpectNamesTheField(w, "tolerance");
    }
    EXPECT_EQ(warned, unresolved) << "order " << order << ": bound " << r.error_bound;
    EXPECT_EQ(r.summary.warnings, r.warnings);
  }
  // Both sides of the rule were exercised (order 5 leaves 2 sigma_6, order 1 five values).
  EXPECT_EQ(below, 1);
  EXPECT_EQ(above, 1);
}

TEST(SummaryTest, SparseOptionMessagesNameTheFields) {
  sysid::SparseReduceOptions o;
  o.order = 0;
  EXPECT_EQ(o.Validate(), "'order' is 0, must be at least 1");
  o.order = 1;
  o.tolerance = 2;
  ExpectNamesTheField(o.Validate(), "tolerance");
  const sysid::SparseDescriptor d = SparseOf(Diagonal({0.9, 0.5}));
  o.tolerance = 1e-10;
  o.order = 2;
  EXPECT_EQ(flapkit_test::InputErrorOf([&] { sysid::ReduceSparse(d, o); }).find("--"),
            std::string::npos);
}

// Margins: kOk for a first-order loop K / (z - a); the option and model errors carry no
// "ComputeMargins: " prefix (the app no longer strips one).
TEST(SummaryTest, MarginsOkAndMessagesWithoutPrefix) {
  StateSpace L = Diagonal({0.5}, {0.8});
  const sysid::Margins m = sysid::ComputeMargins(L);
  ASSERT_EQ(m.status, sysid::MarginsStatus::kSuccess) << m.message;
  ExpectCopies(m.summary, SummaryStatus::kOk, m.message, m.warnings, m.seconds);
  sysid::MarginsOptions o;
  o.linear_points = 1;
  ASSERT_FALSE(o.Validate().empty());
  EXPECT_EQ(ErrorOf([&] { sysid::ComputeMargins(L, o); }), o.Validate());
  L.D = -1.0;
  EXPECT_EQ(ErrorOf([&] { sysid::ComputeMargins(L); }).rfind("D is -1: the loop is ill-posed", 0),
            0u);
}

// Identification, ARX and refinement on the noise-free response of a known 2-state model.
TEST(SummaryTest, IdentifiersFillTheSummary) {
  const StateSpace truth = Diagonal({0.9, 0.5}, {1.0, -0.5});
  const Eigen::VectorXd u = flapkit_test::WhiteNoise(2000, 1.0, 7);
  const Eigen::VectorXd y = sysid::Simulate(truth, u);
  sysid::SubspaceOptions so;
  so.order = 2;
  const sysid::IdentifyResult id = sysid::IdentifySubspace(u, y, kFs, so);
  ASSERT_EQ(id.status, sysid::IdentifyStatus::kSuccess) << id.message;
  ExpectCopies(id.summary, SummaryStatus::kOk, id.message, id.warnings, id.seconds);

  sysid::ArxOptions ao;
  ao.na = 2;
  ao.nb = 2;
  const sysid::ArxResult arx = sysid::IdentifyArx(u, y, kFs, ao);
  ASSERT_TRUE(arx.success) << arx.message;
  ExpectCopies(arx.summary, SummaryStatus::kOk, arx.message, arx.warnings, arx.seconds);

  // From a start with the slow pole moved (0.9 -> 0.8): one LM iteration stops at the budget
  // (kIterationLimit -> kNotConverged); a full budget meets a tolerance (kConverged -> kOk).
  const StateSpace start = Diagonal({0.8, 0.5}, {1.0, -0.5});
  sysid::RefineOptions ro;
  ro.max_iterations = 1;
  const sysid::RefineResult one = sysid::RefineModel(start, u, y, ro);
  ASSERT_EQ(one.status, sysid::RefineStatus::kIterationLimit) << one.message;
  ExpectCopies(one.summary, SummaryStatus::kNotConverged, one.message, one.warnings, one.seconds);
  ro.max_iterations = 200;
  const sysid::RefineResult full = sysid::RefineModel(start, u, y, ro);
  ASSERT_EQ(full.status, sysid::RefineStatus::kConverged) << full.message;
  ExpectCopies(full.summary, SummaryStatus::kOk, full.message, full.warnings, full.seconds);
}

}  // namespace summary_test
