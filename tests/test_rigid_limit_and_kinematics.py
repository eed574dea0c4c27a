"""With no fluid the model is Pinocchio's; kinematics against finite differences and yourdfpy."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from conftest import ODIN_URDF, odin_text, random_state, strip_hydrodynamics

import uvms_pin


@pytest.fixture(scope="module")
def dry_odin():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "no UUV hydrodynamic block"
        return uvms_pin.load_string(strip_hydrodynamics(odin_text()), source="dry odin")


def test_missing_hydrodynamic_block_is_reported():
    with pytest.warns(UserWarning, match="no UUV hydrodynamic block"):
        uvms_pin.load_string(strip_hydrodynamics(odin_text()), source="dry odin")


def test_without_fluid_the_model_is_pinocchios_rigid_body(dry_odin, rng):
    data = dry_odin.model.createData()
    assert dry_odin.model.gravity.linear.tolist() == [0.0, 0.0, 9.81]  # NED: gravity along +z
    for _ in range(10):
        q, zeta = random_state(dry_odin, rng)
        tau, zeta_dot = rng.normal(size=(2, dry_odin.nv)) * 5
        # the same algorithms on the same model: agreement to round-off
        np.testing.assert_allclose(dry_odin.forward_dynamics(q, zeta, tau), pin.aba(dry_odin.model, data, q, zeta, tau), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(dry_odin.inverse_dynamics(q, zeta, zeta_dot), pin.rnea(dry_odin.model, data, q, zeta, zeta_dot), rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(dry_odin.mass_matrix(q), pin.crba(dry_odin.model, data, q), rtol=1e-14, atol=1e-14)
        assert np.allclose(dry_odin.damping_matrix(q, zeta), 0)


def test_jacobian_matches_finite_differences_of_eta_and_p_e(odin, rng):
    h = 1e-6  # O(h^2) truncation ~1e-12 on O(1) curvatures; round-off ~1e-16 / h ~ 1e-10
    for _ in range(10):
        q, zeta = random_state(odin, rng)
        q_plus, q_minus = pin.integrate(odin.model, q, h * zeta), pin.integrate(odin.model, q, -h * zeta)

        def pose(qk):
            return np.r_[odin.eta(qk), odin.end_effector(qk)]

        numeric = (pose(q_plus) - pose(q_minus)) / (2 * h)
        np.testing.assert_allclose(odin.jacobian(q) @ zeta, numeric, rtol=1e-6, atol=1e-7)


def test_end_effector_matches_yourdfpy_forward_kinematics(odin, rng):
    description = yourdfpy.URDF.load(str(ODIN_URDF), build_scene_graph=True, load_meshes=False)
    for _ in range(10):
        q, _ = random_state(odin, rng)
        joints = odin.joints(q)
        description.update_cfg(dict(zip(["arm_joint_1", "arm_joint_2"], joints)))
        base_to_tip = description.get_transform("end_effector", "base_link")
        earth_to_base = pin.XYZQUATToSE3(q[:7]).homogeneous
        expected = earth_to_base @ base_to_tip
        p_e = odin.end_effector(q)
        np.testing.assert_allclose(p_e[:3], expected[:3, 3], atol=1e-12)
        np.testing.assert_allclose(uvms_pin.conventions.rotation_body_to_earth(p_e[3:]), expected[:3, :3], atol=1e-12)


def test_configuration_round_trip(odin, rng):
    for _ in range(10):
        eta = np.r_[rng.uniform(-5, 5, 3), rng.uniform(-1.5, 1.5, 3)]
        joints = rng.uniform(-3, 3, 2)
        q = odin.configuration(eta, joints)
        np.testing.assert_allclose(odin.eta(q), eta, atol=1e-12)
        np.testing.assert_allclose(odin.joints(q), joints, atol=1e-12)


def test_integrate_stays_on_the_manifold(odin, rng):
    q, zeta = random_state(odin, rng, speed=3.0)
    q_next = odin.integrate(q, zeta, 0.5)
    assert np.linalg.norm(q_next[3:7]) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(pin.difference(odin.model, q, q_next), 0.5 * zeta, atol=1e-12)
