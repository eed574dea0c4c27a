"""UUV Simulator's RexROV, alone and with the Oberon 7 arm, loaded from its own xacro files as it is.

The files are tests/data/uuv_simulator/ (README there: repositories, commits,
licence), expanded here at test time with the ``$(find package)`` map.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import random_state

import uvms_pin
from uvms_pin.actuation import BasicConversion, FirstOrderDynamics
from uvms_pin.hydrodynamics import shapes

DATA = Path(__file__).resolve().parent / "data" / "uuv_simulator"
PACKAGES = {
    name: DATA / name
    for name in ("uuv_descriptions", "uuv_sensor_ros_plugins", "uuv_gazebo_ros_plugins", "oberon7_description")
}
SENSOR_JOINTS = 17
#: FLU -> FRD for a wrench [F; M]: a half turn about x.
FLU_TO_FRD_WRENCH = np.diag([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def load_rexrov(name: str):
    pytest.importorskip("xacro")
    with warnings.catch_warnings():
        # the still-water and <box> remarks, and the table's rounding asymmetry: each tested elsewhere
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load(DATA / "uuv_descriptions" / "robots" / f"{name}.xacro", packages=PACKAGES)


@pytest.fixture(scope="module")
def rexrov():
    return load_rexrov("rexrov_default")


@pytest.fixture(scope="module")
def rexrov_oberon7():
    return load_rexrov("rexrov_oberon7")


def published_tam() -> np.ndarray:
    """The thruster manager's RexROV matrix (FLU base_link), as UUV Simulator ships it."""
    return np.array(
        yaml.safe_load((DATA / "uuv_thruster_manager" / "config" / "rexrov" / "TAM.yaml").read_text())["tam"]
    )


def test_rexrov_is_a_vehicle_with_eight_thrusters(rexrov):
    assert (rexrov.nq, rexrov.nv) == (7, 6)
    assert [t.link for t in rexrov.thrusters] == [f"rexrov/thruster_{i}" for i in range(8)]
    assert [t.thruster_id for t in rexrov.thrusters] == list(range(8))
    # with no arm, the end effector is the vehicle itself (its FRD twin)
    assert rexrov.model.frames[rexrov.end_effector_frame].name == "rexrov/base_link_frd"
    locked, thrusters = rexrov.notes[:2]
    assert locked.startswith("locked joints (lower = upper) are fixed frames, not degrees of freedom: ")
    assert len(locked.split(": ", 1)[1].split(", ")) == SENSOR_JOINTS and "rexrov/pose_sensor_default_joint" in locked
    assert thrusters == "thruster joints are fixed frames, not degrees of freedom: " + ", ".join(
        f"rexrov/thruster_{i}_joint" for i in range(8)
    )
    # the hull, the 8 one-gram thruster links and the sensors' links (REPORT: 1863.234 kg)
    assert sum(inertia.mass for inertia in rexrov.model.inertias) == pytest.approx(1863.234, abs=1e-9)


def test_rexrov_thrusters_are_those_of_rexrov_actuators_xacro(rexrov):
    for thruster in rexrov.thrusters:
        assert thruster.dynamics == FirstOrderDynamics(0.05)
        assert thruster.conversion == BasicConversion(0.00031)
        # the plugin blocks give no clamp: the 2000 N limit lives in the thruster manager's config
        assert thruster.thrust_range == (-np.inf, np.inf) and thruster.gain == 1.0


def test_rexrov_thruster_matrix_is_the_thruster_managers(rexrov):
    """Against UUV Simulator's own TAM.yaml, turned from FLU to FRD. The TAM zeroes entries
    below 1e-3 and the xacro's degrees use d2r = 0.01745329: agreement to 1e-6."""
    np.testing.assert_allclose(rexrov.thruster_matrix(), FLU_TO_FRD_WRENCH @ published_tam(), atol=1e-6)


def test_rexrov_oberon7_has_six_arm_joints_and_two_fingers(rexrov_oberon7):
    robot = rexrov_oberon7
    assert (robot.nv, robot.n_joints, len(robot.thrusters)) == (14, 8, 8)
    arm = ["azimuth", "shoulder", "elbow", "roll", "pitch", "wrist", "finger_left_joint", "finger_right_joint"]
    assert list(robot.model.names[2:]) == [f"oberon7/{name}" for name in arm]
    assert robot.model.frames[robot.end_effector_frame].name == "oberon7/end_effector_frd"
    # the anchor and the finger tips are locked like the sensors
    locked = robot.notes[0].split(": ", 1)[1].split(", ")
    assert len(locked) == SENSOR_JOINTS + 3 and {
        "oberon7/anchor",
        "oberon7/finger_tip_left_joint",
        "oberon7/finger_tip_right_joint",
    } <= set(locked)
    assert sum(inertia.mass for inertia in robot.model.inertias) == pytest.approx(1922.3102210630734, rel=1e-12)
    # <limit effort> of each joint, in the order of zeta (oberon7_description/urdf/serial_arm.xacro)
    np.testing.assert_array_equal(robot.effort_limits, [200, 5000, 300, 1000, 50, 10, 30, 30])
    np.testing.assert_allclose(robot.thruster_matrix(), FLU_TO_FRD_WRENCH @ published_tam(), atol=1e-6)


