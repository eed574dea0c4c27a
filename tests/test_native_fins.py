"""The fins in the native core (cpp/fins.cpp, cpp/actuation.cpp, cpp/allocation.cpp) held to the Python path.

Tolerances:

* a fin's model (the lift-drag magnitudes, force and Jacobian, a fin's wrench and its rate in the angle) is
  a few products and sums per entry in numpy's order: 1e-12 of the largest term it is made of. For the
  rate that is the force per radian at the fin (``|F|``), not the rate itself: past ECA A9's stall
  (``cla_stall = 0``) the rate's lift terms cancel to round-off of ``|F|``;
* a fin's allocation range: an angle of attack (a rotation and an arctangent) moved by a difference of
  angles of O(1) rad: 1e-12 rad (measured: at most 1.1e-15 rad, a few ulps);
* the response (thrusts, angles, wrenches, the generalized force, the state rates): 1e-12 relative, as the
  thrusters' (tests/test_native_actuation.py);
* the allocation over ``B(q, zeta)``: Eigen's SVD and numpy's LAPACK round differently, and the allocation
  inverts ``B`` with its columns normalised and its directions below ``EFFECTIVE_RANK`` (1e-2) of the largest
  singular value left out: a condition number up to 100, so a pseudo-inverse's rounding is up to
  ``eps cond^2 ~ 2e-12`` of the largest thrust or angle (measured: 4e-12 on ECA A9, 3e-14 on LAUV).
  ``ALLOCATION`` is 1e-10: that bound with a margin, and 10 times ProxQP's eps_abs for the bounded one;
* the closed loop's right-hand side: its acceleration reads the rotor and fin states, not the allocation,
  and is held at 1e-12 relative (tests/test_native_loop.py's derivation); its actuator states' rates follow
  the allocated commands, to ``ALLOCATION`` of their largest;
* a whole run: issue 17's bounds (tests/test_native_engine.py).

A fin at an end of its allocation range (past stall, so that the end is its angle: a bound of 0) whose
column off the thrusters the effective rank cuts to round-off (3e-15, ECA A9) gets a free thrust of round-off,
whose sign (LAPACK's or Eigen's) used to decide whether DirectionPreservingScaling scaled the whole request to
0 (5 of 25 samples, one side idle); both paths now take a free thrust within round-off of the largest as none.
"""

from __future__ import annotations

import copy
import dataclasses
import warnings

import numpy as np
import pytest
from conftest import ECA_A9_XACRO, LAUV_XACRO, load_fetched
from test_native_engine import ENTRY_TIME, POSITION

import uvms_pin
from uvms_pin.actuation import ALLOCATORS, Actuation, QuadraticLiftDrag, TwoLinesLiftDrag
from uvms_pin.controller import RegionController
from uvms_pin.currents import Profile, Uniform
from uvms_pin.native_actuation import NativeActuation, native_actuation, native_fin, native_lift_drag
from uvms_pin.regions import Box
from uvms_pin.simulation import ClosedLoop, Plant
from uvms_pin.simulation.native_loop import NativeLoop, unsupported
from uvms_pin.simulation.record import Recorder

RELATIVE = 1e-12
ALLOCATION = 1e-10
SAMPLES = 25
_AUVS: dict = {}


@pytest.fixture(scope="module", params=["eca_a9", "lauv"])
def auv(request):
    if request.param not in _AUVS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            _AUVS[request.param] = load_fetched(ECA_A9_XACRO if request.param == "eca_a9" else LAUV_XACRO)
    return _AUVS[request.param]


def assert_close(native, python, tolerance, scale):
    native, python = np.asarray(native, dtype=float), np.asarray(python, dtype=float)
    assert native.shape == python.shape
    assert np.all(np.abs(native - python) <= tolerance * scale), np.max(np.abs(native - python)) / scale


def largest(*arrays) -> float:
    return max(float(np.max(np.abs(a), initial=0.0)) for a in arrays)


