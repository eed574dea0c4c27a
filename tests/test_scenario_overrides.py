"""Scenario overrides by dotted key, and model errors: a perturbed plant under the nominal compensation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state

import uvms_pin
from uvms_pin import errors
from uvms_pin.scenario import load_scenario, override_keys, scenario_document

SQUARE = Path(__file__).resolve().parents[1] / "scenarios" / "paper_square.toml"
#: Relative tolerance of the scaled matrices against the nominal ones scaled by hand: the
#: same sums in another order, so only round-off (~1e-16 per operation) separates them.
SCALED_RTOL = 1e-12


# -- overrides ----------------------------------------------------------------
def test_overrides_reach_every_table_and_array():
    overrides = {
        "scenario.duration": 12.5,
        "controller.damping": [20.0, 0.2],
        "vehicle.0.gain": 3.0,
        "end_effector.0.center": [6.1, 5.9],
        "initial.eta": [0.4, 0.0, 0.6, 0.0, 0.0, 0.1],
        "simulation.rtol": 1e-7,  # a key the file leaves out
    }
    scenario = load_scenario("paper_square", overrides)
    assert scenario.duration == 12.5 and scenario.options["options"].rtol == 1e-7
    np.testing.assert_array_equal(scenario.controller.damping, [20.0] * 6 + [0.2] * 2)
    assert {o.gain for o in scenario.controller.vehicle_regions.objectives} == {3.0}
    np.testing.assert_array_equal(scenario.controller.end_effector_regions.regions[0].center, [6.1, 5.9])
    np.testing.assert_allclose(scenario.robot.eta(scenario.q0), overrides["initial.eta"], atol=1e-12)
    # the file itself, and a scenario loaded without overrides, keep their own values
    plain = load_scenario("paper_square")
    assert plain.duration == 600.0 and plain.options["options"].rtol == uvms_pin.simulation.DEFAULT_RTOL


def test_override_in_an_intersections_part(tmp_path):
    text = SQUARE.read_text().replace(
        'type = "box"\nname = "vehicle square"\naxes = ["x", "z"]\n'
        "center = [5.5, 5.3]\nhalf_widths = [0.1, 0.1]\ngain = 2.5",
        'type = "intersection"\nname = "lens"\nparts = [\n'
        '  { type = "sphere", name = "a", axes = ["x", "z"], center = [5.45, 5.3], radius = 0.1, gain = 2.5 },\n'
        '  { type = "sphere", name = "b", axes = ["x", "z"], center = [5.55, 5.3], radius = 0.1, gain = 2.5 },\n]',
    )
    path = tmp_path / "lens.toml"
    path.write_text(text)
    assert "vehicle.0.parts.1.radius" in override_keys(scenario_document(path)[1])
    scenario = load_scenario(path, {"vehicle.0.parts.1.radius": 0.15})
    assert [part.radius for part in scenario.controller.vehicle_regions.regions[0].parts] == [0.1, 0.15]


@pytest.mark.parametrize(
    "key,message",
    [
        (
            "controller.dampin",
            (
                r"controller.dampin = \[1.0\]: the scenario has no such key to override; "
                r"did you mean 'controller.damping'\?"
            ),
        ),
        ("vehicle.1.gain", r"vehicle.1.gain = \[1.0\]: the scenario has no such key.*did you mean 'vehicle.0.gain'\?"),
        ("vehicle.gain", r"vehicle.gain = .*the scenario has no such key"),
        ("planet.mass", r"planet.mass = .*the scenario has no such key"),
        ("vehicle.0.radius", r"vehicle.0.radius = .*no such key"),  # a box has half-widths
        (3, r"3 = .*must be a dotted key \(a string\)"),
    ],
)
def test_override_of_no_key_is_refused(key, message):
    with pytest.raises(errors.ScenarioError, match=message) as caught:
        load_scenario("paper_square", {key: [1.0]})
    assert caught.value.field == str(key) and caught.value.source.endswith("paper_square.toml")


@pytest.mark.parametrize(
    "key,value,field",
    [
        ("vehicle.0.gain", -1.0, "vehicle[0].gain"),
        ("controller.damping", [35.0, 0.0], "controller.damping[6]"),
        ("initial.eta", [0.5, 0.5], "initial.eta"),
        ("scenario.duration", "long", "scenario.duration"),
    ],
)
def test_a_bad_override_value_is_checked_like_the_files_own(key, value, field):
    with pytest.raises(errors.ScenarioError, match=rf"\(set by the override '{key}'\)") as caught:
        load_scenario("paper_square", {key: value})
    assert caught.value.field == field


def test_robot_cache_loads_a_model_once():
    cache = {}
    first = load_scenario("paper_square", {"vehicle.0.gain": 3.0}, robot_cache=cache)
    second = load_scenario("paper_circle", {"model.added_mass_scale": 1.2}, robot_cache=cache)
    assert len(cache) == 1 and first.robot is next(iter(cache.values()))
    assert second.controller.gravity_compensation is first.robot  # the nominal model, shared


# -- model errors -------------------------------------------------------------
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


def test_scenario_model_errors_keep_the_nominal_compensation():
    nominal = load_scenario("paper_square")
    perturbed = load_scenario("paper_square", {"model.volume_scale": 1.01, "model.added_mass_scale": 0.8})
    plant, controller = perturbed.robot, perturbed.controller
    assert nominal.controller.gravity_compensation is True  # no error: the plant's own exact g
    assert controller.robot is plant and controller.gravity_compensation is not plant
    compensation = controller.gravity_compensation
    assert compensation.hydrodynamics.displaced_mass() == nominal.robot.hydrodynamics.displaced_mass()
    assert plant.hydrodynamics.displaced_mass() == pytest.approx(
        1.01 * compensation.hydrodynamics.displaced_mass(), rel=1e-15
    )
    # the torque differs from the exactly compensated law by the nominal minus the plant's g
    exact = uvms_pin.RegionController(
        plant,
        vehicle=controller.vehicle_regions,
        end_effector=controller.end_effector_regions,
        damping=controller.damping,
        check_reachability=False,
    )
    zeta = np.linspace(-0.1, 0.1, plant.nv)
    terms = plant.evaluate(perturbed.q0, zeta)
    difference = compensation.restoring_forces(perturbed.q0) - plant.restoring_forces(perturbed.q0)
    assert np.abs(difference[:3]).max() > 1.0  # 1 % of ODIN's buoyancy is about 12 N
    np.testing.assert_allclose(controller.torque(terms) - exact.torque(terms), difference, rtol=1e-12, atol=1e-9)
    # and a run's result rebuilds the perturbed plant
    result = perturbed.run(duration=1.0, progress=False)
    assert result.robot().hydrodynamics.displaced_mass() == plant.hydrodynamics.displaced_mass()


def test_model_errors_without_compensation_stay_without():
    scenario = load_scenario("paper_square", {"model.damping_scale": 1.2, "controller.gravity_compensation": False})
    assert scenario.controller.gravity_compensation is False


@pytest.mark.parametrize(
    "key,value", [("model.added_mass_scale", 0.0), ("model.volume_scale", -0.5), ("model.damping_scale", "big")]
)
def test_scenario_model_scales_are_checked(key, value):
    with pytest.raises(errors.ScenarioError, match=rf"{key} = .*set by the override") as caught:
        load_scenario("paper_square", {key: value})
    assert caught.value.field == key
