#include "sysid/arx.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "internal/hankel_gram.h"
#include "sysid/data_scale.h"
#include "sysid/input_matrices.h"

namespace sysid {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string ArxOptions::Validate() const {
  if (na < 0) return "'na' is " + std::to_string(na) + ", must be >= 0";
  if (nb < 1) return "'nb' is " + std::to_string(nb) + ", must be >= 1";
  if (nk < 0) return "'nk' is " + std::to_string(nk) + ", must be >= 0";
  if (!(max_pole_radius > 0 && max_pole_radius <= 1)) return "'max_pole_radius' must be in (0, 1]";
  return "";
}

StateSpace TransferFunctionToStateSpace(const VectorXd& num, const VectorXd& den, double fs) {
  if (den.size() == 0 || den(0) != 1.0) {
    throw std::invalid_argument("TransferFunctionToStateSpace: den(0) must be 1");
  }
  const Index n = std::max(num.size(), den.size()) - 1;
  VectorXd b = VectorXd::Zero(n + 1), a = VectorXd::Zero(n + 1);
  b.head(num.size()) = num;
  a.head(den.size()) = den;
  StateSpace s;
  s.sample_rate_hz = fs;
  s.A = MatrixXd::Zero(n, n);
  s.B.resize(n);
  s.C = Eigen::RowVectorXd::Zero(n);
  s.D = b(0);
  for (Index k = 0; k < n; ++k) {
    s.A(k, 0) = -a(k + 1);
    if (k + 1 < n) s.A(k, k + 1) = 1.0;
    s.B(k) = b(k + 1) - a(k + 1) * b(0);
  }
  if (n > 0) s.C(0) = 1.0;
  return s;
}

ArxResult IdentifyArx(const VectorXd& u_in, const VectorXd& y_in, double fs,
                      const ArxOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string err = options.Validate(); !err.empty()) {
    throw std::invalid_argument("IdentifyArx: " + err);
  }
  if (u_in.size() != y_in.size() || !u_in.allFinite() || !y_in.allFinite()) {
    throw std::invalid_argument("IdentifyArx: u and y must be finite and of equal length");
  }
  const int na = options.na, nb = options.nb, nk = options.nk;
  const Index N = u_in.size();
  const int k0 = std::max(na, nk + nb - 1);  // first sample with every regressor available
  const Index rows = N - k0;
  const int p = na + nb;
  if (rows < 4 * p + 10) {
    throw std::invalid_argument("the record has " + std::to_string(N) +
                                " samples; ARX with na " + std::to_string(na) + ", nb " +
                                std::to_string(nb) + ", nk " + std::to_string(nk) +
                                " needs at least " + std::to_string(k0 + 4 * p + 10) +
                                " (record longer data or lower the orders)");
  }
  CheckDynamicRange(u_in, "u");
  CheckDynamicRange(y_in, "y");
  // Fit on u / s_u and y / s_y (exact powers of two); the numerator is scaled back at the end.
  const double su = PowerOfTwoScale(u_in), sy = PowerOfTwoScale(y_in);
  VectorXd u = u_in / su, y = y_in / sy;
  if (options.detrend) {
    u.array() -= u.mean();
    y.array() -= y.mean();
  }
  if (!(u.squaredNorm() > 0)) {
    throw std::invalid_argument(
        "the input is constant: it is not persistently exciting (record the response to white "
        "noise or another broadband input)");
  }

  // Regressor at time k: [-y(k-1) .. -y(k-na), u(k-nk) .. u(k-nk-nb+1)], target y(k), for
  // k = k0..N-1. A signal lagged by d is the Hankel row with offset k0 - d.
  const int R = k0 + 1;
  const MatrixXd Gyy = internal::HankelGram(y, y, R, rows, true);
  const MatrixXd Guu = internal::HankelGram(u, u, R, rows, true);
  const MatrixXd Guy = internal::HankelGram(u, y, R, rows, false);
  auto off_y = [&](int lag) { return k0 - lag; };
  auto off_u = [&](int m) { return k0 - (nk + m); };  // m = 0..nb-1
  MatrixXd G(p, p);
  VectorXd g(p);
  for (int r = 0; r < p; ++r) {
    const bool ry = r < na;
    const int orr = ry ? off_y(r + 1) : off_u(r - na);
    const double sr = ry ? -1.0 : 1.0;
    g(r) = sr * (ry ? Gyy(orr, k0) : Guy(orr, k0));
    for (int c = 0; c < p; ++c) {
      const bool cy = c < na;
      const int oc = cy ? off_y(c + 1) : off_u(c - na);
      const double sc = cy ? -1.0 : 1.0;
      double v;
      if (ry && cy) v = Gyy(orr, oc);
      else if (!ry && !cy) v = Guu(orr, oc);
      else if (!ry && cy) v = Guy(orr, oc);
      else v = Guy(oc, orr);
      G(r, c) = sr * sc * v;
    }
  }
  VectorXd s(p);
  for (int r = 0; r < p; ++r) s(r) = G(r, r) > 0 ? 1.0 / std::sqrt(G(r, r)) : 0.0;
  Eigen::LDLT<MatrixXd> ldlt(s.asDiagonal() * G * s.asDiagonal());
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) {
    throw std::invalid_argument(
        "the ARX regressors are linearly dependent (the input is not persistently exciting of "
        "order " + std::to_string(nb) + ", or the orders exceed the data's): lower na/nb or "
        "record a broadband input");
  }
  const VectorXd theta = s.asDiagonal() * ldlt.solve(s.asDiagonal() * g);

  ArxResult result;
  result.a = theta.head(na);
  result.b = theta.tail(nb);
  const double yy = Gyy(k0, k0);
  result.rms_residual =
      std::sqrt(std::max(0.0, yy - 2 * theta.dot(g) + theta.dot(G * theta)) / double(rows));

  const int n = std::max(na, nk + nb - 1);
  VectorXd num = VectorXd::Zero(n + 1), den = VectorXd::Zero(n + 1);
  den(0) = 1.0;
  den.segment(1, na) = result.a;
  num.segment(nk, nb) = result.b;
  result.model = TransferFunctionToStateSpace(num, den, fs);

  if (n > 0) {
    result.max_pole_radius_before = result.model.MaxPoleRadius();
    if (options.stabilize && result.max_pole_radius_before >= options.max_pole_radius) {
      const StabilizeResult st = StabilizeByReflection(result.model.A, options.max_pole_radius);
      InputMatricesOptions bd;
      bd.estimate_d = nk == 0;
      const Eigen::RowVectorXd C = result.model.C * st.U;
      const InputMatricesResult fit = EstimateInputMatrices(st.A, C, u, y, bd);
      result.model.A = st.A;
      result.model.B = fit.B;
      result.model.C = C;
      result.model.D = fit.D;
      result.stabilized = true;
      result.reflected_poles = st.reflected;
      result.warnings.push_back(
          "the ARX estimate had " + std::to_string(st.reflected) +
          " pole(s) on or outside the unit circle: reflected inside (p -> 1/conj(p)) and the "
          "numerator re-fitted by least squares on the simulation error; 'stabilize' off keeps "
          "them");
    }
  }
  {
    const double gain = sy / su;
    result.b *= gain;
    result.model.B *= gain;
    result.model.D *= gain;
    result.rms_residual *= sy;
  }
  if (!result.model.A.allFinite() || !result.model.B.allFinite()) {
    result.success = false;
    result.message = "the ARX model is not finite";
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result.summary = MakeSummary(result.success ? SummaryStatus::kOk : SummaryStatus::kFailed,
                               result.message, result.warnings, result.seconds);
  return result;
}

}  // namespace sysid