def velocities(rng, count=SAMPLES):
    """Flows past a fin: from every side, from slow to 3 m/s, and along the fin's axes."""
    random = rng.normal(size=(count, 3)) * rng.uniform(0.05, 3.0, (count, 1))
    return np.r_[random, np.eye(3), -np.eye(3), np.zeros((1, 3))]


def flows(rng, robot, count=SAMPLES):
    """Body twists around cruise (surge 0.3 to 2 m/s) with a current at each fin."""
    for _ in range(count):
        nu = np.r_[rng.uniform(0.3, 2.0), 0.3 * rng.normal(size=5)]
        yield nu, 0.2 * rng.normal(size=(len(robot.fins), 3))


# -- the fin model ----------------------------------------------------------------------------------------------
def test_each_lift_drag_model_is_the_python_one(auv, rng):
    """ECA A9's TwoLines past stall on both sides (the cda_stall lift below -alpha_stall), LAUV's Quadratic."""
    for fin in auv.fins:
        python, native = fin.lift_drag, native_lift_drag(fin.lift_drag)
        for alpha in np.r_[np.linspace(-1.5, 1.5, 31), rng.uniform(-1.5, 1.5, 10)]:
            speed = float(rng.uniform(0.0, 3.0))
            expected = python.magnitudes(alpha, speed)
            assert_close(native.magnitudes(alpha, speed), expected, RELATIVE, largest(expected))
        for w in velocities(rng):
            w[2] = 0.0  # the lift-drag plane's
            assert native.angle_of_attack(w) == pytest.approx(python.angle_of_attack(w), rel=RELATIVE, abs=1e-15)
            force = python.force(w)
            assert_close(native.force(w), force, RELATIVE, largest(force))
            jacobian = python.force_jacobian(w)
            assert_close(native.force_jacobian(w), jacobian, RELATIVE, largest(jacobian))


def test_each_fin_is_the_python_fin(auv, rng):
    for fin in auv.fins:
        native = native_fin(fin)
        for angle, w in zip(rng.uniform(-1.2, 1.2, 40), np.tile(velocities(rng), (2, 1))):
            assert_close(native.frame_rotation(angle), fin.frame_rotation(angle), RELATIVE, 1.0)
            wrench = fin.wrench(angle, w)
            assert_close(native.wrench(angle, w), wrench, RELATIVE, largest(wrench))
            # the rate to 1e-12 of the force per radian it is made of (module docstring)
            assert_close(native.wrench_rate(angle, w), fin.wrench_rate(angle, w), RELATIVE, largest(wrench, w))
            assert native.command_for(angle) == float(fin.command_for(angle))
            assert native.dynamics_input(3 * angle) == float(fin.dynamics_input(3 * angle))
            nu, current = rng.normal(size=6), rng.normal(size=3)
            expected = fin.velocity_through_water(nu, current)
            assert_close(native.velocity_through_water(nu, current), expected, RELATIVE, largest(expected, nu))


def lift_models(model):
    """``model``, and for TwoLines the same fin with the slopes beyond stall rising above it, below it or on both
    sides (every branch of ``TwoLinesLiftDrag.lift_range``; ECA A9's own has ``cla_stall = 0``: neither)."""
    if not isinstance(model, TwoLinesLiftDrag):
        return [model]
    slopes = ((0.3, -0.2), (-0.2, 0.3), (0.3, 0.3))
    return [model] + [
        dataclasses.replace(model, cla_stall=above * model.cla, cda_stall=below * model.cla) for above, below in slopes
    ]


