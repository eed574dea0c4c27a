"""Thrusters read from the description: their place, their chain, the thruster matrix, bad input."""

from __future__ import annotations

import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import flu_description, odin_text

import uvms_pin
from uvms_pin import errors
from uvms_pin.actuation import (
    Actuation,
    BasicConversion,
    BessaDynamics,
    DeadZoneConversion,
    FirstOrderDynamics,
    LinearInterpConversion,
    Thruster,
    YoergerDynamics,
    ZeroOrderDynamics,
)

TAM = (
    Path(__file__).resolve().parent
    / "data"
    / "uuv_simulator"
    / "uuv_thruster_manager"
    / "config"
    / "rexrov"
    / "TAM.yaml"
)
HULL = """<link name="base_link"><inertial><mass value="50"/>
  <inertia ixx="2" iyy="3" izz="4" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
    <fluid_density>1000</fluid_density>
    <link name="base_link"><volume>0.05</volume><hydrodynamic_model><type>sphere</type><radius>0.2</radius>
      <linear_damping>-10 -10 -10 -1 -1 -1</linear_damping></hydrodynamic_model></link></plugin></gazebo>"""
FIRST_ORDER_BASIC = (
    "<dynamics><type>FirstOrder</type><timeConstant>0.1</timeConstant></dynamics>"
    "<conversion><type>Basic</type><rotorConstant>0.001</rotorConstant></conversion>"
)


def thruster_xml(i, xyz, rpy, extra="", axis="1 0 0", chain=FIRST_ORDER_BASIC):
    return f"""
  <joint name="t{i}_joint" type="continuous"><parent link="base_link"/><child link="t{i}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/></joint>
  <link name="t{i}"/>
  <gazebo><plugin name="t{i}_model" filename="libuuv_thruster_ros_plugin.so">
    <linkName>t{i}</linkName><jointName>t{i}_joint</jointName><thrusterID>{i}</thrusterID>{chain}{extra}</plugin></gazebo>"""


def vehicle(*thrusters, convention="frd", arm=""):
    marker = '<uvms_pin frame_convention="frd"/>' if convention == "frd" else ""
    return f'<robot name="boat">{marker}{HULL}{arm}{"".join(thrusters)}</robot>'


HALF_PI = np.pi / 2
#: A layout worked out by hand (FRD): two surge thrusters 0.5 m either side of the centre line,
#: one sway thruster 0.3 m above the origin, one heave thruster 0.5 m forward and 0.2 m below.
LAYOUT = (
    thruster_xml(0, "1 0.5 0", "0 0 0"),
    thruster_xml(1, "1 -0.5 0", "0 0 0"),
    thruster_xml(2, "0 0 -0.3", f"0 0 {HALF_PI!r}"),
    thruster_xml(3, "0.5 0 0.2", f"0 {-HALF_PI!r} 0"),
)
#: its columns [d; p x d], each cross product written out
BY_HAND = np.array(
    [
        [1, 0, 0, 0, 0, -0.5],  # p = (1, 0.5, 0), d = x: M = (0, 0, -0.5)
        [1, 0, 0, 0, 0, 0.5],
        [0, 1, 0, 0.3, 0, 0],  # p = (0, 0, -0.3), d = y: M = (-pz dy, 0, 0) = (0.3, 0, 0)
        [0, 0, 1, 0, -0.5, 0],  # p = (0.5, 0, 0.2), d = z: M = (0, -px dz, 0) = (0, -0.5, 0)
    ]
).T


