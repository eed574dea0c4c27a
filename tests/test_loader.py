"""Loading a model: the URDF and plugin checks of uvms_pin.loader, what they refuse and what keeps working.

Each bad input is one case: it asserts the error's class and that its message names the field at
fault; none may end in a raw numpy, Pinocchio or XML traceback, or in a silent wrong answer.
"""

from __future__ import annotations

import os
import re
import time
import warnings

import numpy as np
import pinocchio as pin
import pytest
from conftest import (
    ODIN,
    WORKCLASS_URDF,
    odin_text,
    odin_variant,
    refused,
    replace_block,
    scenario_variant,
    strip_hydrodynamics,
    write_urdf,
)

import uvms_pin
from uvms_pin import errors, load, urdf_checks
from uvms_pin.errors import DescriptionError, ScenarioError
from uvms_pin.loader import ILL_CONDITIONED
from uvms_pin.scenario import load_scenario
from uvms_pin.study import read_spec

#: ODIN's hull inertia, its first arm joint and its first link, as the file writes them.
HULL_INERTIA = '<inertia ixx="4.805" ixy="0" ixz="0" iyy="4.805" iyz="0" izz="4.805"/>'
JOINT_1 = '<joint name="arm_joint_1" type="revolute">'
LIMIT_1 = '<limit lower="-3.14159" upper="3.14159" effort="20" velocity="2"/>'
AXIS = '<axis xyz="0 1 0"/>'
LINK_2_MASS = '<mass value="0.45"/>'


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
        with refused(error, field):
            call()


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


# -- numbers, sizes and duplicates urdfdom would read otherwise --------------------------------------


WORKCLASS = WORKCLASS_URDF.read_text()


ORIGIN = '<origin xyz="0.20 0 0.20"'


DENSITY = "<fluid_density>1000.0</fluid_density>"


VOLUME = "<volume>0.12479</volume>"


RADIUS = "<radius>0.02</radius>"


THRUSTER_AXIS = (
    '<joint name="thruster_0_joint" type="continuous">\n    '
    '<origin xyz="-0.890895 0.334385 0.528822" rpy="0 -1.3007938915 -0.9286896950"/>\n    '
    '<axis xyz="1 0 0"/>'
)


#: The first ``<hydrodynamic_model>`` of ODIN's block: its hull's (base_link).
HULL_MODEL = re.search(r"<hydrodynamic_model>.*?</hydrodynamic_model>", ODIN, flags=re.DOTALL).group(0)