def test_a_fins_allocation_range_is_the_python_one_at_the_stall(auv, rng):
    """``lift_range`` and ``Fin.allocation_range`` from every angle between the joint's limits: within ECA A9's
    stall, past it on both sides (the range widened to hold the angle), LAUV's Quadratic fold, with the axis
    turned over (the ends' order) and along the fin frame's x (no turn: the joint limits)."""
    past, widened = [0, 0], 0
    for fin in auv.fins:
        for model in lift_models(fin.lift_drag):
            assert native_lift_drag(model).lift_range() == model.lift_range()
            for axis in (fin.axis, -fin.axis, np.array([1.0, 0.0, 0.0])):
                variant = copy.copy(fin)
                object.__setattr__(variant, "lift_drag", model)
                object.__setattr__(variant, "axis", axis)
                native = native_fin(variant)
                for w in velocities(rng, count=5):
                    for angle in np.linspace(*fin.angle_limits, 33):
                        expected = variant.allocation_range(angle, w)
                        assert_close(native.allocation_range(angle, w), expected, RELATIVE, 1.0)
                        alpha = variant.angle_of_attack(angle, w)
                        assert native.angle_of_attack(angle, w) == pytest.approx(alpha, rel=RELATIVE, abs=1e-15)
                        rising = model.lift_range()
                        past[0] += alpha > rising[1]
                        past[1] += alpha < rising[0]
                        widened += angle in expected and angle not in fin.angle_limits
    # ECA A9: past the stall on both sides, the range widened to hold the angle; LAUV: never past its fold
    assert (min(past) > 0 and widened > 0) == isinstance(auv.fins[0].lift_drag, TwoLinesLiftDrag)


def test_a_fin_of_a_users_class_has_no_native_twin(auv):
    class Flat(QuadraticLiftDrag):
        pass

    fin = copy.copy(auv.fins[0])
    object.__setattr__(fin, "lift_drag", Flat(1.0, 0.5))
    assert native_fin(fin) is None
    robot = copy.copy(auv)
    robot.fins = (fin, *auv.fins[1:])
    assert native_actuation(Actuation(robot)) is None


# -- the actuation: B(q, zeta), the allocation and the response -------------------------------------------------
def test_the_effectiveness_matrix_is_the_python_one(auv, rng):
    python = Actuation(auv)
    native = NativeActuation(Actuation(auv))
    for flow in flows(rng, auv):
        angles = rng.uniform(-0.4, 0.4, len(auv.fins))
        expected = python.effectiveness(angles, flow)
        wrenches = uvms_pin.actuation.fin_wrenches(auv.fins, angles, *flow)
        assert_close(native.effectiveness(angles, flow), expected, RELATIVE, largest(expected, wrenches))


@pytest.mark.parametrize("name", ALLOCATORS)
def test_the_allocation_over_thrusters_and_fins_is_the_python_one(auv, name, rng):
    python = Actuation(auv, name)
    native = NativeActuation(Actuation(auv, name))
    assert native.state_size == python.state_size
    saturated = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # BoundedLeastSquares' once-per-process fallback note
        for flow in flows(rng, auv):
            state = rng.uniform(-0.5, 0.5, python.state_size)
            tau = rng.normal(size=auv.nv) * np.r_[30.0, 30.0, 30.0, 3.0, 10.0, 10.0]
            expected, got = python.command(tau, state, flow), native.command(tau, state, flow)
            values = expected.allocation.thrusts
            assert_close(got.allocation.thrusts, values, ALLOCATION, largest(values))
            wrench = largest(tau[:6], expected.allocation.realised_wrench)
            assert_close(got.allocation.realised_wrench, expected.allocation.realised_wrench, ALLOCATION, wrench)
            assert_close(got.unrealised, expected.unrealised, ALLOCATION, wrench)
            # the commands of the native thrusts and angles are the Python chains' of them
            m = len(auv.thrusters)
            assert_close(got.commands, [t.command_for(f) for t, f in zip(auv.thrusters, got.thrusts)], RELATIVE, 1.0)
            assert_close(got.fin_commands, [f.command_for(a) for f, a in zip(auv.fins, got.fin_angles)], 0.0, 1.0)
            assert got.fin_angles.shape == (len(auv.fins),) and got.thrusts.shape == (m,)
            np.testing.assert_array_equal(got.allocation.saturated, expected.allocation.saturated)
            saturated += bool(expected.allocation.saturated.any())
    assert saturated > 0  # the fins' limits or the propeller's range were met


