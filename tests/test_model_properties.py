"""Properties 1-3 of the paper, energy and momentum, checked independently on every model.

The ``model`` fixture runs each test on every bundled model, on the FLU
reading of a native one, and on an example-robot-data arm assembled on a
vehicle (tests/conftest.py), as Menagerie tests every model alike.

Every derivative here is a central finite difference along the flow on the
manifold (``pinocchio.integrate``), whose truncation error is O(h^2) and whose
round-off is O(eps |f| / h); the tolerances below follow from those two, in
units of each model's own scale (a 2-tonne ROV's entries are 1e4 times ODIN's).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import newton_euler_inverse_dynamics, odin_text, random_state, replace_block, write_urdf

import uvms_pin
from uvms_pin.currents import Uniform
from uvms_pin.hydrodynamics import HydrodynamicModel

N_STATES = 12


def along_flow(robot, q, zeta, h):
    return pin.integrate(robot.model, q, zeta * h), pin.integrate(robot.model, q, -zeta * h)


def scale_of(M) -> float:
    """The size of a model's entries: the tolerances below are relative to it."""
    return max(1.0, float(np.abs(M).max()))


def test_mass_matrix_is_symmetric_positive_definite(model, rng):
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        M = model.mass_matrix(q)
        # entries summed from ~10 terms of up to |M|: round-off ~1e-15 |M|
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-13 * scale_of(M))
        assert np.linalg.eigvalsh(M).min() > 0


def test_added_mass_is_the_sum_over_bodies_in_their_own_frames(model, rng):
    """Independent of the per-joint merging: each body's M_A with its own frame Jacobian."""
    data = model.model.createData()
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        pin.computeJointJacobians(model.model, data, q)
        pin.updateFramePlacements(model.model, data)
        expected = pin.crba(model.model, data, q)
        for body in model.hydrodynamics.bodies:
            frame = model.model.getFrameId(body.link, pin.BODY)
            J = body.placement.inverse().action @ pin.getFrameJacobian(model.model, data, frame, pin.LOCAL)
            expected += J.T @ body.added_mass @ J
        np.testing.assert_allclose(model.mass_matrix(q), expected, rtol=1e-12, atol=1e-12 * scale_of(expected))


def test_dM_dt_minus_2C_is_skew_symmetric(model, rng):
    h = 1e-5  # truncation ~ |M'''| h^2 ~ 1e-10 |M|, round-off ~ 1e-16 |M| / h ~ 1e-11 |M|
    for _ in range(N_STATES):
        q, zeta = random_state(model, rng)
        q_plus, q_minus = along_flow(model, q, zeta, h)
        M = model.mass_matrix(q)
        M_dot = (model.mass_matrix(q_plus) - model.mass_matrix(q_minus)) / (2 * h)
        S = M_dot - 2 * model.coriolis_matrix(q, zeta)
        assert np.abs(S + S.T).max() < 1e-10 * scale_of(M)  # measured: up to 3.4e-11 |M|


def test_coriolis_matrix_times_zeta_is_the_bias_force(model, rng):
    for _ in range(N_STATES):
        q, zeta = random_state(model, rng)
        expected = (
            model.coriolis_matrix(q, zeta) @ zeta + model.damping_matrix(q, zeta) @ zeta + model.restoring_forces(q)
        )
        # two independent code paths (numpy matrices vs the compiled bias): round-off only, ~100 terms of
        # 1.1e-16 of the largest (measured: 1.4e-15 of it)
        np.testing.assert_allclose(model.bias_forces(q, zeta), expected, rtol=0, atol=1e-14 * scale_of(expected))


def tangent_derivatives(f, robot, q, h):
    """``e_k(f)`` at ``q`` for every tangent direction ``e_k`` (pinocchio.integrate), stacked on axis 0."""
    return np.array(
        [
            (f(pin.integrate(robot.model, q, h * e)) - f(pin.integrate(robot.model, q, -h * e))) / (2 * h)
            for e in np.eye(robot.nv)
        ]
    )


