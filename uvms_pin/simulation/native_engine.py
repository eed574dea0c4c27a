"""The native engine: a whole run of a :class:`~uvms_pin.simulation.native_loop.NativeLoop` integrated in C++.

The integrator is DOP853 (``cpp/dop853.hpp``): Dormand and Prince's 8(5,3)
pair with scipy's step-size control, so that it takes the steps
``solve_ivp(method="DOP853")`` takes. Its tableau is Hairer's published
coefficients, read here from scipy (:func:`tableau`).
"""

from __future__ import annotations

from functools import cache

import numpy as np

from .. import _native

__all__ = ["tableau"]


@cache
def tableau() -> _native.Tableau:
    """Hairer's DOP853 coefficients (Hairer, Norsett and Wanner, "Solving Ordinary Differential Equations I",
    sec. II.10), as scipy publishes them in ``scipy.integrate._ivp.dop853_coefficients``."""
    from scipy.integrate._ivp import dop853_coefficients as hairer

    arrays = (hairer.A, hairer.B, hairer.C, hairer.D, hairer.E3, hairer.E5)
    return _native.Tableau(*(np.ascontiguousarray(array, dtype=float) for array in arrays))