def test_the_allocation_at_rest_leaves_the_sideways_force_unrealised(auv):
    """At rest no fin can push: the propeller takes the surge, the rest is unrealised (docs/fins.md)."""
    native = NativeActuation(Actuation(auv, "pseudo_inverse_clipping"))
    flow = (np.zeros(6), None)
    command = native.command(np.r_[5.0, 20.0, np.zeros(auv.nv - 2)], np.zeros(native.state_size), flow)
    np.testing.assert_array_equal(command.fin_angles, 0.0)
    assert command.unrealised[1] == pytest.approx(20.0, rel=1e-12)
    assert command.tau[0] == pytest.approx(5.0, rel=1e-9)  # the propeller's column is along surge


def test_the_response_with_fins_is_the_python_one(auv, rng):
    python = Actuation(auv)
    native = NativeActuation(python)
    for flow in flows(rng, auv, count=10):
        state = rng.uniform(-0.6, 0.6, python.state_size) * np.r_[np.full(python.rotor_size, 100.0), np.ones(4)]
        commands = rng.uniform(-300.0, 300.0, len(auv.thrusters))
        fin_commands = rng.uniform(-1.0, 1.0, len(auv.fins))  # beyond the limits too
        joints = np.zeros(auv.n_joints)
        expected = python.respond(state, commands, joints, fin_commands, flow)
        got = native.respond(state, commands, joints, fin_commands, flow)
        for series in ("thrusts", "fin_angles", "rate"):
            assert_close(getattr(got, series), getattr(expected, series), RELATIVE, largest(getattr(expected, series)))
        scale = largest(expected.fin_wrenches, expected.tau)
        assert_close(got.fin_wrenches, expected.fin_wrenches, RELATIVE, scale)
        assert_close(got.tau, expected.tau, RELATIVE, scale)
        assert_close(native.state_rate(state, commands, fin_commands), expected.rate, RELATIVE, largest(expected.rate))


def test_the_python_paths_errors_for_a_missing_state_or_flow(auv):
    python, native = Actuation(auv), NativeActuation(Actuation(auv))
    tau = np.zeros(auv.nv)
    for call in (
        lambda a: a.command(tau),
        lambda a: a.command(tau, np.zeros(python.state_size)),
        lambda a: a.respond(np.zeros(python.state_size), np.zeros(1), np.zeros(0), np.zeros(4)),
    ):
        with pytest.raises(uvms_pin.errors.StateError) as expected:
            call(python)
        with pytest.raises(uvms_pin.errors.StateError) as got:
            call(native)
        assert str(got.value) == str(expected.value)


# -- the closed loop ----------------------------------------------------------------------------------------------
def cruise_law(robot) -> RegionController:
    """A pitch and heading band at cruise: an AUV's depth is through its pitch (docs/fins.md)."""
    band = Box([0.0, 0.45], [0.05, 0.35], ("theta", "psi"), 50.0, "pitch and heading", margin=0.02)
    return RegionController(robot, vehicle=[band], end_effector=[], damping=np.array([1.0, 10, 10, 5, 40, 20]))


CURRENTS = {
    "still": lambda: None,
    "uniform": lambda: Uniform([0.2, -0.1, 0.05]),
    "profile": lambda: Profile([0.0, 10.0, 20.0], [[0.2, 0.0, 0.0], [0.0, 0.3, 0.0], [-0.2, 0.1, 0.05]]),
}