# -- URDF numbers: read as urdfdom (Pinocchio's parser) reads them, or refused -----------
WRITTEN_CASES = {
    # urdfdom refuses these and silently drops arm_link_2's whole <inertial> (its mass becomes 0)
    "mass_with_spaces_around": (
        odin_variant(LINK_2_MASS, '<mass value=" 0.45 "/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = ' 0.45 '",
    ),
    "mass_with_a_trailing_space": (
        odin_variant(LINK_2_MASS, '<mass value="0.45 "/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = '0.45 '",
    ),
    "mass_with_an_underscore": (
        odin_variant(LINK_2_MASS, '<mass value="0_45"/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = '0_45'",
    ),
    "mass_in_arabic_indic_digits": (
        odin_variant(LINK_2_MASS, '<mass value="\u0660.\u0664\u0665"/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass>",
    ),
    "mass_that_overflows_is_shown_as_written": (
        odin_variant(LINK_2_MASS, f'<mass value="{"9" * 400}"/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = '999.*: must be finite",
    ),
    "mass_written_infinity_is_shown_as_written": (
        odin_variant(LINK_2_MASS, '<mass value="infinity"/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = 'infinity': is not a number",
    ),
    "inertia_with_an_underscore": (
        odin_variant(HULL_INERTIA, HULL_INERTIA.replace('ixx="4.805"', 'ixx="4_805"')),
        errors.ParameterError,
        r"link 'base_link' <inertia ixx> = '4_805'",
    ),
    "inertia_without_ixy": (
        odin_variant(HULL_INERTIA, HULL_INERTIA.replace(' ixy="0"', "")),
        errors.ParameterError,
        r"link 'base_link' <inertia ixy>: is missing",
    ),
    # urdfdom refuses these too, and then the whole model, with a message that names no field
    "origin_with_an_underscore": (
        odin_variant(ORIGIN, '<origin xyz="0_20 0 0.20"'),
        errors.ParameterError,
        r"joint 'arm_joint_1' <origin xyz>",
    ),
    "origin_split_by_a_tab": (
        odin_variant(ORIGIN, '<origin xyz="0.20&#9;0 0.20"'),
        errors.ParameterError,
        r"joint 'arm_joint_1' <origin xyz>",
    ),
    "limit_with_an_underscore": (
        odin_variant(LIMIT_1, LIMIT_1.replace('lower="-3.14159"', 'lower="-3_1"')),
        errors.ParameterError,
        r"joint 'arm_joint_1' <limit lower>",
    ),
    # the hydrodynamic block is read by uvms-pin alone: "0_12479" would have been 12479 m^3
    "volume_with_an_underscore": (
        odin_variant(VOLUME, "<volume>0_12479</volume>"),
        errors.ParameterError,
        r"link 'base_link' <volume> = '0_12479'",
    ),
}


def test_what_urdfdom_would_drop_from_an_inertial_is_an_error(monkeypatch):
    # the loader's own check let through: urdfdom's "could not parse inertial" is then an error, not a warning
    monkeypatch.setattr(urdf_checks, "_URDFDOM_NUMBER", re.compile(r".*", re.DOTALL))
    with pytest.raises(
        errors.DescriptionError, match=r"variant\.urdf: <robot>: urdfdom .*dropped part of it.*arm_link_2"
    ):
        load_variant(odin_variant(LINK_2_MASS, '<mass value="0_45"/>'))


@pytest.mark.parametrize("written", [" 0.45", "+0.45", ".45", "45e-2", "4.5E-1", "00.45", "0.450000000000000000001"])
def test_numbers_urdfdom_reads_keep_loading_with_the_same_mass(odin, written):
    # what urdfdom takes must still load, and give exactly the same model (the same double)
    robot = load_variant(odin_variant(LINK_2_MASS, f'<mass value="{written}"/>'))
    assert robot.model.inertias[3].mass == odin.model.inertias[3].mass


def test_the_bundled_models_still_load():
    for name in ("odin_arm", "workclass_rov"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            assert uvms_pin.load(name).nv >= 6


# -- values whose products overflow, refused at load: ParameterError -------------------
SIZE_CASES = {
    "mass_1e300": (
        odin_variant(LINK_2_MASS, '<mass value="1e300"/>'),
        r"link 'arm_link_2' <inertial><mass> = '1e300': is above",
    ),
    "inertia_1e300": (
        odin_variant(HULL_INERTIA, HULL_INERTIA.replace('"4.805"', '"1e300"')),
        r"link 'base_link' <inertia ixx> = '1e300'",
    ),
    "fluid_density_1e300": (
        odin_variant(DENSITY, "<fluid_density>1e300</fluid_density>"),
        r"<fluid_density> = 1e\+300: must be <=",
    ),
    "volume_1e300": (
        odin_variant(VOLUME, "<volume>1e300</volume>"),
        r"link 'base_link' <volume> = 1e\+300: must be <=",
    ),
    "cylinder_radius_1e200": (
        odin_variant(RADIUS, "<radius>1e200</radius>"),
        r"link 'arm_link_1' <hydrodynamic_model> <radius> = 1e\+200",
    ),
    "joint_axis_whose_length_overflows": (
        odin_variant(AXIS, '<axis xyz="1e300 1e300 0"/>'),
        r"joint 'arm_joint_1' <axis xyz> = '1e300 1e300 0': is too long",
    ),
    "thruster_axis_whose_length_overflows": (
        odin_variant(
            THRUSTER_AXIS, THRUSTER_AXIS.replace('<axis xyz="1 0 0"/>', '<axis xyz="1e300 1e300 0"/>'), text=WORKCLASS
        ),
        r"joint 'thruster_0_joint' <axis xyz>",  # not "thruster ... direction = [0, 0, 0]"
    ),
}


# -- the hydrodynamic block: a tag given twice: DescriptionError -----------------------------
DUPLICATE_CASES = {
    "second_volume": (
        odin_variant(VOLUME, VOLUME + "<volume>5</volume>"),
        r"link 'base_link' tag = '<volume>': is given twice",
    ),
    "second_fluid_density": (
        odin_variant(DENSITY, DENSITY + DENSITY),
        r"<plugin> tag = '<fluid_density>': is given twice",
    ),
    "second_hydrodynamic_model": (
        odin_variant(HULL_MODEL, 2 * HULL_MODEL),
        r"link 'base_link' tag = '<hydrodynamic_model>': is given twice",
    ),
    "second_radius": (
        odin_variant(RADIUS, RADIUS + "<radius>0.5</radius>"),
        r"link 'arm_link_1' <hydrodynamic_model type=cylinder> tag = '<radius>'",
    ),
}


#: Every bad description of this file: (text, error, the message from the field on).
DESCRIPTION_CASES = {
    **{name: (text, errors.ParameterError, field) for name, (text, field) in SIZE_CASES.items()},
    **{name: (text, errors.DescriptionError, field) for name, (text, field) in DUPLICATE_CASES.items()},
    **WRITTEN_CASES,
}


@pytest.mark.parametrize("text,error,field", DESCRIPTION_CASES.values(), ids=DESCRIPTION_CASES.keys())
def test_a_bad_description_is_refused_at_load(text, error, field):
    with pytest.raises(error, match=r"variant\.urdf: " + field):
        load_variant(text)


# -- files: not UTF-8, nested too deeply, no data rows ------------------------------
def test_a_urdf_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "latin1.urdf"
    path.write_bytes(ODIN.replace("odin_arm", "odin_\xe9arm", 1).encode("latin-1"))
    with pytest.raises(errors.DescriptionError, match=r"latin1\.urdf: path = .*: is not UTF-8 text"):
        uvms_pin.load(path)


def test_deeply_nested_xml_is_refused():
    text = "<robot name='x'>" + "<a>" * 100000 + "</a>" * 100000 + "<link name='b'/></robot>"
    with pytest.raises(errors.DescriptionError, match=r"variant\.urdf: <robot>: nests elements more than"):
        load_variant(text)


# -- the hydrodynamic plugin's values ----------------------------------------------------------------


HULL_ADDED_MASS = """62.39 0 0 0 0 0
            0 62.39 0 0 0 0
            0 0 62.39 0 0 0
            0 0 0 0 0 0
            0 0 0 0 0 0
            0 0 0 0 0 0"""


def load_file_variant(tmp_path, old, new):
    text = odin_text()
    assert old in text
    return uvms_pin.load(write_urdf(tmp_path, text.replace(old, new, 1)))


def test_missing_file(tmp_path):
    missing = tmp_path / "nowhere.urdf"
    with pytest.raises(errors.ModelFileNotFoundError, match="nowhere.urdf") as caught:
        uvms_pin.load(missing)
    assert isinstance(caught.value, FileNotFoundError)
    assert caught.value.source == str(missing)


def test_malformed_xml(tmp_path):
    path = write_urdf(tmp_path, odin_text()[:-40])
    with pytest.raises(errors.DescriptionError, match="model.urdf.*not a valid URDF"):
        uvms_pin.load(path)


def test_hydrodynamic_block_for_a_link_that_does_not_exist(tmp_path):
    with pytest.raises(errors.UnknownLinkError) as caught:
        load_file_variant(tmp_path, '<link name="load">\n        <center', '<link name="lod">\n        <center')
    message = str(caught.value)
    assert "model.urdf" in message and "<link name>" in message and "'lod'" in message and "arm_link_1" in message


#: One bad value each: (what the file says, what the variant says instead, error, message).
DAMPING = "<linear_damping>-20 -20 -20 -5 -5 -5</linear_damping>"


BAD_VALUES = {
    "unknown_tag_in_link": (
        "<volume>0.12479</volume>",
        "<volumen>0.12479</volumen>",
        errors.UnknownTagError,
        r"model.urdf: link 'base_link' tag = '<volumen>'",
    ),
    "unknown_tag_in_hydrodynamic_model": (
        "<type>fossen</type>",
        "<type>fossen</type><scaling_addedmass>1.0</scaling_addedmass>",
        errors.UnknownTagError,
        r"link 'base_link' <hydrodynamic_model type=fossen> tag = '<scaling_addedmass>'",
    ),
    "unknown_model_type": (
        "<type>fossen</type>",
        "<type>box</type>",
        errors.ParameterError,
        r"<type> = 'box': must be one of fossen, sphere, cylinder, spheroid",
    ),
    "negative_volume": (
        "<volume>0.12479</volume>",
        "<volume>-0.12479</volume>",
        errors.ParameterError,
        r"model.urdf: link 'base_link' <volume> = -0.12479: must be >= 0 m\^3",
    ),
    "negative_mass": (
        '<mass value="0.45"/>',
        '<mass value="-0.45"/>',
        errors.ParameterError,
        r"model.urdf: link 'arm_link_2' <inertial><mass> = -0.45: must be a finite mass >= 0 kg",
    ),
    "wrong_number_of_values": (
        DAMPING,
        "<linear_damping>-20 -20 -20 -5 -5</linear_damping>",
        errors.ParameterError,
        r"<linear_damping> = '-20 -20 -20 -5 -5': has 5 values, expected 6 or 36",
    ),
    "not_a_number": (
        "<volume>0.12479</volume>",
        "<volume>0.12q</volume>",
        errors.ParameterError,
        r"link 'base_link' <volume> = '0.12q': is not a list of numbers",
    ),
    "positive_damping_is_a_sign_error": (
        DAMPING,
        "<linear_damping>20 -20 -20 -5 -5 -5</linear_damping>",
        errors.ParameterError,
        r"<linear_damping> = '20 -20 -20 -5 -5 -5': has a positive diagonal entry",
    ),
    "shape_without_radius": (
        "<radius>0.02</radius>\n          <length>0.35</length>",
        "<length>0.35</length>",
        errors.ParameterError,
        r"link 'arm_link_1' <hydrodynamic_model> <radius>: is required",
    ),
}


@pytest.mark.parametrize("old,new,error,message", BAD_VALUES.values(), ids=BAD_VALUES.keys())
def test_bad_value(tmp_path, old, new, error, message):
    with pytest.raises(error, match=message):
        load_file_variant(tmp_path, old, new)


def test_added_mass_not_positive_semi_definite(tmp_path):
    indefinite = HULL_ADDED_MASS.replace("0 0 62.39 0 0 0", "0 0 -62.39 0 0 0")
    with pytest.raises(
        errors.ParameterError,
        match=r"link 'base_link' <added_mass> = .*not positive semi-definite \(smallest eigenvalue -62.39\)",
    ):
        load_file_variant(tmp_path, HULL_ADDED_MASS, indefinite)


def test_added_mass_not_symmetric(tmp_path):
    asymmetric = HULL_ADDED_MASS.replace("62.39 0 0 0 0 0", "62.39 5 0 0 0 0", 1)
    with pytest.raises(errors.ParameterError, match=r"<added_mass> = .*not symmetric"):
        load_file_variant(tmp_path, HULL_ADDED_MASS, asymmetric)


def test_quadratic_damping_off_diagonal_is_dropped_as_upstream_drops_it(tmp_path):
    """HydrodynamicModel.cc (lines 479-485) applies only the diagonal of a 36-value quadratic damping."""
    full = np.full((6, 6), -1.0)
    full[np.diag_indices(6)] = [-75.48, -75.48, -75.48, -1, -1, -1]
    text = " ".join(f"{value:g}" for value in full.ravel())
    with pytest.warns(UserWarning, match=r"<quadratic_damping>: only the diagonal acts.*\(1,2\) = -1"):
        robot = load_file_variant(
            tmp_path,
            "<quadratic_damping>-75.48 -75.48 -75.48 -1 -1 -1</quadratic_damping>",
            f"<quadratic_damping>{text}</quadratic_damping>",
        )
    hull = robot.hydrodynamics.bodies[0]
    np.testing.assert_array_equal(hull.quadratic_damping, [75.48, 75.48, 75.48, 1, 1, 1])
    assert sum("off-diagonal entries dropped" in note for note in robot.notes) == 1


def test_duplicate_link_entry(tmp_path):
    text = odin_text()
    entry = text[text.index('<link name="load">\n        <center') : text.index("</plugin>")]
    with pytest.raises(errors.DescriptionError, match="appears in two <link> entries"):
        uvms_pin.load(write_urdf(tmp_path, text.replace("</plugin>", entry + "</plugin>", 1)))


def test_unknown_end_effector(tmp_path):
    with pytest.raises(errors.UnknownLinkError, match=r"end_effector = 'gripper': is not a link or frame"):
        uvms_pin.load(end_effector="gripper")


def test_neutral_buoyancy_override_is_reported(tmp_path):
    with pytest.warns(
        UserWarning,
        match=r"link 'base_link' <volume> 0.12479 m\^3 is overridden by <neutrally_buoyant>: V = m / rho = 0.125 m\^3",
    ):
        robot = load_file_variant(
            tmp_path, "<neutrally_buoyant>0</neutrally_buoyant>", "<neutrally_buoyant>1</neutrally_buoyant>"
        )
    assert robot.hydrodynamics.bodies[0].volume == pytest.approx(0.125)


def test_currents_are_reported_as_unused(tmp_path):
    density = "<fluid_density>1000.0</fluid_density>"
    with pytest.warns(
        UserWarning,
        match=r"<plugin> <flow_velocity_topic> is not read: "
        r"uvms-pin takes the current from simulate\(..., current=...\)",
    ):
        load_file_variant(
            tmp_path, density, density + "<flow_velocity_topic>hydrodynamics/current_velocity</flow_velocity_topic>"
        )


def test_replace_block_helper_targets_the_plugin_entry():
    text = replace_block(odin_text(), "load", '<link name="load"><volume>0</volume></link>')
    assert text.count('<link name="load">') == 2


# -- massless frames, conditioning, paths ------------------------------------------------------------


def _inertial_of(text: str, link: str) -> str:
    """The ``<inertial>...</inertial>`` block of ``link`` in a URDF text."""
    match = re.search(rf'<link name="{link}">\s*(<inertial>.*?</inertial>)', text, re.DOTALL)
    assert match, link
    return match.group(1)


def test_a_link_of_mass_zero_with_an_inertia_is_a_massless_frame_with_a_warning(tmp_path):
    """As Gazebo reads it: the inertia is dropped. The model equals, bit for bit, the one whose link has no
    <inertial> at all; the warning and robot.notes name the link."""
    text = odin_text()
    assert ARM_LINK_1_INERTIAL in text
    zero = text.replace(ARM_LINK_1_INERTIAL, ARM_LINK_1_INERTIAL.replace('"0.50"', '"0"'), 1)
    without = text.replace(_inertial_of(text, "arm_link_1"), "", 1)
    with pytest.warns(UserWarning, match=r"links of mass 0 with a non-zero <inertia>, which no body has: arm_link_1;"):
        robot = load(write_urdf(tmp_path, zero))
    plain = load(write_urdf(tmp_path, without, "without.urdf"))
    q = robot.neutral_configuration
    q[7:] = [0.3, -0.7]
    assert robot.mass_matrix(q).tobytes() == plain.mass_matrix(q).tobytes()
    assert any("arm_link_1" in note and "Gazebo" in note for note in robot.notes)
    joint = robot.model.getJointId("arm_joint_1")
    assert np.all(robot.model.inertias[joint].inertia == 0.0)  # Pinocchio would have kept the 1e-4..5e-3 kg m^2


def test_an_ill_conditioned_mass_matrix_warns_with_its_condition_number_and_link(tmp_path):
    """Arm links of 1e-9 kg and no hydrodynamics: cond(M) far above 1e8; the warning names the number
    (checked against numpy's cond of the robot's own M) and the lightest link."""
    text = strip_hydrodynamics(odin_text())
    light = (
        '<inertial><mass value="1e-9"/>'
        '<inertia ixx="1e-13" ixy="0" ixz="0" iyy="1e-13" iyz="0" izz="1e-13"/></inertial>'
    )
    for link in ("arm_link_1", "arm_link_2", "load"):
        text = text.replace(_inertial_of(text, link), light, 1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load(write_urdf(tmp_path, text))
    said = [str(w.message) for w in caught if "ill-conditioned" in str(w.message)]
    assert len(said) == 1, [str(w.message) for w in caught]
    condition = np.linalg.cond(robot.mass_matrix(robot.neutral_configuration))
    assert condition > 1e4 * ILL_CONDITIONED
    number = float(re.search(r"condition number (\S+) at the neutral", said[0]).group(1))
    assert number == pytest.approx(condition, rel=5e-3)  # printed to 3 digits
    assert re.search(r"moves link 'arm_link_[12]' most", said[0]), said[0]
    assert "\n" not in said[0]


def test_the_bundled_models_are_not_ill_conditioned(recwarn):
    load("odin_arm")
    load("workclass_rov")
    assert not [w for w in recwarn if "ill-conditioned" in str(w.message)]


@pytest.mark.parametrize("kind", ["directory", "fifo", "device"])
def test_a_model_path_that_is_not_a_file_is_named_for_what_it_is(tmp_path, kind):
    if kind == "directory":
        path, said = tmp_path / "robot.urdf", "a directory"
        path.mkdir()
    elif kind == "fifo":
        path, said = tmp_path / "robot.urdf", r"a FIFO \(named pipe\)"
        os.mkfifo(path)
    else:
        path, said = "/dev/zero", "a character device"
    with pytest.raises(DescriptionError, match=rf"is {said}, not a URDF or xacro file"):
        load(path)
    scenario = scenario_variant(tmp_path, 'vehicle = "odin_arm"', f'vehicle = "{path}"')
    with pytest.raises(ScenarioError, match=rf"is {said}, not a URDF or xacro file") as caught:
        load_scenario(scenario)
    assert "does not exist" not in str(caught.value)
    # a sweep spec of that scenario is read at once: its digest does not read /dev/zero or wait on the FIFO

    start = time.monotonic()
    plan = read_spec({"sweep": {"scenario": str(scenario), "duration": 1.0}, "grid": {"vehicle.0.gain": [2.5]}})
    assert time.monotonic() - start < 30.0 and set(plan.model_files.values()) == {"missing"}


def test_missing_hydrodynamic_block_is_reported():
    with pytest.warns(UserWarning, match="no UUV hydrodynamic block"):
        uvms_pin.load_string(strip_hydrodynamics(odin_text()), source="dry odin")


ARM_LINK_1_INERTIAL = (
    '<mass value="0.50"/>\n      <inertia ixx="1.0e-4" ixy="0" ixz="0" iyy="5.154167e-3" iyz="0" izz="5.154167e-3"/>'
)
