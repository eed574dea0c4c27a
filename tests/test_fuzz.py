"""Bad input of every kind, and the valid edge cases that must keep working.

Each bad input is one case: what a new user or an adversary might pass to a
public function, put in a URDF, a scenario, a result file or the command
line. Every case asserts the error's class and that its message names the
field at fault; none may end in a raw numpy, scipy, Pinocchio, XML, zipfile
or json traceback, or in a silent wrong answer.
"""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys
import warnings
import zipfile

import numpy as np
import pinocchio as pin
import pytest
from conftest import odin_text

import uvms_pin
from uvms_pin import errors
from uvms_pin.actuation import Actuation, PseudoInverseClipping
from uvms_pin.cli import main
from uvms_pin.currents import GaussMarkov, Profile, Uniform, from_table
from uvms_pin.regions import Box, CustomRegion, Ellipsoid, Intersection, Sphere
from uvms_pin.report import summary
from uvms_pin.scenario import load_scenario
from uvms_pin.study import read_spec

ODIN = odin_text()
#: ODIN's hull inertia, its first arm joint and its first link, as the file writes them.
HULL_INERTIA = '<inertia ixx="4.805" ixy="0" ixz="0" iyy="4.805" iyz="0" izz="4.805"/>'
JOINT_1 = '<joint name="arm_joint_1" type="revolute">'
LIMIT_1 = '<limit lower="-3.14159" upper="3.14159" effort="20" velocity="2"/>'
AXIS = '<axis xyz="0 1 0"/>'
LINK_2_MASS = '<mass value="0.45"/>'


def odin_variant(old: str, new: str, count: int = 1, *, text: str = ODIN) -> str:
    """``text`` (ODIN's description by default) with ``old``, which it must hold, replaced by ``new``."""
    assert old in text, old
    return text.replace(old, new, count)


