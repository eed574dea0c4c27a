"""The public evaluation: a read-only value, its lazy terms, the per-body fluid wrenches and the base wrench."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import newton_euler_inverse_dynamics, random_state

from uvms_pin import errors


def test_terms_are_read_only(odin, rng):
    q, zeta = random_state(odin, rng)
    terms = odin.evaluate(q, zeta)
    with pytest.raises(AttributeError):
        terms.q = q
    with pytest.raises(AttributeError):
        terms.extra = 1.0
    zeta_dot = terms.acceleration(np.zeros(odin.nv))
    for name in ("q", "zeta", "eta", "p_e", "J", "M", "n", "g", "body_twists"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(terms, name)[0] = 1.0
    assert not terms.fluid_wrenches(zeta_dot).inertia.flags.writeable


def test_an_evaluation_is_a_value(odin, rng):
    """Later evaluations, and changes to the arrays given, leave an earlier one as it was."""
    (q1, zeta1), (q2, zeta2) = random_state(odin, rng), random_state(odin, rng)
    first = odin.evaluate(q1, zeta1)
    q1[:3] += 1.0  # the caller's array changes: the evaluation kept its own copy
    second = odin.evaluate(q2, zeta2)
    _ = second.J, second.M  # the robot's working memory now holds the second state
    fresh = odin.evaluate(first.q, first.zeta)
    for name in ("eta", "p_e", "J", "M", "n", "g"):
        np.testing.assert_array_equal(getattr(first, name), getattr(fresh, name), err_msg=name)
    assert not np.allclose(first.J, second.J)


def test_copy_false_keeps_the_arrays_given_and_freezes_them(odin, rng):
    q, zeta = random_state(odin, rng)
    terms = odin.evaluate(q, zeta, copy=False)
    assert terms.q is q and not q.flags.writeable
    np.testing.assert_array_equal(terms.M, odin.evaluate(q.copy(), zeta).M)  # the same Python evaluation, copied


def test_the_getters_and_the_evaluation_against_independent_references(model, rng):
    """Each getter, and the same term of one evaluation, against a reference that shares no code with them.

    ``M``: Pinocchio's CRBA plus each body's ``M_A`` with its own frame
    Jacobian; ``n``, ``g`` and the acceleration: Newton-Euler with the fluid
    as external forces (conftest); ``p_e``: Pinocchio's placement of the
    end-effector frame, in ZYX angles; ``J``: central differences of the pose.
    """
    q, zeta = random_state(model, rng)
    tau, rest = rng.normal(size=model.nv), np.zeros(model.nv)
    terms = model.evaluate(q, zeta)
    jacobians, data = body_jacobians(model, q)  # with the frame placements at q
    bodies = model.hydrodynamics.bodies
    M = pin.crba(model.model, data, q) + sum(J.T @ body.added_mass @ J for J, body in zip(jacobians, bodies))
    frame = data.oMf[model.end_effector_frame]
    h = 1e-6
    poses = [np.r_[model.eta(qk), model.end_effector(qk)] for qk in (model.integrate(q, zeta, s) for s in (h, -h))]
    scale = max(1.0, np.abs(M).max())
    size = scale * (1.0 + np.abs(zeta).max() ** 2)
    # sums of ~100 terms in another order: 100 x 1.1e-16 of the largest, |M| |zeta|^2 (the forces) or |M|;
    # the pose's difference quotient as in test_model_properties (5.5e-10)
    references = {
        "M": (M, [model.mass_matrix(q), terms.M], 1e-14 * scale),
        "n": (newton_euler_inverse_dynamics(model, q, zeta, rest), [model.bias_forces(q, zeta), terms.n], 1e-14 * size),
        "g": (newton_euler_inverse_dynamics(model, q, rest, rest), [model.restoring_forces(q), terms.g], 1e-14 * size),
        "p_e": (
            np.r_[frame.translation, pin.rpy.matrixToRpy(frame.rotation)],
            [model.end_effector(q), terms.p_e],
            1e-14 * (1.0 + np.abs(frame.translation).max()),
        ),
        "J zeta": ((poses[0] - poses[1]) / (2 * h), [model.jacobian(q) @ zeta, terms.J @ zeta], 1e-9),
        "T": (0.5 * zeta @ M @ zeta, [model.kinetic_energy(q, zeta), terms.kinetic_energy], 1e-14 * size),
    }
    for name, (expected, values, tolerance) in references.items():
        for value in values:
            np.testing.assert_allclose(value, expected, rtol=0, atol=tolerance, err_msg=name)
    for zeta_dot in (model.forward_dynamics(q, zeta, tau), terms.acceleration(tau)):
        size = scale * (1.0 + np.abs(zeta_dot).max() + np.abs(zeta).max() ** 2)
        np.testing.assert_allclose(
            newton_euler_inverse_dynamics(model, q, zeta, zeta_dot), tau, rtol=0, atol=1e-14 * size
        )
    # the acceleration from M and n read first equals the fused solve
    later = model.evaluate(q, zeta)
    _ = later.M, later.n
    np.testing.assert_allclose(later.acceleration(tau), terms.acceleration(tau), rtol=1e-12, atol=1e-12)


def body_jacobians(robot, q):
    """Each hydrodynamic body's LOCAL Jacobian in its own frame h, from Pinocchio's frame Jacobians."""
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    return [
        body.placement.inverse().action
        @ pin.getFrameJacobian(robot.model, data, robot.model.getFrameId(body.link, pin.BODY), pin.LOCAL)
        for body in robot.hydrodynamics.bodies
    ], data


def test_fluid_wrenches_add_up_to_the_fluids_share_of_eq_6(model, rng):
    """sum_b J_b^T w_b, with each body's own frame Jacobian, is what eq. (6) holds beyond the rigid body."""
    for _ in range(6):
        q, zeta = random_state(model, rng)
        terms = model.evaluate(q, zeta)
        zeta_dot = terms.acceleration(rng.normal(size=model.nv) * 10)
        wrenches = terms.fluid_wrenches(zeta_dot)
        jacobians, data = body_jacobians(model, q)
        generalized = sum(J.T @ w for J, w in zip(jacobians, wrenches.total))
        rigid = pin.rnea(model.model, data, q, zeta, zeta_dot)  # M_RB zeta_dot + C_RB zeta + G_dry
        fluid_share = terms.M @ zeta_dot + terms.n - rigid
        scale = max(1.0, np.abs(fluid_share).max())
        np.testing.assert_allclose(generalized, -fluid_share, rtol=1e-10, atol=1e-10 * scale)
        # the buoyancy part alone is the displaced fluid's generalized force
        buoyancy = sum(J.T @ w for J, w in zip(jacobians, wrenches.buoyancy))
        np.testing.assert_allclose(
            buoyancy, -(terms.g - pin.computeGeneralizedGravity(model.model, data, q)), rtol=1e-10, atol=1e-10 * scale
        )
        np.testing.assert_allclose(wrenches.twist, terms.body_twists, rtol=1e-13, atol=1e-13)
        assert wrenches.links == tuple(b.link for b in model.hydrodynamics.bodies)


