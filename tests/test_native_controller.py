"""A Python controller on the native plant (cpp/callback_loop.*, uvms_pin/simulation/native_terms.py).

The native terms a controller reads are held to the Python evaluation
(``Robot.evaluate``) at 1e-12 relative, the native core's rule
(tests/test_native.py). Whole runs are held to the Python engine's by
issue 17's bounds (entry times within 0.01 s, final positions within
1e-4 m) and, tighter, by what was measured: both engines take the same
DOP853 steps over right-hand sides equal to 1e-12 (tests/test_dop853.py),
so their samples differ by the rounding the steps amplify: measured up to
1.8e-9 (m/s, the integral controller's velocities in a current), 1e-12 m
on most; the bound below, SAMPLES, sits fifty times above the largest.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
from test_controller import _HoldDepth
from test_native_engine import assert_same_run as assert_issue_bounds

import uvms_pin
from uvms_pin import RegionController, simulate
from uvms_pin.currents import Uniform
from uvms_pin.errors import SimulationError, StateError
from uvms_pin.regions import CustomRegion
from uvms_pin.resources import bundled
from uvms_pin.result import CURRENT_MONITORS
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import ClosedLoop, Plant, SimulationInterrupted
from uvms_pin.simulation.native_loop import CallbackLoop, unsupported
from uvms_pin.simulation.record import Recorder

ENTRY_TIME, POSITION = 0.01, 1e-4  # issue 17's bounds on whole runs
#: the bound on the runs' differences, sample for sample (module docstring)
SAMPLES = 1e-7


class HoldPose(_HoldDepth):
    """PD on the vehicle's pose with g compensation, reading eta, J, g and zeta; with ``integral``, integral
    action on depth (tests/test_controller.py's), and a record of its own."""

    def __init__(self, robot, eta_goal, integral: bool = False):  # without integral action by default
        super().__init__(robot, eta_goal, integral)

    def record(self, terms, state, tau):
        """A Lyapunov-like V and the power tau . zeta, from the terms (M and tau)."""
        error = terms.eta - self.eta_goal
        return {"V": terms.kinetic_energy + 0.5 * error @ (self.kp * error), "power": float(tau @ terms.zeta)}


class DuckDamping:
    """Not a Controller: one method, one argument (as the README's)."""

    def torque(self, terms):
        return terms.g - np.r_[np.full(6, 50.0), np.full(terms.robot.nv - 6, 0.5)] * terms.zeta


def _start(robot):
    q0 = robot.configuration([0.5, 0.0, 2.0, 0.0, 0.0, 0.0], [-1.6, 1.2])
    return q0, np.r_[0.2, 0.0, 0.1, 0.0, 0.0, 0.05, np.zeros(robot.nv - 6)]


def _both(robot, controller, duration, **options):
    q0, zeta0 = _start(robot)
    return [
        simulate(robot, controller, q0, zeta0, duration, progress=False, engine=engine, **options)
        for engine in ("native", "python")
    ]


def assert_same_run(native, python, bound=SAMPLES):
    """The same samples (to ``bound``), entry and rest times as the Python engine's; the engines recorded."""
    assert native.info.engine == "native" and native.info.controller_engine == "python"
    assert python.info.engine == "python" and python.info.controller_engine is None
    for series in ("q", "eta", "p_e", "zeta"):
        assert np.max(np.abs(getattr(native, series) - getattr(python, series))) < bound, series
    scale = max(np.max(np.abs(python.tau)), 1.0)
    assert np.max(np.abs(native.tau - python.tau)) < bound * scale
    assert list(native.monitors) == list(python.monitors)
    for name, values in python.monitors.items():
        assert np.max(np.abs(native.monitors[name] - values)) < bound * max(np.max(np.abs(values)), 1.0), name
    assert np.array_equal(np.isnan(native.V), np.isnan(python.V))
    assert_issue_bounds(native, python)  # entry and rest times, final positions: issue 17's bounds


# -- the terms a controller reads ------------------------------------------------------------------
class _Keep(uvms_pin.Controller):
    """Keeps every evaluation it is handed; no force."""

    def __init__(self):
        self.seen = []

    def torque(self, terms, state):
        self.seen.append(terms)
        return np.zeros(terms.robot.nv)


def _close(native, python, what):
    native, python = np.asarray(native), np.asarray(python)
    scale = max(np.max(np.abs(python)), 1e-300)
    assert np.max(np.abs(native - python)) <= 1e-12 * scale, what  # the native core's 1e-12 relative


@pytest.mark.parametrize("flow", [None, "uniform"])
def test_the_native_terms_are_the_python_evaluation(odin, rng, flow):
    """q, zeta, t, the task space (with and without the angles), g, M, n, the kinetic energy and the
    acceleration, native, at seeded states; the rest (the bodies, the fluid's wrenches) the Python evaluation's."""
    current = None if flow is None else Uniform([0.3, -0.2, 0.1])
    controller = _Keep()
    loop = CallbackLoop(Plant(odin, current), controller, odin.neutral_configuration, {})
    for _ in range(5):
        y = np.r_[0.3 * rng.normal(size=odin.nv), rng.normal(size=odin.nv)]
        t = float(rng.uniform(0.0, 10.0))
        loop.rhs(t, y)
        terms = controller.seen[-1]
        python = odin.evaluate(loop.configuration(y), y[odin.nv :], t=t, current=current)
        assert isinstance(terms, uvms_pin.terms.Terms) and terms.t == t and terms.robot is odin
        _close(terms.q, python.q, "q")
        _close(terms.zeta, python.zeta, "zeta")
        for native, reference, name in zip(terms.task_space(False), python.task_space(False), ["eta", "p_e", "J"]):
            _close(native, reference, name + " (positions)")
        for native, reference, name in zip(terms.task_space(True), python.task_space(True), ["eta", "p_e", "J"]):
            _close(native, reference, name)
        for name in ("g", "M", "n", "kinetic_energy", "body_twists", "damping_power", "mass_rate_power"):
            _close(getattr(terms, name), getattr(python, name), name)
        tau = rng.normal(size=odin.nv)
        _close(terms.acceleration(tau), python.acceleration(tau), "acceleration")
        _close(terms.fluid_wrenches(tau).total, python.fluid_wrenches(tau).total, "fluid_wrenches")
        _close(terms.base_wrench(tau), python.base_wrench(tau), "base_wrench")
        assert not terms.eta.flags.writeable and not terms.M.flags.writeable  # read-only, as a Terms's


def test_an_evaluation_kept_past_the_next_is_still_its_own(odin, rng):
    """The loop's buffers move on; a kept evaluation does not: what it had not read comes from its own state."""
    controller = _Keep()
    loop = CallbackLoop(Plant(odin), controller, odin.neutral_configuration, {})
    states = [np.r_[0.3 * rng.normal(size=odin.nv), rng.normal(size=odin.nv)] for _ in range(2)]
    loop.rhs(0.0, states[0])
    first = controller.seen[0]
    eta = first.eta  # read while it is the latest
    loop.rhs(0.0, states[1])
    python = odin.evaluate(loop.configuration(states[0]), states[0][odin.nv :])
    assert np.array_equal(first.eta, eta)
    for name in ("M", "n", "g", "J"):  # read after the loop moved on
        _close(getattr(first, name), getattr(python, name), name)
    assert not np.allclose(controller.seen[1].M, python.M)  # the second evaluation is another state's


def test_a_state_that_is_no_state_leaves_the_latest_evaluation_as_it_was(odin, rng):
    """A trial state with a NaN gets a NaN rate before the law is called, and the buffers keep the evaluation
    before it: the terms of that one still read their own state's numbers."""
    controller = _Keep()
    loop = CallbackLoop(Plant(odin), controller, odin.neutral_configuration, {})
    y = np.r_[0.3 * rng.normal(size=odin.nv), rng.normal(size=odin.nv)]
    loop.rhs(0.0, y)
    bad = y.copy()
    bad[odin.nv] = np.nan
    assert np.isnan(loop.rhs(0.0, bad)).all() and len(controller.seen) == 1
    python = odin.evaluate(loop.configuration(y), y[odin.nv :])
    for name in ("zeta", "M", "g", "J", "mass_rate_power"):
        _close(getattr(controller.seen[0], name), getattr(python, name), name)


def test_the_python_path_runs_what_the_native_plant_cannot(odin):
    plant = Plant.checked(odin, actuation="pseudo_inverse_clipping")

    class Commands(HoldPose):
        drives_actuators = True

    assert "drives the actuators" in unsupported(plant, Commands(odin, np.zeros(6)))
    assert unsupported(plant, HoldPose(odin, np.zeros(6))) is None  # a force to allocate: native


# -- whole runs ------------------------------------------------------------------------------------
def test_a_user_controller_runs_alike_on_both_engines(odin):
    native, python = _both(odin, HoldPose(odin, [0.5, 0.0, 2.0, 0.0, 0.0, 0.0]), 10.0)
    assert_same_run(native, python)
    assert list(native.monitors) == ["power"] and np.isfinite(native.V).all()  # the controller's record


def test_a_stateful_controller_in_a_current_runs_alike_on_both_engines(odin):
    controller = HoldPose(odin, [0.5, 0.0, 2.0, 0.0, 0.0, 0.0], integral=True)
    native, python = _both(odin, controller, 10.0, current=Uniform([0.0, 0.0, 0.1]))
    assert_same_run(native, python)
    assert list(native.monitors) == ["power", *CURRENT_MONITORS]


def test_a_duck_typed_controller_runs_alike_on_both_engines(odin):
    native, python = _both(odin, DuckDamping(), 5.0)
    assert_same_run(native, python)
    assert np.isnan(native.V).all() and native.monitors == {}


def test_a_controller_through_the_thrusters_runs_alike_on_both_engines(odin):
    """The controller's force allocated, commanded and delivered by ODIN's rotors in C++."""
    native, python = _both(
        odin, HoldPose(odin, [0.5, 0.0, 2.0, 0.0, 0.0, 0.0]), 5.0, actuation="pseudo_inverse_clipping"
    )
    # the rates agree to 1e-12 per right-hand side; the arm's light second link, its torque clipped at its
    # effort limit, carries their round-off to 2.0e-7 rad/s of its joint rate at 3.5 s (measured; the
    # positions stay within 6.5e-10): 1e-6 leaves 5x
    assert_same_run(native, python, bound=1e-6)
    assert list(native.actuators) == list(python.actuators)
    for name, values in python.actuators.items():
        assert np.max(np.abs(native.actuators[name] - values)) < SAMPLES * max(np.max(np.abs(values)), 1.0), name


class _Softer(RegionController):
    """A RegionController subclass: the law with its force scaled (the native region law is not its own)."""

    def torque(self, terms, state=None):
        return 0.9 * super().torque(terms, state) + 0.1 * terms.g


def test_a_region_controller_subclass_enters_its_regions_alike_on_both_engines():
    scenario = load_scenario(bundled("scenarios", "paper_square.toml"))
    c = scenario.controller
    controller = _Softer(
        scenario.robot,
        vehicle=c.vehicle_regions.regions,
        end_effector=c.end_effector_regions.regions,
        damping=c.damping,
    )
    native, python = (
        simulate(scenario.robot, controller, scenario.q0, None, 200.0, progress=False, engine=engine)
        for engine in ("native", "python")
    )
    # 200 s of approach: the arm's joint rates differ by up to 1.9e-5 rad/s (measured), the integration's own
    # tolerance (rtol 1e-8) on its light, stiff joints; the positions by up to 1.2e-7 (measured, a joint angle
    # near the end), so 1e-6 leaves 8x
    assert_same_run(native, python, bound=1e-4)
    assert np.max(np.abs(native.q - python.q)) < 1e-6
    assert native.entry_times and all(np.isfinite(time) for time in native.entry_times.values())
    assert list(native.monitors) == list(python.monitors) and "dV/dt predicted" in native.monitors


def test_a_region_controller_with_a_custom_region_runs_alike_on_both_engines():
    """A CustomRegion's function is Python's: the region law then runs as a Python controller, its entry
    condition located by the law's own conditions."""
    scenario = load_scenario(bundled("scenarios", "paper_square.toml"))
    c = scenario.controller
    centre = c.end_effector_regions.regions[0].center  # a disc of 1 m about the end effector's goal (x, z)
    disc = CustomRegion(
        lambda y: (y[0] - centre[0]) ** 2 + (y[1] - centre[-1]) ** 2 - 1.0,
        lambda y: np.array([2.0 * (y[0] - centre[0]), 2.0 * (y[1] - centre[-1])]),
        ("x", "z"),
        [[centre[0], centre[-1]]],
        1.0,
        "disc",
    )
    controller = RegionController(
        scenario.robot,
        vehicle=c.vehicle_regions.regions,
        end_effector=[*c.end_effector_regions.regions, disc],
        damping=c.damping,
        check_reachability=False,
    )
    native, python = (
        simulate(scenario.robot, controller, scenario.q0, None, 100.0, progress=False, engine=engine)
        for engine in ("native", "python")
    )
    assert_same_run(native, python, bound=1e-4)  # as the subclass's run above
    assert np.isfinite(native.entry_times["end_effector:disc"])


def test_the_records_are_the_python_recorders_on_the_native_samples(odin):
    """The controller's record() at the native samples, with the force the plant received there: the Python
    Recorder's on the same samples, to 1e-12 of each series' scale."""
    controller = HoldPose(odin, [0.5, 0.0, 2.0, 0.0, 0.0, 0.0])
    q0, zeta0 = _start(odin)
    native = simulate(odin, controller, q0, zeta0, 5.0, progress=False, current=Uniform([0.1, 0.0, 0.05]))
    python = Recorder(ClosedLoop(Plant(odin, Uniform([0.1, 0.0, 0.05])), controller, native.q[0])).series(
        native.t, native.q, native.zeta
    )
    for series in ("eta", "p_e", "tau", "V"):
        _close(getattr(native, series), python[series], series)
    assert list(native.monitors) == list(python["monitors"])
    for name, values in python["monitors"].items():
        _close(native.monitors[name], values, name)


# -- errors and Ctrl-C -----------------------------------------------------------------------------
class _FailsAt(uvms_pin.Controller):
    """Raises ``error`` once t passes 0.5 s."""

    def __init__(self, error):
        self.error = error

    def torque(self, terms, state):
        if terms.t > 0.5:
            raise self.error
        return terms.g.copy()


@pytest.mark.parametrize("engine", ["native", "python"])
def test_a_controllers_state_error_ends_the_run_naming_the_time(odin, engine):
    error = StateError("is out of range", source="my controller", field="gain", value=3.0)
    # the first trial stage past 0.5 s, at 0.76 s on both engines (a still start: long steps)
    with pytest.raises(SimulationError, match=r"failed at t = 0\.76\d* s: my controller: gain = 3\.0: is") as caught:
        simulate(odin, _FailsAt(error), None, None, 2.0, progress=False, engine=engine)
    assert caught.value.field == "state"


@pytest.mark.parametrize("engine", ["native", "python"])
def test_anything_else_a_controller_raises_goes_through_as_it_is(odin, engine):
    with pytest.raises(ZeroDivisionError, match="the controller's own"):
        simulate(
            odin, _FailsAt(ZeroDivisionError("the controller's own")), None, None, 2.0, progress=False, engine=engine
        )


class _Bad(uvms_pin.Controller):
    def __init__(self, tau):
        self.tau = tau

    def torque(self, terms, state):
        return self.tau


@pytest.mark.parametrize(("tau", "match"), [(np.full(8, np.nan), "tau = .*: has a NaN"), (np.zeros(3), "tau")])
@pytest.mark.parametrize("engine", ["native", "python"])
def test_a_bad_force_ends_the_run_with_the_python_paths_error(odin, engine, tau, match):
    with pytest.raises(SimulationError, match=r"failed at t = 0 s: simulate: " + match):
        simulate(odin, _Bad(tau), None, None, 1.0, progress=False, engine=engine)


class _CtrlC(uvms_pin.Controller):
    """Sends this process a SIGINT once t passes 1 s (as a person's Ctrl-C)."""

    def __init__(self):
        self.sent = False

    def torque(self, terms, state):
        if terms.t > 1.0 and not self.sent:
            self.sent = True
            os.kill(os.getpid(), signal.SIGINT)
        return terms.g - 50.0 * terms.zeta


def test_ctrl_c_in_a_python_controller_stops_the_native_run_with_its_partial_result(odin):
    with pytest.raises(SimulationInterrupted) as caught:
        simulate(odin, _CtrlC(), None, np.r_[0.2, np.zeros(odin.nv - 1)], 200.0, progress=False)
    result = caught.value.result
    assert result.info.engine == "native" and result.info.controller_engine == "python"
    assert result.partial and 1.0 < result.info.interrupted_at < 200.0 and result.t[-1] == result.info.interrupted_at
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # Python's own handler is back


class _Conditions(HoldPose):
    """Entry conditions of its own: the vehicle's depth past 2.05 m, and the end effector 10 m away (never)."""

    def entry_conditions(self):
        return {
            "vehicle:deep": lambda terms: 2.05 - terms.eta[2],
            "end_effector:far": lambda terms: 10.0 - terms.p_e[0],
        }


def test_a_user_controllers_entry_conditions_are_located_alike_on_both_engines(odin):
    native, python = _both(odin, _Conditions(odin, [0.5, 0.0, 2.1, 0.0, 0.0, 0.0]), 10.0)
    assert_same_run(native, python)
    assert np.isfinite(native.entry_times["vehicle:deep"]) and np.isnan(native.entry_times["end_effector:far"])
