"""Fins as actuators in the closed loop: their angles in the state, their force in the plant, their allocation.

The AUVs are UUV Simulator's ECA A9 (TwoLines fins, cda = 0) and LAUV
(Quadratic fins), fetched under tests/data/ (tests/test_auv_descriptions.py
holds each fin's lift and drag to the upstream formula, transcribed). Here
the fins' place in the run is checked: the first-order angle against its
closed form, the plant's force against the fins' wrenches summed by hand in
a current evaluated at each fin's own frame, the allocation's effectiveness
matrix against finite differences of the whole actuation path, and the
power the fins exchange with the vehicle against its closed form.
"""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin
import pytest

import uvms_pin
from uvms_pin import errors
from uvms_pin.actuation import ALLOCATORS, Actuation, fin_wrenches
from uvms_pin.controller import as_controller
from uvms_pin.currents import Profile
from uvms_pin.simulation import ClosedLoop, Plant, SimulationResult, sample_bytes


def cruising(robot, rng, surge=1.5):
    """A configuration at 20 m depth with a small random attitude, and a twist at cruise speed."""
    q = robot.configuration(np.r_[rng.uniform(-5, 5, 2), 20.0, rng.uniform(-0.3, 0.3, 3)])
    return q, np.r_[surge, rng.normal(scale=0.2, size=5)]


#: A current that changes with depth (0.4 m/s north at 15 m, 0.1 m/s east at 25 m): each fin sees its own.
SHEAR = Profile([15.0, 25.0], [[0.4, 0.0, 0.0], [0.0, 0.1, 0.05]])


class FinCommander:
    """Drives the actuators itself: a held thruster command and held fin commands (rad)."""

    drives_actuators = True

    def __init__(self, thruster_commands, fin_commands):
        self.commands = np.r_[thruster_commands, fin_commands]

    def torque(self, terms):  # pragma: no cover - not called: the commands go to the actuators
        raise AssertionError

    def actuator_commands(self, terms):
        return self.commands, np.zeros(0)


# -- the angles join the state ----------------------------------------------------------------
def test_the_fin_angles_follow_their_limited_commands_in_the_state(eca_a9):
    """FinPlugin.cc: the command limited to the joint (+-80 deg), then the first-order lag of tau = 0.1 s:
    delta(t) = c (1 - exp(-t / tau)) from 0."""
    actuation = Actuation(eca_a9)
    assert (actuation.rotor_size, actuation.state_size) == (1, 5)
    commands = np.array([0.3, 2.0, -2.0, -0.05])  # two beyond the limits
    limited = np.clip(commands, *eca_a9.fins[0].angle_limits)
    q0 = eca_a9.configuration([0, 0, 20, 0, 0, 0])
    result = uvms_pin.simulate(
        eca_a9, FinCommander([0.0], commands), q0, None, 0.5, actuation=actuation, rtol=1e-9, atol=1e-12,
        sample_rate=50, progress=False,
    )  # fmt: skip
    expected = limited * (1 - np.exp(-result.t[:, None] / 0.1))
    # rtol 1e-9 on angles of O(1 rad): the integration's error stays well below 1e-7 rad
    np.testing.assert_allclose(result.actuators["fin angles"], expected, atol=1e-7)
    np.testing.assert_array_equal(result.actuators["fin commands"], np.tile(commands, (result.t.size, 1)))
    assert result.actuators["rotors"].shape == (result.t.size, 1)
    assert result.actuators["saturated"].all()  # two fin commands at or beyond their limits
    assert result.metadata["actuation"]["fins"] == [fin.name for fin in eca_a9.fins]


def test_the_fins_lift_and_drag_reach_the_plant_in_the_current_at_each_fin(lauv, rng):
    """The right-hand side's acceleration is the plant's under ``B f + sum_i [F_i; r_i x F_i]``, each fin's
    flow its own: the twist at its frame (from Pinocchio's frame placement) less the current there."""
    plant = Plant.checked(lauv, SHEAR, "pseudo_inverse_clipping")
    controller = as_controller(FinCommander([40.0], [0.1, -0.2, 0.05, 0.3]), lauv.nv)
    data = lauv.model.createData()
    for _ in range(5):
        q, zeta = cruising(lauv, rng)
        loop = ClosedLoop(plant, controller, q)
        actuators = np.r_[rng.uniform(0, 100, 1), rng.uniform(-0.4, 0.4, 4)]  # rotor speed (rad/s), fin angles
        y = np.r_[np.zeros(lauv.nv), zeta, actuators]
        zeta_dot = loop.rhs(0.0, y)[lauv.nv : 2 * lauv.nv]
        pin.framesForwardKinematics(lauv.model, data, q)
        body = pin.XYZQUATToSE3(q[:7])
        wrench = lauv.thruster_matrix() @ lauv.thrusters[0].thrust(actuators[:1], [40.0])
        for fin, angle in zip(lauv.fins, actuators[1:]):
            frame = data.oMf[lauv.model.getFrameId(fin.link)]
            r = body.actInv(frame).translation  # the fin's origin in the body frame
            water = body.rotation.T @ SHEAR.velocity(0.0, frame.translation)
            w = zeta[:3] + np.cross(zeta[3:6], r) - water
            force = fin.frame_rotation(angle) @ fin.force(angle, w)
            wrench = wrench + np.r_[force, np.cross(r, force)]
        expected = lauv.forward_dynamics(q, zeta, wrench, current=SHEAR)
        # two evaluations of one acceleration, their forces summed in another order: round-off of O(10) terms
        np.testing.assert_allclose(zeta_dot, expected, rtol=1e-10, atol=1e-10)