def load_variant(text: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load_string(text, source="variant.urdf")


def massless(text: str, link: str) -> str:
    """``text`` with ``link``'s inertial and hydrodynamic entry removed."""
    text = re.sub(rf'(<link name="{link}">\s*)<inertial>.*?</inertial>', r"\1", text, count=1, flags=re.DOTALL)
    return re.sub(rf'<link name="{link}">\s*<(volume|center_of_buoyancy).*?</link>', "", text, count=1, flags=re.DOTALL)


# -- the URDF, checked whole -------------------------------------------------------------------
URDF_CASES = {
    "not_xml": ("<robot", errors.DescriptionError, "<robot>"),
    "not_a_robot": ("<html/>", errors.DescriptionError, "<robot>"),
    "robot_without_name": (odin_variant('<robot name="odin_arm"', "<robot"), errors.DescriptionError, "<robot name>"),
    "robot_without_links": ("<robot name='x'/>", errors.DescriptionError, "<robot>"),
    "link_named_twice": (
        odin_variant('<link name="end_effector"/>', '<link name="end_effector"/><link name="end_effector"/>'),
        errors.DescriptionError,
        "<link name>",
    ),
    "joint_named_twice": (
        odin_variant('<joint name="arm_joint_2"', '<joint name="arm_joint_1"'),
        errors.DescriptionError,
        "<joint name>",
    ),
    "joint_without_parent": (
        odin_variant('<parent link="base_link"/>\n    <child link="arm_link_1"/>', '<child link="arm_link_1"/>'),
        errors.DescriptionError,
        "joint 'arm_joint_1' <parent link>",
    ),
    "unknown_parent_link": (
        odin_variant('<parent link="base_link"/>', '<parent link="hull"/>'),
        errors.UnknownLinkError,
        "joint 'arm_joint_1' <parent link>",
    ),
    "unknown_child_link": (
        odin_variant('<child link="arm_link_1"/>', '<child link="arm_1"/>'),
        errors.UnknownLinkError,
        "joint 'arm_joint_1' <child link>",
    ),
    "link_with_two_parents": (
        odin_variant(
            "</robot>",
            '<joint name="extra" type="fixed"><parent link="base_link"/><child link="load"/></joint></robot>',
        ),
        errors.DescriptionError,
        "joint 'extra' <child link>",
    ),
    "two_roots": (
        odin_variant('<link name="end_effector"/>', '<link name="end_effector"/><link name="stray"/>'),
        errors.DescriptionError,
        "root links",
    ),
    "closed_loop": (
        odin_variant(
            "</robot>",
            '<joint name="loop" type="fixed"><parent link="arm_link_2"/><child link="base_link"/></joint></robot>',
        ),
        errors.DescriptionError,
        "joints",
    ),
    "unknown_joint_type": (
        odin_variant(JOINT_1, '<joint name="arm_joint_1" type="hinge">'),
        errors.DescriptionError,
        "<joint type>",
    ),
    "origin_not_finite": (
        odin_variant('<origin xyz="0.20 0 0.20"', '<origin xyz="0.20 nan 0.20"'),
        errors.ParameterError,
        "<origin xyz>",
    ),
    "origin_two_numbers": (
        odin_variant('<origin xyz="0.20 0 0.20"', '<origin xyz="0.20 0.20"'),
        errors.ParameterError,
        "<origin xyz>",
    ),
    "axis_zero": (odin_variant(AXIS, '<axis xyz="0 0 0"/>'), errors.ParameterError, "joint 'arm_joint_1' <axis xyz>"),
    "axis_nan": (odin_variant(AXIS, '<axis xyz="0 nan 0"/>'), errors.ParameterError, "joint 'arm_joint_1' <axis xyz>"),
    "axis_words": (odin_variant(AXIS, '<axis xyz="up"/>'), errors.ParameterError, "joint 'arm_joint_1' <axis xyz>"),
    "limit_lower_above_upper": (
        odin_variant(LIMIT_1, '<limit lower="1" upper="-1" effort="20" velocity="2"/>'),
        errors.ParameterError,
        "<limit lower>",
    ),
    "limit_negative_effort": (
        odin_variant(LIMIT_1, '<limit lower="-3" upper="3" effort="-20" velocity="2"/>'),
        errors.ParameterError,
        "<limit effort>",
    ),
    "limit_not_a_number": (
        odin_variant(LIMIT_1, '<limit lower="-pi" upper="3" effort="20" velocity="2"/>'),
        errors.ParameterError,
        "<limit lower>",
    ),
    "limit_missing_effort": (
        odin_variant(LIMIT_1, '<limit lower="-3" upper="3" velocity="2"/>'),
        errors.DescriptionError,
        "<robot>",
    ),
    "mass_negative": (
        odin_variant(LINK_2_MASS, '<mass value="-0.45"/>'),
        errors.ParameterError,
        "link 'arm_link_2' <inertial><mass>",
    ),
    "mass_nan": (
        odin_variant(LINK_2_MASS, '<mass value="nan"/>'),
        errors.ParameterError,
        "link 'arm_link_2' <inertial><mass>",
    ),
    "mass_missing_value": (
        odin_variant(LINK_2_MASS, "<mass/>"),
        errors.ParameterError,
        "link 'arm_link_2' <inertial><mass>",
    ),
    "inertia_nan": (
        odin_variant(HULL_INERTIA, HULL_INERTIA.replace('ixx="4.805"', 'ixx="nan"')),
        errors.ParameterError,
        "link 'base_link' <inertia ixx>",
    ),
    "inertia_words": (
        odin_variant(HULL_INERTIA, HULL_INERTIA.replace('iyz="0"', 'iyz="zero"')),
        errors.ParameterError,
        "link 'base_link' <inertia iyz>",
    ),
    "inertia_negative": (
        odin_variant(HULL_INERTIA, HULL_INERTIA.replace('ixx="4.805"', 'ixx="-4.805"')),
        errors.ParameterError,
        "link 'base_link' <inertia>",
    ),
    "inertia_indefinite_off_diagonal": (
        odin_variant(HULL_INERTIA, HULL_INERTIA.replace('ixy="0"', 'ixy="9"')),
        errors.ParameterError,
        "link 'base_link' <inertia>",
    ),
    "mimic_joint": (
        odin_variant(
            '<joint name="arm_joint_2" type="revolute">',
            '<joint name="arm_joint_2" type="revolute"><mimic joint="arm_joint_1"/>',
        ),
        errors.DescriptionError,
        "joint 'arm_joint_2' <mimic joint>",
    ),
    "moving_link_without_mass_or_added_mass": (
        massless(massless(ODIN, "load"), "arm_link_2"),
        errors.DescriptionError,
        "joint 'arm_joint_2'",
    ),
    "visual_origin_not_finite": (
        odin_variant('<visual>\n      <origin xyz="0 0 0"', '<visual>\n      <origin xyz="0 0 inf"'),
        errors.ParameterError,
        "link 'base_link' <visual> <origin xyz>",
    ),
}


@pytest.mark.parametrize("text,error,field", URDF_CASES.values(), ids=URDF_CASES.keys())
def test_bad_urdf(text, error, field):
    with pytest.raises(error) as caught:
        load_variant(text)
    assert field in str(caught.value) and "variant.urdf" in str(caught.value)


def test_a_vehicle_without_any_mass_is_refused():
    text = re.sub(
        r"<inertial>.*?</inertial>", "", re.sub(r"<gazebo>.*?</gazebo>", "", ODIN, flags=re.DOTALL), flags=re.DOTALL
    )
    with pytest.raises(
        errors.DescriptionError, match="the free-flyer .*moves links that have neither mass nor added mass"
    ):
        load_variant(text)


def test_pinocchio_parse_errors_name_the_file_and_say_what_urdfdom_said(capfd):
    with pytest.raises(
        errors.DescriptionError,
        match=r"variant.urdf: <robot>: Pinocchio could not read it \(joint \[arm_joint_1\]: limit has no effort",
    ):
        load_variant(URDF_CASES["limit_missing_effort"][0])
    assert capfd.readouterr().err == ""  # urdfdom's own lines are in the error, not on the terminal


def test_what_urdfdom_says_of_a_file_pinocchio_reads_is_a_warning(capfd):
    text = odin_variant("<geometry>", '<geometry><sphere radius="wide"/>')
    with pytest.warns(
        UserWarning,
        match=r"variant.urdf: urdfdom \(Pinocchio's URDF parser\) said: radius \[wide\] is not a valid float",
    ):
        uvms_pin.load_string(text, source="variant.urdf")
    assert capfd.readouterr().err == ""


def test_the_reason_mimic_joints_are_refused_still_holds():
    """Pinocchio builds mimic joints, but its Coriolis matrix is wrong on them and its potential
    energy refuses them (uvms_pin/urdf_checks.py, check_no_mimic). When this fails, Pinocchio has
    fixed them: support mimic joints then, after the property tests pass on a mimic model."""
    text = URDF_CASES["mimic_joint"][0].replace(
        '<mimic joint="arm_joint_1"/>', '<mimic joint="arm_joint_1" multiplier="0.5" offset="0.1"/>'
    )
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer(), True)
    data = model.createData()
    q = pin.neutral(model)
    q[7] = 0.3
    v = np.random.default_rng(0).normal(size=model.nv)
    bias = pin.rnea(model, data, q, v, np.zeros(model.nv)) - pin.computeGeneralizedGravity(model, data, q)
    C = pin.computeCoriolisMatrix(model, data, q, v)
    assert np.abs(C @ v - bias).max() > 1e-3  # C v is not the Coriolis force (1e-13 without the mimic)
    with pytest.raises(RuntimeError, match="does not support Joint Mimic"):
        pin.computePotentialEnergy(model, data, q)


