"""Every compiled kernel against its plain-numpy twin, on every model (Crocoddyl's ``*Derived`` pattern).

The twins (``*_reference`` in ``tests/reference.py``) follow
the formulas line by line with numpy; the kernels are loops written for
speed. Both sum the same terms in a different order, so they agree to
round-off: 1e-12 relative to each quantity's size. CI runs this file a
second time with ``NUMBA_BOUNDSCHECK=1`` (Makefile), where an index out of
range in a kernel raises instead of reading stray memory.
"""

from __future__ import annotations

import os

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state
from numba import njit
from reference import (
    body_wrenches_reference,
    cholesky_solve_reference,
    fluid_terms_reference,
    forward_reference,
    quadratic_potentials_reference,
    region_control_reference,
    state_status_reference,
    task_space_positions_reference,
)

from uvms_pin.kernels import bind
from uvms_pin.kernels.checks import (
    POSITION_LIMIT,
    STATE_FAR,
    STATE_FIRST,
    STATE_OK,
    STATE_Q_NOT_FINITE,
    STATE_QUATERNION,
    STATE_SECOND,
    state_status,
)
from uvms_pin.kernels.dynamics import cholesky_solve, forward
from uvms_pin.kernels.fluid import BODY_PARTS, Flow, body_wrenches, fluid_terms
from uvms_pin.kernels.kinematics import task_space_positions
from uvms_pin.kernels.potentials import QuadraticStack, quadratic_potentials, region_control

N_STATES = 8
#: Same terms summed in another order: agreement to 1e-12 of the quantity's size.
ROUND_OFF = 1e-12


def close(actual, expected):
    np.testing.assert_allclose(
        actual, expected, rtol=ROUND_OFF, atol=ROUND_OFF * max(1.0, np.abs(expected).max(initial=0.0))
    )


def joint_blocks(robot, q, zeta):
    """LOCAL Jacobians and their rates of the hydrodynamic joints, from Pinocchio directly."""
    data = robot.model.createData()
    pin.computeJointJacobiansTimeVariation(robot.model, data, q, zeta)
    jacobians = tuple(pin.getJointJacobian(robot.model, data, j, pin.LOCAL) for j in robot.hydrodynamics.joints)
    rates = tuple(
        pin.getJointJacobianTimeVariation(robot.model, data, j, pin.LOCAL) for j in robot.hydrodynamics.joints
    )
    return jacobians, rates, data


def random_flow(robot, q, rng):
    """A current that differs from body to body, varies in time and space: every term of the kernel at work."""
    m = len(robot.hydrodynamics.bodies)
    rotation = pin.XYZQUATToSE3(q[:7]).rotation
    return Flow(
        np.ascontiguousarray(rotation), rng.normal(size=(m, 3)), rng.normal(size=(m, 3)), rng.normal(size=(m, 3, 3))
    )


def fluid_states(robot, rng, current: bool):
    """``N_STATES`` seeded ``(q, zeta, zeta_dot, jacobians, rates, data, flow)`` for the fluid kernels
    (``flow`` None in still water, a :func:`random_flow` in a current)."""
    for _ in range(N_STATES):
        q, zeta = random_state(robot, rng)
        zeta_dot = rng.normal(size=robot.nv)
        jacobians, rates, data = joint_blocks(robot, q, zeta)
        yield q, zeta, zeta_dot, jacobians, rates, data, random_flow(robot, q, rng) if current else None


@pytest.mark.parametrize("current", [False, True], ids=["still water", "current"])
def test_fluid_terms_match_the_reference(model, rng, current):
    fluid = model.hydrodynamics.kernel
    for q, zeta, zeta_dot, jacobians, rates, data, flow in fluid_states(model, rng, current):
        mass, force = pin.crba(model.model, data, q), rng.normal(size=model.nv)
        expected_mass, expected_force = mass.copy(), force.copy()
        fluid_terms(jacobians, rates, zeta, zeta_dot, fluid, flow, mass, force)
        fluid_terms_reference(jacobians, rates, zeta, zeta_dot, fluid, flow, expected_mass, expected_force)
        close(mass, expected_mass)
        close(force, expected_force)


@pytest.mark.parametrize("current", [False, True], ids=["still water", "current"])
def test_body_wrenches_match_the_reference(model, rng, current):
    fluid = model.hydrodynamics.kernel
    for _, zeta, zeta_dot, jacobians, rates, _, flow in fluid_states(model, rng, current):
        parts = np.full((len(BODY_PARTS), len(model.hydrodynamics.bodies), 6), np.nan)  # every entry must be written
        body_wrenches(jacobians, rates, zeta, zeta_dot, fluid, flow, parts)
        expected = body_wrenches_reference(jacobians, rates, zeta, zeta_dot, fluid, flow)
        for name, values in zip(BODY_PARTS, parts):
            close(values, expected[name])


def test_forward_matches_the_reference(model, rng):
    fluid = model.hydrodynamics.kernel
    for _ in range(N_STATES):
        q, zeta = random_state(model, rng)
        tau, buoyancy = rng.normal(size=(2, model.nv)) * 10
        jacobians, rates, data = joint_blocks(model, q, zeta)
        rigid = (pin.crba(model.model, data, q), pin.rnea(model.model, data, q, zeta, np.zeros(model.nv)))
        results = [
            kernel(tau, jacobians, rates, zeta, fluid, None, rigid[0].copy(), rigid[1].copy(), buoyancy)
            for kernel in (forward, forward_reference)
        ]
        assert results[0][0] == results[1][0] == STATE_OK
        np.testing.assert_allclose(results[0][1], results[1][1], rtol=1e-10, atol=1e-10)
        bad = tau.copy()
        bad[-1] = np.nan
        assert (
            forward(bad, jacobians, rates, zeta, fluid, None, rigid[0].copy(), rigid[1].copy(), buoyancy)[0]
            == STATE_SECOND
        )


