"""The plain-numpy twins of the compiled kernels (Crocoddyl keeps its ``*Derived`` models in its unit tests).

Each function follows its kernel's formula line by line with numpy, with
the kernel's signature; ``tests/test_kernels.py`` holds every kernel of
:mod:`uvms_pin.kernels` to its twin here, on every bundled model. Nothing
in the package imports this module: the kernels are the one runtime path.
"""

from __future__ import annotations

import numpy as np

from uvms_pin.kernels.checks import (
    POSITION_LIMIT,
    STATE_FAR,
    STATE_FIRST,
    STATE_OK,
    STATE_Q_NOT_FINITE,
    STATE_QUATERNION,
    STATE_SECOND,
)
from uvms_pin.kernels.fluid import Flow, FluidModel, body_damping_matrix, cross_star
from uvms_pin.kernels.potentials import PAPER

# -- checks ------------------------------------------------------------------------------------


def all_finite_reference(values) -> bool:
    """Plain twin of :func:`all_finite`."""
    return bool(np.all(np.isfinite(values)))


def state_status_reference(q, first, second, quaternion_tolerance):
    """Plain twin of :func:`state_status`."""
    if not all_finite_reference(q):
        return STATE_Q_NOT_FINITE
    if np.abs(q[:3]).max() > POSITION_LIMIT:
        return STATE_FAR
    if abs(q[3:7] @ q[3:7] - 1.0) > quaternion_tolerance:
        return STATE_QUATERNION
    if not all_finite_reference(first):
        return STATE_FIRST
    if not all_finite_reference(second):
        return STATE_SECOND
    return STATE_OK


# -- dynamics ----------------------------------------------------------------------------------


def cholesky_solve_reference(mass, rhs):
    """Plain twin of :func:`cholesky_solve` (raises the same LinAlgError)."""
    np.linalg.cholesky(mass)
    return np.linalg.solve(mass, rhs)


def forward_reference(tau, jacobians, rates, zeta, fluid, flow, mass, force, buoyancy):
    """Plain twin of :func:`forward`."""
    if not np.all(np.isfinite(tau)):
        return STATE_SECOND, np.empty(0)
    force += buoyancy
    fluid_terms_reference(jacobians, rates, zeta, np.zeros_like(zeta), fluid, flow, mass, force)
    return STATE_OK, cholesky_solve_reference(mass, tau - force)


# -- fluid -------------------------------------------------------------------------------------


def still_water(fluid: FluidModel) -> Flow:
    """The :class:`Flow` of still water (the kernels take None for it)."""
    m = fluid.body_block.shape[0]
    return Flow(np.eye(3), np.zeros((m, 3)), np.zeros((m, 3)), np.zeros((m, 3, 3)))


def body_twists_reference(jacobians, zeta, fluid, flow) -> tuple[np.ndarray, np.ndarray]:
    """Each body's twist ``u_b`` and relative twist ``u_b - [R_b^T v_c; 0]`` in its frame ``h``, (m, 6) each."""
    m = fluid.body_block.shape[0]
    flow = still_water(fluid) if flow is None else flow
    joint_twists = np.array([J @ zeta for J in jacobians])
    u = np.einsum("bij,bj->bi", fluid.body_transform, joint_twists[fluid.body_block]).reshape(m, 6)
    relative = u.copy()
    for b, k in enumerate(fluid.body_block):
        relative[b, :3] -= (fluid.body_transform[b] @ jacobians[k])[:3, :3] @ flow.rotation.T @ flow.velocity[b]
    return u, relative


def body_wrenches_reference(jacobians, rates, zeta, zeta_dot, fluid, flow) -> dict[str, np.ndarray]:
    """The fluid's wrench on each body, part by part, in its frame ``h`` about its origin (module docstring).

    Returns:
        ``{"twist", "relative_twist", "inertia", "coriolis", "damping",
        "froude_krylov"}``, each (m, 6). The last four are the wrenches the
        fluid *exerts on* the body (N, N m): ``-M_A a_r``,
        ``-u_r x* (M_A u_r)``, ``-D(u_r) u_r`` (:func:`body_damping_matrix`) and
        ``[F_FK; r_B x F_FK]``.
    """
    flow = still_water(fluid) if flow is None else flow
    parts = {name: [] for name in ("twist", "relative_twist", "inertia", "coriolis", "damping", "froude_krylov")}
    for b, k in enumerate(fluid.body_block):
        X, J = fluid.body_transform[b], jacobians[k]
        u = X @ J @ zeta
        a = X @ (J @ zeta_dot + rates[k] @ zeta)
        to_body = (X @ J)[:3, :3] @ flow.rotation.T  # R_b^T
        c = to_body @ flow.velocity[b]
        path_velocity = to_body.T @ u[:3]
        c_dot = -np.cross(u[3:], c) + to_body @ (flow.time_rate[b] + flow.gradient[b] @ path_velocity)
        u_r, a_r = u - np.r_[c, np.zeros(3)], a - np.r_[c_dot, np.zeros(3)]
        F = fluid.body_displaced_mass[b] * to_body @ (flow.time_rate[b] + flow.gradient[b] @ flow.velocity[b])
        M_A = fluid.body_added_mass[b]
        parts["twist"].append(u)
        parts["relative_twist"].append(u_r)
        parts["inertia"].append(-M_A @ a_r)
        parts["coriolis"].append(-cross_star(u_r, M_A @ u_r))
        parts["damping"].append(-body_damping_matrix(fluid, b, u_r) @ u_r)
        parts["froude_krylov"].append(np.r_[F, np.cross(fluid.body_buoyancy_centre[b], F)])
    return {name: np.array(values).reshape(-1, 6) for name, values in parts.items()}