class Steady:
    """Asks for one body wrench throughout (N, N m): the allocation shares it over the propeller and the fins."""

    def __init__(self, wrench):
        self.wrench = np.asarray(wrench, dtype=float)

    def torque(self, terms):
        return self.wrench


def test_a_run_records_each_fins_command_angle_and_force_and_reads_them_back(lauv, rng, tmp_path):
    q0, zeta0 = cruising(lauv, rng)
    result = uvms_pin.simulate(
        lauv, Steady([20.0, 0, 5.0, 0, 1.0, 0.5]), q0, zeta0, 2.0, actuation="bounded_least_squares",
        current=SHEAR, sample_rate=10, progress=False,
    )  # fmt: skip
    actuation, actuators = Actuation(lauv), result.actuators
    assert actuators["fin forces"].shape == (result.t.size, 4, 3)
    for k in range(result.t.size):
        terms = lauv.evaluate(result.q[k], result.zeta[k], t=result.t[k], current=SHEAR)
        nu, water = actuation.fin_flow(terms)
        forces = [
            fin.frame_rotation(a) @ fin.force(a, fin.velocity_through_water(nu, w))
            for fin, a, w in zip(lauv.fins, actuators["fin angles"][k], water)
        ]
        # the same products in the same order: equal to round-off
        np.testing.assert_allclose(actuators["fin forces"][k], forces, rtol=1e-12, atol=1e-12)
        wrench = lauv.thruster_matrix() @ actuators["thrusts"][k] + sum(
            np.r_[f, np.cross(fin.position, f)] for fin, f in zip(lauv.fins, forces)
        )
        np.testing.assert_allclose(result.tau[k], wrench, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(actuators["unrealised"], actuators["tau requested"] - result.tau, atol=1e-12)
    loaded = SimulationResult.load(result.save(tmp_path / "lauv.npz"))
    assert loaded.actuators.keys() == actuators.keys()
    for name, values in actuators.items():
        np.testing.assert_array_equal(loaded.actuators[name], values)


def test_fins_need_their_flow_and_a_direct_controller_commands_them_too(eca_a9):
    actuation = Actuation(eca_a9)
    with pytest.raises(errors.StateError, match=r"Actuation.command: state: is needed: a fin's effectiveness"):
        actuation.command(np.zeros(6))
    with pytest.raises(errors.StateError, match=r"Actuation.respond: flow: is needed"):
        actuation.respond(np.zeros(5), [0.0], [], [0.0] * 4)
    q0 = eca_a9.configuration([0, 0, 20, 0, 0, 0])
    with pytest.raises(
        errors.SimulationError, match=r"Actuation.split_commands: commands = .*has 1 values, expected 5"
    ):
        uvms_pin.simulate(eca_a9, FinCommander([1.0], []), q0, None, 1.0, actuation=actuation, progress=False)


# -- allocation over thrusters and fins -----------------------------------------------------------
#: TwoLines' stall angle on the ECA A9 (rad): its lift's slope jumps there, and so would a finite difference.
ECA_STALL = 0.174533


def off_the_stall(actuation, angles, flow) -> bool:
    nu, water = flow
    alphas = [
        fin.angle_of_attack(a, fin.velocity_through_water(nu, w)) for fin, a, w in zip(actuation.fins, angles, water)
    ]
    return all(abs(abs(alpha) - ECA_STALL) > 1e-3 for alpha in alphas)


@pytest.mark.parametrize("name", ["eca_a9", "lauv"])
def test_the_effectiveness_is_the_derivative_of_the_actuators_wrench(name, request, rng):
    """B(q, zeta)'s fin columns against central differences of the whole path (respond's tau) in the fin angles,
    in a current evaluated at each fin; its thruster column is the thruster matrix."""
    robot = request.getfixturevalue(name)
    actuation, h, checked = Actuation(robot), 1e-6, 0
    while checked < 5:
        q, zeta = cruising(robot, rng)
        flow = actuation.fin_flow(robot.evaluate(q, zeta, current=SHEAR))
        state = np.r_[rng.uniform(0, 50, 1), rng.uniform(-0.15, 0.15, 4)]
        if not off_the_stall(actuation, state[1:], flow):
            continue
        B = actuation.effectiveness(state[1:], flow)
        assert B.shape == (6, 5)
        np.testing.assert_array_equal(B[:, 0], robot.thruster_matrix()[:, 0])

        def wrench(s, flow=flow):
            return actuation.respond(s, [0.0], [], s[1:], flow).tau

        steps = h * np.eye(5)[1:]
        finite = np.column_stack([(wrench(state + e) - wrench(state - e)) / (2 * h) for e in steps])
        # truncation |W'''| h^2 ~ 1e-10 N; round-off eps |W| / h ~ 1e-9 N for |W| ~ 10 N
        np.testing.assert_allclose(B[:, 1:], finite, rtol=1e-6, atol=1e-7)
        checked += 1


@pytest.mark.parametrize("name", ["eca_a9", "lauv"])
@pytest.mark.parametrize("allocator", sorted(ALLOCATORS))
def test_an_auv_at_rest_cannot_push_sideways(name, allocator, request, rng):
    """At rest no fin can push (B's fin columns are 0): the propeller realises the request's part along its
    column c, ``(c c^T / c^T c) tau``, and the rest, the lateral part, is the unrealised wrench."""
    robot = request.getfixturevalue(name)
    actuation = Actuation(robot, allocator)
    q = robot.configuration([0, 0, 20, 0, 0, 0])
    flow = actuation.fin_flow(robot.evaluate(q, np.zeros(6), current=None))
    state = np.r_[0.0, rng.uniform(-0.5, 0.5, 4)]
    np.testing.assert_array_equal(actuation.effectiveness(state[1:], flow)[:, 1:], np.zeros((6, 4)))
    c = robot.thruster_matrix()[:, 0]
    for _ in range(5):
        tau = rng.normal(scale=20.0, size=6)  # |F_x| well within LAUV's 50 N
        command = actuation.command(tau, state, flow)
        lateral = tau - c * (c @ tau) / (c @ c)
        # one projection, computed two ways (a pseudo-inverse, or ProxQP's 1e-10 on a scale of 1 to 50 N)
        np.testing.assert_allclose(command.unrealised, lateral, rtol=1e-9, atol=1e-8)
        np.testing.assert_allclose(command.thrusts, [(c @ tau) / (c @ c)], rtol=1e-9, atol=1e-8)


def test_the_realised_wrench_is_the_allocation_to_second_order(lauv, rng):
    """At cruise the allocation is linear in the fin angles about their current values: the wrench it
    predicts and the one the fins give at the allocated angles part as the angles' change squared."""
    actuation = Actuation(lauv, "pseudo_inverse_clipping")
    for _ in range(3):
        q, zeta = cruising(lauv, rng, surge=2.0)
        flow = actuation.fin_flow(lauv.evaluate(q, zeta, current=SHEAR))
        state = np.r_[30.0, rng.uniform(-0.1, 0.1, 4)]
        now = actuation.respond(state, [actuation.thrusters[0].command_for(0.0)], [], state[1:], flow).tau
        B = actuation.effectiveness(state[1:], flow)
        direction = B @ np.r_[rng.normal(scale=5.0), rng.normal(scale=0.1, size=4)]
        gaps = []
        for scale in (0.2, 0.1, 0.05):
            command = actuation.command(now + scale * direction, state, flow)
            at = actuation.steady_state(command.commands, command.fin_commands)
            reached = actuation.respond(at, command.commands, [], command.fin_commands, flow).tau
            np.testing.assert_allclose(command.unrealised, now + scale * direction - command.tau, atol=1e-12)
            gaps.append(np.linalg.norm(reached - command.tau))
        # second order: halving the change quarters the gap (a first-order error would halve it)
        assert 3.5 < gaps[0] / gaps[1] < 4.5 and 3.5 < gaps[1] / gaps[2] < 4.5


@pytest.mark.parametrize("name", ["eca_a9", "lauv"])
def test_the_fins_power_is_their_drag_on_the_flow(name, request, rng):
    """In still water the fins' wrench does ``zeta . W = sum_i F_i . w_i`` of work on the vehicle: lift is
    normal to the flow, so only drag works, ``-sum_i D_i u_i``. ECA A9's TwoLines drag is 0 (cda = cda_stall
    = 0): its fins do no work. LAUV's Quadratic drag is ``K_D alpha^2 u^2``."""
    robot = request.getfixturevalue(name)
    actuation = Actuation(robot)
    for _ in range(10):
        q, zeta = cruising(robot, rng)
        flow = actuation.fin_flow(robot.evaluate(q, zeta))
        angles = rng.uniform(-0.6, 0.6, 4)
        power = zeta[:6] @ actuation.respond(np.r_[0.0, angles], [0.0], [], angles, flow).tau
        expected = 0.0
        for fin, angle in zip(robot.fins, angles):
            w = zeta[:3] + np.cross(zeta[3:6], fin.position)
            local = (fin.rotation @ pin.exp3(angle * fin.axis)).T @ w
            u, alpha = np.hypot(local[0], local[1]), np.arctan(local[1] / local[0])  # atan2 folded to +-pi/2
            if name == "lauv":
                expected -= fin.lift_drag.drag_constant * alpha**2 * u**3
        # sums of products of forces ~10 N and speeds ~1.5 m/s: round-off ~1e-13 W
        assert power == pytest.approx(expected, rel=1e-10, abs=1e-11)


def test_the_memory_estimate_counts_each_fins_series(lauv, rng, monkeypatch):
    """``sample_bytes`` grows with the fins by what a result keeps of them per sample (their command,
    angle and force), and a run asks the memory check for its fins."""
    q0, zeta0 = cruising(lauv, rng)
    asked = {}
    checking = sys.modules["uvms_pin.simulation.simulate"]  # the module, which its function's name shadows
    monkeypatch.setattr(checking, "check_memory", lambda *args: asked.setdefault("args", args))
    result = uvms_pin.simulate(
        lauv, Steady([20.0, 0, 5.0, 0, 1.0, 0.5]), q0, zeta0, 0.4, actuation="pseudo_inverse_clipping",
        sample_rate=10, progress=False,
    )  # fmt: skip
    assert asked["args"][-1] == len(lauv.fins)
    held = sum(result.actuators[name].nbytes for name in ("fin commands", "fin angles", "fin forces"))
    estimate = sample_bytes(lauv, 0.4, 10, fins=4) - sample_bytes(lauv, 0.4, 10, fins=0)
    assert estimate == pytest.approx(held, rel=1e-12)  # 5 doubles per fin and sample, counted exactly


class Capped(Steady):
    """:class:`Steady`, refusing to be asked more than ``cap`` times: a run that crawls fails, not hangs."""

    def __init__(self, wrench, cap):
        super().__init__(wrench)
        self.cap, self.calls = cap, 0

    def torque(self, terms):
        self.calls += 1
        if self.calls > self.cap:
            raise RuntimeError(f"more than {self.cap} right-hand sides")
        return self.wrench


def test_a_saturating_request_keeps_the_bounded_allocation_smooth(lauv):
    """A surge request beyond the propeller's 50 N, at cruise: what the propeller cannot give must not steer
    the fins. Allocated against it, the fins traded their heave and pitch for a few newtons of drag, and their
    allocation hinged on the drag's curvature times the surge left over: with 950 N of it the closed loop's
    fin modes went to -4.5e4 /s, and DOP853 took 4.6 million right-hand sides per simulated second. The fins
    are allocated the part of the request off the thrusters' columns: two requests that differ only in
    surge beyond the propeller's limit give one run."""
    q0 = lauv.configuration([0, 0, 20, 0, 0, 0])
    # 935 right-hand sides with the fix; 20,000 is far below what the stiff loop takes (4.6e6)
    runs = [
        uvms_pin.simulate(
            lauv,
            Capped([surge, -20, -80, 0, -30, 8], cap=20_000),
            q0,
            np.r_[1.2, 0, 0, 0, 0, 0],
            1.0,
            actuation="bounded_least_squares",
            sample_rate=10,
            progress=False,
        )
        for surge in (1000.0, 60.0)
    ]
    assert runs[0].actuators["saturated"].all()
    # the same allocations but for ProxQP's tolerance (1e-10 on thrusts of 50 N), through one integration
    np.testing.assert_allclose(runs[0].actuators["fin angles"], runs[1].actuators["fin angles"], atol=1e-7)
    np.testing.assert_allclose(runs[0].zeta, runs[1].zeta, atol=1e-7)


@pytest.mark.parametrize("allocator", ["bounded_least_squares", "pseudo_inverse_clipping"])
def test_the_fins_are_allocated_what_the_thrusters_do_not_span(lauv, allocator, rng):
    """LAUV's propeller spans surge alone: a request's surge, within the propeller's range or beyond it,
    moves the thrust and leaves the fins' allocated angles as they are. (The direction-preserving scaling
    scales every actuator by one factor, the fins with a saturated propeller, by its definition.)"""
    actuation = Actuation(lauv, allocator)
    for _ in range(3):
        q, zeta = cruising(lauv, rng)
        flow = actuation.fin_flow(lauv.evaluate(q, zeta, current=SHEAR))
        state = np.r_[30.0, rng.uniform(-0.2, 0.2, 4)]
        tau = np.r_[0.0, rng.normal(scale=5.0, size=5)]
        angles = [
            actuation.command(tau + np.r_[surge, 0, 0, 0, 0, 0], state, flow).fin_angles for surge in (0, 30, 900)
        ]
        # one solve per request, the fins' part decoupled from surge: equal but for ProxQP's 1e-10 (scaled)
        np.testing.assert_allclose(angles[1], angles[0], atol=1e-8)
        np.testing.assert_allclose(angles[2], angles[0], atol=1e-8)


@pytest.mark.parametrize("allocator", sorted(ALLOCATORS))
def test_the_allocated_angles_stay_below_stall_and_are_continuous_in_the_request(eca_a9, allocator):
    """ECA A9's TwoLines fins stall at 10 deg (cla_stall = 0: no more lift beyond). A growing request of the
    tail's heave and pitch pair (``M_y = -x_f F_z``) at 1.5 m/s moves the fins' angles continuously up to the
    stall angle of attack and holds them there; the moment the fins give at the allocated angles (the lift
    model, not its linearisation) rises with the request and never past what the fins give at stall."""
    actuation = Actuation(eca_a9, allocator)
    q = eca_a9.configuration([0, 0, 20, 0, 0, 0])
    flow = actuation.fin_flow(eca_a9.evaluate(q, np.r_[1.5, 0, 0, 0, 0, 0]))
    state = np.r_[0.0, np.zeros(4)]
    tail = eca_a9.fins[0].position[0]
    heaves = np.linspace(0.0, 600.0, 1201)  # N: beyond the 325 N the four fins give at stall at this speed
    angles, moments = [], []
    for heave in heaves:
        command = actuation.command(np.r_[0, 0, heave, 0, -tail * heave, 0], state, flow)
        angles.append(command.fin_angles)
        moments.append(fin_wrenches(eca_a9.fins, command.fin_angles, *flow).sum(axis=1)[4])
    angles, moments = np.array(angles), np.array(moments)
    nu = flow[0]
    alphas = np.array(
        [[fin.angle_of_attack(a, fin.velocity_through_water(nu)) for fin, a in zip(eca_a9.fins, row)] for row in angles]
    )
    assert np.abs(alphas).max() <= ECA_STALL + 1e-12  # the stall bound, to round-off
    assert np.isclose(np.abs(alphas).max(), ECA_STALL)  # and reached: the request is beyond it
    # continuous: no step between neighbouring requests beyond the first ones' slope (a linear allocation)
    steps = np.abs(np.diff(angles, axis=0)).max(axis=1)
    assert steps.max() <= 1.01 * steps[0]
    assert np.all(np.diff(moments) >= -1e-9)  # the moment given rises with the moment asked for, to round-off


@pytest.mark.parametrize("name", ["eca_a9", "lauv"])
def test_a_fins_allocation_range_ends_where_its_lift_stops_rising(name, request, rng):
    """Each end of ``Fin.allocation_range`` within the joint's limits has the angle of attack at an end of the
    lift's rising range (ECA A9's +-alpha_stall, LAUV's Quadratic fold +-pi/2), for a flow with sway and heave."""
    robot = request.getfixturevalue(name)
    for fin in robot.fins:
        rising = fin.lift_drag.lift_range()
        for _ in range(5):
            velocity = np.r_[1.5, rng.normal(scale=0.1, size=2)]
            angle = rng.uniform(-0.05, 0.05)
            ends = fin.allocation_range(angle, velocity)
            assert ends[0] <= angle <= ends[1]
            for end, limit in zip(ends, fin.angle_limits):
                if end != limit:
                    alpha = fin.angle_of_attack(end, velocity)
                    # one rotation about the lift plane's normal, undone: round-off of a few angles of O(1) rad
                    assert min(abs(alpha - a) for a in rising) < 1e-12
    expected = (-ECA_STALL, ECA_STALL) if name == "eca_a9" else (-np.pi / 2, np.pi / 2)
    assert robot.fins[0].lift_drag.lift_range() == expected
