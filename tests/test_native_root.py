"""The event location of a native run (cpp/root.hpp, ``_native.bracketed_root``): TOMS 748 to the bracket
width at which solve_ivp's brentq stops (scipy.integrate._ivp.ivp.solve_event_equation: xtol = rtol = 4 eps).

Tolerance: the returned root is the midpoint of a bracket narrower than 4 eps + 4 eps |x| that holds the root,
so it lies within half that width of the true root, plus the rounding of the known root itself (half an ulp).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from uvms_pin import _native

EPS = np.finfo(float).eps
#: functions with a known root in [a, b]: the Dottie number (cos x = x), sqrt 2, a root far from 0 (where the
#: relative tolerance dominates, as at the time of a late event), a near step, and a triple root, on which
#: interpolation gains nothing (brentq fails on it at this tolerance; TOMS 748 falls back on halving)
KNOWN = {
    "dottie": (lambda t: math.cos(t) - t, 0.0, 1.0, 0.7390851332151607),
    "sqrt2": (lambda t: t * t - 2.0, 1.0, 2.0, math.sqrt(2.0)),
    "late": (lambda t: math.expm1(t - 300.1), 300.0, 301.0, 300.1),
    "step": (lambda t: math.tanh(1e6 * (t - 0.2)), 0.0, 1.0, 0.2),
    "triple": (lambda t: (t - 1.0 / 3.0) ** 3, 0.0, 1.0, 1.0 / 3.0),
}


def located(f, a: float, b: float) -> tuple[float, int]:
    """The native root of f on [a, b] and the number of evaluations it took."""
    calls = []

    def counted(t: float) -> float:
        calls.append(t)
        return f(t)

    return _native.bracketed_root(counted, a, b, f(a), f(b)), len(calls)


@pytest.mark.parametrize("name", KNOWN)
def test_a_known_root_is_located_to_the_event_tolerance(name):
    f, a, b, root = KNOWN[name]
    x, evaluations = located(f, a, b)
    assert a <= x <= b
    assert abs(x - root) <= 0.5 * (4 * EPS + 4 * EPS * abs(root)) + 0.5 * math.ulp(root)
    # TOMS 748 halves the bracket at least every 4 evaluations (cpp/root.cpp's bound: 4 x 64)
    assert evaluations <= 4 * 64


@pytest.mark.parametrize("name", ["dottie", "sqrt2", "late", "step"])
def test_where_brentq_converges_it_takes_no_more_evaluations(name):
    """Brent's family, not bisection: about as many evaluations as scipy's brentq (bisection takes about 50)."""
    f, a, b, _ = KNOWN[name]
    calls = []
    brentq(lambda t: calls.append(t) or f(t), a, b, xtol=4 * EPS, rtol=4 * EPS)
    _, evaluations = located(f, a, b)
    assert evaluations <= len(calls) + 2  # brentq counts its two ends as evaluations, the caller gives them here


def test_a_zero_at_an_end_is_that_end():
    assert _native.bracketed_root(lambda t: t - 1.0, 1.0, 2.0, 0.0, 1.0) == 1.0
    assert _native.bracketed_root(lambda t: t - 2.0, 1.0, 2.0, -1.0, 0.0) == 2.0