def fluid_terms_reference(jacobians, rates, zeta, zeta_dot, fluid, flow, mass, force):
    """Plain twin of :func:`fluid_terms`, from the per-body wrenches of :func:`body_wrenches_reference`."""
    parts = body_wrenches_reference(jacobians, rates, zeta, zeta_dot, fluid, flow)
    on_fluid = -(parts["inertia"] + parts["coriolis"] + parts["damping"] + parts["froude_krylov"])
    for b, k in enumerate(fluid.body_block):
        force += jacobians[k].T @ fluid.body_transform[b].T @ on_fluid[b]
    for J, M_A in zip(jacobians, fluid.block_added_mass):
        mass += J.T @ M_A @ J


# -- kinematics --------------------------------------------------------------------------------


def task_space_positions_reference(q, rotation, translation, frame_jacobian, out):
    """Plain twin of :func:`task_space_positions`."""
    nv = frame_jacobian.shape[1]
    J = out[: 12 * nv].reshape(12, nv)
    J[0:3, 0:3] = rotation
    J[6:9] = frame_jacobian[:3]
    out[12 * nv : 12 * nv + 3] = q[:3]
    out[12 * nv + 6 : 12 * nv + 9] = translation


# -- potentials --------------------------------------------------------------------------------


def distance_excess(s: np.ndarray, A: np.ndarray, b: np.ndarray, d: float) -> tuple[float, np.ndarray]:
    """``(e, de/ds)``: how far the offset ``s`` lies outside ``s^T A s + b^T s + d <= 0``, and its gradient.

    The objectives of uvms-pin's regions are of four kinds, told apart by
    ``(A, b, d)``; ``n`` is the norm of ``s`` on the components ``A`` acts on:

    * a plane (``A = 0``): ``e = (b.s + d) / |b|``, the signed distance;
    * an ellipsoid, sphere or box axis (``A >= 0``, ``d < 0``), with
      ``q = s^T A s / (-d)``: ``e = n (1 - q^-1/2)`` outside (``q > 1``),
      the distance to the surface along the ray from the centre (exact for a
      sphere and a box axis, an upper bound for an ellipsoid);
    * a point (``A >= 0``, ``d = 0``): ``e = (s^T A s)^1/2``;
    * the outside of a sphere (``A <= 0``, ``d > 0``), with
      ``q = s^T A s / (-d)``: ``e = n (q^-1/2 - 1)`` inside it.

    ``e <= 0`` (and a zero gradient) where the objective holds.
    """
    if not np.any(A):
        norm = np.linalg.norm(b)
        return (b @ s + d) / norm, b / norm
    As = A @ s
    q = s @ As
    mask = np.diag(A) != 0
    n = np.linalg.norm(s[mask])
    s_P = np.where(mask, s, 0.0)
    if d == 0.0:
        e = np.sqrt(max(q, 0.0))
        return e, (As / e if e > 0 else np.zeros(6))
    q_hat = q / -d
    if d < 0.0:
        if q_hat <= 1.0:
            return 0.0, np.zeros(6)
        return n * (1 - q_hat**-0.5), (1 - q_hat**-0.5) * s_P / n + n * q_hat**-1.5 * As / -d
    if q_hat >= 1.0:
        return 0.0, np.zeros(6)
    if n == 0.0:  # the centre of a keep-out sphere: no direction to push
        return np.sqrt(d), np.zeros(6)
    return n * (q_hat**-0.5 - 1), (q_hat**-0.5 - 1) * s_P / n - n * q_hat**-1.5 * As / -d


def _offset(x, c):
    s = np.asarray(x, float) - c
    s[3:] -= 2.0 * np.pi * np.floor((s[3:] + np.pi) / (2.0 * np.pi))
    return s


def quadratic_potentials_reference(x, stack, values, potentials, gradient):
    """Plain twin of :func:`quadratic_potentials`."""
    gradient[:] = 0.0
    potentials[:] = 0.0
    for j, (A, b, c, d, k, shape) in enumerate(zip(*stack)):
        s = _offset(x, c)
        f = s @ A @ s + b @ s + d
        values[j] = f
        if f <= 0:
            continue
        if shape == PAPER:
            potentials[j] = 0.5 * k * f**2
            gradient += k * f * (2 * A @ s + b)
        else:
            e, de = distance_excess(s, A, b, d)
            if e > 0:
                potentials[j] = 0.5 * k * e**2
                gradient += k * e * de
    return float(np.sum(potentials))


def region_control_reference(zeta, J, eta, p_e, damping, compensation, vehicle, end_effector, extra_gradient):
    """Plain twin of :func:`region_control`."""
    gradient = np.array(extra_gradient, dtype=float)
    for stack, x, rows in ((vehicle, eta, slice(0, 6)), (end_effector, p_e, slice(6, 12))):
        part = np.zeros(6)
        quadratic_potentials_reference(x, stack, np.zeros(len(stack.d)), np.zeros(len(stack.d)), part)
        gradient[rows] += part
    return compensation - J.T @ gradient - damping * zeta
