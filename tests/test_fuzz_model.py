"""Bad input to the model side (URDF, hydrodynamic block, assembly, currents, thrusters, limits,
conventions, views), and the valid inputs next to them that must keep working.

Each case is one finding of the adversarial probe: before the fix it gave a raw traceback or a
silent wrong answer. Every case asserts the error's class and that its message names the field
(pytest.raises(..., match=...)), in the style of tests/test_fuzz.py.
"""

from __future__ import annotations

import dataclasses
import re
import warnings

import numpy as np
import pinocchio as pin
import pytest
from conftest import WORKCLASS_URDF
from test_fuzz import AXIS, HULL_INERTIA, LIMIT_1, LINK_2_MASS, ODIN, load_variant
from test_fuzz import odin_variant as variant

import uvms_pin
from uvms_pin import conventions, errors, limits, urdf_checks
from uvms_pin.actuation import BoundedLeastSquares, PseudoInverseClipping, thruster_matrix
from uvms_pin.currents import Current, GaussMarkov, Profile, Uniform, from_table
from uvms_pin.viz import export_html, scene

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
SDF = "<world><plugin><constant_current><velocity><mean>0.2</mean></velocity></constant_current></plugin></world>"


#: The first ``<hydrodynamic_model>`` of ODIN's block: its hull's (base_link).
HULL_MODEL = re.search(r"<hydrodynamic_model>.*?</hydrodynamic_model>", ODIN, flags=re.DOTALL).group(0)


