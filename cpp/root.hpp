// The root of a bracketed scalar equation, for the event location of a native run (run.cpp), as scipy's
// solve_ivp locates its events (scipy.integrate._ivp.ivp.solve_event_equation: brentq with xtol = rtol = 4 eps).
#pragma once

#include <functional>

namespace uvms_native {

// A root of f on [a, b], f continuous with f(a) = fa and f(b) = fb of opposite signs (or one of them zero):
// by Alefeld, Potra and Shi's TOMS 748 (Boost.Math's toms748_solve, a bracketing method of Brent's family),
// to the bracket width brentq stops at in solve_ivp, 4 eps + 4 eps |x| (its midpoint; an end where f is zero).
double bracketed_root(const std::function<double(double)> &f, double a, double b, double fa, double fb);

}  // namespace uvms_native
