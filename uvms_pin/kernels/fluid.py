"""The fluid's share of eq. (6): added mass in ``M``, and the fluid's force in the bias.

For every hydrodynamic joint ``k`` (LOCAL Jacobian ``J_k`` and its rate
``Jdot_k``, both 6 x nv) and every body ``b`` on it, with ``X_b`` the motion
transform from the joint frame to the body's hydrodynamic frame ``h``:

* twist and acceleration of the body, in ``h``::

      u_b = X_b J_k zeta,    a_b = X_b (J_k zeta_dot + Jdot_k zeta)

* the current as the body sees it (Fossen 2021, sec. 10.3; for a constant,
  irrotational current ``nu_c_dot = [-omega x R^T v_c; 0]``, his eq. 10.45),
  with ``R_b`` the body's rotation to earth, ``v_c`` the earth-frame current
  at the body's centre, ``G = dv_c/dx`` its spatial gradient and ``p_b_dot``
  the centre's earth velocity::

      c_b = R_b^T v_c,                              nu_c = [c_b; 0]
      c_b_dot = -omega_b x c_b + R_b^T (dv_c/dt + G p_b_dot)

  ``R_b^T`` is read from the Jacobians themselves: a pure translation of the
  vehicle moves every body with it, so ``R_b^T R = (X_b J_k)[0:3, 0:3]``
  with ``R`` the vehicle's rotation.
* relative twist and acceleration ``u_r = u_b - [c_b; 0]``,
  ``a_r = a_b - [c_b_dot; 0]``, and the Froude-Krylov force of a fluid that
  itself accelerates, ``F_FK = rho V R_b^T (dv_c/dt + G v_c)``, at the
  centre of buoyancy ``r_B``;
* the wrench the body exerts on the fluid (the fluid pushes back with its
  opposite), Kirchhoff's added-mass force (Fossen 2011, eq. 6.43 in body
  form) plus damping (Fossen 2011, eq. 6.70, diagonal quadratic form)::

      w_b = M_A a_r + u_r x* (M_A u_r) + (D_L + u_r,1 D_F) u_r + d_Q o |u_r| o u_r - [F_FK; r_B x F_FK]

  with ``u_r,1`` the relative surge speed and ``D_F`` UUV Simulator's
  ``linear_damping_forward_speed`` (``HydrodynamicModel.cc``,
  ``HMFossen::ComputeDampingMatrix``, lines 474-477): a linear damping that
  grows with the surge speed, dissipative only for the speeds where the
  symmetric part of ``D_L + u_r,1 D_F`` is positive semi-definite
  (docs/hydrodynamics.md);

Then ``force += sum_k J_k^T sum_b X_b^T w_b`` and
``mass += sum_k J_k^T M_A,k J_k`` with ``M_A,k = sum_b X_b^T M_A,b X_b``:
the added mass sits in ``M`` and the acceleration is solved for implicitly.
In still water (every ``v_c``, ``dv_c/dt`` and ``G`` zero) this is the
classical ``M_A zeta_dot + C_A(zeta) zeta + D(zeta) zeta`` of the fluid.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

__all__ = [
    "BODY_PARTS",
    "Flow",
    "FluidModel",
    "body_damping_matrix",
    "body_wrenches",
    "cross_star",
    "fluid_terms",
]


class FluidModel(NamedTuple):
    """The fixed hydrodynamic arrays of a model, for the kernels.

    ``k`` joints carry hydrodynamic bodies, ``m`` bodies in all.

    Attributes:
        block_added_mass: (k, 6, 6) ``M_A,k`` per joint, about the joint frame.
        body_block: (m,) int64, the joint block of each body.
        body_transform: (m, 6, 6) ``X_b``: motion transform from the joint
            frame to the body's hydrodynamic frame ``h`` (joint_to_h).
        body_added_mass: (m, 6, 6) ``M_A`` in ``h`` (kg, kg m, kg m^2).
        body_linear_damping: (m, 6, 6) ``D_L`` in ``h``, physical sign (>= 0).
        body_quadratic_damping: (m, 6) ``d_Q`` in ``h`` (N s^2/m^2, N m s^2).
        body_displaced_mass: (m,) ``rho V`` (kg).
        body_buoyancy_centre: (m, 3) the centre of buoyancy in ``h`` (m).
        body_forward_damping: (m, 6, 6) ``D_F`` in ``h``, physical sign
            (N s/m per m/s of surge): the linear damping per unit relative surge speed.
    """

    block_added_mass: np.ndarray
    body_block: np.ndarray
    body_transform: np.ndarray
    body_added_mass: np.ndarray
    body_linear_damping: np.ndarray
    body_quadratic_damping: np.ndarray
    body_displaced_mass: np.ndarray
    body_buoyancy_centre: np.ndarray
    body_forward_damping: np.ndarray


class Flow(NamedTuple):
    """The current at each body's centre, earth frame (NED), for the kernels.

    Attributes:
        rotation: (3, 3) the vehicle's rotation, body to earth.
        velocity: (m, 3) ``v_c`` (m/s).
        time_rate: (m, 3) ``dv_c/dt`` at a fixed point (m/s^2).
        gradient: (m, 3, 3) ``G[i, j] = d v_c,i / d x_j`` (1/s).
    """

    rotation: np.ndarray
    velocity: np.ndarray
    time_rate: np.ndarray
    gradient: np.ndarray


# -- the compiled kernel ------------------------------------------------------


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
    """``out += v x* h``: the dual cross product of a twist and a momentum.

    Linear part ``omega x p``, angular part ``v x p + omega x L``, with
    ``v = [v; omega]`` and ``h = [p; L]``, both linear before angular.
    """
    out[0] += v[4] * h[2] - v[5] * h[1]
    out[1] += v[5] * h[0] - v[3] * h[2]
    out[2] += v[3] * h[1] - v[4] * h[0]
    out[3] += v[1] * h[2] - v[2] * h[1] + v[4] * h[5] - v[5] * h[4]
    out[4] += v[2] * h[0] - v[0] * h[2] + v[5] * h[3] - v[3] * h[5]
    out[5] += v[0] * h[1] - v[1] * h[0] + v[3] * h[4] - v[4] * h[3]


@njit(cache=True, inline="always")
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, inline="always")
def _rotate(first, second, w, out):
    """``out = first second^T w`` for 3x3 ``first`` and ``second``.

    With ``B = R_b^T R``, ``_rotate(B, R, w)`` is ``R_b^T w`` (earth to the
    body's ``h``) and ``_rotate(R, B, w)`` is ``R_b w`` (``h`` to earth).
    """
    for i in range(3):
        s = 0.0
        for j in range(3):
            t = 0.0
            for l in range(3):
                t += second[l, j] * w[l]
            s += first[i, j] * t
        out[i] = s


@njit(cache=True, inline="always")
def _relative_to_flow(b, J, X, u, a, flow, fluid, scratch):
    """Subtract the current's twist and rate from ``u`` and ``a`` (in ``h``), and
    return the Froude-Krylov wrench ``[F; r_B x F]`` in ``scratch[6:12]``."""
    B, c, c_dot, rate, path, push = (
        scratch[12:21].reshape(3, 3),
        scratch[21:24],
        scratch[24:27],
        scratch[27:30],
        scratch[30:33],
        scratch[33:36],
    )
    R, v_c, G = flow.rotation, flow.velocity[b], flow.gradient[b]
    # B = R_b^T R: the linear rows of X_b J_k on the vehicle's linear columns
    for i in range(3):
        for j in range(3):
            s = 0.0
            for l in range(6):
                s += X[i, l] * J[l, j]
            B[i, j] = s
    _rotate(B, R, v_c, c)
    _rotate(R, B, u, path)  # the centre's earth velocity R_b u_lin
    for i in range(3):  # the current's rate along the body's path, and along the fluid's own
        s, f = flow.time_rate[b, i], flow.time_rate[b, i]
        for j in range(3):
            s += G[i, j] * path[j]
            f += G[i, j] * v_c[j]
        rate[i], push[i] = s, f
    _rotate(B, R, rate, c_dot)
    _cross(u[3:], c, path)
    for i in range(3):
        u[i] -= c[i]
        a[i] -= c_dot[i] - path[i]
    _rotate(B, R, push, scratch[6:9])  # the fluid's acceleration in h
    for i in range(6, 9):
        scratch[i] *= fluid.body_displaced_mass[b]
    _cross(fluid.body_buoyancy_centre[b], scratch[6:9], scratch[9:12])


@njit(cache=True, inline="always")
def _support(J, out):
    """Write the indices of the columns of ``J`` that are not zero into ``out``; return their count.

    A joint block's Jacobian is zero on the joints that do not support it,
    so ``J^T M_A J`` needs only these columns.
    """
    m = 0
    for col in range(J.shape[1]):
        for i in range(J.shape[0]):
            if J[i, col] != 0.0:
                out[m] = col
                m += 1
                break
    return m


@njit(cache=True)
def fluid_terms(jacobians, rates, zeta, zeta_dot, fluid, flow, mass, force):
    """Add the fluid's added mass to ``mass`` and its force ``sum J^T X^T w`` to ``force`` (module docstring).

    Args:
        jacobians, rates: tuples of the (6, nv) ``J_k`` and ``Jdot_k``, one per joint block.
        zeta, zeta_dot: (nv,) velocity and acceleration.
        fluid: a :class:`FluidModel`.
        flow: a :class:`Flow`, or None in still water (then no current term
            is compiled in).
        mass: (nv, nv), updated in place.
        force: (nv,), updated in place.
    """
    n_blocks, n_bodies, nv = len(jacobians), fluid.body_block.shape[0], zeta.shape[0]
    work = np.zeros(18 * n_blocks + 60 + 6 * nv)  # one allocation, cut into the arrays below
    twists = work[: 6 * n_blocks].reshape(n_blocks, 6)
    accelerations = work[6 * n_blocks : 12 * n_blocks].reshape(n_blocks, 6)
    wrenches = work[12 * n_blocks : 18 * n_blocks].reshape(n_blocks, 6)
    base = 18 * n_blocks
    u, a, w, momentum = (
        work[base : base + 6],
        work[base + 6 : base + 12],
        work[base + 12 : base + 18],
        work[base + 18 : base + 24],
    )
    scratch = work[base + 24 : base + 60]  # the Froude-Krylov wrench, then the current's working space
    inertia_jacobian = work[base + 60 :].reshape(6, nv)
    for k in range(n_blocks):
        _matvec(jacobians[k], zeta, twists[k])
        _matvec(jacobians[k], zeta_dot, accelerations[k])
        _matvec(rates[k], zeta, accelerations[k], True)
    for b in range(n_bodies):
        k, X = fluid.body_block[b], fluid.body_transform[b]
        _matvec(X, twists[k], u)
        _matvec(X, accelerations[k], a)
        if flow is not None:
            _relative_to_flow(b, jacobians[k], X, u, a, flow, fluid, scratch)
        M_A = fluid.body_added_mass[b]
        _matvec(M_A, a, w)
        _matvec(fluid.body_linear_damping[b], u, w, True)
        _matvec(fluid.body_forward_damping[b], u, momentum)
        for i in range(6):
            w[i] += u[0] * momentum[i]
        _matvec(M_A, u, momentum)
        _add_cross_star(u, momentum, w)
        for i in range(6):
            w[i] += fluid.body_quadratic_damping[b, i] * abs(u[i]) * u[i]
        if flow is not None:
            for i in range(6):
                w[i] -= scratch[6 + i]
        _add_transposed_matvec(X, w, wrenches[k])
    support = np.empty(nv, np.int64)
    for k in range(n_blocks):
        J, M_A = jacobians[k], fluid.block_added_mass[k]
        _add_transposed_matvec(J, wrenches[k], force)
        m = _support(J, support)
        for c in range(m):
            col = support[c]
            for i in range(6):
                s = 0.0
                for j in range(6):
                    s += M_A[i, j] * J[j, col]
                inertia_jacobian[i, col] = s
        for r in range(m):  # J^T M_A J is symmetric: one triangle, mirrored
            row = support[r]
            for c in range(r, m):
                col = support[c]
                s = 0.0
                for i in range(6):
                    s += J[i, row] * inertia_jacobian[i, col]
                mass[row, col] += s
                if col != row:
                    mass[col, row] += s


#: The parts :func:`body_wrenches` gives, in the order of its output's first axis.
BODY_PARTS = ("twist", "relative_twist", "inertia", "coriolis", "damping", "froude_krylov")


@njit(cache=True)
def body_wrenches(jacobians, rates, zeta, zeta_dot, fluid, flow, parts):
    """Each body's twist and the fluid's wrench on it, part by part, in its frame ``h`` (module docstring).

    Args:
        jacobians, rates, zeta, zeta_dot, fluid, flow: as for :func:`fluid_terms`.
        parts: (6, m, 6), filled in the order of :data:`BODY_PARTS`: the twist
            ``u_b`` and the relative twist ``u_r`` (m/s, rad/s), then the
            wrenches the fluid *exerts on* the body (N, N m): ``-M_A a_r``,
            ``-u_r x* (M_A u_r)``, ``-D(u_r) u_r`` and ``[F_FK; r_B x F_FK]``.
    """
    work = np.zeros(72)
    joint_twist, joint_acceleration, u, a, momentum, w = (
        work[0:6],
        work[6:12],
        work[12:18],
        work[18:24],
        work[24:30],
        work[30:36],
    )
    scratch = work[36:72]  # the Froude-Krylov wrench, then the current's working space
    for b in range(fluid.body_block.shape[0]):
        k, X = fluid.body_block[b], fluid.body_transform[b]
        _matvec(jacobians[k], zeta, joint_twist)
        _matvec(jacobians[k], zeta_dot, joint_acceleration)
        _matvec(rates[k], zeta, joint_acceleration, True)
        _matvec(X, joint_twist, u)
        _matvec(X, joint_acceleration, a)
        parts[0, b, :] = u
        parts[5, b, :] = 0.0
        if flow is not None:
            _relative_to_flow(b, jacobians[k], X, u, a, flow, fluid, scratch)
            parts[5, b, :] = scratch[6:12]
        parts[1, b, :] = u
        M_A = fluid.body_added_mass[b]
        _matvec(M_A, a, w)
        parts[2, b, :] = -w
        _matvec(M_A, u, momentum)
        w[:] = 0.0
        _add_cross_star(u, momentum, w)
        parts[3, b, :] = -w
        _matvec(fluid.body_linear_damping[b], u, w)
        _matvec(fluid.body_forward_damping[b], u, momentum)
        for i in range(6):
            w[i] += u[0] * momentum[i] + fluid.body_quadratic_damping[b, i] * abs(u[i]) * u[i]
        parts[4, b, :] = -w


# -- plain helpers for the analyses ---------------------------------------------


def cross_star(v: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``v x* h`` for a twist ``v = [v; omega]`` and a momentum ``h = [p; L]`` (Featherstone's dual cross)."""
    return np.r_[np.cross(v[3:], h[:3]), np.cross(v[:3], h[:3]) + np.cross(v[3:], h[3:])]


def body_damping_matrix(fluid: FluidModel, b: int, u_r: np.ndarray) -> np.ndarray:
    """Body ``b``'s damping matrix at relative twist ``u_r`` (6,): ``D_L + u_r,1 D_F + diag(d_Q o |u_r|)`` (6, 6).

    The damping wrench on the fluid is this times ``u_r``, and the power it
    dissipates ``u_r^T D u_r``: not negative while the symmetric part of
    ``D_L + u_r,1 D_F`` is positive semi-definite.
    """
    return (
        fluid.body_linear_damping[b]
        + u_r[0] * fluid.body_forward_damping[b]
        + np.diag(fluid.body_quadratic_damping[b] * np.abs(u_r))
    )