def test_joint_friction_is_reported_as_not_modelled():
    text = odin_variant(
        '<joint name="arm_joint_2" type="revolute">',
        '<joint name="arm_joint_2" type="revolute"><dynamics damping="0.5" friction="0.1"/>',
    )
    with pytest.warns(
        UserWarning,
        match=r"joint damping and friction \(<dynamics>\) are not modelled, the joints are frictionless: arm_joint_2",
    ):
        robot = uvms_pin.load_string(text, source="variant.urdf")
    assert any("frictionless: arm_joint_2" in note for note in robot.notes)


LOAD_CASES = {
    "load_a_number": (lambda: uvms_pin.load(3), errors.DescriptionError, "path"),
    "load_a_mistyped_model": (
        lambda: uvms_pin.load("odin_armm"),
        errors.ModelFileNotFoundError,
        "did you mean 'odin_arm'",
    ),
    "load_string_of_bytes": (lambda: uvms_pin.load_string(ODIN.encode()), errors.DescriptionError, "urdf"),
    "load_string_of_none": (lambda: uvms_pin.load_string(None), errors.DescriptionError, "urdf"),
    "end_effector_a_number": (lambda: uvms_pin.load(end_effector=3), errors.DescriptionError, "end_effector"),
    "unknown_frame_convention": (
        lambda: uvms_pin.load(frame_convention="enu"),
        errors.DescriptionError,
        "frame_convention",
    ),
    "extra_bodies_not_bodies": (
        lambda: uvms_pin.load_string(ODIN, extra_bodies=[{"link": "load"}]),
        errors.DescriptionError,
        "extra_bodies",
    ),
    "package_dirs_a_string": (
        lambda: uvms_pin.load_string(ODIN, package_dirs="meshes"),
        errors.DescriptionError,
        "package_dirs",
    ),
    "description_of_a_list": (lambda: uvms_pin.load_description([ODIN]), errors.DescriptionError, "description"),
    "description_with_a_bad_body": (
        lambda: uvms_pin.load_description(
            {**uvms_pin.load().description, "extra_bodies": [{"link": "load", "volume": 1.0}]}
        ),
        errors.ParameterError,
        "data",
    ),
    "assemble_with_a_mount_string": (
        lambda: uvms_pin.assemble("odin_arm", "bravo7_no_ee", mount="1 0 0"),
        errors.DescriptionError,
        "mount",
    ),
    "assemble_a_mistyped_arm": (
        lambda: uvms_pin.assemble("odin_arm", "bravo7_no_e"),
        errors.UnknownModelError,
        "did you mean 'bravo7_no_ee'",
    ),
    "assemble_an_arm_with_mimic_joints": (
        lambda: uvms_pin.assemble("workclass_rov", "panda"),
        errors.DescriptionError,
        "<mimic joint>",
    ),
}