def test_oberon7_links_take_their_cylinders_from_their_boxes(rexrov_oberon7):
    """The arm's blocks give only ``<type>cylinder</type><axis>i</axis>`` and a ``<box>``: UUV
    Simulator's HMCylinder takes the radius as the smallest extent, the length as the largest."""
    bodies = {body.link: body for body in rexrov_oberon7.hydrodynamics.bodies}
    upper_arm = bodies["oberon7/upper_arm"]  # box 0.141889 x 0.616809 x 0.127829
    expected = shapes.cylinder(0.127829, 0.616809, "i", 1028.0)
    np.testing.assert_allclose(upper_arm.added_mass, expected.added_mass, rtol=1e-12)
    assert upper_arm.volume == pytest.approx(0.0035867525954892433)  # the given <volume> wins over the shape's
    notes = [note for note in rexrov_oberon7.notes if "taken from <box>" in note]
    assert len(notes) == 6 and "link 'oberon7/upper_arm': cylinder radius 0.127829 m, length 0.616809 m" in notes[2]


@pytest.mark.parametrize("name", ["rexrov_default", "rexrov_oberon7"])
def test_mass_matrix_is_positive_definite_and_the_model_steps(name, request, rng):
    robot = request.getfixturevalue(name.replace("_default", ""))
    for _ in range(5):
        q, _ = random_state(robot, rng)
        M = robot.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * np.abs(M).max())
        assert np.linalg.eigvalsh(M).min() > 0
    q0 = robot.configuration([0, 0, 20, 0, 0, 0])
    result = uvms_pin.simulate(robot, None, q0, None, 2.0, progress=False)
    assert result.t[-1] == pytest.approx(2.0) and np.all(np.isfinite(result.zeta))
    # RexROV alone is 263 N buoyant and rises; with the 59 kg arm it is heavy and sinks (NED z grows)
    heavy = sum(inertia.mass for inertia in robot.model.inertias) > robot.hydrodynamics.displaced_mass()
    assert heavy == (name == "rexrov_oberon7")
    assert np.sign(result.eta[-1, 2] - 20.0) == (1 if heavy else -1)


def test_the_description_rebuilds_the_same_robot(rexrov_oberon7):
    again = uvms_pin.load_description(rexrov_oberon7.description)
    assert again.nv == rexrov_oberon7.nv and again.notes == rexrov_oberon7.notes
    np.testing.assert_array_equal(again.thruster_matrix(), rexrov_oberon7.thruster_matrix())
    q = rexrov_oberon7.configuration(np.zeros(6))
    np.testing.assert_array_equal(again.mass_matrix(q), rexrov_oberon7.mass_matrix(q))


# -- locked joints, in a description small enough to check by hand ------------------------
LOCKED = """<robot name="locked">
  <uvms_pin frame_convention="frd"/>
  <link name="base_link"><inertial><mass value="10"/>
    <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tilted"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="slid"><inertial><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="free"><inertial><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="tilt" type="revolute"><parent link="base_link"/><child link="tilted"/>
    <origin xyz="0.5 0 0" rpy="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.3" upper="0.3" effort="0" velocity="0"/></joint>
  <joint name="slide" type="prismatic"><parent link="tilted"/><child link="slid"/>
    <origin xyz="0 0.2 0"/><axis xyz="0 2 0"/><limit lower="-0.05" upper="-0.05" effort="0" velocity="0"/></joint>
  <joint name="unbounded" type="revolute"><parent link="slid"/><child link="free"/>
    <axis xyz="1 0 0"/><limit effort="5" velocity="1"/></joint>
</robot>"""


def test_a_locked_joint_is_a_fixed_frame_at_its_one_position():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # no hydrodynamic block
        robot = uvms_pin.load_string(LOCKED)
    # only the joint without written-out limits moves: URDF's default lower = upper = 0 locks nothing
    assert robot.n_joints == 1 and robot.model.names[2] == "unbounded"
    assert robot.notes[0] == "locked joints (lower = upper) are fixed frames, not degrees of freedom: tilt, slide"
    # the same tree with both joints moving, set at their locked positions, by Pinocchio
    moving = pin.buildModelFromXML(
        LOCKED.replace('lower="0.3" upper="0.3"', 'lower="-1" upper="1"').replace(
            'lower="-0.05" upper="-0.05"', 'lower="-1" upper="1"'
        )
    )
    data = moving.createData()
    pin.framesForwardKinematics(moving, data, np.array([0.3, -0.05, 0.0]))
    robot_data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, robot_data, robot.neutral_configuration)
    for link in ("tilted", "slid", "free"):
        expected = data.oMf[moving.getFrameId(link)]
        found = robot_data.oMf[robot.model.getFrameId(link)]
        np.testing.assert_allclose(found.homogeneous, expected.homogeneous, atol=1e-14)
    # the default end effector is the tip of the one moving joint
    assert robot.model.frames[robot.end_effector_frame].name == "free"


def test_several_moving_tips_need_an_end_effector(tmp_path):
    text = LOCKED.replace('lower="0.3" upper="0.3"', 'lower="-1" upper="1"').replace(
        "</robot>",
        (
            '<link name="other">'
            '<inertial><mass value="0.1"/>'
            '<inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>'
            '<joint name="second" type="continuous"><parent link="base_link"/><child link="other"/></joint></robot>'
        ),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        with pytest.raises(
            uvms_pin.errors.DescriptionError,
            match=r"end_effector = \['free', 'other'\]: the moving joints end in several tips",
        ):
            uvms_pin.load_string(text)
