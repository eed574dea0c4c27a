"""The paper's square runs on the native engine, as ratios to Pinocchio's own ``aba`` and to real time.

For ``paper_square`` (the force applied as the law gives it) and ``paper_square_thrusters`` (through
ODIN's eight thrusters: bounded least-squares allocation on ProxQP, rotor dynamics), each repeat
times, back to back on the same shared machine:

* a batch of ``pinocchio.aba`` calls on the rigid model from Python (the baseline, as in
  ``bench_native.py``);
* one whole :func:`uvms_pin.simulate` call of the scenario (600 s simulated) on the native engine:
  checks, integration, events, sampling and recording, as a user calls it.

The run's cost per right-hand side (its wall time over its right-hand-side count, the integrator and the
recording included) is given as a multiple of that repeat's ``aba``, and the run as a multiple of real
time; medians over the repeats, with their ranges. One Python-engine run gives the speed-up.

The same figures for an AUV with fins (``lauv_fins``): UUV Simulator's LAUV (tests/data/lauv_gazebo) at
1.2 m/s from 10 m into a pitch and heading band for 5 s through its propeller and four fins
(pseudo-inverse with clipping over ``B(q, zeta)``), tests/test_native_fins.py's cruise.

Usage: python benchmarks/bench_native_loop.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time
import timeit
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

import uvms_pin
from uvms_pin.actuation import Actuation
from uvms_pin.controller import RegionController
from uvms_pin.regions import Box
from uvms_pin.scenario import load_scenario

#: Targets of the compiled-loop issue (17), per run: real-time factor, and ratio to aba per rhs (None: no target).
TARGETS = {"paper_square": (5000.0, 3.0), "paper_square_thrusters": (2000.0, None), "lauv_fins": (None, None)}
#: UUV Simulator's descriptions as fetched into the tests (tests/conftest.py's PACKAGES, the ones LAUV reads)
DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
LAUV_PACKAGES = {
    **{
        name: DATA / "uuv_simulator" / name
        for name in ("uuv_descriptions", "uuv_sensor_ros_plugins", "uuv_gazebo_ros_plugins")
    },
    "lauv_description": DATA / "lauv_gazebo" / "lauv_description",
}


def _met(value: float, target: float, above: bool) -> str:
    return "met" if (value >= target if above else value <= target) else "NOT met"


def scenario_figures(name: str, repeats: int) -> dict:
    """The figures of one scenario's whole native run (module docstring)."""
    scenario = _FinRun() if name == "lauv_fins" else load_scenario(name)
    robot = scenario.robot
    data = robot.model.createData()
    q, zeta, tau = scenario.q0, 0.1 * np.ones(robot.nv), np.ones(robot.nv)
    scenario.run(duration=1.0, progress=False)  # load and warm up
    aba, walls, per_rhs = [], [], []
    for _ in range(repeats):
        aba.append(timeit.timeit(lambda: pin.aba(robot.model, data, q, zeta, tau), number=20000) / 20000 * 1e6)
        began = time.perf_counter()
        run = scenario.run(progress=False)
        walls.append(time.perf_counter() - began)
        per_rhs.append(walls[-1] / run.n_rhs * 1e6 / aba[-1])
    began = time.perf_counter()
    python = scenario.run(progress=False, engine="python")
    python_wall = time.perf_counter() - began

    aba, walls, per_rhs = np.array(aba), np.array(walls), np.array(per_rhs)
    factors = scenario.duration / walls
    factor, ratio = float(np.median(factors)), float(np.median(per_rhs))
    real_time_target, rhs_target = TARGETS[name]
    print(f"{name}, {scenario.duration:g} s simulated, {run.info.engine} engine, {run.n_rhs} right-hand sides")
    print(f"  pinocchio.aba: {np.median(aba):.2f} us (range {aba.min():.2f}-{aba.max():.2f})")
    real_time_note = (
        "" if real_time_target is None else f"; target >= {real_time_target:g}x: {_met(factor, real_time_target, True)}"
    )
    print(
        f"  whole simulate call: {np.median(walls) * 1e3:.1f} ms (range {walls.min() * 1e3:.1f}-"
        f"{walls.max() * 1e3:.1f}) = {factor:.0f}x real time (range {factors.min():.0f}-{factors.max():.0f}"
        f"{real_time_note})"
    )
    rhs_note = "" if rhs_target is None else f"; target <= {rhs_target:g}x: {_met(ratio, rhs_target, False)}"
    print(
        f"  per right-hand side, integrator and recording included: {ratio:.2f}x pinocchio.aba (range "
        f"{per_rhs.min():.2f}-{per_rhs.max():.2f}{rhs_note})"
    )
    print(
        f"  the Python engine, once: {python_wall:.2f} s = {scenario.duration / python_wall:.0f}x real time "
        f"({python.info.engine}); native speed-up {python_wall / np.median(walls):.1f}x"
    )
    return {"real_time_factor": factor, "rhs_ratio": ratio, "speedup": python_wall / float(np.median(walls))}


class _FinRun:
    """LAUV's cruise through its fins (module docstring), a ``run(engine=...)`` as a scenario's."""

    duration = 5.0

    def __init__(self):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # each of LAUV's quirks is a warning (docs/fins.md)
            self.robot = uvms_pin.load(
                DATA / "lauv_gazebo" / "lauv_description" / "robots" / "default.xacro", packages=LAUV_PACKAGES
            )
        band = Box([0.0, 0.45], [0.05, 0.35], ("theta", "psi"), 50.0, "pitch and heading", margin=0.02)
        self.law = RegionController(
            self.robot, vehicle=[band], end_effector=[], damping=np.array([1.0, 10, 10, 5, 40, 20])
        )
        self.q0 = self.robot.configuration([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])

    def run(self, duration=None, progress=False, engine="native"):
        return uvms_pin.simulate(
            self.robot,
            self.law,
            self.q0,
            np.r_[1.2, np.zeros(5)],
            duration or self.duration,
            actuation=Actuation(self.robot, "pseudo_inverse_clipping"),
            sample_rate=5,
            progress=progress,
            engine=engine,
        )


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9, help="runs, each with its aba batch (default 9)")
    args = parser.parse_args(argv)
    return {name: scenario_figures(name, args.repeats) for name in TARGETS}


if __name__ == "__main__":
    main()
