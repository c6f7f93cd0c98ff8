// The one file that instantiates Eigen's Levenberg-Marquardt (unsupported/NonLinearOptimization,
// the MINPACK lmder port): heavy template code, kept here (docs/build.md, compile time).
#include "sysid/refine.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/NonLinearOptimization>

#include "internal/enum_name.h"
#include "internal/modal_predictor.h"
#include "sysid/data_scale.h"
#include "sysid/validation.h"

namespace sysid {
namespace {

using internal::ModalPredictor;

// Eigenvalues of the diagonally scaled J^T J below this fraction of the largest are treated as
// zero in its square root (the same rule as internal/normal_equations.cc): a direction the data
// cannot determine is flat for LM instead of a huge step.
constexpr double kRcond = 1e-13;

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// The least-squares problem min |e(theta)|^2 as LM sees it: residual f = [R^{-T} J^T e; t] with
// t = sqrt(|e|^2 - |R^{-T} J^T e|^2) and Jacobian [R; 0], R^T R = J^T J (refine.h, step 3):
// |f| = |e|, [R; 0]^T f = J^T e, [R; 0]^T [R; 0] = J^T J, which is all lmder uses.
class NormalEquationFunctor {
 public:
  typedef double Scalar;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  typedef Eigen::VectorXd InputType;
  typedef Eigen::VectorXd ValueType;
  typedef Eigen::MatrixXd JacobianType;

  NormalEquationFunctor(const ModalPredictor& mp, const Eigen::VectorXd& u,
                        const Eigen::VectorXd& y, const RefineOptions& o, double guard_radius)
      : mp_(mp), u_(u), y_(y), o_(o), guard_(guard_radius), p_(mp.parameters()) {}

  int inputs() const { return p_; }
  int values() const { return p_ + 1; }
  int evaluations() const { return evaluations_; }
  int rejected_unstable() const { return rejected_unstable_; }

  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) {
    f.setZero(p_ + 1);
    // A rejected trial: any norm of at least 10 |e| makes lmder's actual reduction -1 and
    // shrinks its trust region tenfold; the first p components do not matter then.
    const double reject = 1e3 * std::sqrt(accepted_sse_ < INFINITY ? accepted_sse_ : 1.0) + 1.0;
    if (!Admissible(x)) {
      ++rejected_unstable_;
      f(p_) = reject;
      return 0;
    }
    ++evaluations_;
    const double sse = mp_.Evaluate(x, u_, y_, nullptr, nullptr);
    if (!std::isfinite(sse)) {
      f(p_) = reject;
      return 0;
    }
    if (!(sse < accepted_sse_)) {
      // lmder accepts a step only when the cost decreased (ratio >= 1e-4 > 0): without the
      // Jacobian, |f| = |e| is all it needs.
      f(p_) = std::sqrt(sse);
      return 0;
    }
    Compute(x, &cache_[next_]);
    f = cache_[next_].f;
    next_ = 1 - next_;
    return 0;
  }

  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& fjac) {
    const Entry* hit = nullptr;
    for (const Entry& c : cache_)
      if (c.x.size() == x.size() && c.x == x) hit = &c;
    if (!hit) {
      Compute(x, &cache_[next_]);
      hit = &cache_[next_];
      next_ = 1 - next_;
    }
    accepted_sse_ = hit->sse;
    fjac.setZero(p_ + 1, p_);
    fjac.topRows(p_) = hit->R;
    return 0;
  }

 private:
  struct Entry {
    Eigen::VectorXd x, f;
    Eigen::MatrixXd R;
    double sse = INFINITY;
  };

  bool Admissible(const Eigen::VectorXd& x) const {
    if (o_.keep_stable && !(mp_.MaxPoleRadius(x) <= guard_)) return false;
    // The predictor A - K C must be stable for the prediction errors to mean anything.
    if (mp_.noise_model() && !(mp_.PredictorRadius(x) <= guard_)) return false;
    return true;
  }