@pytest.mark.parametrize("flow", CURRENTS)
@pytest.mark.parametrize("name", ALLOCATORS)
def test_rhs_through_the_fins_is_the_python_loop(auv, name, flow, rng):
    plant = Plant.checked(auv, CURRENTS[flow](), Actuation(auv, name))
    law = cruise_law(auv)
    assert unsupported(plant, law) is None
    q0 = auv.configuration([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    python, native = ClosedLoop(plant, law, q0), NativeLoop(plant, law, q0)
    nv, rotors = auv.nv, python.rotors
    assert native.size == rotors.stop
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        for _ in range(6):
            actuators = np.r_[rng.uniform(-400.0, 400.0, plant.actuation.rotor_size), rng.uniform(-0.5, 0.5, 4)]
            zeta = np.r_[rng.uniform(0.5, 2.0), 0.2 * rng.normal(size=nv - 1)]
            y = np.r_[rng.uniform(-0.3, 0.3, nv), zeta, actuators]
            t = float(rng.uniform(0.0, 3.0))
            expected, got = python.rhs(t, y), native.rhs(t, y)
            assert np.isfinite(expected).all()
            assert_close(got[: 2 * nv], expected[: 2 * nv], RELATIVE, largest(expected[: 2 * nv]))
            assert_close(got[rotors], expected[rotors], ALLOCATION, largest(expected[rotors]))


CRUISE_SECONDS = 5.0


def cruise_runs(robot, allocator, engines=("native", "python")):
    """LAUV at 1.2 m/s from 10 m into the pitch and heading band, on each engine (notebooks/09_auv.ipynb's case
    with the region controller itself: the notebook's Cruise law is a Python controller)."""
    q0 = robot.configuration([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    zeta0 = np.r_[1.2, np.zeros(5)]
    return [
        uvms_pin.simulate(
            robot,
            cruise_law(robot),
            q0,
            zeta0,
            CRUISE_SECONDS,
            actuation=Actuation(robot, allocator),
            sample_rate=5,
            progress=False,
            engine=engine,
        )
        for engine in engines
    ]


@pytest.mark.parametrize("allocator", ["pseudo_inverse_clipping", "direction_preserving_scaling"])
def test_a_native_cruise_through_the_fins_is_the_python_run(allocator):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        robot = load_fetched(LAUV_XACRO)
    native, python = cruise_runs(robot, allocator)
    assert native.info.engine == "native" and native.info.engine_fallback is None
    assert python.info.engine == "python"
    assert set(native.entry_times) == set(python.entry_times) == {"vehicle:pitch and heading"}
    for region, time in python.entry_times.items():
        assert np.isfinite(time) and abs(native.entry_times[region] - time) < ENTRY_TIME  # it turns in at 3.4 s
    assert np.max(np.abs(native.eta[-1, :3] - python.eta[-1, :3])) < POSITION
    assert np.array_equal(native.t, python.t)
    assert list(native.actuators) == list(python.actuators)
    for series, values in python.actuators.items():
        assert native.actuators[series].shape == values.shape
    # the fins moved, and their series are the Python run's to the integration's agreement (the final
    # positions' bound over the run's 1 m-scale motion: 1e-4 of each series' range, and 1e-6 rad absolute)
    assert np.ptp(native.actuators["fin angles"]) > 0.05
    for series in ("fin commands", "fin angles", "fin forces"):
        values = python.actuators[series]
        bound = 1e-4 * np.ptp(values) + 1e-6
        assert np.max(np.abs(native.actuators[series] - values)) < bound, series


#: the actuator series a record computes from the allocation (to ALLOCATION), the others from the states (1e-12)
ALLOCATED = {"commands", "fin commands"}


def test_the_records_through_the_fins_are_the_python_records():
    """The C++ record's series on the native run's own samples against the Python Recorder's: the fins' commands,
    angles and forces included (module docstring's tolerances)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        robot = load_fetched(LAUV_XACRO)
    (native,) = cruise_runs(robot, "pseudo_inverse_clipping", engines=("native",))
    plant = Plant.checked(robot, None, Actuation(robot, "pseudo_inverse_clipping"))
    loop = ClosedLoop(plant, cruise_law(robot), native.q[0])
    states = np.c_[native.zeta, native.actuators["rotors"], native.actuators["fin angles"]]  # FirstOrder angles
    expected = Recorder(loop).series(native.t, native.q, states)
    for series in ("eta", "p_e", "tau", "V"):
        assert_close(getattr(native, series), expected[series], RELATIVE, largest(expected[series]))
    assert list(native.actuators) == list(expected["actuators"])
    assert {"fin commands", "fin angles", "fin forces"} <= set(native.actuators)
    for name, values in expected["actuators"].items():
        tolerance = ALLOCATION if name in ALLOCATED else RELATIVE
        assert_close(native.actuators[name], values, tolerance, max(largest(values), 1e-300))
