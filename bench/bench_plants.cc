// The plants of bench_plants.h, compiled once for every benchmark.
#include "bench_plants.h"

#include <cmath>
#include <random>

namespace flapkit_bench {

Eigen::MatrixXd OrthogonalFactor(const Eigen::MatrixXd& m) {
  return Eigen::HouseholderQR<Eigen::MatrixXd>(m).householderQ();
}

const sysid::StateSpace& SyntheticPlant48() {
  static const sysid::StateSpace P = [] {
    constexpr double kFs = 10000.0;
    const int modes = 24, n = 2 * modes;
    std::mt19937_64 gen(48);
    std::normal_distribution<double> nd(0.0, 1.0);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd B(n);
    Eigen::RowVectorXd C(n);
    for (int i = 0; i < modes; ++i) {
      const double hz = 80.0 * std::pow(4500.0 / 80.0, i / double(modes - 1));
      const double zeta = i % 3 == 0 ? 0.002 : (i % 3 == 1 ? 0.01 : 0.05);
      const double wn = 2 * M_PI * hz / kFs, r = std::exp(-zeta * wn);
      const double th = wn * std::sqrt(1 - zeta * zeta);
      A.block(2 * i, 2 * i, 2, 2) << r * std::cos(th), -r * std::sin(th), r * std::sin(th),
          r * std::cos(th);
      B.segment(2 * i, 2) << nd(gen), nd(gen);
      C.segment(2 * i, 2) << nd(gen) * 0.02 / (1 + i), nd(gen) * 0.02 / (1 + i);
    }
    Eigen::MatrixXd G(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) G(i, j) = nd(gen);
    const Eigen::MatrixXd T = OrthogonalFactor(G);
    sysid::StateSpace p;
    p.A = T * A * T.transpose();
    p.B = T * B;
    p.C = C * T.transpose();
    p.sample_rate_hz = kFs;
    p.C /= p.DcGain();
    return p;
  }();
  return P;
}

const sysid::StateSpace& AppendixPlant4() {
  static const sysid::StateSpace P = [] {
    sysid::StateSpace p;
    p.A.resize(4, 4);
    p.A << 0.9920, -0.0684, 0.0148, 0.0346, 0.0684, 0.9602, 0.1562, 0.0089, 0.0148, -0.1562, 0.8619,
        -0.4068, -0.0346, 0.0089, 0.4068, 0.8308;
    p.B.resize(4);
    p.B << -0.0327, 0.0591, 0.0632, -0.0562;
    p.C.resize(4);
    p.C << -0.4644, -0.8401, 0.8980, 0.7987;
    p.sample_rate_hz = 10000.0;
    return p;
  }();
  return P;
}

}  // namespace flapkit_bench
