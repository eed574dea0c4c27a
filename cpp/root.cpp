// One concern: the bracketed root finder of root.hpp, on Boost.Math's TOMS 748 (the cmeel-boost headers).
#include "root.hpp"

#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <cstdint>
#include <limits>

namespace uvms_native {

namespace {

constexpr double EPS = std::numeric_limits<double>::epsilon();
// solve_event_equation's brentq: xtol = rtol = 4 eps
constexpr double XTOL = 4.0 * EPS, RTOL = 4.0 * EPS;
// f's evaluations at most: TOMS 748 at least halves the bracket every 4 of them (Alefeld, Potra and Shi, 1995),
// and a bracket [a, b] with |a|, |b| <= b - a (an integration step's, from t_old > 0 on) is 4 eps |x| wide
// after log2(1 / (2 eps)) = 52 halvings: so this converges where the interpolation steps do not (a multiple
// root), as bisection would (the usual case takes 5 to 25, bisection about 50)
constexpr std::uintmax_t MAX_EVALUATIONS = 4 * 64;

}  // namespace

double bracketed_root(const std::function<double(double)> &f, double a, double b, double fa, double fb) {
  if (fa == 0.0) return a;
  if (fb == 0.0) return b;
  // brentq stops once the bracket is narrower than xtol + rtol |x|
  const auto narrow = [](double low, double high) {
    return std::abs(high - low) < XTOL + RTOL * std::abs(0.5 * (low + high));
  };
  std::uintmax_t evaluations = MAX_EVALUATIONS;
  const auto [low, high] = boost::math::tools::toms748_solve(f, a, b, fa, fb, narrow, evaluations);
  return low == high ? low : 0.5 * (low + high);
}

}  // namespace uvms_native
