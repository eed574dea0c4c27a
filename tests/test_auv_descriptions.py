"""ECA A9 and LAUV loaded as UUV Simulator runs them, and each upstream rule they need, checked by hand.

The descriptions are tests/data/eca_a9/ and tests/data/lauv_gazebo/ (README
there: repositories, commits, licence). Each rule's formula is written out
here again from the upstream C++ (``HydrodynamicModel.cc``, ``FinPlugin.cc``,
``LiftDragModel.cc``), independently of uvms-pin's own code.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from conftest import random_state
from scipy.spatial.transform import Rotation

import uvms_pin
import uvms_pin.cli
from uvms_pin import errors
from uvms_pin.actuation import (
    FirstOrderDynamics,
    QuadraticLiftDrag,
    TwoLinesLiftDrag,
    fin_effectiveness,
    fin_wrenches,
)
from uvms_pin.gazebo_links import lumped_masses
from uvms_pin.hydrodynamics import HydrodynamicBody
from uvms_pin.loader import parse_urdf
from uvms_pin.urdf_checks import link_masses


# -- the two AUVs ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["eca_a9", "lauv"])
def test_an_auv_is_a_vehicle_with_one_propeller_and_four_fins(name, request, rng):
    robot = request.getfixturevalue(name)
    assert robot.nv == 6 and len(robot.thrusters) == 1
    assert [fin.fin_id for fin in robot.fins] == [0, 1, 2, 3]
    assert [fin.link for fin in robot.fins] == [f"{name}/fin{i}" for i in range(4)]
    assert robot.model.frames[robot.end_effector_frame].name == f"{name}/base_link_frd"
    for _ in range(5):
        q, _ = random_state(robot, rng)
        assert np.linalg.eigvalsh(robot.mass_matrix(q)).min() > 0
    # free drift from rest: finite, and up or down as the net buoyancy says (NED: z grows sinking)
    result = uvms_pin.simulate(robot, None, robot.configuration([0, 0, 20, 0, 0, 0]), None, 5.0, progress=False)
    assert result.t[-1] == pytest.approx(5.0) and np.all(np.isfinite(result.zeta))
    heavy = sum(inertia.mass for inertia in robot.model.inertias) - robot.hydrodynamics.displaced_mass()
    assert heavy != 0 and np.sign(result.eta[-1, 2] - 20.0) == np.sign(heavy)


def test_eca_a9_fins_are_its_two_lines_fins(eca_a9):
    """eca_a9_snippets.xacro: TwoLines, cla 13.98, stall at 0.174533 rad, +-80 deg, tau = 0.1 s."""
    for fin in eca_a9.fins:
        assert fin.lift_drag == TwoLinesLiftDrag(0.04155, 1027.0, 0.0, 0.174533, 13.98, 0.0, 0.0, 0.0)
        assert fin.dynamics == FirstOrderDynamics(0.1)
        np.testing.assert_allclose(fin.angle_limits, np.radians([-80, 80]), rtol=1e-6)  # d2r = 0.01745329
    # fin 0 at xyz -0.70777 -0.07876 0.078586 (FLU base_link): in the FRD body, y and z change sign
    np.testing.assert_allclose(eca_a9.fins[0].position, [-0.70777, 0.07876, -0.078586], atol=1e-12)
    assert any(note.startswith("fin joints are fixed frames at angle 0") for note in eca_a9.notes)


def test_lauv_fins_and_thruster_are_lauvs(lauv):
    """snippets.xacro: Quadratic, K = rho A C / 2 = 0.5 * 1028 * 0.0064 * (3.0, 1.98); clampMin 3000 > -3000."""
    for fin in lauv.fins:
        assert fin.lift_drag == QuadraticLiftDrag(0.5 * 1028 * 0.0064 * 3.0, 0.5 * 1028 * 0.0064 * 1.98)
    (thruster,) = lauv.thrusters
    assert thruster.command_clamp == (-np.inf, np.inf) and thruster.thrust_limits == (-50.0, 50.0)


def test_eca_a9_impossible_inertia_loads_with_a_note(eca_a9):
    (note,) = [note for note in eca_a9.notes if "triangle inequality" in note]
    assert note.startswith("link 'eca_a9/base_link' <inertia> breaks the triangle inequality I1 + I2 >= I3")
    assert "(0.6 + 30 < 35 kg m^2)" in note


def test_an_impossible_inertia_warns_once_and_an_indefinite_one_is_refused():
    text = BOX.format(inertia='ixx="1" iyy="1" izz="3"', extra="")
    with pytest.warns(UserWarning) as record:
        robot = uvms_pin.load_string(text, source="box.urdf")
    said = [str(w.message) for w in record if "triangle inequality" in str(w.message)]
    assert said == ["box.urdf: " + robot.notes[0]] and "(1 + 1 < 3 kg m^2)" in said[0]
    with pytest.raises(errors.ParameterError, match=r"link 'base_link' <inertia> = .*not positive semi-definite"):
        uvms_pin.load_string(BOX.format(inertia='ixx="-1" iyy="1" izz="1"', extra=""), source="box.urdf")


# -- Gazebo's lumping of fixed joints --------------------------------------------------------
BOX = """<robot name="box"><uvms_pin frame_convention="frd"/>
  <link name="base_link"><inertial><mass value="100"/><inertia {inertia} ixy="0" ixz="0" iyz="0"/></inertial></link>
  {extra}
  <gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
    <fluid_density>1000</fluid_density>
    <link name="base_link"><volume>0.1</volume><hydrodynamic_model><type>fossen</type>
      <added_mass>10 0 0 0 0 0 0 20 0 0 0 0 0 0 20 0 0 0 0 0 0 1 0 0 0 0 0 0 2 0 0 0 0 0 0 2</added_mass>
    </hydrodynamic_model></link></plugin></gazebo>