@pytest.mark.parametrize("call,error,field", LOAD_CASES.values(), ids=LOAD_CASES.keys())
def test_bad_load_argument(call, error, field):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        with pytest.raises(error) as caught:
            call()
    assert field in str(caught.value)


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
    with pytest.raises(error) as caught:
        call(odin, q, zeta)
    assert field in str(caught.value)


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


# -- the simulation's options --------------------------------------------------------------------
class _NoTorque:
    def force(self, terms):
        return terms.g


SIMULATE_CASES = {
    "t_final_infinite": ({"t_final": float("inf")}, errors.StateError, "t_final = inf"),
    "t_final_a_string": ({"t_final": "10"}, errors.StateError, "t_final = '10'"),
    "t_final_none": ({"t_final": None}, errors.StateError, "t_final"),
    "t_final_negative": ({"t_final": -1.0}, errors.StateError, "t_final = -1.0"),
    "t_final_that_does_not_fit_in_memory": ({"t_final": 1e12}, errors.SimulationError, "sample_rate = 10.0"),
    "sample_rate_zero": ({"sample_rate": 0}, errors.StateError, "sample_rate = 0"),
    "sample_rate_with_no_sample_after_the_start": ({"sample_rate": 0.01}, errors.StateError, "sample_rate = 0.01"),
    "rtol_negative": ({"rtol": -1e-8}, errors.StateError, "rtol = -1e-08"),
    "atol_a_string": ({"atol": "1e-9"}, errors.StateError, "atol = '1e-9'"),
    "method_unknown": ({"method": "Euler"}, errors.StateError, "method = 'Euler'"),
    "method_mistyped": ({"method": "radau"}, errors.StateError, "did you mean 'Radau'"),
    "method_none": ({"method": None}, errors.StateError, "method: must be one of"),
    "controller_without_torque": ({"controller": _NoTorque()}, errors.StateError, "controller = '_NoTorque'"),
    "progress_a_string": ({"progress": "yes"}, errors.StateError, "progress = 'yes'"),
    "rest_speed_zero": ({"rest_speed": 0.0}, errors.StateError, "rest_speed = 0.0"),
    "max_speed_nan": ({"max_speed": float("nan")}, errors.StateError, "max_speed = nan"),
    "q0_too_short": ({"q0": np.zeros(5)}, errors.StateError, "q0 = "),
    "q0_outside_the_joint_limits": (
        {"q0": "outside"},
        errors.StateError,
        "q0 = 3.5: puts joint 'arm_joint_1' at 3.5 rad, outside its limits",
    ),
    "zeta0_with_nan": ({"zeta0": np.r_[np.nan, np.zeros(7)]}, errors.StateError, "zeta0 = "),
    "actuation_a_dict": ({"actuation": {"allocator": "x"}}, errors.StateError, "actuation = 'dict'"),
    "actuation_mistyped": (
        {"actuation": "pseudo_inverse"},
        errors.ParameterError,
        "did you mean 'pseudo_inverse_clipping'",
    ),
    "current_a_list": ({"current": [0.1, 0, 0]}, errors.StateError, "current = 'list'"),
    "robot_a_path": ({"robot": "odin_arm"}, errors.StateError, "robot = 'str'"),
}


@pytest.mark.parametrize("options,error,field", SIMULATE_CASES.values(), ids=SIMULATE_CASES.keys())
def test_bad_simulation_option(odin, options, error, field):
    arguments = {"robot": odin, "controller": None, "q0": None, "zeta0": None, "t_final": 1.0, **options}
    if isinstance(arguments["q0"], str):
        arguments["q0"] = odin.configuration(np.zeros(6), [3.5, 0.0])
    with pytest.raises(error) as caught:
        uvms_pin.simulate(**arguments)
    assert field in str(caught.value)


# -- regions, controllers, currents, actuation -----------------------------------------------------
def _box(**changes):
    arguments = {
        "center": [1.0, 2.0],
        "half_widths": [0.1, 0.1],
        "axes": ("x", "z"),
        "gain": 1.0,
        "name": "b",
        **changes,
    }
    return Box(**arguments)