  void Compute(const Eigen::VectorXd& x, Entry* c) {
    ++evaluations_;
    Eigen::MatrixXd JtJ;
    Eigen::VectorXd Jte;
    c->x = x;
    c->sse = mp_.Evaluate(x, u_, y_, &JtJ, &Jte);
    c->f.setZero(p_ + 1);
    c->R.setZero(p_, p_);
    if (!std::isfinite(c->sse)) {
      c->f(p_) = 1e300;
      return;
    }
    // Square root of the diagonally scaled J^T J = S^{-1} M S^{-1}: M = V L V^T,
    // R = L^{1/2} V^T S^{-1}, R^{-T} J^T e = L^{-1/2} V^T S J^T e.
    Eigen::VectorXd s(p_), sinv(p_);
    for (int i = 0; i < p_; ++i) {
      const double d = JtJ(i, i);
      s(i) = d > 0 ? 1.0 / std::sqrt(d) : 0.0;
      sinv(i) = d > 0 ? std::sqrt(d) : 0.0;
    }
    const Eigen::MatrixXd M = s.asDiagonal() * JtJ * s.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
    if (eig.info() != Eigen::Success) {
      c->f(p_) = std::sqrt(c->sse);
      return;
    }
    const Eigen::VectorXd lam = eig.eigenvalues();
    const double lmax = lam.cwiseAbs().maxCoeff();
    Eigen::VectorXd f1 = eig.eigenvectors().transpose() * (s.asDiagonal() * Jte);
    Eigen::VectorXd root(p_);
    for (int i = 0; i < p_; ++i) {
      if (lam(i) > kRcond * lmax) {
        root(i) = std::sqrt(lam(i));
        f1(i) /= root(i);
      } else {
        root(i) = 0.0;
        f1(i) = 0.0;
      }
    }
    c->R = root.asDiagonal() * eig.eigenvectors().transpose() * sinv.asDiagonal();
    c->f.head(p_) = f1;
    c->f(p_) = std::sqrt(std::max(0.0, c->sse - f1.squaredNorm()));
  }

  const ModalPredictor& mp_;
  const Eigen::VectorXd& u_;
  const Eigen::VectorXd& y_;
  const RefineOptions& o_;
  const double guard_;  // the largest pole radius a step may reach
  const int p_;
  Entry cache_[2];
  int next_ = 0;
  double accepted_sse_ = INFINITY;
  int evaluations_ = 0;
  int rejected_unstable_ = 0;
};

const char* LmMessage(Eigen::LevenbergMarquardtSpace::Status s) {
  using namespace Eigen::LevenbergMarquardtSpace;
  switch (s) {
    case RelativeReductionTooSmall:
      return "the relative reduction of the cost fell below the function tolerance";
    case RelativeErrorTooSmall:
      return "the relative step fell below the parameter tolerance";
    case RelativeErrorAndReductionTooSmall:
      return "the relative reduction and step fell below their tolerances";
    case CosinusTooSmall:
      return "the gradient is orthogonal to the residual";
    case TooManyFunctionEvaluation:
      return "the limit on cost evaluations was reached";
    case FtolTooSmall:
    case XtolTooSmall:
    case GtolTooSmall:
      return "no further reduction is possible in double precision";
    default:
      return "stopped";
  }
}

struct Stage {
  Eigen::VectorXd theta;
  double sse = 0;
  int iterations = 0, evaluations = 0, rejected = 0;
  bool converged = false;
  std::string message;
};

Stage RunLevenbergMarquardt(const ModalPredictor& mp, const Eigen::VectorXd& u,
                            const Eigen::VectorXd& y, const RefineOptions& o, double guard_radius) {
  Stage st;
  NormalEquationFunctor functor(mp, u, y, o, guard_radius);
  Eigen::LevenbergMarquardt<NormalEquationFunctor> lm(functor);
  lm.parameters.ftol = o.function_tolerance;
  lm.parameters.xtol = o.parameter_tolerance;
  lm.parameters.gtol = 0.0;
  // Evaluations are bounded by the iterations below; this only stops a runaway inner loop.
  lm.parameters.maxfev = 100 * (static_cast<Eigen::DenseIndex>(o.max_iterations) + 1);
  Eigen::VectorXd x = mp.theta();
  auto status = lm.minimizeInit(x);
  if (status == Eigen::LevenbergMarquardtSpace::ImproperInputParameters) {
    st.theta = mp.theta();
    st.sse = INFINITY;
    st.message = "improper input to the optimiser";
    return st;
  }
  st.message = "the iteration limit was reached";
  while (st.iterations < o.max_iterations) {
    status = lm.minimizeOneStep(x);
    ++st.iterations;
    if (status != Eigen::LevenbergMarquardtSpace::Running) {
      st.converged = status != Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation;
      st.message = LmMessage(status);
      break;
    }
  }
  st.theta = x;
  st.sse = mp.Evaluate(x, u, y, nullptr, nullptr);
  st.evaluations = functor.evaluations();
  st.rejected = functor.rejected_unstable();
  return st;
}

}  // namespace

