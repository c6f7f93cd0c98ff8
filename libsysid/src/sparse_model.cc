#include "sysid/sparse_model.h"

#include <klu.h>

#include <Eigen/SparseLU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "internal/low_rank_adi.h"
#include "internal/number_format.h"
#include "internal/umfpack_pencil.h"
#include "sysid/error.h"
#include "sysid/file_io.h"

namespace sysid {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

std::string Str(double v) { return internal::FormatG(v, 6); }

std::string Dims(Index r, Index c) { return std::to_string(r) + " x " + std::to_string(c); }

// ------------------------------------------------------------------------------------------
// Sparse helpers.

SparseMatrixD Identity(int n) {
  SparseMatrixD I(n, n);
  I.setIdentity();
  I.makeCompressed();
  return I;
}

bool AllFinite(const SparseMatrixD& m) {
  for (Index k = 0; k < m.nonZeros(); ++k) {
    if (!std::isfinite(m.valuePtr()[k])) return false;
  }
  return true;
}

}  // namespace

// ------------------------------------------------------------------------------------------

void SparseDescriptor::Validate() const {
  const Index n = A.rows();
  if (A.cols() != n) {
    throw InputError(source, 0, 0, "A is " + Dims(A.rows(), A.cols()) + ", it must be square");
  }
  if (!identity_E() && (E.rows() != n || E.cols() != n)) {
    throw InputError(source, 0, 0,
                     "E is " + Dims(E.rows(), E.cols()) + " but A is " + Dims(n, n) +
                         " (E must have A's size, or be empty for the identity)");
  }
  if (B.size() != n) {
    throw InputError(source, 0, 0,
                     "B has " + std::to_string(B.size()) + " rows but A is " + Dims(n, n) +
                         " (B must be n x 1)");
  }
  if (C.size() != n) {
    throw InputError(source, 0, 0,
                     "C has " + std::to_string(C.size()) + " columns but A is " + Dims(n, n) +
                         " (C must be 1 x n)");
  }
  if (!AllFinite(A) || !AllFinite(E) || !B.allFinite() || !C.allFinite() || !std::isfinite(D)) {
    throw InputError(source, 0, 0, "the model has a non-finite entry (fix E, A, B, C or D)");
  }
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    throw InputError(source, 0, 0,
                     "sample rate " + Str(sample_rate_hz) + " Hz must be positive and finite");
  }
}

void SparseDescriptor::CheckNonsingularE() const {
  if (identity_E()) return;
  const std::string file = source.empty() ? std::string("E") : source + "_E.mtx";
  internal::Pencil pe = internal::MakePencil(E, SparseMatrixD(E.rows(), E.cols()));
  klu_common common;
  klu_defaults(&common);
  klu_symbolic* symbolic = klu_analyze(pe.n, pe.p.data(), pe.i.data(), &common);
  if (symbolic == nullptr) {
    throw std::runtime_error(file + ": KLU symbolic analysis failed (status " +
                             std::to_string(common.status) + ")");
  }
  klu_numeric* numeric = klu_factor(pe.p.data(), pe.i.data(), pe.x.data(), symbolic, &common);
  if (numeric == nullptr) {
    const int status = common.status, col = common.singular_col;
    klu_free_symbolic(&symbolic, &common);
    if (status == KLU_SINGULAR) {
      throw InputError(file, 0, 0,
                       "E is singular (a zero pivot in its sparse LU factorization at column " +
                           std::to_string(col + 1) +
                           "): the model is not a regular descriptor system E x(k+1) = A x(k) "
                           "+ B u(k) (remove the algebraic constraints or fix E)");
    }
    throw std::runtime_error(file + ": KLU factorization of E failed (status " +
                             std::to_string(status) + ")");
  }
  // Reciprocal pivot ratio min |u_ii| / max |u_ii| of the row-scaled LU (klu_rcond). The 1-norm
  // condition estimate (klu_condest) is not used: the beams of scripts/gen_beam.py are badly
  // scaled but regular (condest 2e14 at 200 states, pivot ratio 6e-12 at 200,000 states: the
  // stiffness of a fine mesh spans (elements)^4), and a condition number measures scaling as
  // much as singularity. A pivot ratio at or below eps means a pivot is at the rounding level
  // of the largest: numerically singular.
  const int ok = klu_rcond(symbolic, numeric, &common);
  const double rcond = common.rcond;
  klu_free_numeric(&numeric, &common);
  klu_free_symbolic(&symbolic, &common);
  if (!ok) throw std::runtime_error(file + ": KLU pivot ratio failed");
  const double kMinRcond = std::numeric_limits<double>::epsilon();
  if (!(rcond > kMinRcond)) {
    throw InputError(file, 0, 0,
                     "E is numerically singular (reciprocal pivot ratio " + Str(rcond) +
                         " of its sparse LU, at rounding level " + Str(kMinRcond) +
                         "): fix E or remove the algebraic constraints");
  }
}