</robot>"""

#: DAVE's layout: the block on a massless base link, the 3.4 t hull below it across a fixed joint.
LUMPED = """<robot name="lumped"><uvms_pin frame_convention="frd"/>
  <link name="base_link"/>
  <link name="hull"><inertial><origin xyz="0.1 0 0.2"/><mass value="3400"/>
    <inertia ixx="2000" iyy="3000" izz="3000" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="hull_joint" type="fixed"><parent link="base_link"/><child link="hull"/><origin xyz="0.5 0 0"/></joint>
  {extra}
  <gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
    <fluid_density>1028</fluid_density>
    <link name="base_link"><center_of_buoyancy>0.6 0 0.2</center_of_buoyancy><neutrally_buoyant>1</neutrally_buoyant>
      <hydrodynamic_model><type>fossen</type>
      <added_mass>300 0 0 0 0 0 0 800 0 0 0 0 0 0 800 0 0 0 0 0 0 200 0 0 0 0 0 0 400 0 0 0 0 0 0 400</added_mass>
      <linear_damping>-70 -100 -100 -30 -50 -50</linear_damping>
    </hydrodynamic_model></link></plugin></gazebo>
</robot>"""


def test_neutral_buoyancy_takes_the_mass_gazebo_lumps_into_the_link():
    """The hull's 3400 kg reach base_link across the fixed joint (sdformat parser_urdf.cc ReduceFixedJoints):
    V = 3400 / 1028, at the lumped centre of gravity (0.6, 0, 0.2); 5 s from rest it stays put."""
    robot = uvms_pin.load_string(LUMPED.format(extra=""), source="lumped.urdf")
    assert robot.hydrodynamics.bodies[0].volume == pytest.approx(3400 / 1028, rel=1e-15)
    q0 = robot.configuration([0, 0, 10, 0, 0, 0])
    result = uvms_pin.simulate(robot, None, q0, None, 5.0, progress=False)
    drift = np.linalg.norm(result.eta[:, :3] - result.eta[0, :3], axis=1).max()
    # weight and buoyancy cancel to round-off (3400 g vs 1028 V g, ~1e-11 N); the integrator's tolerance
    # (rtol 1e-6 on a state at rest) bounds the rest far below the 1 cm asked
    assert drift < 0.01


def test_a_preserved_fixed_joint_is_not_lumped_and_a_claimed_link_keeps_its_mass():
    for flag in ("preserveFixedJoint", "disableFixedJointLumping"):
        kept = f'<gazebo reference="hull_joint"><{flag}>yes</{flag}></gazebo>'
        for extra, base_mass in (("", 3400.0), (kept, 0.0)):
            root = parse_urdf(LUMPED.format(extra=extra), "lumped.urdf")
            assert lumped_masses(root, link_masses(root, "lumped.urdf")) == {"base_link": base_mass, "hull": 3400.0}
    # a hull with its own hydrodynamic entry keeps its mass for it: no kilogram is neutral twice
    root = parse_urdf(LUMPED.format(extra=""), "lumped.urdf")
    assert lumped_masses(root, link_masses(root, "lumped.urdf"), {"base_link", "hull"})["base_link"] == 0.0


# -- UUV Simulator's whole Fossen model --------------------------------------------------------
ADDED = np.array(
    [
        [10, 0, 0, 0, 1, 0],
        [0, 20, 0, -1, 0, 0],
        [0, 0, 30, 0, 0, 0],
        [0, -1, 0, 3, 0, 0],
        [1, 0, 0, 0, 4, 0],
        [0, 0, 0, 0, 0, 5],
    ],
    dtype=float,
)
LINEAR = np.array([-5, -10, -10, -2, -3, -3], dtype=float)
FORWARD = -np.diag([8.0, 162, 108, 13, 20, 32])
FORWARD[1, 5], FORWARD[2, 4], FORWARD[4, 2], FORWARD[5, 1] = 150, -100, 37, -34  # ECA A9's couplings
QUADRATIC = -np.diag([2.4, 80, 80, 0.0006, 9.1, 9.1])
QUADRATIC[1, 5], QUADRATIC[4, 2] = 0.3, 1.5  # LAUV's off-diagonal entries, which upstream drops
FACTORS = {
    "scaling_added_mass": 1.1,
    "offset_added_mass": 0.5,
    "scaling_damping": 0.8,
    "offset_linear_damping": -1.0,
    "offset_lin_forward_speed_damping": -0.5,
    "offset_nonlin_damping": -2.0,
    "scaling_volume": 0.9,
    "offset_volume": 0.01,
}


def fossen_vehicle(factors=FACTORS):
    def text(matrix):
        return " ".join(f"{v:.17g}" for v in np.ravel(matrix))

    tags = "".join(f"<{tag}>{value!r}</{tag}>" for tag, value in factors.items())
    block = (
        f"<added_mass>{text(ADDED)}</added_mass><linear_damping>{text(LINEAR)}</linear_damping>"
        f"<linear_damping_forward_speed>{text(FORWARD)}</linear_damping_forward_speed>"
        f"<quadratic_damping>{text(QUADRATIC)}</quadratic_damping>{tags}"
    )
    urdf = BOX.format(inertia='ixx="10" iyy="20" izz="20"', extra="").replace(
        f"<added_mass>{BOX.split('<added_mass>')[1].split('</added_mass>')[0]}</added_mass>", block
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the dropped entries and the forward speed's range: below
        return uvms_pin.load_string(urdf, source="fossen.urdf")


def upstream_damping(v: np.ndarray, f=FACTORS) -> np.ndarray:
    """HMFossen::ComputeDampingMatrix (lines 463-487) and the force -D v (line 406), as written there."""
    D = -(np.diag(LINEAR) + f["offset_linear_damping"] * np.eye(6)) - v[0] * (
        FORWARD + f["offset_lin_forward_speed_damping"] * np.eye(6)
    )
    for i in range(6):
        D[i, i] += -(QUADRATIC[i, i] + f["offset_nonlin_damping"]) * abs(v[i])
    D *= f["scaling_damping"]
    return -D @ v


def test_the_fossen_block_is_hmfossen_with_its_offsets_and_scalings(rng):
    robot = fossen_vehicle()
    (body,) = robot.hydrodynamics.bodies
    # GetAddedMass (lines 490-494) and BuoyantObject::GetVolume (lines 224-227)
    np.testing.assert_allclose(body.added_mass, 1.1 * (ADDED + 0.5 * np.eye(6)), rtol=1e-15)
    assert body.volume == pytest.approx(0.9 * (0.1 + 0.01), rel=1e-15)
    for _ in range(10):
        q, zeta = random_state(robot, rng, speed=2.0)
        damping = robot.evaluate(q, zeta).fluid_wrenches(np.zeros(6)).damping[0]
        # a native FRD vehicle: the body frame is the block's frame, so the twist is zeta; round-off only
        np.testing.assert_allclose(damping, upstream_damping(zeta), rtol=1e-12, atol=1e-12)


def test_a_negative_scaling_is_refused_as_setparam_refuses_it():
    with pytest.raises(errors.ParameterError, match=r"<scaling_damping> = -1.0: must be >= 0: .*SetParam"):
        fossen_vehicle({**FACTORS, "scaling_damping": -1.0})


def test_forward_speed_damping_dissipates_ahead_and_adds_energy_astern(eca_a9):
    """ECA A9 has D_L = 0 and a positive semi-definite D_F: dissipative exactly for u >= 0 (the note says so)."""
    (body,) = eca_a9.hydrodynamics.bodies
    assert body.dissipative_surge_speeds() == (0.0, np.inf)
    assert any("dissipates for relative surge speeds u in [0, inf] m/s" in note for note in eca_a9.notes)
    q = eca_a9.configuration([0, 0, 20, 0, 0, 0])
    for surge, sign in ((1.0, 1), (-1.0, -1)):
        zeta = np.array([surge, 0.2, -0.1, 0.05, 0.1, -0.1])
        parts = eca_a9.evaluate(q, zeta).fluid_wrenches(np.zeros(6))
        dissipated = -float(np.sum(parts.relative_twist * parts.damping))
        assert np.sign(dissipated) == sign


def test_dissipative_surge_speeds_of_a_diagonal_pair():
    """D_L = I, D_F = diag(2, -1, 0, ...): 1 + 2u >= 0 and 1 - u >= 0, so u in [-1/2, 1]."""
    body = HydrodynamicBody(
        "hull", np.zeros((6, 6)), np.eye(6), np.zeros(6), 0.0, np.zeros(3),
        forward_speed_damping=np.diag([2.0, -1.0, 0, 0, 0, 0]),
    )  # fmt: skip
    low, high = body.dissipative_surge_speeds()
    # the bisection's own step is 1e3 / 2^80 m/s; the semi-definiteness test allows eigenvalues down to
    # -1e-9 of the entries' scale (about 2), which moves each end by ~2e-9 / slope (1 or 2): 1e-8 m/s
    assert low == pytest.approx(-0.5, abs=1e-8) and high == pytest.approx(1.0, abs=1e-8)


# -- fins: lift and drag, and the effectiveness matrix ----------------------------------------
def upstream_lift_drag(model, vL: np.ndarray) -> np.ndarray:
    """LiftDragQuadratic::compute (lines 110-139) and LiftDragTwoLines::compute (197-267), transcribed."""
    angle = math.atan2(vL[1], vL[0])
    if angle > math.pi / 2:
        angle -= math.pi
    elif angle < -math.pi / 2:
        angle += math.pi
    u = math.sqrt(vL @ vL)
    if isinstance(model, QuadraticLiftDrag):
        drag = angle * angle * u * u * model.drag_constant
        lift = angle * u * u * model.lift_constant
    else:
        alpha = angle + model.a0
        while abs(alpha) > 0.5 * math.pi:
            alpha = alpha - math.pi if alpha > 0 else alpha + math.pi
        q = 0.5 * model.fluid_density * u * u
        if alpha > model.alpha_stall:
            cl = model.cla * model.alpha_stall + model.cla_stall * (alpha - model.alpha_stall)
            cd = model.cda * model.alpha_stall + model.cda_stall * (alpha - model.alpha_stall)
        elif alpha < -model.alpha_stall:
            cl = -model.cla * model.alpha_stall + model.cda_stall * (alpha + model.alpha_stall)
            cd = -model.cda * model.alpha_stall + model.cda_stall * (alpha + model.alpha_stall)
        else:
            cl, cd = model.cla * alpha, model.cda * alpha
        lift, drag = cl * q * model.area, cd * q * model.area
    lift_direction = -np.cross([0, 0, 1.0], vL)
    return lift * lift_direction / np.linalg.norm(lift_direction) - drag * vL / np.linalg.norm(vL)


def upstream_fin_force(fin, angle: float, nu: np.ndarray, current: np.ndarray) -> np.ndarray:
    """FinPlugin::OnUpdate (lines 158-177): the link's velocity less the current, in the lift-drag plane."""
    R = fin.rotation @ Rotation.from_rotvec(angle * fin.axis).as_matrix()
    velocity = nu[:3] + np.cross(nu[3:], fin.position) - current
    normal = R @ [0, 0, 1.0]
    in_plane = np.cross(normal, np.cross(velocity, normal))
    return upstream_lift_drag(fin.lift_drag, R.T @ in_plane)


