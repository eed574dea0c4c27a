"""The native engine (uvms_pin.simulation.native_engine, cpp/run.*): whole runs held to the Python path.

Tolerances (issue 17's): entry times within 0.01 s, final positions within
1e-4 m. Both paths integrate the same equations at the same tolerances
(rtol 1e-8, atol 1e-9), whose global error on these runs is ~1e-6 m
(options.DEFAULT_RTOL); the native steps are scipy's up to the rounding
of the error estimate (tests/test_dop853.py), so the two runs differ by
at most that global error, two orders below the bounds. An entry time is a
root of a smooth condition on that solution: it moves by the position
error over the approach speed, far below 0.01 s. Both locate it to
brentq's 4 eps + 4 eps |t| (cpp/root.hpp: TOMS 748; bisection before), so
what separates them is the two trajectories, which any change of
rounding moves within the integration error. Measured on the seven
scenarios: entry times within 2.1e-8 s, final positions within 1.3e-8 m
with bisection (2b416cd); within 2.7e-7 s and
1.4e-7 m with TOMS 748 and the record and Cholesky of f1c46c2.
The same holds in a current and through the thrusters, whose right-hand
sides agree to 1e-12 too (tests/test_native_loop.py). Measured: in the three
currents entry times within 1.9e-7 s, final positions within 4.5e-7 m;
through the thrusters within 1.9e-7 s and 3.1e-8 m; the records of the
native samples within 4.1e-15 of each series' scale.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_native_loop import THRUSTER_SCENARIOS, native_scenarios

from uvms_pin import simulate
from uvms_pin.currents import GaussMarkov, Process, Profile, Uniform
from uvms_pin.resources import bundled
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import ClosedLoop, Plant
from uvms_pin.simulation.record import Recorder

ENTRY_TIME = 0.01
POSITION = 1e-4
_RUNS: dict = {}
#: currents of a tenth of the vehicle's speed, in which paper_square still enters its regions: steady, in
#: depth (over the run's depths), and UUV Simulator's, drawn every 5 s over the whole run
RUN_CURRENTS = {
    "uniform": lambda: Uniform([0.06, -0.04, 0.01]),
    "profile": lambda: Profile([0.0, 5.0, 10.0], [[0.06, 0.0, 0.0], [0.03, 0.03, 0.0], [-0.03, 0.02, 0.01]]),
    "gauss_markov": lambda: GaussMarkov(
        Process(0.06, 0.0, 0.1, mu=0.05, noise=0.02),
        Process(0.3, -np.pi, np.pi, mu=0.05, noise=0.3),
        Process(0.0, -0.2, 0.2, mu=0.05, noise=0.1),
        seed=11,
        step=5.0,
        duration=600.0,
    ),
}


def runs(name: str):
    """The scenario's native and Python results (each made once)."""
    if name not in _RUNS:
        scenario = load_scenario(bundled("scenarios", name + ".toml"))
        _RUNS[name] = scenario.run(progress=False), scenario.run(progress=False, engine="python")
    return _RUNS[name]


def assert_same_run(native, python):
    """Issue 17's bounds on the entry times and final positions, and the same series, sample for sample."""
    assert native.info.engine == "native" and native.info.engine_fallback is None
    assert python.info.engine == "python"
    assert set(native.entry_times) == set(python.entry_times)
    for region, time in python.entry_times.items():
        assert np.isnan(time) == np.isnan(native.entry_times[region])
        assert np.isnan(time) or abs(native.entry_times[region] - time) < ENTRY_TIME
    assert np.isnan(python.rest_time) == np.isnan(native.rest_time)
    assert np.max(np.abs(native.eta[-1, :3] - python.eta[-1, :3])) < POSITION
    assert np.max(np.abs(native.p_e[-1, :3] - python.p_e[-1, :3])) < POSITION
    # the same series, sample for sample
    assert np.array_equal(native.t, python.t)
    assert list(native.monitors) == list(python.monitors)
    for series in ("q", "eta", "p_e", "zeta", "tau", "V"):
        assert getattr(native, series).shape == getattr(python, series).shape
    assert list(native.actuators) == list(python.actuators)
    for series, values in python.actuators.items():
        assert native.actuators[series].shape == values.shape


@pytest.mark.parametrize("name", native_scenarios())
def test_a_native_run_is_the_python_run(name):
    assert_same_run(*runs(name))