SparseDescriptor ReadSparseDescriptor(const std::string& prefix, double sample_rate_hz) {
  auto file_exists = [](const std::string& p) {
    std::FILE* f = std::fopen(p.c_str(), "rb");
    if (f == nullptr) return false;
    std::fclose(f);
    return true;
  };
  SparseDescriptor sys;
  sys.source = prefix;
  sys.sample_rate_hz = sample_rate_hz;
  const std::string fa = prefix + "_A.mtx", fb = prefix + "_B.mtx", fc = prefix + "_C.mtx";
  const std::string fe = prefix + "_E.mtx", fd = prefix + "_D.mtx";
  // Every file's declared size first (the banner and size line: cheap), so that a mismatch is
  // found before a large matrix is read (issue 16: after 15 s).
  {
    const auto [ar, ac] = ReadMatrixMarketSize(fa);
    const long n = ar;
    if (ac != n) throw InputError(fa, 0, 0, "A is " + Dims(ar, ac) + ", it must be square");
    if (file_exists(fe)) {
      const auto [er, ec] = ReadMatrixMarketSize(fe);
      if (er != n || ec != n) {
        throw InputError(fe, 0, 0,
                         fe + " is " + Dims(er, ec) + " but " + fa + " is " + Dims(n, n) +
                             " (E and A must have the same size)");
      }
    }
    const auto [br, bc] = ReadMatrixMarketSize(fb);
    if (br != n || bc != 1) {
      throw InputError(fb, 0, 0,
                       fb + " is " + Dims(br, bc) + " but " + fa + " is " + Dims(n, n) +
                           " (B must be " + Dims(n, 1) + ": one input)");
    }
    const auto [cr, cc] = ReadMatrixMarketSize(fc);
    if (cr != 1 || cc != n) {
      throw InputError(fc, 0, 0,
                       fc + " is " + Dims(cr, cc) + " but " + fa + " is " + Dims(n, n) +
                           " (C must be " + Dims(1, n) + ": one output)");
    }
    if (file_exists(fd)) {
      const auto [dr, dc] = ReadMatrixMarketSize(fd);
      if (dr != 1 || dc != 1) {
        throw InputError(fd, 0, 0, fd + " is " + Dims(dr, dc) + " (D must be 1 x 1)");
      }
    }
  }
  sys.A = ReadMatrixMarket(fa);
  const Index n = sys.A.rows();
  if (sys.A.cols() != n) {
    throw InputError(fa, 0, 0, "A is " + Dims(n, sys.A.cols()) + ", it must be square");
  }
  if (file_exists(fe)) {
    sys.E = ReadMatrixMarket(fe);
    if (sys.E.rows() != n || sys.E.cols() != n) {
      throw InputError(fe, 0, 0,
                       fe + " is " + Dims(sys.E.rows(), sys.E.cols()) + " but " + fa + " is " +
                           Dims(n, n) + " (E and A must have the same size)");
    }
  }
  const SparseMatrixD B = ReadMatrixMarket(fb);
  if (B.rows() != n || B.cols() != 1) {
    throw InputError(fb, 0, 0,
                     fb + " is " + Dims(B.rows(), B.cols()) + " but " + fa + " is " + Dims(n, n) +
                         " (B must be " + Dims(n, 1) + ": one input)");
  }
  const SparseMatrixD C = ReadMatrixMarket(fc);
  if (C.rows() != 1 || C.cols() != n) {
    throw InputError(fc, 0, 0,
                     fc + " is " + Dims(C.rows(), C.cols()) + " but " + fa + " is " + Dims(n, n) +
                         " (C must be " + Dims(1, n) + ": one output)");
  }
  sys.B = VectorXd(B.col(0));
  sys.C = Eigen::RowVectorXd(C.row(0));
  if (file_exists(fd)) {
    const SparseMatrixD Dm = ReadMatrixMarket(fd);
    if (Dm.rows() != 1 || Dm.cols() != 1) {
      throw InputError(fd, 0, 0,
                       fd + " is " + Dims(Dm.rows(), Dm.cols()) + " (D must be 1 x 1)");
    }
    sys.D = Dm.coeff(0, 0);
  }
  sys.Validate();
  sys.CheckNonsingularE();
  return sys;
}