def coriolis_from_mass_matrix(robot, q, zeta, h):
    """``C zeta`` from ``M(q)`` alone: the Euler-Lagrange (Hamel) equations of ``T = 1/2 zeta^T M zeta``.

    With ``zeta`` the coordinates of the velocity on the frame fields ``e_k``
    that ``pinocchio.integrate`` moves along:
    ``c_i = sum_jk (e_k(M_ij) - 1/2 e_i(M_jk)) zeta_j zeta_k + sum_jk gamma^k_ij zeta_j (M zeta)_k``.
    The joints' fields commute; the floating base's are left-invariant on
    SE(3), whose brackets ``gamma`` give the base rows ``zeta_b x* p_b``
    (Featherstone's dual cross, here Pinocchio's ``Motion.cross(Force)``)
    with ``p_b`` the first six entries of ``M zeta``: Euler's ``omega x I omega``
    for a lone rigid body, Kirchhoff's ``u x* (M_A u)`` for its added mass.
    """
    dM = tangent_derivatives(robot.mass_matrix, robot, q, h)  # dM[k, i, j] = e_k(M_ij)
    c = np.einsum("kij,j,k->i", dM, zeta, zeta) - 0.5 * np.einsum("ijk,j,k->i", dM, zeta, zeta)
    p = robot.mass_matrix(q) @ zeta
    c[:6] += pin.Motion(zeta[:6]).cross(pin.Force(p[:6])).vector
    return c


def test_coriolis_force_follows_from_the_mass_matrix_alone(model, rng):
    """``C zeta`` (the matrix, and the compiled bias ``n - D zeta - g``) against Christoffel symbols of ``M(q)``.

    Independent of how the fluid's Coriolis force is built (Kirchhoff's
    ``u x* (M_A u)`` per body, projected): a sign or a factor on it breaks this
    on every model, where the skew-symmetry of ``dM/dt - 2C`` cannot see a
    skew part scaled.
    """
    h = 1e-5
    for _ in range(N_STATES):
        q, zeta = random_state(model, rng)
        expected = coriolis_from_mass_matrix(model, q, zeta, h)
        # each central difference of M: truncation h^2 |M'''| <= h^2 max|dM| (M goes as sines and cosines
        # of the angles) and round-off 1.1e-16 |M| / h, times nv^2 products zeta_j zeta_k (|zeta|_1^2 bounds
        # them); measured: 2 % of it (0 on the vehicle alone, whose M is constant)
        dM = np.abs(tangent_derivatives(model.mass_matrix, model, q, h)).max()
        tolerance = (h**2 * dM + 1.1e-16 * scale_of(model.mass_matrix(q)) / h) * np.abs(zeta).sum() ** 2
        bias = model.bias_forces(q, zeta) - model.damping_matrix(q, zeta) @ zeta - model.restoring_forces(q)
        np.testing.assert_allclose(model.coriolis_matrix(q, zeta) @ zeta, expected, rtol=0, atol=tolerance)
        np.testing.assert_allclose(bias, expected, rtol=0, atol=tolerance)


