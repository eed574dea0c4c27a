"""Integration on the manifold: accuracy of the defaults, re-basing, errors, results on disk."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import refused

import uvms_pin
from uvms_pin import errors
from uvms_pin.report import summary
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import SimulationResult


@pytest.fixture(scope="module")
def square():
    return load_scenario("paper_square")


def test_default_tolerances_give_micrometres(square):
    run = square.run(duration=60.0, progress=False)
    reference = uvms_pin.simulate(
        square.robot,
        square.controller,
        square.q0,
        square.zeta0,
        60.0,
        rtol=1e-12,
        atol=1e-13,
        sample_rate=square.options["options"].sample_rate,
    )
    error = max(
        np.abs(run.eta[:, :3] - reference.eta[:, :3]).max(), np.abs(run.p_e[:, :3] - reference.p_e[:, :3]).max()
    )
    assert error < 1e-6  # metres, over a run that travels 7 m at up to 3 m/s


def vehicle_alone(damping="0 0 0 0 0 0"):
    return uvms_pin.load_string(
        '<robot name="ball"><uvms_pin frame_convention="frd"/><link name="hull"><inertial><mass value="100"/>'
        '<inertia ixx="4" iyy="4" izz="4" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so"><link name="hull">'
        "<neutrally_buoyant>1</neutrally_buoyant><hydrodynamic_model><type>fossen</type>"
        f"<linear_damping>{damping}</linear_damping></hydrodynamic_model></link></plugin></gazebo></robot>",
        source="ball",
    )


def test_long_rotations_rebase_the_tangent_coordinates():
    """A free, symmetric body spinning at 3 rad/s for 4 s turns 12 rad: psi(t) = 3 t, wrapped."""
    ball = vehicle_alone()
    result = uvms_pin.simulate(ball, None, None, [0, 0, 0, 0, 0, 3.0], 4.0, rtol=1e-11, atol=1e-12, sample_rate=25)
    expected = np.angle(np.exp(3.0j * result.t))
    np.testing.assert_allclose(np.angle(np.exp(1j * (result.eta[:, 5] - expected))), 0, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(result.q[:, 3:7], axis=1), 1.0, atol=1e-14)


def test_result_round_trip(tmp_path, square):
    run = square.run(duration=5.0, progress=False)
    path = run.save(tmp_path / "run.npz")
    with np.load(path) as archive:
        for name in ("t", "q", "eta", "p_e", "zeta", "tau", "V"):
            assert archive[name].shape[0] == run.t.size  # time along the first axis
    loaded = SimulationResult.load(path)
    for name in ("t", "q", "eta", "p_e", "zeta", "tau", "V"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(run, name))
    np.testing.assert_equal(loaded.entry_times, run.entry_times)  # NaN-aware
    assert loaded.monitors.keys() == run.monitors.keys()
    assert loaded.metadata["scenario"] == "paper_square"
    # the result describes itself: its regions, its robot, its summary
    assert (
        [r.key for r in loaded.regions]
        == [r.key for r in run.regions]
        == ["vehicle:vehicle square", "end_effector:end-effector square"]
    )
    for saved, original in zip(loaded.regions, run.regions):
        np.testing.assert_array_equal(saved.distance, original.distance)
        assert [d.kind for d in saved.drawables] == [d.kind for d in original.drawables]
    robot = loaded.robot()
    np.testing.assert_array_equal(robot.mass_matrix(loaded.q[-1]), square.robot.mass_matrix(loaded.q[-1]))
    assert summary(loaded) == summary(run)


def test_missing_result_file(tmp_path):
    with pytest.raises(errors.ModelFileNotFoundError, match="nothing.npz"):
        SimulationResult.load(tmp_path / "nothing.npz")


def test_nan_stops_the_run_with_time_and_state(odin):
    class Broken:
        def torque(self, terms):
            return np.full(8, np.nan) if terms.zeta[0] > 0.05 else np.r_[10.0, np.zeros(7)]

    with pytest.raises(
        errors.SimulationError, match=r"(?s)simulate: state = array\(.*failed at t = [\d.]+ s: .*tau = .*NaN"
    ):
        uvms_pin.simulate(odin, Broken(), None, None, 10.0)


def test_divergence_stops_the_run(odin):
    class Push:
        def torque(self, terms):
            return 1e9 * np.ones(8)

    with pytest.raises(errors.SimulationError, match=r"diverged at t = [\d.e-]+ s: \|zeta\| > 1000"):
        uvms_pin.simulate(odin, Push(), None, None, 10.0)


def test_a_failed_event_location_is_a_simulation_error(odin, monkeypatch):
    # scipy's event locator raises a bare ValueError when an interpolant disagrees with its
    # own step (seen with LSODA); the run must end with our error, naming the method
    def solve_event_equation():  # the name of scipy's event locator
        raise ValueError("f(a) and f(b) must have different signs")

    def failing(*args, **kwargs):
        solve_event_equation()

    monkeypatch.setattr(uvms_pin.simulation.integrate, "solve_ivp", failing)
    with pytest.raises(
        errors.SimulationError, match=r"method = 'LSODA': solve_ivp could not locate an event after t = 0 s"
    ):
        uvms_pin.simulate(odin, None, None, None, 1.0, method="LSODA")


def test_a_controllers_own_value_error_is_not_blamed_on_the_event_locator(odin):
    class Broken:
        calls = 0

        def torque(self, terms):
            self.calls += 1
            if self.calls > 10:  # inside solve_ivp, not in the first (compiling) call before it
                raise errors.GainError("must be positive", source="Broken", field="gain", value=-1.0)
            return terms.g

    with pytest.raises(errors.GainError, match="Broken: gain = -1.0: must be positive"):
        uvms_pin.simulate(odin, Broken(), None, None, 1.0)


def test_bad_duration(odin):
    with pytest.raises(errors.StateError, match="simulate: t_final = 0.0: must be > 0"):
        uvms_pin.simulate(odin, None, None, None, 0.0)


def test_progress_bar_only_on_a_terminal(odin, capsys):
    uvms_pin.simulate(odin, None, None, None, 1.0)  # stderr is not a terminal under pytest
    assert capsys.readouterr().err == ""
    uvms_pin.simulate(odin, None, None, None, 1.0, progress=True)
    assert "/1.0 s" in capsys.readouterr().err  # the bar, over simulated time


def test_regions_reached_at_the_start_count_as_entered_at_zero(odin, square):
    q0 = odin.configuration([5.5, 0, 5.3, 0, 0, 0], [-1.6167, 1.1726])
    run = uvms_pin.simulate(odin, square.controller, q0, None, 2.0)
    assert run.entry_times["vehicle:vehicle square"] == 0.0


def test_the_right_hand_side_reads_a_strided_state_as_a_contiguous_one(square, rng):
    # scipy's implicit methods estimate their Jacobian on columns of a matrix: strided views of y
    loop = uvms_pin.ClosedLoop(uvms_pin.Plant(square.robot), square.controller, square.q0)
    y = np.r_[0.01 * rng.normal(size=square.robot.nv), 0.1 * rng.normal(size=square.robot.nv)]
    columns = np.repeat(y[:, None], 3, axis=1)
    assert not columns[:, 1].flags.c_contiguous
    assert np.array_equal(loop.rhs(0.0, columns[:, 1]), loop.rhs(0.0, y))


def test_a_stiff_run_is_not_reported_as_diverged(monkeypatch):
    # An arm damping of 3e3 makes the explicit method's trial stages overshoot far past max_speed while
    # every accepted step stays below 1 m/s: the bound is checked on accepted steps only, so the run ends
    # with the stiffness hint, not "diverged at t = 0.0001 s" as when trial stages were checked.
    monkeypatch.setattr(uvms_pin.simulation.watch, "_STIFF_MIN_CALLS", 2000)  # the rate is reached within 0.05 s
    scenario = load_scenario("paper_square", {"controller.damping": [35.0, 3000.0], "simulation.sample_rate": 100.0})
    with pytest.warns(UserWarning, match="the run looks stiff"):
        result = scenario.run(duration=0.05, progress=False)
    assert np.abs(result.zeta).max() < 1.0 and result.metadata["stiff"] > uvms_pin.simulation.STIFF_RHS_RATE


def test_a_start_past_the_speed_bound_has_diverged_at_once(odin):
    zeta0 = np.r_[2000.0, np.zeros(odin.nv - 1)]
    with pytest.raises(errors.SimulationError, match=r"diverged at t = 0 s: \|zeta\| > 1000"):
        uvms_pin.simulate(odin, None, None, zeta0, 1.0, progress=False)


def test_a_record_value_that_stops_being_a_number_later_in_a_run_is_named(odin):
    class Late:
        def torque(self, terms):
            return terms.g

        def record(self, terms):
            return {"late": 1.0 if terms.t < 0.5 else "soon"}

    with pytest.raises(
        errors.StateError, match=r"simulate: controller.record\(\)\['late'\] = 'soon': must be a number"
    ):
        uvms_pin.simulate(odin, Late(), None, None, 1.0, progress=False)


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
    with refused(error, field):
        uvms_pin.simulate(**arguments)


@pytest.mark.parametrize("rtol", [1.0, 2.5, 1e308])
def test_a_relative_tolerance_of_one_or_more_is_refused(odin, rtol):
    # with rtol >= 1 any step passes, and the run "diverges" for no reason of its own
    with pytest.raises(errors.StateError, match=r"simulate: rtol = .*: must be below 1"):
        uvms_pin.simulate(odin, None, None, None, 0.1, rtol=rtol, progress=False)


# -- reproducibility ---------------------------------------------------------------------------------
# The same input gives the same answer, bit for bit, in one process and in fresh ones (whose heaps
# lie elsewhere: address-space layout is randomised per process). Why the allocator needed
# ProxSuite's baseline build: test_allocation.py, and docs/thrusters.md.


#: A short run of the thruster scenario: long enough that the allocation saturates and the
#: adaptive steps depend on every bit of the thrusts (the issue's n_rhs differed within 20 s).
_SECONDS = 5.0


_RUN = f"""
import hashlib, numpy as np
from uvms_pin.scenario import load_scenario
result = load_scenario("paper_square_thrusters", {{"scenario.duration": {_SECONDS}}}).run(progress=False)
digest = hashlib.sha256()
for array in (result.t, result.q, result.zeta, result.tau):
    digest.update(np.ascontiguousarray(array).tobytes())