StateSpace ToDense(const SparseDescriptor& sys, int max_order) {
  const int n = sys.order();
  if (n > max_order) {
    throw std::invalid_argument("ToDense: the model has " + std::to_string(n) +
                                " states, above max_order " + std::to_string(max_order) +
                                " (dense methods are for small models)");
  }
  StateSpace out;
  out.sample_rate_hz = sys.sample_rate_hz;
  out.D = sys.D;
  out.C = sys.C;
  if (sys.identity_E()) {
    out.A = MatrixXd(sys.A);
    out.B = sys.B;
    return out;
  }
  Eigen::SparseLU<SparseMatrixD> lu;
  lu.compute(sys.E);
  if (lu.info() != Eigen::Success) {
    throw std::invalid_argument("ToDense: E is singular (" + lu.lastErrorMessage() + ")");
  }
  out.A = lu.solve(MatrixXd(sys.A));
  out.B = lu.solve(sys.B);
  return out;
}

// ------------------------------------------------------------------------------------------

struct SparseFrequencyEvaluator::Impl {
  explicit Impl(const SparseDescriptor& s)
      : B(s.B.cast<std::complex<double>>()),
        C(s.C.cast<std::complex<double>>()),
        D(s.D),
        sample_rate_hz(s.sample_rate_hz),
        lu(-s.A, s.identity_E() ? Identity(s.order()) : s.E,
           "frequency response of " + (s.source.empty() ? std::string("the model") : s.source)) {}
  VectorXcd B;
  Eigen::RowVectorXcd C;
  double D;
  double sample_rate_hz;
  internal::UmfPencil lu;  // -A + z E
};

SparseFrequencyEvaluator::SparseFrequencyEvaluator(const SparseDescriptor& sys) {
  sys.Validate();
  impl_ = std::make_unique<Impl>(sys);
}

SparseFrequencyEvaluator::~SparseFrequencyEvaluator() = default;

std::complex<double> SparseFrequencyEvaluator::AtZ(std::complex<double> z) const {
  Impl& m = *impl_;
  if (m.B.size() == 0) return m.D;
  if (!m.lu.Factor(z)) {
    return {std::numeric_limits<double>::infinity(), 0.0};  // z is a pole
  }
  VectorXcd x = m.B;
  m.lu.Solve(x, false);
  return m.D + (m.C * x).value();
}

std::complex<double> SparseFrequencyEvaluator::AtHz(double hz) const {
  const double w = 2.0 * M_PI * hz / impl_->sample_rate_hz;
  return AtZ(std::polar(1.0, w));
}

Eigen::VectorXcd SparseFrequencyEvaluator::AtHz(const std::vector<double>& hz) const {
  VectorXcd out(static_cast<Index>(hz.size()));
  for (size_t k = 0; k < hz.size(); ++k) out(static_cast<Index>(k)) = AtHz(hz[k]);
  return out;
}

