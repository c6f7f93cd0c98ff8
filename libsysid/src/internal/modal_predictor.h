// A SISO model in real modal coordinates with an optional innovations gain, parametrised for
// prediction-error refinement (sysid/refine.h), and its analytic Jacobian.
//
// Innovations form ([Ljung1999], Section 4.3, eq. (4.84)):
//   x(k+1) = A x(k) + B u(k) + K e(k),   y(k) = C x(k) + D u(k) + e(k),   x(0) = x0,
// whose one-step predictor is x^(k+1) = A x^(k) + B u(k) + K e(k), e(k) = y(k) - C x^(k) - D u(k).
// With K = 0 it is the simulation (output-error) model: e is the simulation error.
// A is block diagonal: a 1 x 1 block p per real pole, a 2 x 2 block [[a, -b], [b, a]] per complex
// pair a +- jb (the real modal form identification returns). C is fixed, block by block: g
// (real pole) or [g, 0] (pair), with g chosen once so that each block's B and C have equal norms;
// the rotations and scalings that commute with a block would otherwise be free directions. In
// complex notation a pair's state is z = x1 + j x2, A acts as z -> p z with p = a + jb, B as
// beta = B1 + j B2, K as kappa = K1 + j K2, and the block's output is g Re z.
//
// Parameters theta, in this order: per block (a, b, B1, B2) or (p, B); D; with the noise model K
// (n entries, state order); x0 (n entries). 3n + 1 parameters, 4n + 1 with K: minimal (the
// transfer functions G and H of order n have 2n + 1 and 2n free coefficients, plus n for x0).
//
// Jacobian of e with respect to theta (the output sensitivities are simulations of small systems
// driven by the state, the input and the prediction error): e = H^{-1} (y - G u - C A^k x0) with
// H = 1 + C (zI - A)^{-1} K, so de/dtheta = H^{-1} v_theta, where for a pair (complex notation,
// each recursion from zero at k = 0)
//   a, b:   v = -g Re s, +g Im s,   s(k+1) = p s(k) + z^(k)     (z^: the predictor's state)
//   B1, B2: v = -g Re w, +g Im w,   w(k+1) = p w(k) + u(k)
//   K1, K2: v = -g Re o, +g Im o,   o(k+1) = p o(k) + e(k)
//   x0:     v = -g Re p^k, +g Im p^k;      D: v = -u(k)
// (the same with real numbers for a real pole), and H^{-1} is the predictor's error filter
// d(k+1) = A d(k) + K f(k), f(k) = v(k) - C d(k), d(0) = 0: block-diagonal A plus a rank-one
// coupling, O(n) per sample and column. Without the noise model H = 1. Derivation: differentiate
// the predictor; the terms in the state sensitivity driven through K are what H^{-1} undoes.
#ifndef SYSID_INTERNAL_MODAL_PREDICTOR_H_
#define SYSID_INTERNAL_MODAL_PREDICTOR_H_

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "sysid/state_space.h"

namespace sysid::internal {

class ModalPredictor {
 public:
  /// The real modal form of `sys` (eigenvectors of A; residue r of each pole), with K = 0 and
  /// x0 = 0. Returns an empty message on success, else why the modal form is unusable (an
  /// eigenvector matrix with condition above `max_condition`: nearly coincident poles).
  std::string Build(const StateSpace& sys, double max_condition);

  /// Adds (true) or removes K from the parameters; K starts at zero.
  void SetNoiseModel(bool on);
  bool noise_model() const { return noise_model_; }

  int states() const { return n_; }
  int parameters() const { return static_cast<int>(theta_.size()); }
  /// Index of the first x0 parameter (the last n).
  int x0_offset() const { return parameters() - n_; }
  const Eigen::VectorXd& theta() const { return theta_; }
  void set_theta(const Eigen::VectorXd& t) { theta_ = t; }

  /// The model of theta (A, B, C, D in modal coordinates) at sample rate fs.
  StateSpace Model(const Eigen::VectorXd& theta, double fs) const;
  Eigen::VectorXd X0(const Eigen::VectorXd& theta) const { return theta.tail(n_); }
  /// K of theta (zeros without the noise model).
  Eigen::VectorXd Gain(const Eigen::VectorXd& theta) const;
  /// Largest |pole| of A, and of the predictor's A - K C (the same without the noise model).
  double MaxPoleRadius(const Eigen::VectorXd& theta) const;
  double PredictorRadius(const Eigen::VectorXd& theta) const;

  /// Sum of squared prediction errors over the record; with JtJ and Jte (both or neither) the
  /// normal equations J^T J, J^T e of the Jacobian J = de/dtheta, accumulated in blocks of rows
  /// (memory O(p^2), not O(N p)). `e` and `J` (optional, for tests) receive the errors and the
  /// whole N x p Jacobian. Infinite when the prediction overflows.
  double Evaluate(const Eigen::VectorXd& theta, const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                  Eigen::MatrixXd* JtJ, Eigen::VectorXd* Jte, Eigen::VectorXd* e = nullptr,
                  Eigen::MatrixXd* J = nullptr) const;

 private:
  struct Block {
    bool pair;  // 2 x 2 block
    int state;  // first state
    int param;  // first parameter
    double g;   // fixed output gain
  };
  std::vector<Block> blocks_;
  int n_ = 0;
  bool noise_model_ = false;
  Eigen::VectorXd theta_;
};

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_MODAL_PREDICTOR_H_