print(result.n_rhs, digest.hexdigest())
"""


def _fingerprint(result) -> tuple[int, str]:
    digest = hashlib.sha256()
    for array in (result.t, result.q, result.zeta, result.tau):
        digest.update(np.ascontiguousarray(array).tobytes())
    return result.n_rhs, digest.hexdigest()


def test_same_run_same_bits_in_one_process_and_in_three_others(tmp_path):
    """5 s of paper_square_thrusters, twice here and once in each of three fresh processes; the first of
    those compiles every numba kernel anew (an empty NUMBA_CACHE_DIR), the others load them from the
    cache: kernels compiled and kernels loaded give the same bits."""
    here = [
        _fingerprint(load_scenario("paper_square_thrusters", {"scenario.duration": _SECONDS}).run(progress=False))
        for _ in range(2)
    ]
    fresh = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    others = [
        subprocess.run([sys.executable, "-c", _RUN], capture_output=True, text=True, check=True, env=env).stdout.split()
        for env in (fresh, None, None)
    ]
    assert any((tmp_path / "numba").rglob("*.nbi")), "the first process did not compile its kernels"
    assert here[0] == here[1]
    assert all((int(n), digest) == here[0] for n, digest in others), (here, others)


@pytest.mark.parametrize("engine", ["native", "python"])
def test_a_state_that_stops_being_finite_stops_the_run_with_it(odin, engine):
    class Runaway:
        """A controller whose own state's rate is NaN: nothing in the model catches it, the solve loop does."""

        def initial_state(self):
            return np.zeros(1)

        def state_rate(self, terms, state):
            return np.array([np.nan])

        def torque(self, terms, state):
            return terms.g

    # solve_ivp gives up, or the native DOP853 does, at the first step: every trial rate is NaN
    with pytest.raises(
        errors.SimulationError,
        match=r"simulate: state = .*: (the state is not finite|solve_ivp gave up|the integrator gave up)",
    ):
        uvms_pin.simulate(odin, Runaway(), None, None, 1.0, progress=False, engine=engine)