std::string RefineOptions::Validate() const {
  if (max_iterations < 1 || max_iterations > 10000) {
    return "max_iterations is " + std::to_string(max_iterations) + ": give 1 to 10000";
  }
  if (!(function_tolerance >= 0 && function_tolerance < 1)) {
    return "function_tolerance is " + Num(function_tolerance) + ": give a value in [0, 1)";
  }
  if (!(parameter_tolerance >= 0 && parameter_tolerance < 1)) {
    return "parameter_tolerance is " + Num(parameter_tolerance) + ": give a value in [0, 1)";
  }
  if (!(max_pole_radius > 0 && max_pole_radius <= 1)) {
    return "max_pole_radius is " + Num(max_pole_radius) + ": give a value in (0, 1]";
  }
  if (!(max_eigenvector_condition >= 1)) {
    return "max_eigenvector_condition is " + Num(max_eigenvector_condition) + ": give >= 1";
  }
  return "";
}

const char* ToString(RefineStatus s) {
  static constexpr const char* kNames[] = {"converged", "iteration_limit", "no_improvement",
                                           "not_refined"};
  return internal::EnumName<RefineStatus::kNotRefined>(s, kNames, "?");
}

RefineResult RefineModel(const StateSpace& start, const Eigen::VectorXd& u_in,
                         const Eigen::VectorXd& y_in, const RefineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  if (const std::string err = options.Validate(); !err.empty()) {
    throw std::invalid_argument("RefineModel: " + err);
  }
  start.Validate();
  if (u_in.size() != y_in.size()) {
    throw std::invalid_argument("RefineModel: u has " + std::to_string(u_in.size()) +
                                " samples, y " + std::to_string(y_in.size()));
  }
  const int n = start.order();
  const Eigen::Index N = u_in.size();
  const int params = (options.noise_model ? 4 : 3) * n + 1;
  if (N <= params) {
    throw std::invalid_argument("the record has " + std::to_string(N) +
                                " samples, too few to refine " + std::to_string(params) +
                                " parameters (give a longer record or a lower order)");
  }
  CheckDynamicRange(u_in, "u");
  CheckDynamicRange(y_in, "y");
  // On u / s_u and y / s_y, powers of two (data_scale.h): the state is the same as the model's
  // (B s_u, C / s_y, D s_u / s_y), and scaling back is exact.
  const double su = PowerOfTwoScale(u_in), sy = PowerOfTwoScale(y_in);
  const Eigen::VectorXd u = ScaledSignal(u_in, su, options.detrend);
  const Eigen::VectorXd y = ScaledSignal(y_in, sy, options.detrend);
  const StateSpace scaled = ScaledModel(start, su, sy);
  const double ynorm2 = y.squaredNorm();
  auto fit = [&](double sse) {
    return ynorm2 > 0 ? 100.0 * (1.0 - std::sqrt(sse / ynorm2)) : -INFINITY;
  };

  RefineResult r;
  r.model = start;
  double sse_start = 0;  // the start's own sum of squares, with its least-squares x0
  auto finish = [&](RefineResult& res) {
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // The common summary (sysid/summary.h): an iteration that met a tolerance is kOk; one that
    // stopped at its budget or without improving did not converge; a start that cannot be
    // refined is a failure of the refinement (the start is returned).
    const SummaryStatus status = res.status == RefineStatus::kConverged ? SummaryStatus::kOk
                                 : res.status == RefineStatus::kNotRefined
                                     ? SummaryStatus::kFailed
                                     : SummaryStatus::kNotConverged;
    res.summary = MakeSummary(status, res.message, res.warnings, res.seconds);
    return res;
  };
  {
    // The start as it is, with its least-squares initial state.
    const Eigen::VectorXd e0 = y - Simulate(scaled, u);
    r.x0 = LeastSquaresInitialState(scaled, e0);
    const double sse0 = (e0 - Simulate(scaled, Eigen::VectorXd::Zero(N), r.x0)).squaredNorm();
    sse_start = sse0;
    r.cost_before = r.cost_after = r.simulation_cost_after = sse0 / N * sy * sy;
    r.fit_before = r.fit_after = fit(sse0);
    r.max_pole_radius = r.predictor_max_pole_radius = start.MaxPoleRadius();
  }
  if (options.noise_model) r.criterion = "prediction";
  if (!std::isfinite(r.cost_before)) {
    r.message = "the start model's simulation overflows on this record";
    return finish(r);
  }
  // A pole the stabilisation put exactly at max_pole_radius is inside (to rounding).
  const double tolerance = options.max_pole_radius * (1 + 1e-9);
  if (options.keep_stable && !(r.max_pole_radius <= tolerance)) {
    r.message = "the start model has a pole of radius " + Num(r.max_pole_radius) + ", not inside " +
                Num(options.max_pole_radius) + " (stabilise it first, or allow unstable models)";
    return finish(r);
  }

  ModalPredictor mp;
  if (const std::string why = mp.Build(scaled, options.max_eigenvector_condition); !why.empty()) {
    r.message = why + "; the start model is kept";
    return finish(r);
  }
  {
    // x0 of the modal form: the least-squares initial state there.
    Eigen::VectorXd theta = mp.theta();
    theta.tail(n).setZero();
    const StateSpace modal = mp.Model(theta, start.sample_rate_hz);
    const Eigen::VectorXd e0 = y - Simulate(modal, u);
    if (n > 0) theta.tail(n) = LeastSquaresInitialState(modal, e0);
    mp.set_theta(theta);
  }
  const double start_sse = mp.Evaluate(mp.theta(), u, y, nullptr, nullptr);
  if (!(start_sse > 0) || !std::isfinite(start_sse)) {
    r.status = RefineStatus::kNoImprovement;
    r.message = !(start_sse > 0) ? "the start fits the record exactly"
                                 : "the start's modal form overflows on this record";
    return finish(r);
  }

  // Steps may not take a pole beyond max_pole_radius, or beyond the start's (modal) largest
  // radius when rounding put that a little outside.
  const double guard = std::max(options.max_pole_radius, mp.MaxPoleRadius(mp.theta()));
  if (options.keep_stable && !(guard <= tolerance)) {
    r.message = "the start model's modal form has a pole of radius " +
                Num(mp.MaxPoleRadius(mp.theta())) + ", not inside " + Num(options.max_pole_radius);
    return finish(r);
  }
  Stage st = RunLevenbergMarquardt(mp, u, y, options, guard);
  r.iterations = st.iterations;
  r.evaluations = st.evaluations;
  r.rejected_unstable = st.rejected;
  Eigen::VectorXd theta = st.sse < start_sse ? st.theta : mp.theta();
  double sse = std::min(st.sse, start_sse);
  bool converged = st.converged;
  std::string message = st.message;
  const double simulation_sse = sse;
  const double predictor_guard = std::max(options.max_pole_radius, mp.MaxPoleRadius(theta));
  if (options.noise_model && !(predictor_guard <= tolerance)) {
    r.warnings.push_back(
        "no noise model: it needs a stable predictor A - K C, and with K = 0 "
        "that is A, which has a pole of radius " +
        Num(mp.MaxPoleRadius(theta)));
  } else if (options.noise_model) {
    mp.set_theta(theta);
    mp.SetNoiseModel(true);  // K = 0: the predictor is the simulation, same cost
    Stage pe = RunLevenbergMarquardt(mp, u, y, options, predictor_guard);
    r.iterations += pe.iterations;
    r.evaluations += pe.evaluations;
    r.rejected_unstable += pe.rejected;
    theta = mp.theta();
    if (pe.sse < sse) {
      theta = pe.theta;
      sse = pe.sse;
    }
    converged = pe.converged;
    message = "output error: " + message + "; prediction error: " + pe.message;
  }
  if (!(sse < sse_start)) {
    // Never worse than the start: compared with the cost of `start` itself (not of its modal
    // form, which differs from it by rounding).
    r.status = RefineStatus::kNoImprovement;
    r.message = "the cost did not decrease (" + message + "); the start model is kept";
    return finish(r);
  }
  StateSpace m = mp.Model(theta, start.sample_rate_hz);
  m.B /= su;
  m.C *= sy;
  m.D *= sy / su;
  m.provenance = start.provenance;
  r.model = m;
  r.x0 = mp.X0(theta);
  if (options.noise_model) r.K = mp.Gain(theta) / sy;
  r.cost_after = sse / N * sy * sy;
  r.fit_after = fit(sse);
  r.simulation_cost_after = simulation_sse / N * sy * sy;
  r.max_pole_radius = mp.MaxPoleRadius(theta);
  r.predictor_max_pole_radius = mp.PredictorRadius(theta);
  r.status = converged ? RefineStatus::kConverged : RefineStatus::kIterationLimit;
  r.message = message;
  return finish(r);
}

}  // namespace sysid