def current_runs(flow: str):
    """paper_square in the current, natively and on the Python path (made once), and the current."""
    key = "current:" + flow
    if key not in _RUNS:
        scenario, current = load_scenario(bundled("scenarios", "paper_square.toml")), RUN_CURRENTS[flow]()
        robot, controller, q0 = scenario.robot, scenario.controller, scenario.q0
        results = [
            simulate(robot, controller, q0, None, 600.0, progress=False, current=current, engine=engine)
            for engine in ("native", "python")
        ]
        _RUNS[key] = current, *results
    return _RUNS[key]


@pytest.mark.parametrize("flow", list(RUN_CURRENTS))
def test_a_native_run_in_a_current_is_the_python_run(flow):
    _, native, python = current_runs(flow)
    assert_same_run(native, python)
    assert all(np.isfinite(time) for time in native.entry_times.values())  # the current does not keep it out
    assert native.current is not None and python.current is not None


def python_records(robot, controller, native, current=None, actuation=None) -> dict:
    """The Python Recorder's series on the native run's own samples (y without delta: zeta, z, rotors)."""
    loop = ClosedLoop(Plant.checked(robot, current, actuation), controller, native.q[0])
    integral = [native.monitors[f"z:{i}"] for i in range(controller.state_size)]
    rotors = native.actuators.get("rotors", np.zeros((native.t.size, 0)))
    states = np.c_[native.zeta, np.array(integral).T.reshape(native.t.size, -1), rotors]
    return Recorder(loop).series(native.t, native.q, states)


def assert_same_records(native, python: dict):
    """Every series, monitor and actuator series to the rhs test's 1e-12 of its scale (tests/test_native_loop.py)."""
    for series in ("eta", "p_e", "tau", "V"):
        scale = np.max(np.abs(python[series]))
        assert np.max(np.abs(getattr(native, series) - python[series])) <= 1e-12 * scale, series
    for kind, expected in (("monitors", python["monitors"]), ("actuators", python["actuators"])):
        got = getattr(native, kind)
        assert list(got) == list(expected), kind
        for name, values in expected.items():
            scale = max(np.max(np.abs(values)), 1e-300)
            assert np.max(np.abs(got[name] - values)) <= 1e-12 * scale, name


@pytest.mark.parametrize("flow", list(RUN_CURRENTS))
def test_the_records_in_a_current_are_the_python_records(flow):
    """The current at the vehicle (CURRENT_MONITORS) and the in-current n of dV/dt predicted included."""
    current, native, _ = current_runs(flow)
    scenario = load_scenario(bundled("scenarios", "paper_square.toml"))
    assert_same_records(native, python_records(scenario.robot, scenario.controller, native, current))


@pytest.mark.parametrize("name", THRUSTER_SCENARIOS)
def test_the_records_through_the_thrusters_are_the_python_records(name):
    """The actuator series (tau requested, unrealised, commands, thrusts, rotors, saturated) too; the bounded
    allocation's ProxQP solutions agree far inside 1e-12 of the thrust scale (test_native_loop's docstring)."""
    scenario = load_scenario(bundled("scenarios", name + ".toml"))
    native, _ = runs(name)
    # the allocation's bounded stages ran on paper_square's and paper_circle's approach (paper_repulsive's
    # gentler one stays within the thrusters' ranges, on the pseudo-inverse)
    assert native.actuators["saturated"].any() == (name != "paper_repulsive_thrusters")
    actuation = scenario.options["actuation"]
    assert_same_records(native, python_records(scenario.robot, scenario.controller, native, None, actuation))


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("paper_repulsive", {}),  # the joint box, repulsive regions
        ("odin_3d", {"controller.integral_gain": 0.5, "controller.integral_limit": 20.0}),  # attitude, integral
    ],
)
def test_the_records_are_the_python_records_of_the_same_samples(name, overrides):
    """The C++ recording against the Python Recorder on the native run's own samples: the same numbers to the
    rhs test's 1e-12 relative (tests/test_native_loop.py), every series and monitor."""
    from uvms_pin.simulation import ClosedLoop, Plant
    from uvms_pin.simulation.record import Recorder

    scenario = load_scenario(bundled("scenarios", name + ".toml"), overrides)
    native = scenario.run(duration=30.0, progress=False)
    assert native.info.engine == "native"
    loop = ClosedLoop(Plant(scenario.robot), scenario.controller, native.q[0])
    integral = [native.monitors[f"z:{i}"] for i in range(scenario.controller.state_size)]
    states = np.c_[native.zeta, np.array(integral).T.reshape(native.t.size, -1)]
    python = Recorder(loop).series(native.t, native.q, states)
    for series in ("eta", "p_e", "tau", "V"):
        scale = np.max(np.abs(python[series]))
        assert np.max(np.abs(getattr(native, series) - python[series])) <= 1e-12 * scale, series
    assert list(native.monitors) == list(python["monitors"])
    for monitor, values in python["monitors"].items():
        scale = max(np.max(np.abs(values)), 1e-300)
        assert np.max(np.abs(native.monitors[monitor] - values)) <= 1e-12 * scale, monitor