def cruise(rng, surge=1.5):
    """A twist at cruise speed, with a little of every other component, and a current in the body frame."""
    return np.r_[surge, rng.normal(scale=0.2, size=2), rng.normal(scale=0.2, size=3)], rng.normal(scale=0.2, size=3)


@pytest.mark.parametrize("name", ["eca_a9", "lauv"])
def test_a_fins_lift_and_drag_are_the_upstream_formula(name, request, rng):
    robot = request.getfixturevalue(name)
    for _ in range(20):
        nu, current = cruise(rng)
        for fin in robot.fins:
            angle = rng.uniform(*fin.angle_limits)
            velocity = fin.velocity_through_water(nu, current)
            expected = upstream_fin_force(fin, angle, nu, current)
            # two transcriptions of one formula: round-off of a few products of O(10 N)
            np.testing.assert_allclose(fin.force(angle, velocity), expected, rtol=1e-12, atol=1e-12)
            R = fin.rotation @ Rotation.from_rotvec(angle * fin.axis).as_matrix()
            np.testing.assert_allclose(fin.wrench(angle, velocity)[:3], R @ expected, rtol=1e-12, atol=1e-12)


def test_lift_and_drag_by_hand():
    """Quadratic at 2 m/s, 0.2 m/s across: angle atan(0.1), L = K_L angle u^2, D = K_D angle^2 u^2."""
    model = QuadraticLiftDrag(9.8688, 6.513408)
    angle, u2 = math.atan(0.1), 4.04
    lift, drag = 9.8688 * angle * u2, 6.513408 * angle**2 * u2
    # e_lift = -(z x w)/|w| = (0.2, -2)/|w|, e_drag = -w/|w|
    expected = (lift * np.array([0.2, -2.0, 0]) - drag * np.array([2.0, 0.2, 0])) / math.sqrt(u2)
    np.testing.assert_allclose(model.force([2.0, 0.2, 0.0]), expected, rtol=1e-14)
    # the flow from behind folds the angle by a half turn; at rest there is no force
    np.testing.assert_allclose(model.force([-2.0, -0.2, 0.0]), -expected, rtol=1e-14)
    np.testing.assert_array_equal(model.force(np.zeros(3)), np.zeros(3))
    # TwoLines past stall keeps the slope cla_stall: ECA's fin stalls at 10 deg with cla_stall 0
    fin = TwoLinesLiftDrag(0.04155, 1027.0, 0.0, 0.174533, 13.98, 0.0, 0.0, 0.0)
    w = np.array([math.cos(0.5), math.sin(0.5), 0.0])  # 0.5 rad: stalled
    np.testing.assert_allclose(
        fin.force(w),
        13.98 * 0.174533 * 0.5 * 1027.0 * 0.04155 * np.array([math.sin(0.5), -math.cos(0.5), 0]),
        rtol=1e-14,
    )


