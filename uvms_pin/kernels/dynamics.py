"""The equation of motion (paper eq. 6) solved for the acceleration.

    M(q) zeta_dot + n(q, zeta) = tau,    n = C zeta + D zeta + g

``M`` comes in as Pinocchio's CRBA and ``n`` as its RNEA at zero
acceleration; :func:`~uvms_pin.kernels.fluid.fluid_terms` adds the fluid and
the buoyancy. ``M = L L^T`` is factored by LAPACK (``numpy.linalg.cholesky``),
and two triangular substitutions give ``zeta_dot = M^-1 (tau - n)``. ``M`` is
symmetric positive definite (Property 1), so a failed factorisation means a
model error, and raises.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .checks import STATE_OK, STATE_SECOND, all_finite
from .fluid import fluid_terms

__all__ = ["cholesky_solve", "forward"]


@njit(cache=True)
def cholesky_solve(mass, rhs):
    """``x = M^-1 rhs`` for a symmetric positive definite ``M``.

    Raises:
        numpy.linalg.LinAlgError: ``M`` is not positive definite.
    """
    L = np.linalg.cholesky(mass)
    n = rhs.shape[0]
    y = np.empty(n)
    for i in range(n):
        s = rhs[i]
        for j in range(i):
            s -= L[i, j] * y[j]
        y[i] = s / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = y[i]
        for j in range(i + 1, n):
            s -= L[j, i] * x[j]
        x[i] = s / L[i, i]
    return x


@njit(cache=True)
def forward(tau, jacobians, rates, zeta, fluid, flow, mass, force, buoyancy):
    """Complete ``M`` and ``n`` in place, then solve eq. (6) for ``zeta_dot``.

    Args:
        tau: (nv,) generalized force (N, N m).
        jacobians, rates, zeta, fluid, flow: as for :func:`~uvms_pin.kernels.fluid.fluid_terms`
            (``flow`` None in still water).
        mass: (nv, nv) ``M_RB`` in, ``M`` out.
        force: (nv,) ``C_RB zeta + G_dry`` in, ``n`` out.
        buoyancy: (nv,) generalized buoyancy force, added to ``n``.

    Returns:
        ``(status, zeta_dot)``: ``STATE_OK``, or ``STATE_SECOND`` when ``tau``
        has a NaN or infinite entry (then ``zeta_dot`` is empty and ``M``,
        ``n`` are left as they came).
    """
    if not all_finite(tau):
        return STATE_SECOND, np.empty(0)
    n = zeta.shape[0]
    for i in range(n):
        force[i] += buoyancy[i]
    fluid_terms(jacobians, rates, zeta, np.zeros(n), fluid, flow, mass, force)
    rhs = np.empty(n)
    for i in range(n):
        rhs[i] = tau[i] - force[i]
    return STATE_OK, cholesky_solve(mass, rhs)