def test_cholesky_solve_matches_the_reference(rng):
    for n in (6, 8, 14):
        A = rng.normal(size=(n, n))
        M, b = A @ A.T + n * np.eye(n), rng.normal(size=n)
        close(cholesky_solve(M, b), cholesky_solve_reference(M, b))
    with pytest.raises(np.linalg.LinAlgError):
        cholesky_solve(-np.eye(3), np.ones(3))
    with pytest.raises(np.linalg.LinAlgError):
        cholesky_solve_reference(-np.eye(3), np.ones(3))


def test_state_status_matches_the_reference(model, rng):
    q, zeta = random_state(model, rng)
    cases = [(q, zeta, zeta, STATE_OK)]
    nan_q, off_unit, far = q.copy(), q.copy(), q.copy()
    nan_q[0] = np.nan
    far[2] = -1.5 * POSITION_LIMIT
    off_unit[3:7] *= 1.1
    nan_zeta = zeta.copy()
    nan_zeta[-1] = np.inf
    cases += [
        (nan_q, zeta, zeta, STATE_Q_NOT_FINITE),
        (off_unit, zeta, zeta, STATE_QUATERNION),
        (q, nan_zeta, zeta, STATE_FIRST),
        (q, zeta, nan_zeta, STATE_SECOND),
    ]
    cases += [(far, zeta, zeta, STATE_FAR)]
    for q_case, first, second, expected in cases:
        assert (
            state_status(q_case, first, second, 2e-6) == state_status_reference(q_case, first, second, 2e-6) == expected
        )


def random_stack(rng, m) -> QuadraticStack:
    """``m`` random quadratic objectives, attitude components included (to exercise the wrap)."""
    A = rng.normal(size=(m, 6, 6))
    return QuadraticStack(
        A + A.transpose(0, 2, 1),
        rng.normal(size=(m, 6)),
        rng.normal(size=(m, 6)) * 3,
        rng.normal(size=m),
        rng.uniform(0.1, 5, m),
        np.zeros(m, dtype=np.int64),
    )


def test_potentials_and_control_law_match_the_reference(model, rng):
    for m in (0, 1, 4):
        vehicle, end_effector = random_stack(rng, m), random_stack(rng, m + 1)
        for _ in range(N_STATES):
            x = np.r_[rng.normal(size=3) * 3, rng.uniform(-6, 6, 3)]
            values, potentials, gradient = np.zeros(m), np.zeros(m), np.zeros(6)
            values_ref, potentials_ref, gradient_ref = np.zeros(m), np.zeros(m), np.zeros(6)
            close(
                quadratic_potentials(x, vehicle, values, potentials, gradient),
                quadratic_potentials_reference(x, vehicle, values_ref, potentials_ref, gradient_ref),
            )
            close(values, values_ref)
            close(potentials, potentials_ref)
            close(gradient, gradient_ref)
            zeta, damping, compensation = rng.normal(size=(3, model.nv))
            J, extra = rng.normal(size=(12, model.nv)), rng.normal(size=12)
            eta, p_e = rng.normal(size=(2, 6))
            arguments = (zeta, J, eta, p_e, np.abs(damping), compensation, vehicle, end_effector, extra)
            close(region_control(*arguments), region_control_reference(*arguments))


def test_task_space_positions_match_the_reference(model, rng):
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        rotation = pin.XYZQUATToSE3(q[:7]).rotation  # Fortran order, as Pinocchio gives it
        translation, frame_jacobian = rng.normal(size=3), rng.normal(size=(6, model.nv))
        out, expected = np.zeros(12 * model.nv + 12), np.zeros(12 * model.nv + 12)
        task_space_positions(q, rotation, translation, frame_jacobian, out)
        task_space_positions_reference(q, rotation, translation, frame_jacobian, expected)
        np.testing.assert_array_equal(out, expected)


def test_a_bound_kernel_is_the_kernel(model, rng):
    """bind() returns the compiled function itself: the same numbers, for the layouts it was bound to."""
    fluid = model.hydrodynamics.kernel
    q, zeta = random_state(model, rng)
    tau, buoyancy = rng.normal(size=(2, model.nv))
    jacobians, rates, data = joint_blocks(model, q, zeta)
    mass, force = pin.crba(model.model, data, q), pin.rnea(model.model, data, q, zeta, np.zeros(model.nv))
    arguments = (tau, jacobians, rates, zeta, fluid, None, mass, force, buoyancy)
    bound = bind(forward, *arguments)
    # bind ran the kernel on copies: the in-place arguments are untouched
    np.testing.assert_array_equal(mass, pin.crba(model.model, data, q))
    direct = forward(tau, jacobians, rates, zeta, fluid, None, mass.copy(), force.copy(), buoyancy)
    np.testing.assert_array_equal(bound(*arguments)[1], direct[1])


@pytest.mark.skipif(
    os.environ.get("NUMBA_BOUNDSCHECK") != "1",
    reason="only under NUMBA_BOUNDSCHECK=1 (the Makefile's second kernel run)",
)
def test_bounds_checking_is_on():
    """The second run really checks bounds: an index past the end raises."""

    @njit
    def past_the_end(values):
        return values[values.shape[0]]

    with pytest.raises(IndexError):
        past_the_end(np.zeros(3))