@pytest.mark.parametrize("name", ["eca_a9", "lauv"])
def test_the_fin_effectiveness_is_the_derivative_of_the_fin_wrenches(name, request, rng):
    robot = request.getfixturevalue(name)
    fins = robot.fins
    h = 1e-6
    checked = 0
    while checked < 10:
        nu, current = cruise(rng)
        angles = rng.uniform(-0.1, 0.1, len(fins))
        # keep off TwoLines' stall kinks (|alpha| = alpha_stall), where the derivative jumps
        alphas = [fin.angle_of_attack(a, fin.velocity_through_water(nu, current)) for fin, a in zip(fins, angles)]
        if any(abs(abs(alpha) - 0.174533) < 1e-3 for alpha in alphas):
            continue
        B = fin_effectiveness(fins, angles, nu, current)
        finite = np.column_stack(
            [
                (fin_wrenches(fins, angles + h * e, nu, current) - fin_wrenches(fins, angles - h * e, nu, current))
                @ e
                / (2 * h)
                for e in np.eye(len(fins))
            ]
        )
        # central difference: truncation |F'''| h^2 ~ 1e-10 N, round-off eps |F| / h ~ 1e-9 N for |F| ~ 10 N
        np.testing.assert_allclose(B, finite, rtol=1e-6, atol=1e-7)
        checked += 1