def test_two_native_runs_are_bit_for_bit_the_same():
    scenario = load_scenario(bundled("scenarios", "odin_3d.toml"))
    first, second = (scenario.run(duration=20.0, progress=False) for _ in range(2))
    for name in ("t", "q", "eta", "p_e", "zeta", "tau", "V"):
        assert np.array_equal(getattr(first, name), getattr(second, name))
    assert all(np.array_equal(first.monitors[k], second.monitors[k]) for k in first.monitors)
    assert first.entry_times == second.entry_times and first.n_rhs == second.n_rhs


def test_two_native_runs_through_the_thrusters_are_bit_for_bit_the_same():
    scenario = load_scenario(bundled("scenarios", "paper_square_thrusters.toml"))
    first, second = (scenario.run(duration=60.0, progress=False) for _ in range(2))
    assert first.info.engine == "native"
    for name in ("t", "q", "eta", "p_e", "zeta", "tau", "V"):
        assert np.array_equal(getattr(first, name), getattr(second, name))
    assert all(np.array_equal(first.actuators[k], second.actuators[k]) for k in first.actuators)
    assert first.entry_times == second.entry_times and first.n_rhs == second.n_rhs


def test_a_run_the_native_loop_does_not_cover_falls_back_and_says_why(rng):
    from test_native import Linear

    from uvms_pin.report import summary

    scenario = load_scenario(bundled("scenarios", "paper_square.toml"))
    result = simulate(scenario.robot, scenario.controller, scenario.q0, None, 0.5, progress=False, current=Linear(rng))
    assert result.info.engine == "python" and "current without a native twin" in result.info.engine_fallback
    assert "python engine" in repr(result)
    assert "the Python path ran: a current without a native twin" in summary(result)


def test_the_python_engine_when_asked():
    scenario = load_scenario(bundled("scenarios", "paper_square.toml"))
    result = scenario.run(duration=0.5, progress=False, engine="python")
    assert result.info.engine == "python" and result.info.engine_fallback is None


def test_an_unknown_engine_is_refused():
    from uvms_pin.errors import StateError

    scenario = load_scenario(bundled("scenarios", "paper_square.toml"))
    with pytest.raises(StateError, match="engine"):
        scenario.run(duration=0.5, progress=False, engine="fortran")


def test_an_implicit_method_runs_scipy_over_the_native_rhs():
    scenario = load_scenario(bundled("scenarios", "paper_square.toml"), {"simulation.method": "Radau"})
    native = scenario.run(duration=20.0, progress=False)
    python = scenario.run(duration=20.0, progress=False, engine="python")
    assert native.info.engine == "native"
    # the same scipy steps over rates equal to 1e-12: the runs agree far inside the integration tolerance
    assert np.max(np.abs(native.q - python.q)) < 1e-6
    assert list(native.monitors) == list(python.monitors)


def test_a_diverging_native_run_ends_as_the_python_run_does():
    """The speed bound, on accepted steps: the same error, at nearly the same time."""
    from uvms_pin.errors import SimulationError

    scenario = load_scenario(bundled("scenarios", "paper_square.toml"), {"simulation.max_speed": 0.05})
    times = {}
    for engine in ("native", "python"):
        with pytest.raises(SimulationError, match=r"diverged at t = .* \|zeta\| > 0\.05") as caught:
            scenario.run(duration=20.0, progress=False, engine=engine)
        assert caught.value.field == "zeta"
        times[engine] = float(str(caught.value).split("t = ")[1].split(" s")[0])
    assert abs(times["native"] - times["python"]) < ENTRY_TIME


