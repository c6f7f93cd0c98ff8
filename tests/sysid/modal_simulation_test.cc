// Tests of the vectorised simulation of a real modal form (libsysid/src/internal/
// modal_simulation.h), the validation's simulator.
#include "internal/modal_simulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "util/test_util.h"

namespace sysid {
namespace modal_simulation_test {  // one per file: tests/CMakeLists.txt compiles unity batches
namespace {

using flapkit_test::WhiteNoise;
using internal::ModalSimulator;
using internal::SimdVariant;

constexpr double kU = 0x1p-53;  // unit roundoff of double

struct Model {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  double D = 0.0;
};

// A block diagonal A in the order of `kinds` (2: a 2 x 2 block, a complex pair r e^{+-j w} as
// [[a, b], [-b, a]] or, for kind 3, a coupled pair of real poles [[p1, h], [0, p2]]; 1: a real
// pole), radii in [0.9, 0.999]; B, C, D random.
Model MakeModal(const std::vector<int>& kinds, uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> radius(0.9, 0.999), angle(0.01, 3.0), coef(-1.0, 1.0);
  Eigen::Index n = 0;
  for (const int k : kinds) n += k == 1 ? 1 : 2;
  Model m{Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd(n), Eigen::RowVectorXd(n), coef(gen)};
  Eigen::Index r = 0;
  for (const int k : kinds) {
    if (k == 1) {
      m.A(r, r) = coef(gen) < 0 ? -radius(gen) : radius(gen);
      r += 1;
    } else if (k == 2) {
      const double rho = radius(gen), w = angle(gen);
      m.A(r, r) = m.A(r + 1, r + 1) = rho * std::cos(w);
      m.A(r, r + 1) = rho * std::sin(w);
      m.A(r + 1, r) = -rho * std::sin(w);
      r += 2;
    } else {
      m.A(r, r) = radius(gen);
      m.A(r + 1, r + 1) = -radius(gen);
      m.A(r, r + 1) = coef(gen);
      r += 2;
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    m.B(i) = coef(gen);
    m.C(i) = coef(gen);
  }
  return m;
}

// The independent reference: the validation's former tridiagonal loop, as it was written
// there (x kept with a zero on either side),
//   x'(r) = ((A(r,r) x(r) + B(r) u) + A(r,r+1) x(r+1)) + A(r,r-1) x(r-1),
// and the output's sum over states in the order modal_simulation.h documents: lane j adds,
// group by group, block 4g + j's c1 p then c2 q (2 x 2 blocks), then the 1 x 1 blocks' c s;
// y = ((Y0 + Y2) + (Y1 + Y3)) + D u. Also the
// output C x + D u in long double, and sum |C(r) x(r)| + |D u| for its error bound.
// a * b rounded to double: never fused with a following addition into an FMA (which the
// compilers would do under -march=native, FLAPKIT_NATIVE), as in the simulator.
double Mul(double a, double b) {
  volatile double p = a * b;
  return p;
}

struct Reference {
  std::vector<double> y;
  std::vector<long double> y_long;
  std::vector<double> magnitude;
  Eigen::VectorXd x;  // the final state
};
Reference ReferenceRun(const Model& m, const Eigen::VectorXd& u) {
  const Eigen::Index n = m.A.rows();
  std::vector<Eigen::Index> pairs, singles;
  for (Eigen::Index r = 0; r < n;) {
    const bool pair = r + 1 < n && (m.A(r + 1, r) != 0.0 || m.A(r, r + 1) != 0.0);
    (pair ? pairs : singles).push_back(r);
    r += pair ? 2 : 1;
  }
  std::vector<double> x(static_cast<size_t>(n + 2), 0.0), next = x;
  Reference ref;
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    const double* xs = x.data() + 1;
    double Y[4] = {0, 0, 0, 0};
    for (size_t i = 0; i < pairs.size(); ++i) {
      Y[i % 4] += Mul(m.C(pairs[i]), xs[pairs[i]]);
      Y[i % 4] += Mul(m.C(pairs[i] + 1), xs[pairs[i] + 1]);
    }
    for (size_t i = 0; i < singles.size(); ++i) Y[i % 4] += Mul(m.C(singles[i]), xs[singles[i]]);
    ref.y.push_back(((Y[0] + Y[2]) + (Y[1] + Y[3])) + Mul(m.D, u(k)));
    long double yl = static_cast<long double>(m.D) * u(k);
    double mag = std::abs(m.D * u(k));
    for (Eigen::Index r = 0; r < n; ++r) {
      yl += static_cast<long double>(m.C(r)) * xs[r];
      mag += std::abs(m.C(r) * xs[r]);
    }
    ref.y_long.push_back(yl);
    ref.magnitude.push_back(mag);
    for (Eigen::Index r = 0; r < n; ++r) {
      const double up = r + 1 < n ? m.A(r, r + 1) : 0.0, lo = r > 0 ? m.A(r, r - 1) : 0.0;
      next[static_cast<size_t>(r + 1)] =
          Mul(m.A(r, r), xs[r]) + Mul(m.B(r), u(k)) + Mul(up, xs[r + 1]) + Mul(lo, xs[r - 1]);
    }
    x.swap(next);
  }
  ref.x = Eigen::Map<const Eigen::VectorXd>(x.data() + 1, n);
  return ref;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Runs the simulator in chunks of these lengths (the validation's chunks continue the state).
std::vector<double> RunChunks(ModalSimulator* sim, SimdVariant variant, const Eigen::VectorXd& u,
                              const std::vector<long>& chunks) {
  std::vector<double> y(static_cast<size_t>(u.size()));
  long k0 = 0;
  for (size_t c = 0; k0 < u.size(); ++c) {
    const long len = std::min<long>(chunks[c % chunks.size()], u.size() - k0);
    sim->Run(variant, u.data() + k0, y.data() + k0, len);
    k0 += len;
  }
  return y;
}

// Block patterns: counts of each kind not multiples of the 4 lanes, interleaved; the edge
// orders 1 and 2; only pairs; only real poles.
const std::vector<std::vector<int>> kPatterns = {
    {2, 1, 2, 3, 1, 1, 2, 2, 2, 1, 2, 2}, {1}, {2}, {3}, {2, 2, 2, 2, 2}, {1, 1, 1, 1, 1, 1, 1}};

// The states equal the former tridiagonal loop's exactly (its extra terms are products with a
// zero coefficient), and the output is the documented order's bit for bit, in both variants
// and across chunks; the output is also within the documented order's error bound of C x + D u
// in long double: each product c x passes through at most m = 2 ceil(blocks / 4) + 5
// roundings (its own; two additions per group of 2 x 2 blocks and one per group of 1 x 1
// blocks in its lane, at most 2 ceil(blocks / 4) + 1; two in the lanes' reduction; one adding
// D u), so |y - y_exact| <= gamma_m (sum |c x| + |D u|) ([Higham2002] 3.1; plus the long
// double sum's own n u_ld, covered by the 1e-3 margin).
TEST(ModalSimulatorTest, MatchesTheTridiagonalLoopAndTheDocumentedOutputOrder) {
  const Eigen::VectorXd u = WhiteNoise(3001, 1.0, 51);
  for (size_t pi = 0; pi < kPatterns.size(); ++pi) {
    const Model m = MakeModal(kPatterns[pi], 60 + pi);
    ASSERT_TRUE(ModalSimulator::Applies(m.A)) << "pattern " << pi;
    const Reference ref = ReferenceRun(m, u);
    std::vector<SimdVariant> variants = {SimdVariant::kSse2};
    if (internal::CpuHasAvx2()) variants.push_back(SimdVariant::kAvx2);
    for (const SimdVariant v : variants) {
      ModalSimulator sim(m.A, m.B, m.C, m.D);
      const std::vector<double> y = RunChunks(&sim, v, u, {4096, 1, 7, 1000});
      const Eigen::VectorXd x = sim.State();
      for (Eigen::Index r = 0; r < x.size(); ++r) {
        EXPECT_EQ(x(r), ref.x(r)) << "pattern " << pi << ", state " << r;
      }
      const double rounds = 2 * std::ceil(static_cast<double>(kPatterns[pi].size()) / 4) + 5;
      const double gamma = rounds * kU / (1 - rounds * kU);
      int wrong_bits = 0, outside = 0;
      for (size_t k = 0; k < y.size(); ++k) {
        if (!SameBits(y[k], ref.y[k])) ++wrong_bits;
        const long double err = std::abs(static_cast<long double>(y[k]) - ref.y_long[k]);
        if (err > gamma * ref.magnitude[k] + 1e-3 * gamma * ref.magnitude[k]) ++outside;
      }
      EXPECT_EQ(wrong_bits, 0) << "pattern " << pi << ", variant " << static_cast<int>(v);
      EXPECT_EQ(outside, 0) << "pattern " << pi << ", variant " << static_cast<int>(v);
    }
  }
}

// The SSE2 and AVX2 variants agree bit for bit (where the CPU has AVX2; this machine's has).
TEST(ModalSimulatorTest, VariantsAgreeBitForBit) {
  if (!internal::CpuHasAvx2()) GTEST_SKIP() << "the CPU has no AVX2";
  const Eigen::VectorXd u = WhiteNoise(20000, 1.0, 52);
  const Model m = MakeModal(kPatterns[0], 53);
  ModalSimulator a(m.A, m.B, m.C, m.D), b(m.A, m.B, m.C, m.D);
  const std::vector<double> ya = RunChunks(&a, SimdVariant::kSse2, u, {4096});
  const std::vector<double> yb = RunChunks(&b, SimdVariant::kAvx2, u, {4096});
  int differ = 0;
  for (size_t k = 0; k < ya.size(); ++k) differ += SameBits(ya[k], yb[k]) ? 0 : 1;
  EXPECT_EQ(differ, 0);
  const Eigen::VectorXd xa = a.State(), xb = b.State();
  for (Eigen::Index r = 0; r < xa.size(); ++r) EXPECT_TRUE(SameBits(xa(r), xb(r))) << r;
}

TEST(ModalSimulatorTest, AppliesOnlyToBlockDiagonalMatrices) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  A.diagonal() << 0.5, 0.6, 0.7;
  EXPECT_TRUE(ModalSimulator::Applies(A));
  A(0, 1) = 0.1;  // a pair (0, 1) and a single
  EXPECT_TRUE(ModalSimulator::Applies(A));
  A(1, 2) = 0.1;  // tridiagonal, three states coupled: not 1 x 1 and 2 x 2 blocks
  EXPECT_FALSE(ModalSimulator::Applies(A));
  A(1, 2) = 0.0;
  A(2, 0) = 0.1;  // a coupling outside the blocks
  EXPECT_FALSE(ModalSimulator::Applies(A));
  EXPECT_FALSE(ModalSimulator::Applies(Eigen::MatrixXd::Zero(2, 3)));
  EXPECT_EQ(flapkit_test::InvalidArgumentOf([&] {
              ModalSimulator(A, Eigen::VectorXd::Zero(3), Eigen::RowVectorXd::Zero(3), 0.0);
            }),
            "ModalSimulator: A must be block diagonal with 1 x 1 and 2 x 2 blocks, B and C of "
            "its order");
}

}  // namespace
}  // namespace modal_simulation_test
}  // namespace sysid
