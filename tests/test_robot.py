"""The Robot's public API: states, kinematics and dynamics on its configuration manifold, and what it refuses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from conftest import ODIN_URDF, random_state, refused

import uvms_pin
from uvms_pin import errors


# -- the model's public API --------------------------------------------------------------------
def _state(robot):
    return robot.configuration([1.0, 0.0, 2.0, 0.1, 0.2, 0.3], [-1.6, 1.2]), np.zeros(robot.nv)


API_CASES = {
    "q_a_string": (lambda r, q, z: r.mass_matrix("abc"), errors.StateError, "q = 'abc'"),
    "q_none": (lambda r, q, z: r.mass_matrix(None), errors.StateError, "q: is missing"),
    "q_a_dict": (lambda r, q, z: r.mass_matrix({}), errors.StateError, "q = {}"),
    "q_a_matrix": (lambda r, q, z: r.mass_matrix(np.zeros((3, 3))), errors.StateError, "q = array"),
    "q_too_short": (lambda r, q, z: r.jacobian(q[:8]), errors.StateError, "q = "),
    "q_of_booleans": (lambda r, q, z: r.end_effector(np.ones(9, dtype=bool)), errors.StateError, "q = "),
    "q_with_nan": (lambda r, q, z: r.restoring_forces(np.r_[q[:8], np.nan]), errors.StateError, "q = "),
    "q_with_a_zero_quaternion": (
        lambda r, q, z: r.eta(np.r_[q[:3], 0, 0, 0, 0, q[7:]]),
        errors.StateError,
        "quaternion q[3:7]",
    ),
    "huge_torque": (lambda r, q, z: r.forward_dynamics(q, z, np.full(r.nv, 1e308)), errors.StateError, "tau = "),
    "huge_velocity": (lambda r, q, z: r.forward_dynamics(q, np.full(r.nv, 1e200), z), errors.StateError, "zeta = "),
    "huge_velocity_bias": (lambda r, q, z: r.bias_forces(q, np.full(r.nv, 1e200)), errors.StateError, "zeta = "),
    "huge_velocity_energy": (lambda r, q, z: r.kinetic_energy(q, np.full(r.nv, 1e200)), errors.StateError, "zeta = "),
    "huge_acceleration": (
        lambda r, q, z: r.inverse_dynamics(q, z, np.full(r.nv, 1e308)),
        errors.StateError,
        "zeta_dot = ",
    ),
    "tau_a_string": (lambda r, q, z: r.forward_dynamics(q, z, "push"), errors.StateError, "tau = 'push'"),
    "t_a_string": (lambda r, q, z: r.evaluate(q, z, t="now"), errors.StateError, "t = 'now'"),
    "copy_a_string": (lambda r, q, z: r.evaluate(q, z, copy="no"), errors.StateError, "copy = 'no'"),
    "current_a_dict": (
        lambda r, q, z: r.evaluate(q, z, current={"velocity": [1, 0, 0]}),
        errors.StateError,
        "current = ",
    ),
    "eta_a_string": (lambda r, q, z: r.configuration("origin"), errors.StateError, "eta = 'origin'"),
    "joints_too_many": (lambda r, q, z: r.configuration(np.zeros(6), [0, 0, 0]), errors.StateError, "joints = "),
    "dt_infinite": (lambda r, q, z: r.integrate(q, z, float("inf")), errors.StateError, "dt = inf"),
    "perturbed_by_zero": (lambda r, q, z: r.perturbed(added_mass=0.0), errors.ParameterError, "added_mass = 0.0"),
    "zeta_dot_a_string": (lambda r, q, z: r.evaluate(q, z).base_wrench("fast"), errors.StateError, "zeta_dot = 'fast'"),
}


@pytest.mark.parametrize("call,error,field", API_CASES.values(), ids=API_CASES.keys())
def test_bad_model_argument(odin, call, error, field):
    q, zeta = _state(odin)
    with refused(error, field):
        call(odin, q, zeta)


def test_a_mass_matrix_that_is_not_positive_definite_names_m_and_shows_q(odin):
    # an evaluation whose M is -I: the solve must say it is M that fails, and at which q
    q, zeta = _state(odin)
    terms = odin.evaluate(q, zeta)
    object.__setattr__(terms, "_M", -np.eye(odin.nv))
    object.__setattr__(terms, "_n", np.zeros(odin.nv))
    with pytest.raises(
        errors.StateError, match=r"Robot.evaluate: M\(q\): is not positive definite at q = \[1.0, 0.0, 2.0"
    ):
        terms.acceleration(np.zeros(odin.nv))


@pytest.mark.parametrize("distance", [1e6, 1e8, 9e8])
def test_huge_but_finite_positions_keep_working(odin, distance):
    near, far = (odin.configuration([x, -x, x, 0.1, 0.2, 0.3], [-1.6, 1.2]) for x in (1.0, distance))
    zeta = np.full(odin.nv, 0.1)
    # the dynamics do not depend on where the vehicle is; Pinocchio's earth-frame algebra loses about
    # |p| 1e-16 of their relative precision, 1.3e-7 at 1e9 m (uvms_pin/kernels/checks.py): 1e-6 bounds it
    expected = odin.forward_dynamics(near, zeta, np.zeros(odin.nv))
    found = odin.forward_dynamics(far, zeta, np.zeros(odin.nv))
    assert np.abs(found - expected).max() <= 1e-6 * np.abs(expected).max()
    assert odin.end_effector(far)[0] == pytest.approx(distance)
    assert np.isfinite(odin.potential_energy(far))
    result = uvms_pin.simulate(odin, None, far, zeta, 0.2, progress=False)
    assert result.eta[-1, 0] == pytest.approx(distance) and np.all(np.isfinite(result.zeta))


def test_positions_beyond_the_precision_limit_are_refused(odin):
    # at 1e12 m the accelerations would be off by 3e-5, at 1e15 m by 13 %: refused, not answered wrongly
    far = odin.configuration([1e12, 0.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(
        errors.StateError,
        match=r"Robot.mass_matrix: q = .*: puts the vehicle 1e\+12 m from the origin, beyond the 1e\+09 m",
    ):
        odin.mass_matrix(far)


@pytest.mark.parametrize(
    "call",
    [
        lambda r, q, z: r.forward_dynamics(q, z[:5], z),
        lambda r, q, z: r.forward_dynamics(q[:8], z, z),
        lambda r, q, z: r.mass_matrix(np.r_[q, 0.0]),
    ],
)
def test_wrong_state_length(odin, call):
    q, zeta = odin.configuration(np.zeros(6)), np.zeros(odin.nv)
    with pytest.raises(errors.StateError, match=r"Robot\.\w+: \w+ = .*has \d+ values, expected \d+"):
        call(odin, q, zeta)


@pytest.mark.parametrize("index,field", [(0, "q"), (8, "q"), (None, "zeta"), (-1, "tau")])
def test_nan_in_state(odin, index, field):
    q, zeta, tau = odin.configuration(np.zeros(6)), np.zeros(odin.nv), np.zeros(odin.nv)
    target = {"q": q, "zeta": zeta, "tau": tau}[field]
    target[3 if index is None else index] = np.nan
    with pytest.raises(
        errors.StateError, match=rf"Robot.forward_dynamics: {field} = .*nan.*: has a NaN or infinite entry"
    ):
        odin.forward_dynamics(q, zeta, tau)


def test_non_unit_quaternion(odin):
    q = odin.configuration(np.zeros(6))
    q[6] = 0.9
    with pytest.raises(errors.StateError, match="quaternion q\\[3:7\\] has norm 0.9"):
        odin.mass_matrix(q)


# -- kinematics --------------------------------------------------------------------------------------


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


# -- a perturbed plant -------------------------------------------------------------------------------


#: Relative tolerance of the scaled matrices against the nominal ones scaled by hand: the
#: same sums in another order, so only round-off (~1e-16 per operation) separates them.
SCALED_RTOL = 1e-12


def test_a_scaled_body_multiplies_its_coefficients_exactly(odin):
    for body in odin.hydrodynamics.bodies:
        scaled = body.scaled(added_mass=1.3, damping=0.7, volume=1.01)
        np.testing.assert_array_equal(scaled.added_mass, 1.3 * body.added_mass)
        np.testing.assert_array_equal(scaled.linear_damping, 0.7 * body.linear_damping)
        np.testing.assert_array_equal(scaled.quadratic_damping, 0.7 * body.quadratic_damping)
        assert scaled.volume == 1.01 * body.volume and scaled.link == body.link
        np.testing.assert_array_equal(scaled.center_of_buoyancy, body.center_of_buoyancy)
        assert scaled.placement.isApprox(body.placement, 0.0)


def test_a_perturbed_robot_scales_added_mass_damping_and_buoyancy(model, rng):
    """Against Pinocchio's own rigid-body terms: only the fluid's part of each term scales."""
    plant = model.perturbed(added_mass=1.3, damping=0.7, volume=1.02)
    data = model.model.createData()
    for _ in range(3):
        q, zeta = random_state(model, rng)
        M_rigid = pin.crba(model.model, data, q)
        M_rigid = np.triu(M_rigid) + np.triu(M_rigid, 1).T
        scale = np.abs(model.mass_matrix(q)).max()
        np.testing.assert_allclose(
            plant.mass_matrix(q) - M_rigid,
            1.3 * (model.mass_matrix(q) - M_rigid),
            rtol=SCALED_RTOL,
            atol=SCALED_RTOL * scale,
        )
        C_rigid = pin.computeCoriolisMatrix(model.model, data, q, zeta)
        np.testing.assert_allclose(
            plant.coriolis_matrix(q, zeta) - C_rigid,
            1.3 * (model.coriolis_matrix(q, zeta) - C_rigid),
            rtol=SCALED_RTOL,
            atol=SCALED_RTOL * scale,
        )
        D = model.damping_matrix(q, zeta)
        np.testing.assert_allclose(
            plant.damping_matrix(q, zeta), 0.7 * D, rtol=SCALED_RTOL, atol=SCALED_RTOL * np.abs(D).max()
        )
        g_dry = pin.computeGeneralizedGravity(model.model, data, q)
        buoyancy = model.restoring_forces(q) - g_dry
        np.testing.assert_allclose(
            plant.restoring_forces(q) - g_dry,
            1.02 * buoyancy,
            rtol=SCALED_RTOL,
            atol=SCALED_RTOL * np.abs(buoyancy).max(),
        )
        np.testing.assert_array_equal(plant.end_effector(q), model.end_effector(q))  # kinematics untouched
    assert plant.hydrodynamics.displaced_mass() == pytest.approx(1.02 * model.hydrodynamics.displaced_mass(), rel=1e-15)


def test_a_perturbed_robot_is_rebuilt_from_its_description(odin, rng):
    plant = odin.perturbed(added_mass=1.3, damping=0.7, volume=1.01)
    assert plant.description["perturbation"] == {"added_mass": 1.3, "damping": 0.7, "volume": 1.01}
    # the note is the plant's, not the description's (which describes the nominal model it scales)
    assert plant.description["notes"] == odin.description["notes"] and plant.notes[-1].startswith(
        "hydrodynamics scaled"
    )
    rebuilt = uvms_pin.load_description(plant.description)
    q, zeta = random_state(odin, rng)
    for name in ("mass_matrix", "restoring_forces"):
        np.testing.assert_array_equal(getattr(rebuilt, name)(q), getattr(plant, name)(q))
    np.testing.assert_array_equal(rebuilt.damping_matrix(q, zeta), plant.damping_matrix(q, zeta))
    assert rebuilt.notes == plant.notes
    # scales compound, and the description holds their product
    twice = plant.perturbed(added_mass=2.0)
    assert (
        twice.description["perturbation"]["added_mass"] == 2.6
        and len([n for n in twice.notes if n.startswith("hydrodynamics")]) == 1
    )
    np.testing.assert_allclose(
        uvms_pin.load_description(twice.description).mass_matrix(q), twice.mass_matrix(q), rtol=SCALED_RTOL
    )


@pytest.mark.parametrize(
    "name,value", [("added_mass", 0.0), ("damping", -1.0), ("volume", "1.1"), ("volume", float("nan"))]
)
def test_perturbation_scales_must_be_positive_numbers(odin, name, value):
    with pytest.raises(errors.ParameterError, match=rf"Robot.perturbed: {name} = ") as caught:
        odin.perturbed(**{name: value})
    assert caught.value.field == name


def test_a_description_with_a_malformed_perturbation_is_refused(odin):
    description = {**odin.description, "perturbation": {"added_mass": 1.1}}
    with pytest.raises(errors.DescriptionError, match="perturbation") as caught:
        uvms_pin.load_description(description)
    assert caught.value.field == "perturbation"
