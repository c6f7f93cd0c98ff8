// One-dimensional searches shared by the library's refinements, each written once: header-only
// templates on a callable f(double) -> double.
//   Zeroin                Brent's root finder (R. P. Brent, "Algorithms for Minimization
//                         without Derivatives", 1973, ch. 4): the margins' crossings.
//   BrentMinimize         Brent's minimizer ("localmin", ibid., ch. 5: golden section with
//                         parabolic interpolation): the modulus margin, the Bode peak.
//   GoldenSectionMaximum  golden-section search for a maximum of a unimodal f on [a, b]
//                         (J. Kiefer, "Sequential minimax search for a maximum", Proc. AMS 4,
//                         1953): the sparse peak of SummarizeSparseResponse.
#ifndef SYSID_INTERNAL_LINE_SEARCH_H_
#define SYSID_INTERNAL_LINE_SEARCH_H_

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace sysid::internal {

/// Brent's root finder on [a, b] with fa = f(a), fb = f(b) of opposite signs; absolute tolerance
/// `tol` in x (plus 4 eps |x|). At most 300 steps. Returns as soon as an f value is not finite
/// (the caller then rejects the point).
template <typename F>
double Zeroin(const F& f, double a, double b, double fa, double fb, double tol) {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  double c = b, fc = fb, d = b - a, e = d;
  for (int iter = 0; iter < 300; ++iter) {
    if ((fb > 0 && fc > 0) || (fb < 0 && fc < 0)) {
      c = a;
      fc = fa;
      d = e = b - a;
    }
    if (std::abs(fc) < std::abs(fb)) {  // b, the best point so far, is c: swap them; a = old b
      a = b;
      fa = fb;
      std::swap(b, c);
      std::swap(fb, fc);
    }
    const double tol1 = 2 * kEps * std::abs(b) + 0.5 * tol;
    const double xm = 0.5 * (c - b);
    if (std::abs(xm) <= tol1 || fb == 0) return b;
    if (std::abs(e) >= tol1 && std::abs(fa) > std::abs(fb)) {
      const double s = fb / fa;
      double p, q;
      if (a == c) {
        p = 2 * xm * s;
        q = 1 - s;
      } else {
        const double qq = fa / fc, r = fb / fc;
        p = s * (2 * xm * qq * (qq - r) - (b - a) * (r - 1));
        q = (qq - 1) * (r - 1) * (s - 1);
      }
      if (p > 0) q = -q;
      p = std::abs(p);
      if (2 * p < std::min(3 * xm * q - std::abs(tol1 * q), std::abs(e * q))) {
        e = d;
        d = p / q;
      } else {
        d = xm;
        e = d;
      }
    } else {
      d = xm;
      e = d;
    }
    a = b;
    fa = fb;
    b += std::abs(d) > tol1 ? d : std::copysign(tol1, xm);
    fb = f(b);
    if (!std::isfinite(fb)) return b;  // the caller rejects the root
  }
  return b;
}

/// Brent's minimizer of f on [a, b], starting from x0 in [a, b] with f0 = f(x0). Stops when x
/// is known to rel_tol |x| + abs_tol (at most 200 steps).
struct BrentMinimum {
  double x = 0, fx = 0;  ///< the minimizer found and f there
  double a = 0, b = 0;   ///< the final bracket of x
  int evaluations = 0;   ///< of f, not counting f0
};
template <typename F>
BrentMinimum BrentMinimize(const F& f, double a, double b, double x0, double f0, double rel_tol,
                           double abs_tol) {
  constexpr double kGold = 0.3819660112501051;  // (3 - sqrt(5)) / 2
  BrentMinimum out;
  double x = x0, w = x0, v = x0, fx = f0, fw = f0, fv = f0, d = 0, e = 0;
  for (int iter = 0; iter < 200; ++iter) {
    const double xm = 0.5 * (a + b);
    const double tol1 = abs_tol + rel_tol * std::abs(x), tol2 = 2 * tol1;
    if (std::abs(x - xm) <= tol2 - 0.5 * (b - a)) break;
    bool golden = true;
    if (std::abs(e) > tol1) {
      double r = (x - w) * (fx - fv), q = (x - v) * (fx - fw), p = (x - v) * q - (x - w) * r;
      q = 2 * (q - r);
      if (q > 0) p = -p;
      q = std::abs(q);
      const double etemp = e;
      e = d;
      if (!(std::abs(p) >= std::abs(0.5 * q * etemp) || p <= q * (a - x) || p >= q * (b - x))) {
        d = p / q;  // parabolic step
        const double u = x + d;
        if (u - a < tol2 || b - u < tol2) d = std::copysign(tol1, xm - x);
        golden = false;
      }
    }
    if (golden) {
      e = (x >= xm ? a : b) - x;  // golden-section step
      d = kGold * e;
    }
    const double u = std::abs(d) >= tol1 ? x + d : x + std::copysign(tol1, d);
    const double fu = f(u);
    ++out.evaluations;
    if (fu <= fx) {
      (u >= x ? a : b) = x;
      v = w;
      fv = fw;
      w = x;
      fw = fx;
      x = u;
      fx = fu;
    } else {
      (u < x ? a : b) = u;
      if (fu <= fw || w == x) {
        v = w;
        fv = fw;
        w = u;
        fw = fu;
      } else if (fu <= fv || v == x || v == w) {
        v = u;
        fv = fu;
      }
    }
  }
  out.x = x;
  out.fx = fx;
  out.a = a;
  out.b = b;
  return out;
}

/// Golden-section search for the maximum of f on [*a, *b]: at most `max_steps` steps, each
/// shrinking the bracket by (sqrt(5) - 1) / 2 = 0.618 with one evaluation, stopping early when
/// the bracket is 4 ulps of *b wide. Returns (x, f(x)) for the better of the two inner points;
/// on return [*a, *b] is the final bracket and *evaluations has been increased by the number of
/// evaluations (2 + steps).
template <typename F>
std::pair<double, double> GoldenSectionMaximum(const F& f, double* a, double* b, int max_steps,
                                               int* evaluations) {
  const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
  double lo = *a, hi = *b;
  double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  *evaluations += 2;
  for (int i = 0; i < max_steps && hi - lo > 4 * std::numeric_limits<double>::epsilon() * hi; ++i) {
    if (f1 > f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - golden * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + golden * (hi - lo);
      f2 = f(x2);
    }
    ++*evaluations;
  }
  *a = lo;
  *b = hi;
  return {f1 > f2 ? x1 : x2, std::max(f1, f2)};
}

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_LINE_SEARCH_H_