// ------------------------------------------------------------------------------------------

// Messages name the option fields in quotes ('order', 'tolerance'), never a program's flags:
// flapkit maps the names to its flags (apps/flapkit/common.cc, FlagText).
std::string SparseReduceOptions::Validate() const {
  if (order < 1) return "'order' is " + std::to_string(order) + ", must be at least 1";
  if (!(tolerance > 0.0 && tolerance < 1.0)) {
    return "'tolerance' " + Str(tolerance) + " must be in (0, 1) (relative ADI residual)";
  }
  if (max_iterations < 1) {
    return "'max_iterations' is " + std::to_string(max_iterations) + ", must be at least 1";
  }
  if (shifts < 0) {
    return "'shifts' is " + std::to_string(shifts) + ", must be 0 (automatic) or more";
  }
  if (!(shift_reuse >= 0.0 && shift_reuse < 1.0)) {
    return "'shift_reuse' " + Str(shift_reuse) + " must be in [0, 1) (pseudo-hyperbolic distance)";
  }
  if (!(factorization_memory >= 0.0)) {
    return "'factorization_memory' " + Str(factorization_memory) + " must be 0 or more (bytes)";
  }
  return "";
}

LowRankGramians ComputeLowRankGramians(const SparseDescriptor& sys,
                                       const SparseReduceOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SparseReduceOptions checked = options;
  checked.order = std::max(1, options.order);  // not used here
  if (const std::string err = checked.Validate(); !err.empty()) throw InputError("", 0, 0, err);
  sys.Validate();
  // Cayley transform z = (1 + s) / (1 - s): z E - A = (s M - K) / (1 - s) with M = A + E,
  // K = A - E (docs/sparse.md). |z| < 1 <=> Re s < 0.
  const SparseMatrixD E = sys.identity_E() ? Identity(sys.order()) : sys.E;
  const SparseMatrixD M = sys.A + E;
  const SparseMatrixD K = sys.A - E;
  const double sqrt2 = std::sqrt(2.0);
  LowRankGramians result = internal::LowRankAdi(
      K, M, sqrt2 * sys.B, sqrt2 * VectorXd(sys.C.transpose()), options, sys.source);
  result.adi.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

namespace {

SparseReduceResult ReduceSparseSteps(const SparseDescriptor& sys,
                                     const SparseReduceOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string err = options.Validate(); !err.empty()) throw InputError("", 0, 0, err);
  sys.Validate();
  const int n = sys.order();
  if (options.order >= n) {
    throw InputError("", 0, 0,
                     "'order' " + std::to_string(options.order) + " must be below the model's " +
                         std::to_string(n) + " states");
  }
  SparseReduceResult result;
  LowRankGramians g = ComputeLowRankGramians(sys, options);
  result.adi = g.adi;
  auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  if (!g.adi.converged) {
    result.converged = false;
    result.message = g.adi.message;
    result.seconds = elapsed();
    return result;
  }

  // Square-root balanced truncation. With P = Zp Zp^T (discrete controllability Gramian of
  // (E^{-1} A, E^{-1} B)) and Y = Zq Zq^T (A^T Y A - E^T Y E + C^T C = 0), the observability
  // Gramian of (E^{-1} A, C) is Q = E^T Y E, so the HSVs are the singular values of
  // (E^T Zq)^T Zp = Zq^T E Zp (docs/sparse.md).
  const MatrixXd& Zp = g.Zp;
  const MatrixXd& Zq = g.Zq;
  int r = options.order;
  if (Zp.cols() == 0 || Zq.cols() == 0) {
    result.converged = false;
    result.message = "the model's Hankel singular values are all zero (B or C is zero)";
    result.seconds = elapsed();
    return result;
  }
  const MatrixXd EZp = sys.identity_E() ? MatrixXd(Zp) : MatrixXd(sys.E * Zp);
  const MatrixXd S = Zq.transpose() * EZp;
  Eigen::BDCSVD<MatrixXd> svd(S, Eigen::ComputeThinU | Eigen::ComputeThinV);
  result.hankel_singular_values = svd.singularValues();
  const VectorXd& hsv = result.hankel_singular_values;
  const Index available = hsv.size();
  if (r > available || !(hsv(r - 1) > 1e-14 * hsv(0))) {
    // Balancing divides by sqrt(sigma_i): states with sigma_i below 1e-14 sigma_1 carry no
    // information the factors resolve, so the model is cut at the numerical rank instead (the
    // reduced model is then as accurate as the Gramian factors allow).
    Index nonzero = 0;
    while (nonzero < available && hsv(nonzero) > 1e-14 * hsv(0)) ++nonzero;
    if (nonzero == 0) {
      result.converged = false;
      result.message = "the Gramian factors are numerically zero (no state is reachable and "
                       "observable)";
      result.seconds = elapsed();
      return result;
    }
    result.warnings.push_back("only " + std::to_string(nonzero) +
                              " Hankel singular values are numerically nonzero (above 1e-14 "
                              "sigma_1): the reduced model has " + std::to_string(nonzero) +
                              " states, not " + std::to_string(r));
    r = nonzero;
  }
  result.error_bound = 2.0 * hsv.tail(available - r).sum();
  const VectorXd s_inv_sqrt = hsv.head(r).cwiseSqrt().cwiseInverse();
  const MatrixXd U1 = svd.matrixU().leftCols(r), V1 = svd.matrixV().leftCols(r);
  const MatrixXd Tr = Zp * V1 * s_inv_sqrt.asDiagonal();  // n x r
  const MatrixXd Lt = s_inv_sqrt.asDiagonal() * U1.transpose() * Zq.transpose();  // r x n
  // A_r = T_l E^{-1} A T_r with T_l = Lt E: no E^{-1} is needed.
  StateSpace red;
  red.sample_rate_hz = sys.sample_rate_hz;
  red.A = Lt * MatrixXd(sys.A * Tr);
  red.B = Lt * sys.B;
  red.C = sys.C * Tr;
  red.D = sys.D;
  if (!red.A.allFinite() || !red.B.allFinite() || !red.C.allFinite()) {
    result.converged = false;
    result.message = "the reduced model is not finite";
    result.seconds = elapsed();
    return result;
  }
  // The approximate Hankel singular values come from Gramians known to a relative residual
  // `tolerance`; a perturbation of that size moves sigma_i^2 by up to about tolerance *
  // sigma_1^2, so values (and a bound) below sqrt(tolerance) * sigma_1 are not resolved.
  // Measured on the 200-state beam of scripts/gen_beam.py: at order 8 the bound 9.9e-8 is below
  // that level (4.5e-5) and the actual error, 1.0e-7, exceeds it; at order 6 (bound 4.8e-5) it
  // does not (2.2e-5).
  const double resolution = std::sqrt(options.tolerance) * hsv(0);
  if (result.error_bound < resolution) {
    result.warnings.push_back("the error bound " + internal::FormatG(result.error_bound, 3) +
                              " is below the resolution of the approximate Hankel singular "
                              "values (about sqrt('tolerance') * sigma_1 = " +
                              internal::FormatG(resolution, 3) +
                              "): the actual error can be larger (check with flapkit compare, "
                              "or lower 'tolerance')");
  }
  result.model = std::move(red);
  result.converged = true;
  result.seconds = elapsed();
  return result;
}

}  // namespace

SparseReduceResult ReduceSparse(const SparseDescriptor& sys, const SparseReduceOptions& options) {
  SparseReduceResult r = ReduceSparseSteps(sys, options);
  r.summary = MakeSummary(r.converged ? SummaryStatus::kOk : SummaryStatus::kNotConverged,
                          r.message, r.warnings, r.seconds);
  return r;
}

}  // namespace sysid