def test_a_run_that_turns_past_the_rebase_angle_is_the_python_run():
    """The vehicle yaws by 2.5 rad: the tangent coordinates re-base on the way (at 1 rad), in C++ and in
    Python, and the runs still agree."""
    from uvms_pin import RegionController, simulate
    from uvms_pin.regions import Box, Sphere

    scenario = load_scenario(bundled("scenarios", "odin_3d.toml"))
    robot = scenario.robot
    controller = RegionController(
        robot,
        vehicle=[Box([2.5], [0.05], ("psi",), 200.0, "heading"), Sphere([0.0, 0.0, 0.5], 0.3, gain=5.0)],
        end_effector=[Sphere([0.0, 0.0, 0.5], 3.0, gain=1.0, name="near")],
        damping=[60.0, 0.5],
    )
    native, python = (
        simulate(robot, controller, scenario.q0, None, 60.0, progress=False, engine=engine)
        for engine in ("native", "python")
    )
    assert native.info.engine == "native"
    assert abs(native.eta[-1, 5] - 2.5) < 0.06  # turned into the heading band
    assert abs(native.entry_times["vehicle:heading"] - python.entry_times["vehicle:heading"]) < ENTRY_TIME
    assert np.max(np.abs(native.eta[-1] - python.eta[-1])) < POSITION


def test_an_entry_is_into_the_region_itself_not_its_margin():
    """With a margin the potential starts inside the region, but entry is crossing the region's own boundary
    (Region.boundary), on both engines."""
    from uvms_pin import RegionController, simulate
    from uvms_pin.regions import Box

    scenario = load_scenario(bundled("scenarios", "paper_square.toml"))
    c = scenario.controller
    regions = [
        [Box(r.center, r.half_widths, ("x", "z"), r.objectives[0].gain, r.name, margin=0.03) for r in s.regions]
        for s in c.region_sets
    ]
    controller = RegionController(scenario.robot, vehicle=regions[0], end_effector=regions[1], damping=c.damping)
    native, python = (
        simulate(scenario.robot, controller, scenario.q0, None, 600.0, progress=False, engine=engine)
        for engine in ("native", "python")
    )
    assert native.info.engine == "native"
    for region, time in python.entry_times.items():
        assert np.isfinite(time) and abs(native.entry_times[region] - time) < ENTRY_TIME


def test_an_allocation_proxqp_leaves_unsolved_ends_the_run_on_both_engines():
    """ProxQP held to one iteration cannot solve paper_square's saturated start: both engines end the run with
    a SimulationError that names the allocation's stage."""
    from uvms_pin.actuation import Actuation
    from uvms_pin.errors import SimulationError

    scenario = load_scenario(bundled("scenarios", "paper_square_thrusters.toml"))
    actuation = Actuation(scenario.robot, "bounded_least_squares")
    for problem in actuation.allocator._problems:  # the two stages, set up on first use
        problem.settings.max_iter = 1
    for engine in ("native", "python"):
        with pytest.raises(SimulationError, match=r"ProxQP stopped without a solution \(.*nearest wrench stage"):
            simulate(
                scenario.robot,
                scenario.controller,
                scenario.q0,
                None,
                5.0,
                progress=False,
                actuation=actuation,
                engine=engine,
            )


def test_another_method_through_the_thrusters_runs_scipy_over_the_native_rhs():
    """RK45 over the native right-hand side with its rotor states, the Python events and recording."""
    scenario = load_scenario(bundled("scenarios", "paper_square_thrusters.toml"), {"simulation.method": "RK45"})
    native, python = (scenario.run(duration=10.0, progress=False, engine=engine) for engine in ("native", "python"))
    assert native.info.engine == "native"
    # The rates agree to 1e-15 relative, not bit for bit, and RK45's error estimate on its first steps (of
    # 1e-6 s to 1e-4 s) is itself at round-off level: its step sizes then differ at 1e-8 relative (measured
    # at the step to t = 1.4e-3 s, numpy 2.4 and scipy 1.17), and the saturated allocation carries that on.
    # Measured over the 10 s: q within 7.7e-7 m, rotor states within 1.2e-6 of their largest; the bounds
    # leave 10x for another platform's round-off, far inside the run's tolerance (entries within 0.01 s,
    # positions within 1e-4 m, issue 17).
    assert np.max(np.abs(native.q - python.q)) < 1e-5
    assert np.max(np.abs(native.actuators["rotors"] - python.actuators["rotors"])) < 1e-5 * np.max(
        np.abs(python.actuators["rotors"])
    )