# -- URDF numbers: read as urdfdom (Pinocchio's parser) reads them, or refused (finding A1, D5) -----------
URDF_CASES = {
    # urdfdom refuses these and silently drops arm_link_2's whole <inertial> (its mass becomes 0)
    "mass_with_spaces_around": (
        variant(LINK_2_MASS, '<mass value=" 0.45 "/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = ' 0.45 '",
    ),
    "mass_with_a_trailing_space": (
        variant(LINK_2_MASS, '<mass value="0.45 "/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = '0.45 '",
    ),
    "mass_with_an_underscore": (
        variant(LINK_2_MASS, '<mass value="0_45"/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = '0_45'",
    ),
    "mass_in_arabic_indic_digits": (
        variant(LINK_2_MASS, '<mass value="\u0660.\u0664\u0665"/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass>",
    ),
    "mass_that_overflows_is_shown_as_written": (
        variant(LINK_2_MASS, f'<mass value="{"9" * 400}"/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = '999.*: must be finite",
    ),
    "mass_written_infinity_is_shown_as_written": (
        variant(LINK_2_MASS, '<mass value="infinity"/>'),
        errors.ParameterError,
        r"link 'arm_link_2' <inertial><mass> = 'infinity': is not a number",
    ),
    "inertia_with_an_underscore": (
        variant(HULL_INERTIA, HULL_INERTIA.replace('ixx="4.805"', 'ixx="4_805"')),
        errors.ParameterError,
        r"link 'base_link' <inertia ixx> = '4_805'",
    ),
    "inertia_without_ixy": (
        variant(HULL_INERTIA, HULL_INERTIA.replace(' ixy="0"', "")),
        errors.ParameterError,
        r"link 'base_link' <inertia ixy>: is missing",
    ),
    # urdfdom refuses these too, and then the whole model, with a message that names no field
    "origin_with_an_underscore": (
        variant(ORIGIN, '<origin xyz="0_20 0 0.20"'),
        errors.ParameterError,
        r"joint 'arm_joint_1' <origin xyz>",
    ),
    "origin_split_by_a_tab": (
        variant(ORIGIN, '<origin xyz="0.20&#9;0 0.20"'),
        errors.ParameterError,
        r"joint 'arm_joint_1' <origin xyz>",
    ),
    "limit_with_an_underscore": (
        variant(LIMIT_1, LIMIT_1.replace('lower="-3.14159"', 'lower="-3_1"')),
        errors.ParameterError,
        r"joint 'arm_joint_1' <limit lower>",
    ),
    # the hydrodynamic block is read by uvms-pin alone: "0_12479" would have been 12479 m^3
    "volume_with_an_underscore": (
        variant(VOLUME, "<volume>0_12479</volume>"),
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
        load_variant(variant(LINK_2_MASS, '<mass value="0_45"/>'))


@pytest.mark.parametrize("written", [" 0.45", "+0.45", ".45", "45e-2", "4.5E-1", "00.45", "0.450000000000000000001"])
def test_numbers_urdfdom_reads_keep_loading_with_the_same_mass(odin, written):
    # what urdfdom takes must still load, and give exactly the same model (the same double)
    robot = load_variant(variant(LINK_2_MASS, f'<mass value="{written}"/>'))
    assert robot.model.inertias[3].mass == odin.model.inertias[3].mass


def test_the_bundled_models_still_load():
    for name in ("odin_arm", "workclass_rov"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            assert uvms_pin.load(name).nv >= 6


# -- values whose products overflow, refused at load (findings B4, D4): ParameterError -------------------
SIZE_CASES = {
    "mass_1e300": (
        variant(LINK_2_MASS, '<mass value="1e300"/>'),
        r"link 'arm_link_2' <inertial><mass> = '1e300': is above",
    ),
    "inertia_1e300": (
        variant(HULL_INERTIA, HULL_INERTIA.replace('"4.805"', '"1e300"')),
        r"link 'base_link' <inertia ixx> = '1e300'",
    ),
    "fluid_density_1e300": (
        variant(DENSITY, "<fluid_density>1e300</fluid_density>"),
        r"<fluid_density> = 1e\+300: must be <=",
    ),
    "volume_1e300": (variant(VOLUME, "<volume>1e300</volume>"), r"link 'base_link' <volume> = 1e\+300: must be <="),
    "cylinder_radius_1e200": (
        variant(RADIUS, "<radius>1e200</radius>"),
        r"link 'arm_link_1' <hydrodynamic_model> <radius> = 1e\+200",
    ),
    "joint_axis_whose_length_overflows": (
        variant(AXIS, '<axis xyz="1e300 1e300 0"/>'),
        r"joint 'arm_joint_1' <axis xyz> = '1e300 1e300 0': is too long",
    ),
    "thruster_axis_whose_length_overflows": (
        variant(
            THRUSTER_AXIS, THRUSTER_AXIS.replace('<axis xyz="1 0 0"/>', '<axis xyz="1e300 1e300 0"/>'), text=WORKCLASS
        ),
        r"joint 'thruster_0_joint' <axis xyz>",  # not "thruster ... direction = [0, 0, 0]"
    ),
}


def test_a_huge_collision_size_is_refused_by_assemble(tmp_path):
    arm = tmp_path / "arm.urdf"
    arm.write_text(
        '<robot name="arm"><link name="root">'
        '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
        '<link name="tip"><inertial><mass value="1"/>'
        '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'
        '<collision><geometry><cylinder radius="1e200" length="1"/></geometry></collision></link>'
        '<joint name="j" type="revolute"><parent link="root"/><child link="tip"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        with pytest.raises(errors.ParameterError, match=r"link 'arm_tip' <collision> cylinder radius = 1e\+200"):
            uvms_pin.assemble("odin_arm", arm, mount_link="base_link")


# -- the hydrodynamic block: a tag given twice (finding A7): DescriptionError -----------------------------
DUPLICATE_CASES = {
    "second_volume": (
        variant(VOLUME, VOLUME + "<volume>5</volume>"),
        r"link 'base_link' tag = '<volume>': is given twice",
    ),
    "second_fluid_density": (variant(DENSITY, DENSITY + DENSITY), r"<plugin> tag = '<fluid_density>': is given twice"),
    "second_hydrodynamic_model": (
        variant(HULL_MODEL, 2 * HULL_MODEL),
        r"link 'base_link' tag = '<hydrodynamic_model>': is given twice",
    ),
    "second_radius": (
        variant(RADIUS, RADIUS + "<radius>0.5</radius>"),
        r"link 'arm_link_1' <hydrodynamic_model type=cylinder> tag = '<radius>'",
    ),
}


#: Every bad description of this file: (text, error, the message from the field on).
DESCRIPTION_CASES = {
    **{name: (text, errors.ParameterError, field) for name, (text, field) in SIZE_CASES.items()},
    **{name: (text, errors.DescriptionError, field) for name, (text, field) in DUPLICATE_CASES.items()},
    **URDF_CASES,
}


@pytest.mark.parametrize("text,error,field", DESCRIPTION_CASES.values(), ids=DESCRIPTION_CASES.keys())
def test_a_bad_description_is_refused_at_load(text, error, field):
    with pytest.raises(error, match=r"variant\.urdf: " + field):
        load_variant(text)


# -- files: not UTF-8, nested too deeply, no data rows (findings B3, B6, D7) ------------------------------
def test_a_urdf_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "latin1.urdf"
    path.write_bytes(ODIN.replace("odin_arm", "odin_\xe9arm", 1).encode("latin-1"))
    with pytest.raises(errors.DescriptionError, match=r"latin1\.urdf: path = .*: is not UTF-8 text"):
        uvms_pin.load(path)


def test_deeply_nested_xml_is_refused():
    text = "<robot name='x'>" + "<a>" * 100000 + "</a>" * 100000 + "<link name='b'/></robot>"
    with pytest.raises(errors.DescriptionError, match=r"variant\.urdf: <robot>: nests elements more than"):
        load_variant(text)


def test_a_xacro_package_without_a_directory_is_said_once(tmp_path):
    pytest.importorskip("xacro")
    path = tmp_path / "find.xacro"
    path.write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="x"><link name="$(find nopkg)/a"/></robot>'
    )
    with pytest.raises(errors.DescriptionError) as caught:
        uvms_pin.load(path)
    message = str(caught.value)
    assert (
        message.startswith(f"{path}: packages = 'nopkg': $(find nopkg) names a package")
        and message.count("names a package") == 1
        and "<class" not in message
    )


DAVE_HEADER = "north,east,depth\n# stratified current\n# m/s, m/s, m\n"


def test_a_dave_table_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "dave.csv"
    path.write_bytes(DAVE_HEADER.encode() + b"0.1,0.0,\xff\n")
    with pytest.raises(errors.ParameterError, match=r"dave\.csv: path = .*: is not UTF-8 text"):
        Profile.read_dave(path)


def test_a_dave_table_with_only_its_header_says_so(tmp_path):
    path = tmp_path / "dave.csv"
    path.write_text(DAVE_HEADER)
    with pytest.raises(errors.ParameterError, match=r"dave\.csv: path = .*: has no data rows"):
        Profile.read_dave(path)


# -- assemble: the mount and the prefix (findings A8, D6) -----------------------------------------------
ASSEMBLE_CASES = {
    "mount_scaled": (
        {"mount": pin.SE3(2.0 * np.eye(3), np.zeros(3))},
        r"assemble: mount\.rotation = .*: has a rotation that is not a rotation matrix",
    ),
    "mount_reflected": ({"mount": pin.SE3(np.diag([1.0, 1.0, -1.0]), np.zeros(3))}, r"assemble: mount\.rotation"),
    "mount_sheared": (
        {"mount": pin.SE3(np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), np.zeros(3))},
        r"assemble: mount\.rotation",
    ),
    "prefix_that_clashes_with_a_vehicle_material": (
        {"prefix": "thruster_"},
        r"prefix = 'thruster_': makes arm material names the vehicle's own \(thruster_black\)",
    ),
}


@pytest.mark.parametrize("options,field", ASSEMBLE_CASES.values(), ids=ASSEMBLE_CASES.keys())
def test_bad_assembly(options, field):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        with pytest.raises(errors.DescriptionError, match=field):
            uvms_pin.assemble("odin_arm", "bravo7_no_ee", end_effector="contact_point", **options)


def test_a_mount_rotation_typed_to_eight_digits_is_still_a_rotation():
    rotation = np.round(pin.rpy.rpyToMatrix(0.1, -0.4, 0.3), 8)  # R^T R - I about 1e-8, below the 1e-6 allowed
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        robot = uvms_pin.assemble(
            "odin_arm", "bravo7_no_ee", end_effector="contact_point", mount=pin.SE3(rotation, np.zeros(3))
        )
    assert robot.nv > 6


# -- custom currents that return the wrong thing (findings A2, B10) -------------------------------------
def _current(uniform: bool, **methods):
    return type(
        "Custom", (Current,), {"uniform": uniform, "velocity": lambda self, t, p: np.array([0.1, 0.0, 0.0]), **methods}
    )()


CURRENT_CASES = {
    "uniform_velocity_of_two": (
        _current(True, velocity=lambda self, t, p: np.array([0.1, 0.0])),
        r"Custom: velocity\(t, position\) = .*shape \(3,\)",
    ),
    "uniform_gradient_of_three": (
        _current(True, gradient=lambda self, t, p: np.zeros(3)),
        r"Custom: gradient\(t, position\) = .*shape \(3, 3\)",
    ),
    "uniform_gradient_two_by_two": (
        _current(True, gradient=lambda self, t, p: np.zeros((2, 2))),
        r"Custom: gradient\(t, position\)",
    ),
    "uniform_time_rate_a_string": (
        _current(True, time_rate=lambda self, t, p: "abc"),
        r"Custom: time_rate\(t, position\) = 'abc'",
    ),
    "field_velocity_a_string": (
        _current(False, velocity=lambda self, t, p: "abc"),
        r"Custom: velocity\(t, position\) = 'abc'",
    ),
    "field_velocity_of_four": (
        _current(False, velocity=lambda self, t, p: np.zeros(4)),
        r"Custom: velocity\(t, position\) = array",
    ),
    "field_time_rate_of_two": (
        _current(False, time_rate=lambda self, t, p: np.zeros(2)),
        r"Custom: time_rate\(t, position\) = array\(\[0\., 0\.\]\)",
    ),
}


@pytest.mark.parametrize("current,field", CURRENT_CASES.values(), ids=CURRENT_CASES.keys())
def test_a_custom_current_of_the_wrong_shape_is_refused(odin, current, field):
    q = odin.configuration([0.5, 0, 0.5, 0.1, 0.2, 0.3], [-1.6, 1.2])
    with pytest.raises(errors.ParameterError, match=field):
        odin.forward_dynamics(q, np.full(odin.nv, 0.1), np.zeros(odin.nv), current=current)


@pytest.mark.parametrize("uniform", [True, False])
def test_a_custom_current_returning_lists_equals_uniform(odin, uniform):
    q, zeta = odin.configuration([0.5, 0, 0.5, 0.1, 0.2, 0.3], [-1.6, 1.2]), np.full(odin.nv, 0.1)
    custom = _current(uniform, velocity=lambda self, t, p: [0.1, 0, 0], gradient=lambda self, t, p: [[0] * 3] * 3)
    expected = odin.forward_dynamics(q, zeta, np.zeros(odin.nv), current=Uniform([0.1, 0.0, 0.0]))
    # the same flow rows reach the same kernels: equal to round-off only
    np.testing.assert_allclose(
        odin.forward_dynamics(q, zeta, np.zeros(odin.nv), current=custom), expected, rtol=1e-12, atol=1e-12
    )


CURRENT_ARGUMENT_CASES = {
    "profile_velocity_without_a_position": (
        lambda: Profile([0.0, 1.0], [[0, 0, 0], [1, 0, 0]]).velocity(0, None),
        errors.StateError,
        r"Profile\.velocity: position: is missing",
    ),
    "profile_gradient_at_a_string": (
        lambda: Profile([0.0, 1.0], [[0, 0, 0], [1, 0, 0]]).gradient(0, "abc"),
        errors.StateError,
        r"Profile\.gradient: position = 'abc'",
    ),
    "profile_table_without_depths": (
        lambda: from_table({"type": "profile"}),
        errors.ParameterError,
        r"Profile: depths: is required",
    ),
    "read_dave_of_none": (
        lambda: Profile.read_dave(None),
        errors.ParameterError,
        r"Profile\.read_dave: path: must be the path",
    ),
    "from_sdf_with_an_unknown_keyword": (
        lambda: GaussMarkov.from_sdf(SDF, foo=1),
        errors.ParameterError,
        r"GaussMarkov\.from_sdf: foo = 1: is not a keyword here \(keywords: seed, step, duration\)",
    ),
}


@pytest.mark.parametrize("call,error,field", CURRENT_ARGUMENT_CASES.values(), ids=CURRENT_ARGUMENT_CASES.keys())
def test_bad_current_argument(call, error, field):
    with pytest.raises(error, match=field):
        call()


# -- allocators and thrusters (finding B10, and the minor ones) ------------------------------------------
@pytest.fixture(scope="module")
def rov():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load("workclass_rov")


def _ones(robot):
    return np.ones(len(robot.thrusters))


ACTUATION_CASES = {
    "limits_of_strings": (
        lambda r: PseudoInverseClipping(r.thruster_matrix(), ["a"] * len(r.thrusters), _ones(r)),
        r"PseudoInverseClipping: lower = \['a'",
    ),
    "complex_limits": (
        lambda r: PseudoInverseClipping(r.thruster_matrix(), -_ones(r) + 1j, _ones(r)),
        r"PseudoInverseClipping: lower = .*complex",
    ),
    "ragged_limits": (
        lambda r: PseudoInverseClipping(r.thruster_matrix(), [[-1.0], [-1.0, -1.0]], _ones(r)),
        r"PseudoInverseClipping: lower = ",
    ),
    "ragged_matrix": (
        lambda r: PseudoInverseClipping([[1.0], [0.0, 1.0]] * 3, [-1.0], [1.0]),
        r"PseudoInverseClipping: matrix = .*rows of equal length",
    ),
    "for_robot_of_none": (
        lambda r: PseudoInverseClipping.for_robot(None),
        r"PseudoInverseClipping: robot = 'NoneType': must be a uvms_pin Robot",
    ),
    "for_robot_with_an_unknown_keyword": (
        lambda r: BoundedLeastSquares.for_robot(r, foo=1),
        r"BoundedLeastSquares\.for_robot: foo = 1: is not a keyword here \(keywords: wrench_weights\)",
    ),
    "for_robot_with_another_allocators_keyword": (
        lambda r: PseudoInverseClipping.for_robot(r, wrench_weights=np.ones(6)),
        r"PseudoInverseClipping\.for_robot: wrench_weights = ",
    ),
    "thruster_matrix_of_none": (
        lambda r: thruster_matrix(None),
        r"thruster_matrix: thrusters: must be a sequence of Thruster",
    ),
    "thruster_matrix_of_numbers": (lambda r: thruster_matrix([1, 2]), r"thruster_matrix: thrusters = \[1, 2\]"),
    "command_clamp_of_three": (
        lambda r: dataclasses.replace(r.thrusters[0], command_clamp=(1, 2, 3)),
        r"thruster '.*' command_clamp = \(1, 2, 3\): must be a pair",
    ),
    "thrust_limits_a_number": (
        lambda r: dataclasses.replace(r.thrusters[0], thrust_limits=5.0),
        r"thruster '.*' thrust_limits = 5\.0: must be a pair",
    ),
    "thrust_limit_nan_says_inf_is_allowed": (
        lambda r: dataclasses.replace(r.thrusters[0], thrust_limits=(np.nan, 1.0)),
        r"<thrustMin> = nan: must be a number or \+-inf, not NaN",
    ),
    "dynamics_none": (
        lambda r: dataclasses.replace(r.thrusters[0], dynamics=None),
        r"thruster '.*' dynamics = 'NoneType': must be a RotorDynamics",
    ),
    "conversion_a_string": (
        lambda r: dataclasses.replace(r.thrusters[0], conversion="basic"),
        r"thruster '.*' conversion = 'str': must be a ThrustConversion",
    ),
    "thruster_id_a_string": (
        lambda r: dataclasses.replace(r.thrusters[0], thruster_id="x"),
        r"<thrusterID> = 'x': must be an integer",
    ),
    "thruster_name_none": (
        lambda r: dataclasses.replace(r.thrusters[0], name=None),
        r"thruster name: must be a string",
    ),
}


@pytest.mark.parametrize("call,field", ACTUATION_CASES.values(), ids=ACTUATION_CASES.keys())
def test_bad_actuation_argument(rov, call, field):
    with pytest.raises(errors.ParameterError, match=field):
        call(rov)


def test_valid_allocators_and_thrusters_keep_working(rov):
    m = len(rov.thrusters)
    unlimited = PseudoInverseClipping(rov.thruster_matrix(), np.full(m, -np.inf), np.full(m, np.inf))
    wrench = np.array([10.0, -5.0, 3.0, 0.5, -0.2, 1.0])
    # unlimited thrusts produce the wrench exactly (B B^+ = I: the ROV's eight thrusters span all six axes)
    np.testing.assert_allclose(unlimited.allocate(wrench).realised_wrench, wrench, atol=1e-9)
    weighted = BoundedLeastSquares.for_robot(rov, wrench_weights=np.ones(6))
    assert weighted.allocate(wrench).thrusts.shape == (m,)
    same = dataclasses.replace(
        rov.thrusters[0], command_clamp=[-1, 1], thruster_id=np.int64(rov.thrusters[0].thruster_id)
    )
    assert same.command_clamp == (-1.0, 1.0) and type(same.thruster_id) is int


# -- joint limits and the frame conventions (finding B10) ------------------------------------------------
LIMITS_AND_CONVENTIONS_CASES = {
    "check_within_a_short_q": (
        lambda r: limits.check_within(r, np.zeros(3), source="probe", field="q0"),
        r"probe: q0 = array\(\[0\., 0\., 0\.\]\): has 3 values, expected 9",
    ),
    "excursions_of_strings": (lambda r: limits.excursions(r, "t", "q"), r"excursions: t = 't'"),
    "excursions_of_the_wrong_width": (
        lambda r: limits.excursions(r, np.zeros(3), np.zeros((3, 4))),
        r"excursions: q = .*has shape \(3, 4\), expected \(3, 9\)",
    ),
    "joint_limits_of_none": (
        lambda r: limits.joint_limits(None),
        r"joint_limits: robot = 'NoneType': must be a uvms_pin Robot",
    ),
    "rotation_of_two_angles": (
        lambda r: conventions.rotation_body_to_earth([1, 2]),
        r"rotation_body_to_earth: euler = \[1, 2\]: has 2 values, expected 3",
    ),
    "euler_of_a_string": (lambda r: conventions.euler_from_rotation("R"), r"euler_from_rotation: rotation = 'R'"),
    "euler_of_a_2x2": (
        lambda r: conventions.euler_from_rotation(np.eye(2)),
        r"euler_from_rotation: rotation = .*expected \(3, 3\)",
    ),
    "euler_rates_of_a_string": (lambda r: conventions.euler_rate_matrix("x"), r"euler_rate_matrix: euler = 'x'"),
    "gravity_of_a_string": (
        lambda r: conventions.gravity_in_earth("g"),
        r"gravity_in_earth: g = 'g': must be a number",
    ),
}


@pytest.mark.parametrize("call,field", LIMITS_AND_CONVENTIONS_CASES.values(), ids=LIMITS_AND_CONVENTIONS_CASES.keys())
def test_bad_limits_or_conventions_argument(odin, call, field):
    with pytest.raises(errors.StateError, match=field):
        call(odin)


def test_limits_and_conventions_keep_their_answers(odin):
    q = odin.configuration(np.zeros(6), [0.5, -0.5])
    report = limits.excursions(odin, np.array([0.0, 1.0]), np.array([q, q]))
    assert all(entry["first_outside"] is None for entry in report.values())
    limits.check_within(odin, list(q), source="probe", field="q0")  # a list is a configuration too
    euler = np.array([0.1, -0.4, 0.3])
    R = conventions.rotation_body_to_earth(list(euler))
    np.testing.assert_allclose(conventions.euler_from_rotation(R), euler, atol=1e-14)  # round trip, to round-off
    np.testing.assert_allclose(
        conventions.euler_from_rotation(np.eye(3, dtype=int)), np.zeros(3), atol=0
    )  # integers convert


# -- views of a result (finding B10, and arrows="no") ----------------------------------------------------
@pytest.fixture(scope="module")
def result(odin):
    q0 = odin.configuration([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.0, 0.0])
    return uvms_pin.simulate(odin, None, q0, np.zeros(odin.nv), 0.1, progress=False)


VIEW_CASES = {
    "robot_a_model_name": (
        lambda res, path: export_html(res, path, robot="odin_arm"),
        errors.ResultError,
        r"export_html: robot = 'odin_arm': must be a uvms_pin Robot",
    ),
    "result_a_dict": (
        lambda res, path: export_html({"t": [0]}, path),
        errors.ResultError,
        r"export_html: result = 'dict': must be a SimulationResult",
    ),
    "scene_viewer_a_string": (
        lambda res, path: scene(res, viewer="x"),
        errors.UsageError,
        r"viz\.scene: viewer = 'str': must be a meshcat\.Visualizer",
    ),
    "arrows_a_string": (
        lambda res, path: export_html(res, path, arrows="no"),
        errors.UsageError,
        r"viz\.scene: arrows = 'no': must be true or false",
    ),
}


@pytest.mark.parametrize("call,error,field", VIEW_CASES.values(), ids=VIEW_CASES.keys())
def test_bad_view_argument(result, tmp_path, call, error, field):
    with pytest.raises(error, match=field):
        call(result, tmp_path / "replay.html")
    assert not (tmp_path / "replay.html").exists()
