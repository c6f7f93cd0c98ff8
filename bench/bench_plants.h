// Plants shared by the benchmarks (bench/*_bench.cc).
#ifndef FLAPKIT_BENCH_BENCH_PLANTS_H_
#define FLAPKIT_BENCH_BENCH_PLANTS_H_

#include <Eigen/Dense>

#include "sysid/state_space.h"

namespace flapkit_bench {

/// A synthetic stable 48-state plant at 10 kHz: 24 modes from 80 Hz to 4.5 kHz (damping 0.002,
/// 0.01, 0.05 in turn), random B and C (C falling with the mode's index) from a fixed seed, in
/// a dense basis (an orthogonal factor of a Gaussian matrix), scaled to unit DC gain like the
/// paper's plants. The same plant in every benchmark, so their numbers compare.
const sysid::StateSpace& SyntheticPlant48();

/// The seed paper's Appendix 4th-order plant at 10 kHz (data/reference/
/// appendix_plant_4th_order.json; the matrices as printed, to 4 decimals).
const sysid::StateSpace& AppendixPlant4();

/// The orthogonal factor Q of the Householder QR of `m` (bench_plants.cc: compiled once, not in
/// every benchmark file, for build time: Eigen's Householder sequence is heavy to instantiate).
Eigen::MatrixXd OrthogonalFactor(const Eigen::MatrixXd& m);

}  // namespace flapkit_bench

#endif  // FLAPKIT_BENCH_BENCH_PLANTS_H_
