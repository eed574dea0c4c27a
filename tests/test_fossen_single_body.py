"""A vehicle alone against Fossen's closed-form single-body equations.

T. I. Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control
(Wiley, 2011): M_RB eq. (3.44), C_RB eq. (3.60), C_A eq. (6.43), D(nu) with
diagonal quadratic terms (6.70), g(eta) eq. (4.6). Written out here by hand,
with a fully coupled added mass and offset centres of gravity and buoyancy,
so that nothing is shared with the implementation but the URDF.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import write_urdf

import uvms_pin

RHO, G = 1025.0, 9.81
MASS, VOLUME = 180.0, 0.172
R_G = np.array([0.03, -0.02, 0.08])  # centre of gravity, body frame (m)
R_B = np.array([0.01, 0.015, -0.04])  # centre of buoyancy
I_G = np.array([[20.0, 0.4, -1.1], [0.4, 32.0, 0.7], [-1.1, 0.7, 28.0]])  # about the CG


def spd(rng, scale, size=6):
    A = rng.normal(size=(size, size))
    return scale * (A @ A.T / size + 0.3 * np.eye(size))


RNG = np.random.default_rng(7)
M_A = spd(RNG, 40.0)
D_L = spd(RNG, 25.0)
D_Q = np.array([80.0, 95.0, 120.0, 6.0, 7.5, 5.0])


def S(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def rigid_mass():
    """M_RB, Fossen eq. (3.44)."""
    I_o = I_G - MASS * S(R_G) @ S(R_G)
    return np.block([[MASS * np.eye(3), -MASS * S(R_G)], [MASS * S(R_G), I_o]])


def rigid_coriolis(nu):
    """C_RB(nu), Fossen eq. (3.60)."""
    nu1, nu2 = nu[:3], nu[3:]
    I_o = I_G - MASS * S(R_G) @ S(R_G)
    C12 = -MASS * S(nu1) - MASS * S(S(nu2) @ R_G)
    return np.block([[np.zeros((3, 3)), C12], [C12, MASS * S(S(nu1) @ R_G) - S(I_o @ nu2)]])


def added_coriolis(nu):
    """C_A(nu), Fossen eq. (6.43)."""
    a = M_A @ nu
    return np.block([[np.zeros((3, 3)), -S(a[:3])], [-S(a[:3]), -S(a[3:])]])


def fossen_terms(eta, nu):
    M_RB, C_RB, C_A = rigid_mass(), rigid_coriolis(nu), added_coriolis(nu)
    D = D_L + np.diag(D_Q * np.abs(nu))
    phi, theta = eta[3], eta[4]
    W, B = MASS * G, RHO * G * VOLUME
    xg, yg, zg = R_G
    xb, yb, zb = R_B
    s, c = np.sin, np.cos
    g = np.array(
        [
            (W - B) * s(theta),
            -(W - B) * c(theta) * s(phi),
            -(W - B) * c(theta) * c(phi),
            -(yg * W - yb * B) * c(theta) * c(phi) + (zg * W - zb * B) * c(theta) * s(phi),
            (zg * W - zb * B) * s(theta) + (xg * W - xb * B) * c(theta) * c(phi),
            -(xg * W - xb * B) * c(theta) * s(phi) - (yg * W - yb * B) * s(theta),
        ]
    )
    return M_RB + M_A, (C_RB + C_A) @ nu, D @ nu, g


def numbers(values):
    return " ".join(f"{v:.17g}" for v in np.ravel(values))


@pytest.fixture(scope="module")
def vehicle(tmp_path_factory):
    inertia = " ".join(
        f'{k}="{I_G[i, j]:.17g}"'
        for k, (i, j) in zip(
            ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
        )
    )
    urdf = f"""<robot name="fossen_vehicle"><uvms_pin frame_convention="frd"/>
  <link name="hull">
    <inertial><origin xyz="{numbers(R_G)}"/><mass value="{MASS}"/><inertia {inertia}/></inertial>
  </link>
  <gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
    <fluid_density>{RHO}</fluid_density>
    <link name="hull">
      <volume>{VOLUME}</volume>
      <center_of_buoyancy>{numbers(R_B)}</center_of_buoyancy>
      <hydrodynamic_model><type>fossen</type>
        <added_mass>{numbers(M_A)}</added_mass>
        <linear_damping>{numbers(-D_L)}</linear_damping>
        <quadratic_damping>{numbers(-D_Q)}</quadratic_damping>
      </hydrodynamic_model>
    </link>
  </plugin></gazebo>