PART_CASES = {
    "box_axes_a_string": (lambda r: _box(axes="xz"), errors.RegionError, "axes = 'xz'"),
    "box_axes_none": (lambda r: _box(axes=None), errors.RegionError, "axes"),
    "box_gain_a_boolean": (lambda r: _box(gain=True), errors.GainError, "gain = True"),
    "box_named_by_a_number": (lambda r: _box(name=3), errors.RegionError, "name = 3"),
    "box_centre_of_strings": (lambda r: _box(center=["1", "2"]), errors.RegionError, "center = "),
    "sphere_radius_nan": (lambda r: Sphere([1.0, 2.0], float("nan"), ("x", "z")), errors.RegionError, "radius = nan"),
    "empty_intersection": (lambda r: Intersection(), errors.RegionError, "parts"),
    "intersection_of_a_string": (lambda r: Intersection("sphere"), errors.RegionError, "parts[0]"),
    "controller_regions_not_regions": (
        lambda r: uvms_pin.RegionController(r, vehicle=[1], end_effector=[], damping=(1, 1)),
        errors.RegionError,
        "vehicle[0]",
    ),
    "controller_damping_a_string": (
        lambda r: uvms_pin.RegionController(r, vehicle=[], end_effector=[], damping="high"),
        errors.GainError,
        "damping = 'high'",
    ),
    "controller_check_reachability_a_string": (
        lambda r: uvms_pin.RegionController(r, vehicle=[], end_effector=[], damping=(1, 1), check_reachability="no"),
        errors.GainError,
        "check_reachability = 'no'",
    ),
    "uniform_current_a_string": (lambda r: Uniform("north"), errors.ParameterError, "velocity = 'north'"),
    "uniform_current_table_of_strings": (
        lambda r: Uniform([["a", 0, 0]], times=[0.0]),
        errors.ParameterError,
        "velocity = ",
    ),
    "profile_velocities_a_string": (
        lambda r: Profile([0.0, 1.0], "still"),
        errors.ParameterError,
        "velocities = 'still'",
    ),
    "gauss_markov_negative_seed": (lambda r: GaussMarkov(seed=-1), errors.ParameterError, "seed = -1"),
    "gauss_markov_seed_a_string": (lambda r: GaussMarkov(seed="a"), errors.ParameterError, "seed = 'a'"),
    "gauss_markov_speed_a_dict": (lambda r: GaussMarkov(speed={"mean": 0.2}), errors.ParameterError, "speed = "),
    "gauss_markov_too_many_draws": (lambda r: GaussMarkov(duration=1e12), errors.ParameterError, "duration = "),
    "current_table_none": (lambda r: from_table(None), errors.ParameterError, "current"),
    "current_table_mistyped_key": (
        lambda r: from_table({"type": "uniform", "velocty": [0, 0, 0]}),
        errors.ParameterError,
        "did you mean 'velocity'",
    ),
    "current_sdf_none": (lambda r: GaussMarkov.from_sdf(None), errors.DescriptionError, "<sdf>"),
    "actuation_of_none": (lambda r: Actuation(None), errors.ParameterError, "robot = 'NoneType'"),
    "actuation_allocator_a_number": (lambda r: Actuation(r, 3), errors.ParameterError, "allocator = 'int'"),
    "actuation_allocator_mistyped": (
        lambda r: Actuation(r, "bounded_least_square"),
        errors.ParameterError,
        "did you mean 'bounded_least_squares'",
    ),
    "actuation_command_a_string": (
        lambda r: Actuation(r).command("full ahead"),
        errors.StateError,
        "tau = 'full ahead'",
    ),
    "allocator_matrix_a_string": (
        lambda r: PseudoInverseClipping("B", [0], [1]),
        errors.ParameterError,
        "matrix = 'B'",
    ),
    "ellipsoid_semi_axes_a_string": (
        lambda r: Ellipsoid([0.0, 0.0], "round", ("x", "z")),
        errors.RegionError,
        "semi_axes = 'round'",
    ),
    "custom_region_function_not_callable": (
        lambda r: CustomRegion("x**2 - 1", lambda y: 2 * y, ("x",), [[0.0]]),
        errors.RegionError,
        "function = 'str'",
    ),
    "setpoint_of_a_string": (
        lambda r: uvms_pin.RegionController.setpoint(
            r, vehicle="home", end_effector=np.zeros(6), axes=("x", "z"), gains=(1, 1), damping=(1, 1)
        ),
        errors.RegionError,
        "vehicle = 'home'",
    ),
    "reachability_from_no_start": (
        lambda r: uvms_pin.RegionController(
            r, vehicle=[], end_effector=[], damping=(1, 1), check_reachability=False
        ).check_reachability(starts=0),
        errors.GainError,
        "starts = 0",
    ),
    "rest_report_of_a_string": (
        lambda r: uvms_pin.RegionController(
            r, vehicle=[], end_effector=[], damping=(1, 1), check_reachability=False
        ).rest_report("at rest"),
        errors.StateError,
        "terms = 'str'",
    ),
    "summary_of_a_dict": (lambda r: summary({"t": [0.0]}), errors.ResultError, "result = 'dict'"),
}


