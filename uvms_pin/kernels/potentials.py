"""Region potentials (paper eqs. 13-22) and the control law (eq. 23).

Every built-in objective is a quadratic form in the offset ``s = x - c``
(its Euler-angle components wrapped to [-pi, pi): an attitude bound is
measured the short way round)::

    f_j(x) = s^T A_j s + b_j^T s + d_j

Its potential has one of two shapes:

* ``PAPER``: ``P_j = k_j/2 max(0, f_j)^2`` (eqs. 15-16), gradient
  ``k_j max(0, f_j) (2 A_j s + b_j)`` (eqs. 19-22). Its stiffness at the
  boundary is ``2 k_j |grad f_j|^2``: ``4 k eps^2`` for a box axis of
  half-width eps, flat for small regions.
* ``DISTANCE``: ``P_j = k_j/2 e_j^2`` with ``e_j`` the distance outside the
  objective's boundary (:func:`distance_excess`): stiffness ``k_j`` at the
  boundary whatever the region's size, and a force that grows only linearly
  far out. ``P`` is C^1 with a Lipschitz gradient and zero exactly on the
  region, which is all the argument of eqs. (25)-(30) uses
  (docs/currents.md).

The two-block law of eq. (23) (docs/paper_errata.md, erratum 1) is then::

    tau = g_c - J^T [dP_V/d eta; dP_M/d p_e] - K_v zeta
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = [
    "DISTANCE",
    "PAPER",
    "QuadraticStack",
    "quadratic_potentials",
    "region_control",
]


#: Potential shapes, by code.
PAPER, DISTANCE = 0, 1


class QuadraticStack(NamedTuple):
    """``m`` quadratic objectives on one 6-vector, stacked for the kernels.

    Attributes:
        A: (m, 6, 6) symmetric.
        b: (m, 6).
        c: (m, 6) reference points.
        d: (m,) constants.
        gain: (m,) ``k_j > 0``.
        shape: (m,) int64, ``PAPER`` or ``DISTANCE``.
    """

    A: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    gain: np.ndarray
    shape: np.ndarray


@njit(cache=True, inline="always")
def _distance(j, s, stack, scratch):
    """The compiled :func:`distance_excess` of objective ``j``: returns ``e``, with ``de/ds`` in ``scratch``."""
    A, b, d = stack.A[j], stack.b[j], stack.d[j]
    plane = True
    for i in range(6):
        for l in range(6):
            if A[i, l] != 0.0:
                plane = False
    if plane:
        norm, e = 0.0, d
        for i in range(6):
            norm += b[i] * b[i]
            e += b[i] * s[i]
        norm = np.sqrt(norm)
        for i in range(6):
            scratch[i] = b[i] / norm
        return e / norm
    q, n2 = 0.0, 0.0
    for i in range(6):
        As = 0.0
        for l in range(6):
            As += A[i, l] * s[l]
        scratch[6 + i] = As
        q += s[i] * As
        if A[i, i] != 0.0:
            n2 += s[i] * s[i]
    n = np.sqrt(n2)
    for i in range(6):
        scratch[i] = 0.0
    if d == 0.0:
        e = np.sqrt(max(q, 0.0))
        if e > 0.0:
            for i in range(6):
                scratch[i] = scratch[6 + i] / e
        return e
    q_hat = q / -d
    if (d < 0.0 and q_hat <= 1.0) or (d > 0.0 and q_hat >= 1.0):
        return 0.0
    if n == 0.0:  # the centre of a keep-out sphere: no direction to push
        return np.sqrt(d)
    root = q_hat**-0.5
    radial = 1.0 - root if d < 0.0 else root - 1.0
    along = n * q_hat**-1.5 / -d * (1.0 if d < 0.0 else -1.0)
    for i in range(6):
        mask = 1.0 if A[i, i] != 0.0 else 0.0
        scratch[i] = radial * mask * s[i] / n + along * scratch[6 + i]
    return n * radial


@njit(cache=True)
def quadratic_potentials(x, stack, values, potentials, gradient):
    """The potential ``P(x)`` (J) of a stack, its gradient and its parts: the one implementation of eqs. (15)-(22).

    Fills ``values`` (m,) with each ``f_j``, ``potentials`` (m,) with each
    ``P_j`` (J) and ``gradient`` (6,) with ``dP/dx``; returns ``P = sum_j P_j``.
    """
    total = 0.0
    gradient[:] = 0.0
    potentials[:] = 0.0
    s = np.empty(6)
    scratch = np.empty(12)
    for j in range(stack.d.shape[0]):
        for i in range(6):
            s[i] = x[i] - stack.c[j, i]
        for i in range(3, 6):
            s[i] -= 2.0 * np.pi * np.floor((s[i] + np.pi) / (2.0 * np.pi))
        f = stack.d[j]
        for i in range(6):
            As = 0.0
            for l in range(6):
                As += stack.A[j, i, l] * s[l]
            f += s[i] * As + stack.b[j, i] * s[i]
        values[j] = f
        if stack.shape[j] == PAPER:
            if f > 0.0:
                potentials[j] = 0.5 * stack.gain[j] * f * f
                total += potentials[j]
                for i in range(6):
                    g = stack.b[j, i]
                    for l in range(6):
                        g += 2.0 * stack.A[j, i, l] * s[l]
                    gradient[i] += stack.gain[j] * f * g
        elif f > 0.0:
            e = _distance(j, s, stack, scratch)
            if e > 0.0:
                potentials[j] = 0.5 * stack.gain[j] * e * e
                total += potentials[j]
                for i in range(6):
                    gradient[i] += stack.gain[j] * e * scratch[i]
    return total


@njit(cache=True)
def region_control(zeta, J, eta, p_e, damping, compensation, vehicle, end_effector, extra_gradient):
    """``tau`` (nv,) of eq. (23).

    Args:
        zeta: (nv,) velocity.
        J: (12, nv) Jacobian of eq. (4).
        eta, p_e: (6,) vehicle and end-effector poses.
        damping: (nv,) diagonal of ``K_v``.
        compensation: (nv,) gravity and buoyancy compensation ``g_c``.
        vehicle, end_effector: :class:`QuadraticStack` s on ``eta`` and on ``p_e``.
        extra_gradient: (12,) gradient of any other objectives' potentials.
    """
    gradient = extra_gradient.copy()
    part = np.empty(6)
    m_V, m_M = vehicle.d.shape[0], end_effector.d.shape[0]
    quadratic_potentials(eta, vehicle, np.empty(m_V), np.empty(m_V), part)
    gradient[:6] += part
    quadratic_potentials(p_e, end_effector, np.empty(m_M), np.empty(m_M), part)
    gradient[6:] += part
    nv = zeta.shape[0]
    tau = np.empty(nv)
    for col in range(nv):
        s = compensation[col] - damping[col] * zeta[col]
        for row in range(12):
            s -= J[row, col] * gradient[row]
        tau[col] = s
    return tau