</robot>"""
    return uvms_pin.load(write_urdf(tmp_path_factory.mktemp("fossen"), urdf))


def states(robot, count=10):
    rng = np.random.default_rng(11)
    for _ in range(count):
        eta = np.r_[rng.uniform(-5, 5, 3), rng.uniform(-1.2, 1.2, 3)]
        yield eta, robot.configuration(eta), rng.normal(size=6)


def test_vehicle_alone_has_six_dof_and_no_joints(vehicle):
    assert (vehicle.nq, vehicle.nv, vehicle.n_joints) == (7, 6, 0)


def test_matches_fossen_closed_form(vehicle):
    for eta, q, nu in states(vehicle):
        M, C_nu, D_nu, g = fossen_terms(eta, nu)
        # all quantities are O(1e3) at most; both sides are exact up to round-off
        np.testing.assert_allclose(vehicle.mass_matrix(q), M, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(vehicle.restoring_forces(q), g, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(vehicle.damping_matrix(q, nu) @ nu, D_nu, rtol=1e-12, atol=1e-10)
        coriolis = vehicle.bias_forces(q, nu) - D_nu - g
        np.testing.assert_allclose(coriolis, C_nu, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(vehicle.coriolis_matrix(q, nu) @ nu, C_nu, rtol=1e-10, atol=1e-9)


def test_forward_dynamics_matches_fossen(vehicle):
    tau = np.array([30.0, -12.0, 50.0, 4.0, -3.0, 2.0])
    for eta, q, nu in states(vehicle):
        M, C_nu, D_nu, g = fossen_terms(eta, nu)
        expected = np.linalg.solve(M, tau - C_nu - D_nu - g)
        np.testing.assert_allclose(vehicle.forward_dynamics(q, nu, tau), expected, rtol=1e-10, atol=1e-10)


def test_forward_dynamics_in_a_current_matches_fossen(vehicle):
    """Fossen 2021 eq. (10.48) for an irrotational constant current:
    M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r + g = tau,
    nu_r = nu - [R^T v_c; 0], nu_r_dot = nu_dot - [-omega x R^T v_c; 0]."""
    from uvms_pin.currents import Uniform

    v_c = np.array([0.4, -0.25, 0.1])
    tau = np.array([30.0, -12.0, 50.0, 4.0, -3.0, 2.0])
    for eta, q, nu in states(vehicle):
        _, _, _, g = fossen_terms(eta, nu)
        c = uvms_pin.conventions.rotation_body_to_earth(eta[3:]).T @ v_c
        nu_r = nu - np.r_[c, np.zeros(3)]
        current_rate = np.r_[-np.cross(nu[3:], c), np.zeros(3)]
        force = (
            tau
            - rigid_coriolis(nu) @ nu
            - added_coriolis(nu_r) @ nu_r
            - (D_L + np.diag(D_Q * np.abs(nu_r))) @ nu_r
            - g
            + M_A @ current_rate
        )
        expected = np.linalg.solve(rigid_mass() + M_A, force)
        np.testing.assert_allclose(
            vehicle.forward_dynamics(q, nu, tau, current=Uniform(v_c)), expected, rtol=1e-10, atol=1e-10
        )


def test_kinematics_matches_fossen(vehicle):
    """eta_dot = J_v(eta) nu with R = Rz Ry Rx and T(Theta) of Fossen eq. (2.29)."""
    for eta, q, _ in states(vehicle):
        phi, theta, psi = eta[3:]
        c, s, t = np.cos, np.sin, np.tan
        Rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
        Ry = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
        Rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
        T = np.array(
            [[1, s(phi) * t(theta), c(phi) * t(theta)], [0, c(phi), -s(phi)], [0, s(phi) / c(theta), c(phi) / c(theta)]]
        )
        J = vehicle.jacobian(q)
        np.testing.assert_allclose(J[:3, :3], Rz @ Ry @ Rx, atol=1e-14)
        np.testing.assert_allclose(J[3:6, 3:6], T, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(vehicle.eta(q), eta, atol=1e-12)