def test_a_fin_cannot_push_at_rest_and_sees_the_current_as_relative_flow(eca_a9, rng):
    fins = eca_a9.fins
    angles = rng.uniform(-0.5, 0.5, 4)
    np.testing.assert_array_equal(fin_effectiveness(fins, angles, np.zeros(6)), np.zeros((6, 4)))
    nu, current = cruise(rng)
    moving_water = fin_wrenches(fins, angles, nu, current)
    # the same flow reached two ways: round-off of forces up to ~100 N
    still = fin_wrenches(fins, angles, nu - np.r_[current, 0, 0, 0])
    np.testing.assert_allclose(moving_water, still, rtol=1e-13, atol=1e-12)


def test_several_single_joint_tips_and_no_arm_give_the_vehicle():
    flaps = "".join(
        f'<link name="flap{i}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" '
        f'iyz="0"/></inertial></link><joint name="flap{i}_joint" type="continuous"><parent link="base_link"/>'
        f'<child link="flap{i}"/><origin xyz="-1 0 {i}"/></joint>'
        for i in range(2)
    )
    robot = uvms_pin.load_string(BOX.format(inertia='ixx="10" iyy="20" izz="20"', extra=flaps), source="flaps.urdf")
    assert robot.nv == 8 and robot.model.frames[robot.end_effector_frame].name == "base_link"
    assert robot.notes[-1].startswith("the moving joints (flap0_joint, flap1_joint) are each a chain of one joint")
    # a chosen end effector is taken as it is, with no note
    chosen = uvms_pin.load_string(BOX.format(inertia='ixx="10" iyy="20" izz="20"', extra=flaps), end_effector="flap1")
    assert chosen.model.frames[chosen.end_effector_frame].name == "flap1"
    assert not any("chain of one joint" in note for note in chosen.notes)


