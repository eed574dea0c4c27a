"""Scenario files (uvms_pin.scenario): what they refuse and what keeps loading."""

from __future__ import annotations

import pytest
from conftest import SQUARE_SCENARIO, scenario_variant

from uvms_pin import errors
from uvms_pin.scenario import load_scenario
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
    with pytest.raises(error) as caught:
        load_scenario(path, overrides, robot_cache=_ROBOTS)
    assert field in str(caught.value)


@pytest.mark.parametrize(
    "duration,field", [(0, "duration = 0"), (-5.0, "duration = -5.0"), ("long", "duration = 'long'")]
)
def test_a_scenario_run_takes_no_bad_duration(duration, field):
    scenario = load_scenario("paper_circle", robot_cache=_ROBOTS)
    with pytest.raises(errors.ScenarioError) as caught:
        scenario.run(duration=duration)
    assert field in str(caught.value)


def test_a_bundled_scenario_is_found_by_its_file_name():
    assert load_scenario("paper_square.toml", robot_cache=_ROBOTS).name == "paper_square"


# -- scenarios -----------------------------------------------------------------------------------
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