def test_froude_krylov_force_on_a_robot_carried_by_accelerating_water(model, rng):
    """The whole robot translating with a uniform current that accelerates at ``a``: no relative motion.

    Then the fluid pushes only with ``rho V_b a`` at each centre of buoyancy
    (Froude-Krylov: the pressure gradient of accelerating water), whose
    generalized force is minus the tangent derivative of the potential
    ``-sum_b rho V_b a . p_B,b(q)``, with ``p_B,b`` read from Pinocchio's frame
    placements and the URDF's centres of buoyancy. The rest of ``tau`` is the
    rigid inertia (Pinocchio's CRBA; a pure translation has no rigid velocity
    terms) and the restoring forces.
    """
    hydro = model.hydrodynamics
    frames = [model.model.getFrameId(body.link, pin.BODY) for body in hydro.bodies]
    data = model.model.createData()

    def froude_krylov_potential(q, a):
        pin.framesForwardKinematics(model.model, data, q)
        return -sum(
            hydro.fluid_density * body.volume * a @ (data.oMf[frame] * body.center_of_buoyancy)
            for body, frame in zip(hydro.bodies, frames)
        )

    h = 1e-6
    for _ in range(N_STATES // 3):
        q, _ = random_state(model, rng)
        v_0, a = rng.normal(size=(2, 3)) * 0.5
        current = Uniform([v_0, v_0 + 10.0 * a], times=[0.0, 10.0])  # dv_c/dt = a on (0, 10) s
        R = pin.XYZQUATToSE3(q[:7]).rotation
        zeta = np.r_[R.T @ (v_0 + 5.0 * a), np.zeros(model.nv - 3)]
        zeta_dot = np.r_[R.T @ a, np.zeros(model.nv - 3)]
        tau = model.inverse_dynamics(q, zeta, zeta_dot, current=current, t=5.0)
        push = -tangent_derivatives(lambda qk, a=a: froude_krylov_potential(qk, a), model, q, h)
        expected = pin.crba(model.model, data, q) @ zeta_dot + model.restoring_forces(q) - push
        # the potential's round-off over 2h: 10 x 1.1e-16 rho V |a| (|x| + 2 m) / h (as for the restoring
        # forces below), and the sums' round-off relative to their terms; measured: up to 18 % of it
        size = hydro.displaced_mass() * np.linalg.norm(a) * (np.abs(q[:3]).max() + 2.0)
        scale = scale_of(pin.crba(model.model, data, q)) * np.linalg.norm(zeta_dot) + np.abs(expected).max()
        np.testing.assert_allclose(tau, expected, rtol=0, atol=10 * 1.1e-16 * size / h + 1e-12 * scale)


def test_damping_is_positive(model, rng):
    for _ in range(N_STATES):
        q, zeta = random_state(model, rng)
        D = model.damping_matrix(q, zeta)
        # positive semi-definite (a slender link is not damped along its axis), round-off aside
        assert np.linalg.eigvalsh(0.5 * (D + D.T)).min() > -1e-12 * scale_of(D)
        assert zeta @ D @ zeta > 0


def test_dynamics_match_newton_euler_with_the_fluid_as_external_forces(model, rng):
    """Forward and inverse dynamics against RNEA with Kirchhoff's per-body wrenches (conftest's reference)."""
    for _ in range(N_STATES):
        q, zeta = random_state(model, rng)
        tau, zeta_dot = rng.normal(size=(2, model.nv)) * 10
        # the same forces summed in another order: ~100 terms' round-off, 100 x 1.1e-16 of the largest of
        # them, |M| |zeta_dot| and |M| |zeta|^2 (measured: up to 3.4e-16 of it)
        size = scale_of(model.mass_matrix(q)) * (np.abs(zeta_dot).max() + np.abs(zeta).max() ** 2 + 1.0)
        np.testing.assert_allclose(
            model.inverse_dynamics(q, zeta, zeta_dot),
            newton_euler_inverse_dynamics(model, q, zeta, zeta_dot),
            rtol=0,
            atol=1e-14 * size,
        )
        reached = model.forward_dynamics(q, zeta, tau)
        size = scale_of(model.mass_matrix(q)) * (np.abs(reached).max() + np.abs(zeta).max() ** 2 + 1.0)
        np.testing.assert_allclose(
            newton_euler_inverse_dynamics(model, q, zeta, reached), tau, rtol=0, atol=1e-14 * size
        )


def test_power_balance(model, rng):
    """d/dt (T + U) = zeta^T tau - zeta^T D zeta, with gravity and buoyancy in U."""
    h = 1e-5
    for _ in range(N_STATES):
        q, zeta = random_state(model, rng)
        tau = rng.normal(size=model.nv) * 10
        zeta_dot = model.forward_dynamics(q, zeta, tau)
        q_plus, q_minus = along_flow(model, q, zeta, h)

        def energy(qk, zk):
            return model.kinetic_energy(qk, zk) + model.potential_energy(qk)

        # the curvature of the path cancels in the central difference: error O(h^2);
        # the round-off of T + U (up to ~1e5 J for the work-class ROV) over 2h is ~1e-16 |T + U| / h
        rate = (energy(q_plus, zeta + h * zeta_dot) - energy(q_minus, zeta - h * zeta_dot)) / (2 * h)
        power = zeta @ tau - zeta @ model.damping_matrix(q, zeta) @ zeta
        assert rate == pytest.approx(power, rel=1e-6, abs=max(1e-6, 100 * 1e-16 * abs(energy(q, zeta)) / h))


def test_restoring_forces_are_the_gradient_of_the_potential(model, rng):
    h = 1e-6
    U = model.potential_energy
    weights = (sum(inertia.mass for inertia in model.model.inertias) + model.hydrodynamics.displaced_mass()) * 9.81
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        gradient = [
            (U(pin.integrate(model.model, q, h * e)) - U(pin.integrate(model.model, q, -h * e))) / (2 * h)
            for e in np.eye(model.nv)
        ]
        # U is a difference of the weight's and the buoyancy's potentials, each up to
        # (m + rho V) g (|z| + 2 m): their round-off over 2h is what the difference quotient can resolve
        size = weights * (np.abs(q[:3]).max() + 2.0)
        np.testing.assert_allclose(model.restoring_forces(q), gradient, rtol=0, atol=10 * 1.1e-16 * size / h)


def test_without_fluid_the_model_is_pinocchios_rigid_body(model, rng):
    """The dry twin (no hydrodynamic bodies) against Pinocchio's own aba, rnea and crba."""
    dry = uvms_pin.Robot(model.model, HydrodynamicModel(model.model, (), 1000.0), model.end_effector_frame, name="dry")
    data = model.model.createData()
    assert model.model.gravity.linear.tolist() == [0.0, 0.0, 9.81]  # NED: gravity along +z
    for _ in range(N_STATES):
        q, zeta = random_state(dry, rng)
        tau, zeta_dot = rng.normal(size=(2, dry.nv)) * 5
        M = pin.crba(dry.model, data, q)
        # the same algorithms on the same model: agreement to round-off, relative to the inertia's size
        np.testing.assert_allclose(
            dry.forward_dynamics(q, zeta, tau), pin.aba(dry.model, data, q, zeta, tau), rtol=1e-8, atol=1e-9
        )
        np.testing.assert_allclose(
            dry.inverse_dynamics(q, zeta, zeta_dot),
            pin.rnea(dry.model, data, q, zeta, zeta_dot),
            rtol=0,
            atol=1e-14 * scale_of(M),  # RNEA against CRBA plus the bias: ~100 terms' round-off (measured 3.9e-15)
        )
        np.testing.assert_allclose(dry.mass_matrix(q), M, rtol=1e-13, atol=1e-13 * scale_of(M))
        assert np.allclose(dry.damping_matrix(q, zeta), 0)


def test_jacobian_matches_finite_differences_of_eta_and_p_e(model, rng):
    # O(h^2) truncation ~1e-12 on O(1) curvatures; round-off 2 x 1.1e-16 |pose| / (2h) with |pose| up to
    # ~5 (m, rad): 5.5e-10 (measured: up to 4.8e-10)
    h = 1e-6
    for _ in range(N_STATES):
        q, zeta = random_state(model, rng)
        q_plus, q_minus = pin.integrate(model.model, q, h * zeta), pin.integrate(model.model, q, -h * zeta)

        def pose(qk):
            return np.r_[model.eta(qk), model.end_effector(qk)]

        numeric = (pose(q_plus) - pose(q_minus)) / (2 * h)
        np.testing.assert_allclose(model.jacobian(q) @ zeta, numeric, rtol=0, atol=1e-9)


def conservative_odin(tmp_path):
    """ODIN neutrally buoyant with CB = CG on every body, and no damping."""
    text = odin_text()
    undamped = "<linear_damping>0 0 0 0 0 0</linear_damping>"
    text = text.replace("<linear_damping>-20 -20 -20 -5 -5 -5</linear_damping>", undamped)
    text = text.replace("<quadratic_damping>-75.48 -75.48 -75.48 -1 -1 -1</quadratic_damping>", "")
    text = text.replace("<linear_damping>0 -0.5 -0.5 -0.01 -0.01 -0.01</linear_damping>", "")
    text = text.replace(
        "<center_of_buoyancy>0 0 0</center_of_buoyancy>", "<center_of_buoyancy>0 0 0.02</center_of_buoyancy>"
    )
    text = text.replace("<neutrally_buoyant>0</neutrally_buoyant>", "<neutrally_buoyant>1</neutrally_buoyant>")
    text = text.replace("<volume>0.12479</volume>", "")
    # the cylinders' geometric drag: swap them for Fossen blocks with their added mass only
    for link, length, radius in (("arm_link_1", 0.35, 0.02), ("arm_link_2", 0.30, 0.02), ("load", 0.05, 0.015)):
        strip = 1000.0 * np.pi * radius**2
        M = np.diag([0, strip * length, strip * length, 0, strip * length**3 / 12, strip * length**3 / 12])
        c = length / 2
        # move the added mass from the midpoint to the link origin: v_mid = v_o + omega x (c, 0, 0)
        X = np.eye(6)
        X[1, 5], X[2, 4] = c, -c
        M_o = X.T @ M @ X
        block = (
            f'<link name="{link}"><center_of_buoyancy>{c} 0 0</center_of_buoyancy>'
            "<neutrally_buoyant>1</neutrally_buoyant>"
            "<hydrodynamic_model><type>fossen</type>"
            f"<added_mass>{' '.join(f'{v:.17g}' for v in M_o.ravel())}</added_mass>"
            "</hydrodynamic_model></link>"
        )
        text = replace_block(text, link, block)
    return uvms_pin.load(write_urdf(tmp_path, text))


def test_free_motion_conserves_momentum_and_energy(tmp_path, rng):
    robot = conservative_odin(tmp_path)
    q0, zeta0 = random_state(robot, rng, speed=0.5)
    assert np.allclose(robot.restoring_forces(q0), 0, atol=1e-10)
    result = uvms_pin.simulate(robot, None, q0, zeta0, 5.0, rtol=1e-11, atol=1e-12, sample_rate=20)
    momenta = np.array([robot.momentum_in_earth(q, z) for q, z in zip(result.q, result.zeta)])
    energies = np.array([robot.kinetic_energy(q, z) for q, z in zip(result.q, result.zeta)])
    # integration error at rtol 1e-11 over 5 s stays far below 1e-7 of the momentum's size
    scale = np.abs(momenta[0]).max()
    assert np.abs(momenta - momenta[0]).max() < 1e-7 * scale
    assert np.abs(energies - energies[0]).max() < 1e-7 * energies[0]
    # and the motion is not trivial: the arm swings and the vehicle turns
    assert np.ptp(result.zeta[:, 6:]) > 0.1


def test_light_link_with_large_added_mass_stays_stable(tmp_path):
    """A 10 g link carrying 0.8 kg of added mass: the implicit solve has no lag to amplify."""
    text = odin_text().replace('<mass value="0.45"/>', '<mass value="0.01"/>')
    text = text.replace('<mass value="0.05"/>', '<mass value="0.001"/>')
    robot = uvms_pin.load(write_urdf(tmp_path, text))
    link_2 = robot.hydrodynamics.bodies[2]
    assert link_2.added_mass[1, 1] > 30 * 0.01  # added mass far above the dry mass
    q0 = robot.configuration([0, 0, 0, 0, 0, 0], [0.5, -1.0])
    result = uvms_pin.simulate(robot, None, q0, np.r_[np.zeros(6), 2.0, -3.0], 20.0)
    assert np.all(np.isfinite(result.zeta))
    # with damping and no input the joint rates die out
    assert np.abs(result.zeta[-1, 6:]).max() < 0.05
    # an explicit RK would need tiny steps if the system were stiff; here it is not
    assert result.n_rhs < 20000


def test_planar_motion_stays_planar(odin):
    class InPlane:
        def torque(self, terms):
            return np.array([20.0, 0, -10.0, 0, 3.0, 0, 0.2, -0.1])

    q0 = odin.configuration([0.5, 0, 0.5, 0, 0.1, 0], [-0.6, 0.4])
    result = uvms_pin.simulate(odin, InPlane(), q0, np.r_[0.1, 0, 0.1, 0, 0.2, 0, 0.3, -0.3], 10.0)
    out_of_plane = np.c_[result.eta[:, [1, 3, 5]], result.zeta[:, [1, 3, 5]], result.p_e[:, 1]]
    assert np.abs(out_of_plane).max() < 1e-12
    # the end effector may pitch past 90 deg, where ZYX angles flip to (pi, pi - theta, pi):
    # check its rotation stays about y instead of its Euler angles
    rotations = [uvms_pin.conventions.rotation_body_to_earth(p[3:]) for p in result.p_e]
    assert max(abs(1.0 - R[1, 1]) for R in rotations) < 1e-12
    assert np.ptp(result.eta[:, 0]) > 0.5 and np.ptp(result.eta[:, 4]) > 0.01