def load(text, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load_string(text, source="boat.urdf", **options)


def test_thruster_matrix_of_a_layout_worked_out_by_hand():
    robot = load(vehicle(*LAYOUT))
    assert robot.nv == 6 and [t.name for t in robot.thrusters] == ["t0_model", "t1_model", "t2_model", "t3_model"]
    # positions and directions: rpy rounded to 17 digits and composed by Pinocchio, so round-off only
    np.testing.assert_allclose(robot.thruster_matrix(), BY_HAND, atol=1e-15)
    np.testing.assert_allclose(robot.thrusters[3].position, [0.5, 0, 0.2])
    assert robot.thruster_matrix(robot.neutral_configuration) is robot.thruster_matrix()


def test_the_same_layout_written_as_a_ros_description_gives_the_same_matrix():
    flu = flu_description(vehicle(*LAYOUT))
    robot = load(flu)
    assert robot.frame_convention == "flu"
    np.testing.assert_allclose(robot.thruster_matrix(), BY_HAND, atol=1e-15)


def test_a_ros_thruster_worked_out_by_hand():
    """FLU (1, 0.5, 0.2) pushing along FLU +y is FRD p = (1, -0.5, -0.2), d = (0, -1, 0):
    p x d = (py dz - pz dy, pz dx - px dz, px dy - py dx) = (-0.2, 0, -1)."""
    robot = load(vehicle(thruster_xml(0, "1 0.5 0.2", f"0 0 {HALF_PI!r}"), convention="flu"))
    np.testing.assert_allclose(robot.thruster_matrix()[:, 0], [0, -1, 0, -0.2, 0, -1], atol=1e-15)


def test_thrust_follows_the_joint_axis():
    robot = load(vehicle(thruster_xml(0, "0 0 0.1", "0 0 0", axis="0 0 2")))
    np.testing.assert_allclose(robot.thrusters[0].direction, [0, 0, 1])


def test_thrusters_are_ordered_by_id_and_kept_by_copies_and_descriptions():
    robot = load(vehicle(LAYOUT[2].replace("<thrusterID>2<", "<thrusterID>7<"), LAYOUT[0]))
    assert [t.thruster_id for t in robot.thrusters] == [0, 7]
    assert robot.copy().thrusters == robot.thrusters
    rebuilt = uvms_pin.load_description(robot.description)
    np.testing.assert_array_equal(rebuilt.thruster_matrix(), robot.thruster_matrix())


def test_every_bundled_model_has_eight_thrusters_of_full_rank(model):
    assert len(model.thrusters) == 8
    B = model.thruster_matrix()
    assert B.shape == (6, 8) and np.linalg.matrix_rank(B) == 6
    # independently of the thrusters' parsed positions and directions: each thruster link's pose from
    # Pinocchio's kinematics with the vehicle at the origin (the world is then the body frame, FRD), and
    # the thrust along the URDF joint's <axis> (UUV Simulator's convention)
    joints = {joint.get("name"): joint for joint in ET.fromstring(model.description["urdf"]).iter("joint")}
    data = model.model.createData()
    pin.framesForwardKinematics(model.model, data, model.configuration(np.zeros(6)))
    for column, thruster in zip(B.T, model.thrusters):
        axis = joints[thruster.joint].find("axis")
        axis = np.array([float(v) for v in ("1 0 0" if axis is None else axis.get("xyz")).split()])
        pose = data.oMf[model.model.getFrameId(thruster.link)]
        d = pose.rotation @ axis / np.linalg.norm(axis)
        # poses composed from a few rotations of unit entries: round-off ~1e-15 m
        np.testing.assert_allclose(column, np.r_[d, np.cross(pose.translation, d)], rtol=0, atol=1e-14)


def test_odin_as_a_ros_description_has_odins_thrusters(odin):
    flu = load(flu_description(odin_text()))
    np.testing.assert_allclose(flu.thruster_matrix(), odin.thruster_matrix(), atol=1e-12)


def test_odin_layout_as_its_readme_gives_it(odin):
    """Four horizontal thrusters tangential on a 0.356 m circle at 45, 135, 225, 315 deg; four
    vertical ones pushing down 0.252 m from the centre on the body axes (urdf/odin_arm/README.md)."""
    columns = []
    for azimuth in np.radians([45, 135, 225, 315]):
        columns.append([-np.sin(azimuth), np.cos(azimuth), 0, 0, 0, 0.356])  # d = tangent, M_z = r
    for azimuth in np.radians([0, 90, 180, 270]):
        x, y = 0.252 * np.cos(azimuth), 0.252 * np.sin(azimuth)
        columns.append([0, 0, 1, y, -x, 0])  # d = z: M = (py, -px, 0)
    # the file's positions have six decimals: 0.356 cos 45 deg = 0.251730
    np.testing.assert_allclose(odin.thruster_matrix(), np.array(columns).T, atol=2e-7)
    for thruster in odin.thrusters:
        assert thruster.thrust_range == (-100.0, 100.0)
        assert thruster.dynamics == FirstOrderDynamics(0.1) and thruster.conversion == BasicConversion(0.001)


def test_workclass_thrusters_are_rexrovs():
    rov = uvms_pin.load("workclass_rov")
    tam = np.array(yaml.safe_load(TAM.read_text())["tam"])
    # the manager's FLU matrix turned into FRD; it zeroes entries below 1e-3 and its xacro's
    # degrees use d2r = 0.01745329 where this file uses pi/180: agreement to 1e-6
    np.testing.assert_allclose(rov.thruster_matrix(), np.diag([1.0, -1, -1, 1, -1, -1]) @ tam, atol=1e-6)
    for thruster in rov.thrusters:
        assert thruster.dynamics == FirstOrderDynamics(0.05) and thruster.conversion == BasicConversion(0.00031)
        assert thruster.thrust_range == (-2000.0, 2000.0)
        # the thruster manager's inverse for 2000 N: sqrt(2000 / 0.00031) = 2540 rad/s
        assert thruster.command_for(2000.0) == pytest.approx(np.sqrt(2000 / 0.00031), rel=1e-12)


# -- the chain of one thruster ------------------------------------------------------------
def make(dynamics=None, conversion=None, **options):
    return Thruster(
        name="t",
        link="t",
        joint="t_joint",
        thruster_id=0,
        position=np.zeros(3),
        direction=np.array([1.0, 0, 0]),
        dynamics=dynamics or FirstOrderDynamics(0.1),
        conversion=conversion or BasicConversion(0.001),
        **options,
    )


CHAINS = {
    "basic": make(),
    "clamped_negative_gain": make(command_clamp=(-200.0, 250.0), gain=-1.5),
    "efficiencies": make(thrust_efficiency=0.8, propeller_efficiency=0.9, thrust_limits=(-30.0, 40.0)),
    "yoerger_dead_zone": make(
        YoergerDynamics(0.01, 5.0), DeadZoneConversion(0.001, 0.002, -100.0, 400.0), command_clamp=(-100.0, 100.0)
    ),
    "bessa_table": make(
        BessaDynamics(0.02, 0.05, 0.003, 0.5, 2.0),
        LinearInterpConversion([-100, -5, 5, 100], [-40, 0, 0, 60]),
        gain=2.0,
    ),
    "zero_order": make(ZeroOrderDynamics(), command_clamp=(-300.0, 300.0)),
}


@pytest.mark.parametrize("thruster", CHAINS.values(), ids=CHAINS.keys())
def test_command_for_is_the_inverse_of_the_steady_thrust(thruster):
    low, high = thruster.thrust_range
    assert low < 0 < high
    thrusts = np.linspace(max(low, -80.0), min(high, 80.0), 41)
    commands = thruster.command_for(thrusts)
    np.testing.assert_allclose(thruster.steady_thrust(commands), thrusts, rtol=1e-10, atol=1e-10)
    # at the steady state the rotor rests and the thrust is the steady thrust
    states = thruster.steady_state(commands)
    if thruster.state_size:
        np.testing.assert_allclose(thruster.state_rate(states, commands), 0.0, atol=1e-9)
    np.testing.assert_allclose(thruster.thrust(states, commands), thrusts, rtol=1e-10, atol=1e-10)
    # beyond the range: the command of the nearest end
    assert thruster.steady_thrust(thruster.command_for(1e9)) == pytest.approx(min(high, 1e9))


def test_thrust_range_is_what_the_clamps_and_the_curve_reach():
    # clamp (-200, 250) rad/s times gain -1.5 reaches rotor speeds -375 .. 300 rad/s
    assert CHAINS["clamped_negative_gain"].thrust_range == pytest.approx((-0.001 * 375**2, 0.001 * 300**2))
    assert CHAINS["efficiencies"].thrust_range == (-30.0, 40.0)
    assert CHAINS["bessa_table"].thrust_range == (-40.0, 60.0)  # the table's ends
    failed = make(thrust_efficiency=0.0)
    assert failed.thrust_range == (0.0, 0.0) and failed.command_for(50.0) == 0.0


def test_the_chain_clamps_then_applies_the_gain_as_uuv_simulator_does():
    thruster = CHAINS["clamped_negative_gain"]
    assert thruster.dynamics_input(1000.0) == -1.5 * 250.0
    assert thruster.command_limits == (-375.0, 300.0)


# -- bad input -----------------------------------------------------------------------------------
GOOD = thruster_xml(0, "1 0 0", "0 0 0")
BAD_PLUGINS = {
    "missing_joint": (
        GOOD.replace("<jointName>t0_joint", "<jointName>t9_joint"),
        errors.UnknownLinkError,
        r"boat.urdf: thruster plugin 't0_model' <jointName> = 't9_joint': is not a joint of this model",
    ),
    "missing_link": (
        GOOD.replace("<linkName>t0<", "<linkName>t9<"),
        errors.UnknownLinkError,
        r"thruster plugin 't0_model' <linkName> = 't9': is not a link of this model",
    ),
    "no_joint_name": (
        GOOD.replace("<jointName>t0_joint</jointName>", ""),
        errors.ParameterError,
        r"thruster plugin 't0_model' <jointName>: is required",
    ),
    "joint_carries_another_link": (
        GOOD.replace("<linkName>t0<", "<linkName>base_link<"),
        errors.DescriptionError,
        r"<jointName> = 't0_joint': does not carry the thruster link 'base_link'",
    ),
    "unknown_dynamics": (
        GOOD.replace("<type>FirstOrder<", "<type>SecondOrder<"),
        errors.ParameterError,
        (
            r"thruster plugin 't0_model' <dynamics> <type> = 'SecondOrder': "
            r"must be one of ZeroOrder, FirstOrder, Yoerger, Bessa"
        ),
    ),
    "unknown_conversion": (
        GOOD.replace("<type>Basic<", "<type>Quadratic<"),
        errors.ParameterError,
        r"<conversion> <type> = 'Quadratic': must be one of Basic, Bessa, LinearInterp",
    ),
    "missing_parameter": (
        GOOD.replace("<timeConstant>0.1</timeConstant>", ""),
        errors.ParameterError,
        r"<dynamics> <timeConstant>: is required",
    ),
    "negative_time_constant": (
        GOOD.replace("<timeConstant>0.1<", "<timeConstant>-0.1<"),
        errors.ParameterError,
        r"thruster plugin 't0_model' <dynamics> <timeConstant> = -0.1: must be > 0",
    ),
    "wrong_parameter_for_the_type": (
        GOOD.replace("<timeConstant>", "<alpha>1</alpha><timeConstant>"),
        errors.UnknownTagError,
        r"<dynamics> type=FirstOrder tag = '<alpha>'",
    ),
    "efficiency_above_one": (
        thruster_xml(0, "1 0 0", "0 0 0", "<thrust_efficiency>1.2</thrust_efficiency>"),
        errors.ParameterError,
        r"thruster 't0_model' <thrust_efficiency> = 1.2: must be in \[0, 1\]",
    ),
    "negative_efficiency": (
        thruster_xml(0, "1 0 0", "0 0 0", "<propeller_efficiency>-0.1</propeller_efficiency>"),
        errors.ParameterError,
        r"<propeller_efficiency> = -0.1: must be >= 0",
    ),
    "zero_gain": (
        thruster_xml(0, "1 0 0", "0 0 0", "<gain>0</gain>"),
        errors.ParameterError,
        r"<gain> = 0.0: must be non-zero",
    ),
    "unknown_tag": (
        thruster_xml(0, "1 0 0", "0 0 0", "<thrusterId>0</thrusterId>"),
        errors.UnknownTagError,
        r"thruster plugin 't0_model' tag = '<thrusterId>'",
    ),
    "id_not_an_integer": (
        GOOD.replace("<thrusterID>0<", "<thrusterID>zero<"),
        errors.ParameterError,
        r"<thrusterID> = 'zero': must be an integer",
    ),
    "zero_axis": (
        thruster_xml(0, "1 0 0", "0 0 0", axis="0 0 0"),
        errors.ParameterError,
        r"joint 't0_joint' <axis xyz> = '0 0 0': must be three numbers, not all zero",
    ),
    "table_unsorted": (
        thruster_xml(
            0,
            "1 0 0",
            "0 0 0",
            chain=FIRST_ORDER_BASIC.split("<conversion>")[0]
            + "<conversion><type>LinearInterp</type><inputValues>0 2 1</inputValues>"
            "<outputValues>0 1 2</outputValues></conversion>",
        ),
        errors.ParameterError,
        r"<conversion> <inputValues> = \[0.0, 2.0, 1.0\]: must be strictly increasing",
    ),
    "table_lengths_differ": (
        thruster_xml(
            0,
            "1 0 0",
            "0 0 0",
            chain=FIRST_ORDER_BASIC.split("<conversion>")[0]
            + "<conversion><type>LinearInterp</type><inputValues>0 1 2</inputValues>"
            "<outputValues>0 1</outputValues></conversion>",
        ),
        errors.ParameterError,
        r"<outputValues> = \[0.0, 1.0\]: has 2 values and <inputValues> 3",
    ),
    "table_folds_back": (
        thruster_xml(
            0,
            "1 0 0",
            "0 0 0",
            chain=FIRST_ORDER_BASIC.split("<conversion>")[0]
            + "<conversion><type>LinearInterp</type><inputValues>0 1 2</inputValues>"
            "<outputValues>0 2 1</outputValues></conversion>",
        ),
        errors.ParameterError,
        r"<outputValues> = \[0.0, 2.0, 1.0\]: must be monotonic",
    ),
    "dead_zone_edge_on_the_wrong_side": (
        thruster_xml(
            0,
            "1 0 0",
            "0 0 0",
            chain=FIRST_ORDER_BASIC.split("<conversion>")[0]
            + "<conversion><type>Bessa</type><rotorConstantL>1</rotorConstantL><rotorConstantR>1</rotorConstantR>"
            "<deltaL>5</deltaL><deltaR>5</deltaR></conversion>",
        ),
        errors.ParameterError,
        r"<conversion> <deltaL> = 5.0: must be <= 0",
    ),
    "bessa_without_drag": (
        thruster_xml(
            0,
            "1 0 0",
            "0 0 0",
            chain="<dynamics><type>Bessa</type><Jmsp>1</Jmsp><Kv1>0</Kv1><Kv2>0</Kv2><Kt>1</Kt><Rm>1</Rm></dynamics><conversion><type>Basic</type><rotorConstant>1</rotorConstant></conversion>",
        ),
        errors.ParameterError,
        r"<dynamics> <Kv1> = 0.0: and <Kv2> are both 0",
    ),
    "two_thrusters_one_id": (
        GOOD + thruster_xml(1, "1 0 0", "0 0 0").replace("<thrusterID>1<", "<thrusterID>0<"),
        errors.DescriptionError,
        r"thruster plugin <thrusterID> = 0: is given to two thrusters",
    ),
}


@pytest.mark.parametrize("plugins,error,message", BAD_PLUGINS.values(), ids=BAD_PLUGINS.keys())
def test_bad_thruster_plugin(plugins, error, message):
    with pytest.raises(error, match=message):
        load(vehicle(plugins))


def test_a_thruster_on_an_arm_link_is_refused():
    arm = """<link name="arm"><inertial><mass value="1"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="shoulder" type="revolute"><parent link="base_link"/><child link="arm"/><axis xyz="0 1 0"/>
      <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>"""
    mounted = GOOD.replace('<parent link="base_link"/>', '<parent link="arm"/>')
    with pytest.raises(
        errors.DescriptionError,
        match=r"thruster plugin 't0_model' <linkName> = 't0': moves with joint 'shoulder': "
        r"a thruster on an arm link is not supported",
    ):
        load(vehicle(mounted, arm=arm))


@pytest.mark.parametrize(
    ("tags", "said"),
    [
        ("<clampMin>0</clampMin><clampMax>0</clampMax>", "<clampMin> = 0 >= <clampMax> = 0"),
        # LAUV's description (lauv_description/urdf/snippets.xacro) writes its clamp this way round
        ("<clampMin>3000</clampMin><clampMax>-3000</clampMax>", "<clampMin> = 3000 >= <clampMax> = -3000"),
        ("<thrustMin>50</thrustMin><thrustMax>40</thrustMax>", "<thrustMin> = 50 >= <thrustMax> = 40"),
    ],
)
def test_a_minimum_not_below_its_maximum_means_no_bounds_with_a_warning(tags, said):
    """ThrusterPlugin.cc (lines 117-122, 131-136) drops both bounds when min >= max."""
    with pytest.warns(UserWarning, match=r"boat.urdf: thruster plugin 't0_model' " + re.escape(said)) as record:
        robot = uvms_pin.load_string(vehicle(thruster_xml(0, "1 0 0", "0 0 0", tags)), source="boat.urdf")
    assert "ThrusterPlugin.cc drops both bounds" in str(record[0].message)
    assert robot.thrusters[0].command_clamp == (-np.inf, np.inf)
    assert robot.thrusters[0].thrust_limits == (-np.inf, np.inf)


def test_a_thruster_made_by_hand_is_checked():
    with pytest.raises(
        errors.ParameterError, match=r"thruster 't' direction = \[1.0, 1.0, 0.0\]: must be a unit vector"
    ):
        Thruster("t", "t", "j", 0, np.zeros(3), np.array([1.0, 1.0, 0.0]), ZeroOrderDynamics(), BasicConversion(1.0))
    with pytest.raises(errors.ParameterError, match=r"<rotorConstant> = -1.0: must be > 0"):
        BasicConversion(-1.0)


def test_actuation_of_mixed_chains_matches_each_thruster_on_its_own(rng):
    """Thrusters of three chains (one without a rotor state), computed group by group on arrays."""
    zero_order = (
        "<dynamics><type>ZeroOrder</type></dynamics>"
        "<conversion><type>Basic</type><rotorConstant>0.002</rotorConstant></conversion>"
    )
    yoerger = (
        "<dynamics><type>Yoerger</type><alpha>0.01</alpha><beta>5</beta></dynamics>"
        "<conversion><type>Basic</type><rotorConstant>0.001</rotorConstant></conversion>"
    )
    chains = (FIRST_ORDER_BASIC, zero_order, FIRST_ORDER_BASIC, yoerger)
    robot = load(vehicle(*(layout.replace(FIRST_ORDER_BASIC, chain) for layout, chain in zip(LAYOUT, chains))))
    actuation = Actuation(robot)
    assert actuation.state_size == 3 and [members.tolist() for _, members, _ in actuation.groups] == [[0, 2], [1], [3]]
    assert actuation.slices == (slice(0, 1), slice(1, 1), slice(1, 2), slice(2, 3))
    command = actuation.command(rng.normal(size=6) * 5)
    state = rng.normal(size=3) * 50
    own = [state[s][0] if t.state_size else 0.0 for t, s in zip(robot.thrusters, actuation.slices)]
    expected_thrusts = [float(t.thrust(x, c)) for t, x, c in zip(robot.thrusters, own, command.commands)]
    expected_rates = [
        float(t.state_rate(x, c)) for t, x, c in zip(robot.thrusters, own, command.commands) if t.state_size
    ]
    np.testing.assert_array_equal(actuation.thrusts(state, command.commands), expected_thrusts)
    np.testing.assert_array_equal(actuation.state_rate(state, command.commands), expected_rates)
    np.testing.assert_array_equal(
        command.commands, [float(t.command_for(f)) for t, f in zip(robot.thrusters, command.thrusts)]
    )