@pytest.mark.parametrize("call,error,field", PART_CASES.values(), ids=PART_CASES.keys())
def test_bad_part(odin, call, error, field):
    with pytest.raises(error) as caught:
        call(odin)
    assert field in str(caught.value)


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


# -- studies -----------------------------------------------------------------------------------
STUDY_CASES = {
    "spec_none": (None, errors.StudyError, "spec"),
    "scenario_missing": ({"sweep": {}}, errors.StudyError, "sweep.scenario"),
    "negative_samples": (
        {"sweep": {"scenario": "paper_square", "samples": -1}},
        errors.StudyError,
        "sweep.samples = -1",
    ),
    "seed_a_string": (
        {
            "sweep": {"scenario": "paper_square", "samples": 2, "seed": "a"},
            "random": {"model.damping_scale": {"uniform": [0.8, 1.2]}},
        },
        errors.StudyError,
        "sweep.seed = 'a'",
    ),
    "mistyped_key": (
        {"sweep": {"scenario": "paper_square"}, "grid": {"controller.dampin": [[1, 1]]}},
        errors.StudyError,
        "did you mean 'controller.damping'",
    ),
    "unknown_distribution": (
        {"sweep": {"scenario": "paper_square", "samples": 2}, "random": {"model.damping_scale": {"gauss": [1, 2]}}},
        errors.StudyError,
        "gauss",
    ),
    "zero_duration": (
        {"sweep": {"scenario": "paper_square", "duration": 0}, "grid": {"controller.damping": [[1, 1]]}},
        errors.StudyError,
        "sweep.duration = 0",
    ),
}


@pytest.mark.parametrize("spec,error,field", STUDY_CASES.values(), ids=STUDY_CASES.keys())
def test_bad_study_spec(spec, error, field):
    with pytest.raises(error) as caught:
        read_spec(spec)
    assert field in str(caught.value)


# -- result files --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def saved(tmp_path_factory, odin):
    scenario = load_scenario("paper_circle", robot_cache=_ROBOTS)
    result = scenario.run(duration=1.0, progress=False)
    return result, result.save(tmp_path_factory.mktemp("result") / "result.npz")


