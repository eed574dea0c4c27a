"""Scenario files (uvms_pin.scenario): what they refuse and what keeps loading."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SQUARE_SCENARIO, refused, scenario_variant
from conftest import scenario_variant as variant

import uvms_pin
from uvms_pin import errors
from uvms_pin.scenario import load_scenario, override_keys, scenario_document
from uvms_pin.study import read_spec

# -- scenarios ---------------------------------------------------------------------------------
_ROBOTS: dict = {}


SCENARIO_CASES = {
    "mistyped_name": ("paper_sqare", None, errors.ModelFileNotFoundError, "did you mean 'paper_square'"),
    "path_a_number": (3, None, errors.ScenarioError, "path = 3"),
    "overrides_a_list": ("paper_square", [("controller.damping", [1, 1])], errors.ScenarioError, "overrides = "),
    "override_of_no_key": (
        "paper_square",
        {"controller.dampin": [1, 1]},
        errors.ScenarioError,
        "did you mean 'controller.damping'",
    ),
    "method_mistyped": (
        "paper_square",
        {"simulation.method": "RK44"},
        errors.ScenarioError,
        "simulation.method = 'RK44'",
    ),
    "vehicle_a_number": ("paper_square", {"model.vehicle": 3}, errors.ScenarioError, "model.vehicle = 3"),
    "vehicle_mistyped": (
        "paper_square",
        {"model.vehicle": "odin_armm"},
        errors.ModelFileNotFoundError,
        "did you mean 'odin_arm'",
    ),
    "description_a_number": (
        "paper_square",
        {"scenario.description": 3},
        errors.ScenarioError,
        "scenario.description = 3",
    ),
    "name_a_list": ("paper_square", {"scenario.name": ["square"]}, errors.ScenarioError, "scenario.name = "),
    "joints_outside_their_limits": (
        "paper_square",
        {"initial.joints": [10.0, 0.0]},
        errors.ScenarioError,
        "initial.joints = 10.0",
    ),
    "current_velocity_a_string": (
        "paper_square",
        {"current.velocity": "north"},
        errors.ScenarioError,
        "current.velocity = 'north'",
    ),
    "frame_convention_mistyped": (
        "paper_square",
        {"model.frame_convention": "fru"},
        errors.ScenarioError,
        "model.frame_convention = 'fru'",
    ),
    "region_named_by_a_number": ("paper_square", {"vehicle.0.name": 3}, errors.ScenarioError, "vehicle[0].name = 3"),
    "allocator_mistyped": (
        "paper_square_thrusters",
        {"actuation.allocator": "least_squares"},
        errors.ScenarioError,
        "actuation.allocator = 'least_squares'",
    ),
}


@pytest.mark.parametrize("path,overrides,error,field", SCENARIO_CASES.values(), ids=SCENARIO_CASES.keys())
def test_bad_scenario(path, overrides, error, field):
    with refused(error, field):
        load_scenario(path, overrides, robot_cache=_ROBOTS)


@pytest.mark.parametrize(
    "duration,field", [(0, "duration = 0"), (-5.0, "duration = -5.0"), ("long", "duration = 'long'")]
)
def test_a_scenario_run_takes_no_bad_duration(duration, field):
    scenario = load_scenario("paper_circle", robot_cache=_ROBOTS)
    with refused(errors.ScenarioError, field):
        scenario.run(duration=duration)


def test_a_bundled_scenario_is_found_by_its_file_name():
    assert load_scenario("paper_square.toml", robot_cache=_ROBOTS).name == "paper_square"


# -- scenario files --------------------------------------------------------------------------------
SCENARIO_FILES = {
    "a_region_type_that_is_a_list": ('type = "box"', 'type = ["box"]', "vehicle[0].type = ['box']: must be one of"),
    "a_region_type_that_is_a_table": ('type = "box"', "type = {a = 1}", "vehicle[0].type = {'a': 1}: must be one of"),
    "a_region_without_its_centre": (
        "center = [5.5, 5.3]\n",
        "",
        "is missing center (a box region needs center, half_widths)",
    ),
    "intersection_parts_not_a_list": (
        "[[vehicle]]",
        '[[vehicle]]\ntype = "intersection"\nparts = 3\n\n[[vehicle]]',
        "vehicle[0].parts = 3: must be an array of region tables",
    ),
    "check_reachability_named_once": (
        "[controller]",
        "[controller]\ncheck_reachability = 1",
        "bad.toml: controller.check_reachability = 1: must be true or false",
    ),
    "rtol_of_one_or_more": ("[simulation]", "[simulation]\nrtol = 2.5", "simulation.rtol = 2.5: must be below 1"),
    "a_name_that_is_a_path": (
        'name = "paper_square"',
        'name = "../../etc/x"',
        "scenario.name = '../../etc/x': must be a plain name",
    ),
    "a_volume_scale_that_overflows": (
        'vehicle = "odin_arm"',
        'vehicle = "odin_arm"\nvolume_scale = 1e308',
        "model.volume_scale = 1e+308: leaves the model without finite dynamics",
    ),
}


@pytest.mark.parametrize("old,new,message", SCENARIO_FILES.values(), ids=SCENARIO_FILES.keys())
def test_bad_scenario_file(tmp_path, old, new, message):
    with pytest.raises(errors.ScenarioError) as caught:
        load_scenario(scenario_variant(tmp_path, old, new))
    assert message in str(caught.value)


def test_keys_that_place_an_arm_need_one(tmp_path):
    text = (
        "[scenario]\nduration = 1.0\n\n"
        '[model]\nvehicle = "workclass_rov"\nmount_xyz = "abc"\n\n'
        "[initial]\neta = [0, 0, 10, 0, 0, 0]\n\n[controller]\ndamping = [20.0, 0.1]\n"
    )
    path = tmp_path / "alone.toml"
    path.write_text(text)
    with pytest.raises(errors.ScenarioError, match=r"alone.toml: model.mount_xyz = 'abc': needs model.arm"):
        load_scenario(path)
    path.write_text(text.replace('mount_xyz = "abc"', "prefix = 3"))
    with pytest.raises(errors.ScenarioError, match=r"model.prefix = 3: needs model.arm"):
        load_scenario(path)


def test_a_scenario_and_a_spec_that_are_not_utf8(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(SQUARE.replace("Region control", "R\xe9gion control").encode("latin-1"))
    with pytest.raises(errors.ScenarioError, match=r"latin.toml: file: is not UTF-8 text"):
        load_scenario(path)
    spec = tmp_path / "spec.toml"
    spec.write_bytes(b"[sweep]\nscenario = 'paper_square' # \xe9\n")
    with pytest.raises(errors.StudyError, match=r"spec.toml: file: is not UTF-8 text"):
        read_spec(spec)


def test_a_valid_scale_and_name_still_load():
    scenario = load_scenario("paper_square", {"model.volume_scale": 1.3, "scenario.name": "square_heavier"})
    assert scenario.name == "square_heavier" and scenario.robot is not load_scenario("paper_square").robot


SQUARE = SQUARE_SCENARIO.read_text()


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
    text = SQUARE_SCENARIO.read_text().replace(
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


# -- bundled and malformed scenarios -----------------------------------------------------------------


def test_bundled_scenarios_load():
    for name in ("paper_square", "paper_circle", "paper_repulsive", "odin_3d"):
        scenario = load_scenario(name)
        assert scenario.duration > 0 and scenario.controller.vehicle_regions.regions


def test_scenario_holds_the_papers_numbers():
    scenario = load_scenario("paper_repulsive")
    c = scenario.controller
    gains = {o.name: o.gain for o in c.vehicle_regions.objectives + c.end_effector_regions.objectives}
    assert gains["obstacle"] == gains["keep-out zone"] == 500.0  # K_pr
    assert gains["vehicle square.x"] == 0.7 and gains["end-effector square.z"] == 0.007
    np.testing.assert_array_equal(c.damping, [28.0] * 6 + [0.001] * 2)
    np.testing.assert_allclose(scenario.robot.eta(scenario.q0)[[0, 2]], [0.5, 0.5])


@pytest.mark.parametrize(
    "old,new,message",
    [
        ("sample_rate = 10.0", "sample_rates = 10.0", r"bad.toml: simulation.sample_rates = 10.0: is not a key here"),
        ("[simulation]", "[simulations]", r"bad.toml: simulations = .*is not a key here"),
        (
            "half_widths = [0.1, 0.1]\ngain = 2.5",
            'half_widths = [0.1, 0.1]\ngain = 2.5\ncolour = "red"',
            r"vehicle\[0\].colour = 'red': is not a key here",
        ),
        (
            "center = [5.5, 5.3]",
            "center = [5.5, 5.3, 1.0]",
            r"bad.toml: vehicle\[0\].center = \[5.5, 5.3, 1.0\]: has 3 values, expected 2",
        ),
        ("gain = 2.5", "gain = -2.5", r"bad.toml: vehicle\[0\].gain = -2.5: must be a positive number"),
        ('axes = ["x", "z"]', 'axes = ["x", "depth"]', r"bad.toml: vehicle\[0\].axes = 'depth': is not an axis"),
        ('type = "box"', 'type = "cube"', r"bad.toml: vehicle\[0\].type = 'cube': must be one of box, sphere"),
        (
            "damping = [35.0, 0.1]",
            "damping = [35.0, 0.0]",
            r"bad.toml: controller.damping\[6\] = 0.0: must be a positive number",
        ),
        (
            "eta = [0.5, 0.0, 0.5, 0.0, 0.0, 0.0]",
            "eta = [0.5, 0.5]",
            r"bad.toml: initial.eta = \[0.5, 0.5\]: has 2 values, expected 6",
        ),
        (
            "eta = [0.5, 0.0, 0.5, 0.0, 0.0, 0.0]",
            "eta = [0.5, 0.0, nan, 0.0, 0.0, 0.0]",
            r"bad.toml: initial.eta = \[0.5, 0.0, nan, .*: has a NaN or infinite entry",
        ),
        ("duration = 600.0", "duration = -1.0", r"bad.toml: scenario.duration = -1.0: must be > 0"),
        (
            "gravity_compensation = true",
            "gravity_compensation = 1",
            r"controller.gravity_compensation = 1: must be true or false",
        ),
        ("[initial]", "[initial", r"bad.toml: file: is not valid TOML"),
    ],
)
def test_malformed_scenarios(tmp_path, old, new, message):
    with pytest.raises(errors.ScenarioError, match=message):
        load_scenario(variant(tmp_path, old, new))


def test_unreachable_scenario(tmp_path):
    path = variant(tmp_path, "center = [6.0, 6.0]", "center = [9.0, 6.0]")
    with pytest.raises(
        errors.ScenarioError, match=r"bad.toml: controller.regions = .*no configuration puts the vehicle"
    ):
        load_scenario(path)


def test_missing_scenario_file(tmp_path):
    with pytest.raises(errors.ModelFileNotFoundError, match="nowhere.toml"):
        load_scenario(tmp_path / "nowhere.toml")