def test_base_wrench_closes_newton_euler_on_the_vehicle(model, rng):
    """The vehicle body alone: I a + v x* I v = tau_v + weight + fluid on the vehicle + the arm's wrench."""
    hydro = model.hydrodynamics
    for _ in range(6):
        q, zeta = random_state(model, rng)
        terms = model.evaluate(q, zeta)
        tau = rng.normal(size=model.nv) * 10
        zeta_dot = terms.acceleration(tau)
        inertia = model.model.inertias[1]  # the vehicle's joint: its body and the links fixed to it
        v, a = pin.Motion(zeta[:6]), pin.Motion(zeta_dot[:6])  # the root's LOCAL Jacobian is [I 0], its rate 0
        inertial = (inertia * a).vector + v.cross(inertia * v).vector
        rotation = pin.XYZQUATToSE3(q[:7]).rotation
        weight = (inertia * pin.Motion(rotation.T @ [0.0, 0.0, 9.81], np.zeros(3))).vector
        wrenches = terms.fluid_wrenches(zeta_dot).total
        on_vehicle = sum(
            (
                hydro.kernel.body_transform[b].T @ wrenches[b]
                for b in range(len(hydro.bodies))
                if hydro.kernel.body_block[b] == 0
            ),
            np.zeros(6),
        )
        base = terms.base_wrench(zeta_dot)
        scale = max(1.0, np.abs(inertial).max(), np.abs(weight).max())
        np.testing.assert_allclose(inertial, tau[:6] + weight + on_vehicle + base, rtol=1e-9, atol=1e-9 * scale)
        if model.n_joints == 0:
            np.testing.assert_array_equal(base, 0.0)
        else:
            assert np.abs(base).max() > 1e-3  # the arm does load its vehicle


def test_matrices_in_a_current_are_refused(odin, rng):
    from uvms_pin.currents import Uniform

    terms = odin.evaluate(*random_state(odin, rng), current=Uniform([0.1, 0.0, 0.0]))
    with pytest.raises(errors.StateError, match="defined in still water only"):
        terms.coriolis_matrix()
    with pytest.raises(
        errors.StateError, match="Robot.evaluate: current = 'dict': must be a uvms_pin.currents.Current"
    ):
        odin.evaluate(terms.q, current={"velocity": [0.1, 0, 0]})


def test_bad_accelerations_are_refused(odin, rng):
    terms = odin.evaluate(*random_state(odin, rng))
    with pytest.raises(errors.StateError, match="Robot.evaluate: tau = .*has 3 values, expected 8"):
        terms.acceleration(np.zeros(3))
    with pytest.raises(errors.StateError, match="Robot.evaluate: tau = .*NaN"):
        terms.acceleration(np.full(odin.nv, np.nan))
    with pytest.raises(errors.StateError, match="zeta_dot = 'fast': must be a vector of 8 numbers, not str"):
        terms.fluid_wrenches("fast")
    strided = np.zeros(2 * odin.nv)[::2]  # not contiguous: read through a copy, never misread
    np.testing.assert_array_equal(terms.acceleration(strided), terms.acceleration(np.zeros(odin.nv)))


def test_repr_names_the_robot_and_the_water(odin):
    assert repr(odin.evaluate(odin.neutral_configuration, t=2.5)) == "Terms(odin_arm, t = 2.5 s, still water)"