def _members(path) -> dict:
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def _rewritten(path, target, change):
    """A copy of the archive at ``path`` with its members passed through ``change(members)``."""
    members = change(_members(path))
    with zipfile.ZipFile(target, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return target


def _npy(data: bytes):
    return io.BytesIO(data)


def _array_bytes(array) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()


def _info_of(members) -> dict:
    return json.loads(str(np.load(_npy(members["info.npy"]))))


RESULT_CASES = {
    "truncated": (
        lambda path, target: target.write_bytes(path.read_bytes()[: path.stat().st_size // 2]) and target,
        "file",
    ),
    "not_a_zip": (lambda path, target: target.write_text("t,q\n0,1\n") and target, "file"),
    "a_key_missing": (
        lambda path, target: _rewritten(path, target, lambda m: {k: v for k, v in m.items() if k != "zeta.npy"}),
        "zeta: is missing",
    ),
    "info_missing": (
        lambda path, target: _rewritten(path, target, lambda m: {k: v for k, v in m.items() if k != "info.npy"}),
        "info: is missing",
    ),
    "info_not_json": (
        lambda path, target: _rewritten(path, target, lambda m: {**m, "info.npy": _array_bytes(np.array("{not json"))}),
        "info: is not the JSON",
    ),
    "info_without_regions": (
        lambda path, target: _rewritten(
            path,
            target,
            lambda m: {
                **m,
                "info.npy": _array_bytes(
                    np.array(json.dumps({k: v for k, v in _info_of(m).items() if k != "regions"}))
                ),
            },
        ),
        "info.regions: is missing",
    ),
    "entry_time_a_string": (
        lambda path, target: _rewritten(
            path,
            target,
            lambda m: {
                **m,
                "info.npy": _array_bytes(
                    np.array(json.dumps({**_info_of(m), "entry_times": {"vehicle:circle": "soon"}}))
                ),
            },
        ),
        "info.entry_times['vehicle:circle']",
    ),
    "pickled_objects": (
        lambda path, target: _rewritten(
            path, target, lambda m: {**m, "V.npy": _array_bytes(np.array([object()], dtype=object))}
        ),
        "V: cannot be read",
    ),
    "shapes_that_disagree": (
        lambda path, target: _rewritten(path, target, lambda m: {**m, "tau.npy": _array_bytes(np.zeros((3, 8)))}),
        "tau: has shape (3, 8)",
    ),
    "times_that_go_back": (
        lambda path, target: _rewritten(
            path, target, lambda m: {**m, "t.npy": _array_bytes(np.load(_npy(m["t.npy"]))[::-1].copy())}
        ),
        "t: must be",
    ),
    "a_region_without_its_distances": (
        lambda path, target: _rewritten(
            path, target, lambda m: {k: v for k, v in m.items() if not k.startswith("distance:")}
        ),
        "distance:",
    ),
}


@pytest.mark.parametrize("damage,field", RESULT_CASES.values(), ids=RESULT_CASES.keys())
def test_bad_result_file(saved, tmp_path, damage, field):
    _, path = saved
    target = damage(path, tmp_path / "damaged.npz")
    with pytest.raises(errors.ResultError) as caught:
        uvms_pin.SimulationResult.load(target)
    assert field in str(caught.value) and "damaged.npz" in str(caught.value)


def test_a_result_does_not_fit_another_robot(saved):
    from uvms_pin.viz import scene

    pytest.importorskip("meshcat")
    result, _ = saved
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        other = uvms_pin.load("workclass_rov")
    with pytest.raises(
        errors.ResultError,
        match="viz.scene: robot = 'workclass_rov': has nq = 7 and nv = 6; the result's q has 9 columns",
    ):
        scene(result, other)


def test_a_result_is_saved_only_where_it_can_be(saved, tmp_path):
    from uvms_pin.plotting import save_figures

    result, _ = saved
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    with pytest.raises(errors.UsageError, match="save_figures: directory = .*: is a file, not a directory"):
        save_figures(result, a_file)
    with pytest.raises(errors.UsageError, match="path = .*: is in .*nowhere.*, which is not a directory"):
        result.save(tmp_path / "nowhere" / "result.npz")
    with pytest.raises(errors.UsageError, match="path = .*: is a directory, not a file"):
        result.save(tmp_path)


# -- the command line ----------------------------------------------------------------------------
def cli_error(arguments, capsys) -> tuple[int, str]:
    code = main(arguments)
    return code, capsys.readouterr().err


CLI_CASES = {
    "duration_zero": (["run", "paper_circle", "--duration", "0"], "UsageError", "--duration = 0.0"),
    "duration_infinite": (["run", "paper_circle", "--duration", "inf"], "UsageError", "--duration = inf"),
    "out_is_a_file": (["run", "paper_circle", "--out", "{file}"], "UsageError", "--out = "),
    "html_in_a_missing_directory": (
        ["run", "paper_circle", "--html", "{tmp}/missing/replay.html"],
        "UsageError",
        "--html = ",
    ),
    "mistyped_scenario": (["run", "paper_cirle"], "ModelFileNotFoundError", "did you mean 'paper_circle'"),
    "mistyped_model": (["info", "workclass_rv"], "ModelFileNotFoundError", "did you mean 'workclass_rov'"),
    "view_speed_zero": (["view", "{file}", "--speed", "0"], "UsageError", "--speed = 0.0"),
    "view_a_file_that_is_not_a_result": (["view", "{file}"], "ResultError", "file: is not a result file"),
}


@pytest.mark.parametrize("arguments,error,field", CLI_CASES.values(), ids=CLI_CASES.keys())
def test_bad_command_line(tmp_path, capsys, arguments, error, field):
    a_file = tmp_path / "a_file.txt"
    a_file.write_text("not a directory, not a result\n")
    arguments = [argument.format(file=a_file, tmp=tmp_path) for argument in arguments]
    code, written = cli_error(arguments, capsys)
    assert code == 2
    assert written.count("\n") == 1 and written.startswith(f"uvms-pin: {error}: ") and field in written, written


def test_a_mistyped_command_is_one_line_with_a_suggestion(capsys):
    with pytest.raises(SystemExit) as caught:
        main(["rnu", "paper_square"])
    written = capsys.readouterr().err
    assert caught.value.code == 2 and written.count("\n") == 1
    assert (
        written.startswith("uvms-pin: UsageError: argument command: invalid choice: 'rnu'")
        and "did you mean 'run'?" in written
    )


def test_debug_shows_the_traceback_instead(capsys):
    with pytest.raises(errors.UsageError, match="--duration = 0.0"):
        main(["run", "paper_circle", "--duration", "0", "--debug"])
    with pytest.raises(errors.UsageError, match="--duration = 0.0"):
        main(["--debug", "run", "paper_circle", "--duration", "0"])


def test_an_unexpected_error_is_one_line_too(monkeypatch, capsys):
    import uvms_pin.loader

    def broken(*args, **kwargs):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(uvms_pin.loader, "load", broken)
    assert main(["info"]) == 1
    written = capsys.readouterr().err
    assert (
        written.count("\n") == 1
        and written.startswith("uvms-pin: ZeroDivisionError: division by zero")
        and "--debug" in written
    )


def test_list_and_version(capsys):
    assert main(["list"]) == 0
    listed = capsys.readouterr().out
    assert (
        "paper_square" in listed and "workclass_bravo" in listed and "odin_arm" in listed and "workclass_rov" in listed
    )
    with pytest.raises(SystemExit) as caught:
        main(["--version"])
    assert caught.value.code == 0 and capsys.readouterr().out.strip() == f"uvms-pin {uvms_pin.__version__}"


def test_a_closed_pipe_ends_the_listing_quietly():
    """``uvms-pin list | head``: the reader is gone before the first write; no traceback, exit 128 + SIGPIPE."""
    command = [sys.executable, "-c", "import sys; from uvms_pin.cli import main; sys.exit(main(['list']))"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()
    _, stderr = process.communicate(timeout=120)
    assert (process.returncode, stderr.decode()) == (141, "")


def test_warnings_are_one_line_at_the_terminal(tmp_path, capsys):
    text = odin_variant(
        '<joint name="arm_joint_2" type="revolute">',
        '<joint name="arm_joint_2" type="revolute"><dynamics damping="0.5"/>',
    )
    path = tmp_path / "rubbing.urdf"
    path.write_text(text)
    assert main(["info", str(path)]) == 0
    written = capsys.readouterr().err
    assert (
        written.startswith("uvms-pin: warning: ")
        and "frictionless: arm_joint_2" in written
        and written.count("\n") == 1
    )


# -- valid edge cases that must keep working ----------------------------------------------------
EDGE_JOINTS = {
    "prismatic": (odin_variant(JOINT_1, '<joint name="arm_joint_1" type="prismatic">'), 9, 8),
    "continuous": (odin_variant(JOINT_1, '<joint name="arm_joint_1" type="continuous">'), 10, 8),
    "planar": (
        odin_variant(JOINT_1, '<joint name="arm_joint_1" type="planar">').replace(AXIS, '<axis xyz="0 1 0"/>', 1),
        12,
        10,
    ),
}


@pytest.mark.parametrize("text,nq,nv", EDGE_JOINTS.values(), ids=EDGE_JOINTS.keys())
def test_other_joint_types_load_and_run(text, nq, nv):
    robot = load_variant(text)
    assert (robot.nq, robot.nv) == (nq, nv)
    rng = np.random.default_rng(7)
    q = pin.integrate(robot.model, robot.configuration([0.5, 0, 0.5, 0, 0, 0]), 0.1 * rng.normal(size=nv))
    M = robot.mass_matrix(q)
    assert np.linalg.eigvalsh(M).min() > 0  # still positive definite
    result = uvms_pin.simulate(robot, None, q, 0.1 * rng.normal(size=nv), 0.5, progress=False)
    assert result.t[-1] == pytest.approx(0.5) and np.all(np.isfinite(result.q))
    assert result.metadata["joint_limits"] == {} or all(
        entry["first_outside"] is None for entry in result.metadata["joint_limits"].values()
    )


def test_zero_mass_frames_are_fine():
    # a chain of massless sensor frames on fixed joints, as UUV Simulator's snippets add them
    frames = "".join(
        f'<link name="sensor_{k}"/><joint name="sensor_{k}_joint" type="fixed">'
        f'<parent link="{"base_link" if k == 0 else f"sensor_{k - 1}"}"/>'
        f'<child link="sensor_{k}"/><origin xyz="0.1 0 0"/></joint>'
        for k in range(3)
    )
    robot = load_variant(odin_variant("</robot>", frames + "</robot>"))
    q = robot.configuration([0.5, 0, 0.5, 0, 0, 0], [-1.6, 1.2])
    np.testing.assert_allclose(robot.mass_matrix(q), uvms_pin.load().mass_matrix(q), atol=1e-12)
    assert robot.model.existFrame("sensor_2")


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