def test_info_lists_the_fins(eca_a9, tmp_path, capsys):
    path = tmp_path / "eca_a9.urdf"
    path.write_text(eca_a9.description["urdf"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        assert uvms_pin.cli.main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "  fins: 4: 0 'eca_a9/fin0' (TwoLines, [-80, 80] deg), 1 'eca_a9/fin1'" in out


def test_a_fins_angle_follows_its_limited_command_as_a_first_order_lag(eca_a9):
    """FinPlugin.cc limits the command to the joint's limits (lines 150-152), then Dynamics.cc's first order."""
    fin = eca_a9.fins[0]
    upper = fin.angle_limits[1]
    assert fin.state_size == 1
    commands, states = np.array([0.3, 2.0, -2.0]), np.array([0.1, 0.0, 0.0])
    np.testing.assert_allclose(fin.dynamics_input(commands), [0.3, upper, -upper], rtol=1e-15)
    angle, rate = fin.response(states, commands)
    np.testing.assert_array_equal(angle, states)
    np.testing.assert_allclose(rate, (np.array([0.3, upper, -upper]) - states) / 0.1, rtol=1e-14)
    np.testing.assert_array_equal(fin.state_rate(states, commands), rate)
    np.testing.assert_allclose(fin.command_for([0.2, 3.0]), [0.2, upper], rtol=1e-15)


def test_the_compiled_fluid_kernel_holds_to_its_twin_with_forward_speed_damping(eca_a9, rng):
    """tests/test_kernels.py holds the kernel to its twin on the bundled models, which have no D_F."""
    from reference import fluid_terms_reference

    from uvms_pin.kernels.fluid import fluid_terms

    fluid = eca_a9.hydrodynamics.kernel
    assert np.any(fluid.body_forward_damping)
    J = np.eye(6)  # one body on the free-flyer: its LOCAL Jacobian in the body frame
    for _ in range(10):
        zeta, zeta_dot = rng.normal(size=(2, 6))
        outputs = []
        for kernel in (fluid_terms, fluid_terms_reference):
            mass, force = np.zeros((6, 6)), np.zeros(6)
            kernel((J,), (np.zeros((6, 6)),), zeta, zeta_dot, fluid, None, mass, force)
            outputs.append((mass, force))
        # the same sums in another order: round-off of entries up to ~1e3
        np.testing.assert_allclose(outputs[0][1], outputs[1][1], rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(outputs[0][0], outputs[1][0], rtol=1e-14, atol=1e-12)


def test_the_description_rebuilds_the_same_auv(eca_a9):
    again = uvms_pin.load_description(eca_a9.description)
    assert again.notes == eca_a9.notes and [fin.name for fin in again.fins] == [fin.name for fin in eca_a9.fins]
    (body,), (rebuilt,) = eca_a9.hydrodynamics.bodies, again.hydrodynamics.bodies
    np.testing.assert_array_equal(rebuilt.forward_speed_damping, body.forward_speed_damping)
    # a body written before D_F was read (no such key) rebuilds with D_F = 0; one written now keeps it
    data = body.to_dict()
    np.testing.assert_array_equal(HydrodynamicBody.from_dict(data).forward_speed_damping, body.forward_speed_damping)
    del data["forward_speed_damping"]
    assert not np.any(HydrodynamicBody.from_dict(data).forward_speed_damping)
    perturbed = eca_a9.perturbed(damping=2.0)
    np.testing.assert_array_equal(
        perturbed.hydrodynamics.bodies[0].forward_speed_damping, 2.0 * body.forward_speed_damping
    )
    assert len(perturbed.fins) == 4


# -- fin blocks: what is read, what is refused --------------------------------------------------
FIN_LINK = (
    '<link name="fin0"><inertial><mass value="0.0001"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'
    '</inertial></link><joint name="fin0_joint" type="revolute"><parent link="base_link"/><child link="fin0"/>'
    '<origin xyz="-1 0 0.1"/><axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="0" velocity="0"/></joint>'
)
QUADRATIC_FIN = (
    '<gazebo><plugin name="fin0_model" filename="libuuv_fin_ros_plugin.so"><dynamics><type>FirstOrder</type>'
    "<timeConstant>0.1</timeConstant></dynamics><liftdrag><type>Quadratic</type><lift_constant>7.2</lift_constant>"
    "<drag_constant>6.3</drag_constant></liftdrag><fin_id>0</fin_id><link_name>fin0</link_name>"
    "<joint_name>fin0_joint</joint_name></plugin></gazebo>"
)


def fin_vehicle(fin_link=FIN_LINK, plugin=QUADRATIC_FIN):
    return uvms_pin.load_string(BOX.format(inertia='ixx="10" iyy="20" izz="20"', extra=fin_link + plugin), "fin.urdf")


def test_a_fin_block_is_a_fin_and_its_joint_a_fixed_frame():
    robot = fin_vehicle()
    (fin,) = robot.fins
    assert robot.nv == 6 and fin.name == "fin0_model" and fin.angle_limits == (-0.5, 0.5)
    np.testing.assert_array_equal(fin.position, [-1, 0, 0.1])
    assert fin.lift_drag == QuadraticLiftDrag(7.2, 6.3) and fin.dynamics == FirstOrderDynamics(0.1)


@pytest.mark.parametrize(
    ("old", "new", "error", "message"),
    [
        ("<link_name>fin0<", "<link_name>fin9<", errors.UnknownLinkError, r"'fin0_model' <link_name> = 'fin9'"),
        ('"fin0_joint" type="revolute"', '"fin0_joint" type="prismatic"', errors.DescriptionError,
         r"<joint_name> = 'fin0_joint': is a prismatic joint; a fin turns on a revolute or continuous joint"),
        ("<type>Quadratic<", "<type>Cubic<", errors.ParameterError, r"<liftdrag> <type> = 'Cubic': must be one of"),
        ("<lift_constant>7.2</lift_constant>", "", errors.ParameterError, r"<liftdrag> <lift_constant>: is required"),
        ("<fin_id>0<", "<fin_id>-1<", errors.ParameterError, r"<fin_id> = -1: must be >= 0"),
        ("<fin_id>0</fin_id>", "<fin_id>0</fin_id><finID>0</finID>", errors.UnknownTagError, r"tag = '<finID>'"),
    ],
)  # fmt: skip
def test_a_bad_fin_block_is_refused_naming_the_rule(old, new, error, message):
    with pytest.raises(error, match=message):
        fin_vehicle(FIN_LINK.replace(old, new), QUADRATIC_FIN.replace(old, new))


def test_two_fins_may_not_share_an_id():
    second = FIN_LINK.replace("fin0", "fin1")
    plugin = QUADRATIC_FIN + QUADRATIC_FIN.replace("fin0", "fin1")
    with pytest.raises(errors.DescriptionError, match=r"fin plugin <fin_id> = 0: is given to two fins"):
        fin_vehicle(FIN_LINK + second, plugin)


def test_two_lines_quirks_are_followed_with_a_warning():
    two_lines = QUADRATIC_FIN.replace(
        "<type>Quadratic</type><lift_constant>7.2</lift_constant><drag_constant>6.3</drag_constant>",
        "<type>TwoLines</type><area>0.04</area><fluid_density>1028</fluid_density><a0>0</a0>"
        "<alpha_stall>0.2</alpha_stall><cla>3</cla><cla_stall>-1</cla_stall><cda>0.5</cda><cda_stall></cda_stall>",
    )
    with pytest.warns(UserWarning) as record:
        (fin,) = fin_vehicle(plugin=two_lines).fins
    said = " ".join(str(w.message) for w in record)
    assert "<cda_stall> is empty: read as 0" in said and "cda * alpha is odd in alpha" in said
    assert "below -alpha_stall UUV Simulator's lift uses cda_stall" in said
    # below -alpha_stall the lift's slope is cda_stall (0 here), as LiftDragModel.cc line 249 writes it
    lift_below = fin.lift_drag.coefficients(-0.5)[0]
    assert lift_below == pytest.approx(-3 * 0.2 + 0.0 * (-0.5 + 0.2))


def test_the_effectiveness_holds_for_a_fin_turning_about_a_tilted_axis(lauv, rng):
    """Every snippet turns its fins about their own z axis; the derivative also holds off it (P (w x a) != w x a)."""
    from dataclasses import replace

    fin = replace(lauv.fins[1], axis=np.array([0.0, 0.6, 0.8]))
    h = 1e-6
    for _ in range(10):
        nu, current = cruise(rng)
        angle = rng.uniform(-0.5, 0.5)
        w = fin.velocity_through_water(nu, current)
        finite = (fin.wrench(angle + h, w) - fin.wrench(angle - h, w)) / (2 * h)
        # as in the test above: truncation ~1e-10, round-off ~1e-9 of forces ~10 N
        np.testing.assert_allclose(fin.wrench_rate(angle, w), finite, rtol=1e-6, atol=1e-7)
