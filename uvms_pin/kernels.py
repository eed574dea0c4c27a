"""Compiled inner loops (numba) of the hot paths.

Per call of the dynamics, the fluid terms of every hydrodynamic joint are a
handful of 6-vector products, and every input needs a finiteness check.
Written with numpy each costs one interpreter round trip (about 1 us on the
reference machine, more than a third of Pinocchio's whole ``aba``), so these
loops are compiled with numba instead. The formulas are those of
:mod:`uvms_pin.robot`; the tests check the fluid kernel against Pinocchio's
own spatial algebra (``Motion.cross(Force)``) and against the numpy forms of
``C(q, zeta)`` and ``D(q, zeta)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["all_finite", "state_status", "fluid_terms", "solve_dynamics", "quadratic_potentials", "region_control", "closed_loop"]

#: Codes returned by :func:`state_status`.
STATE_OK, STATE_Q_NOT_FINITE, STATE_QUATERNION, STATE_FIRST, STATE_SECOND = range(5)


@njit(cache=True)
def all_finite(values) -> bool:
    """True when no entry of the 1-D array ``values`` is NaN or infinite."""
    for value in values:
        if not np.isfinite(value):
            return False
    return True


@njit(cache=True)
def state_status(q, first, second, quaternion_tolerance):
    """Check a configuration and two vectors in one call.

    Returns:
        ``STATE_OK``; ``STATE_Q_NOT_FINITE`` or ``STATE_QUATERNION`` (``q[3:7]``
        off unit norm: ``| |quat|^2 - 1 | > quaternion_tolerance``); else
        ``STATE_FIRST`` or ``STATE_SECOND`` for a non-finite vector.
    """
    if not all_finite(q):
        return STATE_Q_NOT_FINITE
    norm2 = q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]
    if abs(norm2 - 1.0) > quaternion_tolerance:
        return STATE_QUATERNION
    if not all_finite(first):
        return STATE_FIRST
    if not all_finite(second):
        return STATE_SECOND
    return STATE_OK


@njit(cache=True, inline="always")
def _matvec(A, x, out, add=False):
    """``out = A x`` (or ``out += A x``), with no allocation."""
    rows, cols = A.shape
    for i in range(rows):
        s = out[i] if add else 0.0
        for j in range(cols):
            s += A[i, j] * x[j]
        out[i] = s


@njit(cache=True, inline="always")
def _add_transposed_matvec(A, x, out):
    """``out += A^T x``, with no allocation."""
    rows, cols = A.shape
    for j in range(cols):
        s = 0.0
        for i in range(rows):
            s += A[i, j] * x[i]
        out[j] += s


@njit(cache=True, inline="always")
def _add_cross_star(v, h, out):
    """``out += v x* h``: dual cross product of a twist and a momentum (Featherstone's ``v x* h``).

    Linear part ``omega x p``, angular part ``v x p + omega x L``, with
    ``v = [v; omega]`` and ``h = [p; L]``, both linear before angular.
    """
    out[0] += v[4] * h[2] - v[5] * h[1]
    out[1] += v[5] * h[0] - v[3] * h[2]
    out[2] += v[3] * h[1] - v[4] * h[0]
    out[3] += v[1] * h[2] - v[2] * h[1] + v[4] * h[5] - v[5] * h[4]
    out[4] += v[2] * h[0] - v[0] * h[2] + v[5] * h[3] - v[3] * h[5]
    out[5] += v[0] * h[1] - v[1] * h[0] + v[3] * h[4] - v[4] * h[3]


@njit(cache=True)
def fluid_terms(
    jacobians,
    rates,
    zeta,
    zeta_dot,
    added_mass,
    linear_damping,
    body_block,
    body_transform,
    body_damping,
    mass,
    force,
    buoyancy,
):
    """Add the fluid's share to a generalized mass matrix and force.

    For each hydrodynamic joint ``k`` with LOCAL Jacobian ``J_k``:
    ``V_k = J_k zeta``, ``A_k = J_k zeta_dot + Jdot_k zeta``,
    ``f_k = M_A,k A_k + V_k x* (M_A,k V_k) + D_L,k V_k``, plus, for each body
    ``b`` on joint ``k`` with twist ``u_b = X_b V_k``,
    ``X_b^T (d_Q,b * |u_b| * u_b)``. Then ``mass += J_k^T M_A,k J_k`` and
    ``force += buoyancy + J_k^T f_k``.

    Args:
        jacobians, rates: tuples of (6, nv) ``J_k`` and ``Jdot_k``.
        zeta, zeta_dot: (nv,) velocity and acceleration.
        added_mass, linear_damping: (k, 6, 6) per joint, joint frames.
        body_block: (m,) joint index of each quadratically damped body.
        body_transform: (m, 6, 6) motion transforms ``X_b`` joint -> body.
        body_damping: (m, 6) ``d_Q,b`` (N s^2/m^2, N m s^2).
        mass: (nv, nv) rigid-body mass matrix, updated in place.
        force: (nv,) rigid-body inverse dynamics, updated in place.
        buoyancy: (nv,) generalized buoyancy force, added to ``force``.
    """
    n_blocks = len(jacobians)
    nv = zeta.shape[0]
    twists = np.zeros((n_blocks, 6))
    wrenches = np.zeros((n_blocks, 6))
    acceleration = np.zeros(6)
    momentum = np.zeros(6)
    body_twist = np.zeros(6)
    inertia_jacobian = np.zeros((6, nv))
    for r in range(nv):
        force[r] += buoyancy[r]
    for k in range(n_blocks):
        J, V, wrench = jacobians[k], twists[k], wrenches[k]
        _matvec(J, zeta, V)
        _matvec(J, zeta_dot, acceleration)
        _matvec(rates[k], zeta, acceleration, True)
        _matvec(added_mass[k], acceleration, wrench)
        _matvec(linear_damping[k], V, wrench, True)
        _matvec(added_mass[k], V, momentum)
        _add_cross_star(V, momentum, wrench)
    for b in range(body_block.shape[0]):
        k = body_block[b]
        _matvec(body_transform[b], twists[k], body_twist)
        for i in range(6):
            body_twist[i] *= body_damping[b, i] * abs(body_twist[i])
        _add_transposed_matvec(body_transform[b], body_twist, wrenches[k])
    for k in range(n_blocks):
        J = jacobians[k]
        _add_transposed_matvec(J, wrenches[k], force)
        for c in range(nv):
            for i in range(6):
                s = 0.0
                for j in range(6):
                    s += added_mass[k, i, j] * J[j, c]
                inertia_jacobian[i, c] = s
        for r in range(nv):
            for c in range(nv):
                s = 0.0
                for i in range(6):
                    s += J[i, r] * inertia_jacobian[i, c]
                mass[r, c] += s


@njit(cache=True)
def solve_dynamics(q, zeta, tau, quaternion_tolerance, jacobians, rates, fluid, mass, force, buoyancy):
    """Forward dynamics: ``zeta_dot = M^-1 (tau - n)`` by a Cholesky solve.

    ``mass`` and ``force`` come in as the rigid-body ``M_RB`` and
    ``C_RB zeta + G`` (Pinocchio's CRBA and RNEA); :func:`fluid_terms` adds
    buoyancy and the fluid. ``M = L L^T`` is factored by LAPACK
    (``numpy.linalg.cholesky``), then two triangular substitutions give the
    acceleration. The inputs are checked first, as by :func:`state_status`,
    so that one compiled call does both.

    Args:
        fluid: ``(added_mass, linear_damping, body_block, body_transform,
            body_damping)`` of :func:`fluid_terms`.

    Returns:
        ``(status, tau, zeta_dot)``: a :func:`state_status` code, the force
        given, and the acceleration (empty unless the status is ``STATE_OK``).

    Raises:
        numpy.linalg.LinAlgError: ``M`` is not positive definite.
    """
    status = state_status(q, zeta, tau, quaternion_tolerance)
    if status != STATE_OK:
        return status, tau, np.empty(0)
    fluid_terms(jacobians, rates, zeta, np.zeros_like(zeta), fluid[0], fluid[1], fluid[2], fluid[3], fluid[4], mass, force, buoyancy)
    L = np.linalg.cholesky(mass)
    n = zeta.shape[0]
    y = np.empty(n)
    for i in range(n):
        s = tau[i] - force[i]
        for j in range(i):
            s -= L[i, j] * y[j]
        y[i] = s / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = y[i]
        for j in range(i + 1, n):
            s -= L[j, i] * x[j]
        x[i] = s / L[i, i]
    return STATE_OK, tau, x


@njit(cache=True)
def quadratic_potentials(x, A, b, c, d, gain, values, gradient):
    """Potentials of stacked quadratic objectives (paper eqs. 13-22).

    ``f_j = s^T A_j s + b_j^T s + d_j`` with ``s = x - c_j``, its Euler-angle
    components wrapped to [-pi, pi) (:func:`uvms_pin.regions.objective.offset`); the potential is
    ``sum_j gain_j/2 max(0, f_j)^2`` and its gradient
    ``sum_j gain_j max(0, f_j) (2 A_j s + b_j)``.

    Args:
        x: (6,) the point (``eta`` or ``p_e``).
        A: (m, 6, 6); b, c: (m, 6); d, gain: (m,).
        values: (m,) filled with ``f_j``.
        gradient: (6,) filled with the potential's gradient.

    Returns:
        The potential (J).
    """
    total = 0.0
    gradient[:] = 0.0
    s = np.empty(6)
    for j in range(d.shape[0]):
        for i in range(6):
            s[i] = x[i] - c[j, i]
        for i in range(3, 6):
            s[i] -= 2.0 * np.pi * np.floor((s[i] + np.pi) / (2.0 * np.pi))
        f = d[j]
        for i in range(6):
            As = 0.0
            for l in range(6):
                As += A[j, i, l] * s[l]
            f += s[i] * As + b[j, i] * s[i]
        values[j] = f
        if f > 0.0:
            total += 0.5 * gain[j] * f * f
            for i in range(6):
                g = b[j, i]
                for l in range(6):
                    g += 2.0 * A[j, i, l] * s[l]
                gradient[i] += gain[j] * f * g
    return total


@njit(cache=True)
def region_control(zeta, J, eta, p_e, damping, compensation, vehicle, tip, extra_gradient):
    """The control law of eq. (23): ``g_c - J^T [dP_V; dP_M] - K_v zeta``.

    Args:
        zeta: (nv,) velocity.
        J: (12, nv) Jacobian of eq. (4).
        eta, p_e: (6,) vehicle and end-effector poses.
        damping: (nv,) diagonal of ``K_v``.
        compensation: (nv,) gravity and buoyancy compensation ``g_c``.
        vehicle, tip: ``(A, b, c, d, gain)`` stacks of quadratic objectives
            (see :func:`quadratic_potentials`) on ``eta`` and on ``p_e``.
        extra_gradient: (12,) gradient of any other objectives' potentials.

    Returns:
        ``tau`` (nv,).
    """
    gradient = extra_gradient.copy()
    part = np.empty(6)
    quadratic_potentials(eta, vehicle[0], vehicle[1], vehicle[2], vehicle[3], vehicle[4], np.empty(vehicle[3].shape[0]), part)
    gradient[:6] += part
    quadratic_potentials(p_e, tip[0], tip[1], tip[2], tip[3], tip[4], np.empty(tip[3].shape[0]), part)
    gradient[6:] += part
    nv = zeta.shape[0]
    tau = np.empty(nv)
    for c in range(nv):
        s = compensation[c] - damping[c] * zeta[c]
        for r in range(12):
            s -= J[r, c] * gradient[r]
        tau[c] = s
    return tau


@njit(cache=True)
def closed_loop(q, zeta, control, quaternion_tolerance, jacobians, rates, fluid, mass, force, buoyancy):
    """:func:`region_control` then :func:`solve_dynamics`, in one call.

    Args:
        control: the arguments of :func:`region_control` after ``zeta``;
            the others as for :func:`solve_dynamics`.

    Returns:
        ``(status, tau, zeta_dot)``.
    """
    J, eta, p_e, damping, compensation, vehicle, tip, extra_gradient = control
    tau = region_control(zeta, J, eta, p_e, damping, compensation, vehicle, tip, extra_gradient)
    return solve_dynamics(q, zeta, tau, quaternion_tolerance, jacobians, rates, fluid, mass, force, buoyancy)
