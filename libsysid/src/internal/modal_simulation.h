// Simulation of a state-space model in real modal form, the validation's inner loop
// (validation.cc):
//   x(k+1) = A x(k) + B u(k),  y(k) = C x(k) + D u(k),
// with A block diagonal of 1 x 1 blocks (real poles) and 2 x 2 blocks (complex pairs, or two
// real poles coupled), the form the identification returns (modal_form.h).
//
// Method (issue 15, item 8): the blocks are independent, so the states are regrouped (an exact
// permutation) into the 2 x 2 blocks' first states p and second states q and the 1 x 1 blocks'
// states s, each a contiguous array, and a sample updates them in place, vectorised across
// blocks, without a dense or even tridiagonal matrix-vector product (no loads of neighbouring
// states, so the next sample's loads meet the stores whole). For a 2 x 2 block [a11 a12; a21 a22]
// with inputs b1, b2 and for a 1 x 1 block a with input b:
//   p' = (a11 p + b1 u) + a12 q,   q' = (a22 q + b2 u) + a21 p,   s' = a s + b u,
// which is the tridiagonal loop's order ((A(r,r) x_r + B_r u) + A(r,r+1) x_{r+1}) + A(r,r-1)
// x_{r-1} less its terms with a zero coefficient: the states are those of that loop exactly.
// The output's sum over states (fixed order, the same in every variant): in four lanes j,
// over the groups g = 0, 1, ... of four consecutive blocks of each kind (lane j: block 4g + j),
//   Y_j = (...((0 + c1 p + c2 q)_{g=0} + (c1 p + c2 q)_{g=1}) ...) + (c s)_{g=0} + ...,
// each term added in turn (the 2 x 2 blocks' c1 p then c2 q, group by group, then the 1 x 1
// blocks' c s), and y = ((Y_0 + Y_2) + (Y_1 + Y_3)) + D u. Each lane's sum is short and the
// lanes are independent, so they pipeline; the tridiagonal loop's single running sum over the
// states was a chain of n dependent additions per sample. The arrays are padded to groups of
// four with zero coefficients (adding exact zeros). Two samples are taken at a time: a group's
// coefficients and states are loaded once for both, and its states stay in registers between
// them (the same operations in the same order as one sample at a time).
// Variants: SSE2 (the x86-64 baseline, 2-wide) and AVX2 (4-wide, no FMA), chosen at run time
// (simd.h); their results are equal bit for bit. Cost per sample at order 48 (22 pairs, 4 real
// poles), on this project's 2-core AMD EPYC VM: 9.0 ns (AVX2), 18 ns (SSE2); the tridiagonal
// loop took 40 ns (its additions in one chain).
#ifndef SYSID_INTERNAL_MODAL_SIMULATION_H_
#define SYSID_INTERNAL_MODAL_SIMULATION_H_

#include <Eigen/Dense>
#include <cstddef>
#include <vector>

#include "internal/simd.h"

namespace sysid::internal {

class ModalSimulator {
 public:
  /// True when A is block diagonal with 1 x 1 and 2 x 2 blocks (blocks taken greedily from
  /// the top: rows r, r + 1 form a block when A(r, r + 1) or A(r + 1, r) is nonzero).
  static bool Applies(const Eigen::MatrixXd& A);

  /// From the zero state. Requires Applies(A), B of n and C of n entries.
  ModalSimulator(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, const Eigen::RowVectorXd& C,
                 double D);

  /// y[k] for u[k], k < len, continuing from the state the previous call left (the fastest
  /// variant the CPU supports).
  void Run(const double* u, double* y, std::ptrdiff_t len);
  /// The same by the given variant (kAvx2 only when CpuHasAvx2()).
  void Run(SimdVariant variant, const double* u, double* y, std::ptrdiff_t len);

  /// The state, in the model's order.
  Eigen::VectorXd State() const;

  /// The coefficients and states, each array padded to a multiple of 4 entries (public for the
  /// kernels in modal_simulation.cc).
  struct Arrays {
    std::ptrdiff_t pairs4 = 0, singles4 = 0;  // padded counts of 2 x 2 and 1 x 1 blocks
    std::vector<double> a11, a12, a21, a22, b1, b2, c1, c2, p, q;  // 2 x 2 blocks
    std::vector<double> a, b, c, s;                                // 1 x 1 blocks
    double D = 0.0;
  };

 private:
  Arrays m_;
  std::vector<Eigen::Index> pair_at_, single_at_;  // each block's first row in A
};

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_MODAL_SIMULATION_H_
