"""The figures of the compiled-loop issue (17) that exist today, each a ratio to ``pinocchio.aba`` in this run.

Every figure is timed around the whole public call (a run's recording
included) and divided by the median time of Pinocchio's own ``aba`` on the
same rigid model (ODIN, nv = 8), called from Python and measured in the same
run, in batches interleaved with the figure's own, so that the shared
machine's noise falls on both alike. For each figure:

* ``median``: the figure's median time per call (us), or per right-hand side
  for a whole run (its wall time over its right-hand-side count);
* ``x aba``: median over median, and the range of the per-batch (per-run)
  ratios, each batch against the ``aba`` batch next to it;
* ``engine``: what computed it (``native``: one call into ``uvms_pin._native``;
  ``python``: the Python evaluation and numba kernels; a run's is the one its
  result records, ``python`` for a result that records none).

The figures are printed as a table and, with ``--json``, saved for
``benchmarks/readme_table.py``, which writes the README's performance table
(``make bench`` then ``make readme-bench``).

Usage: python benchmarks/bench_figures.py [--repeats N] [--number N] [--runs N] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import time
import timeit
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from timing import batch_microseconds, seeded_state

import uvms_pin
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import ClosedLoop, Plant

#: The scenarios run whole, and the figures in the order they are printed (``benchmarks/readme_table.py``'s rows).
RUNS = ("paper_square", "paper_square_thrusters")
#: The Python controllers paper_square's robot runs whole under, from its start, for its duration, on each
#: engine (issue 17's "a Python controller on the native plant"): its region law as a subclass (the same run,
#: the paper's law and record in Python) and a user's PD on the vehicle's pose (a light law, no record).
PYTHON_CONTROLLERS = ("paper_square's law in Python", "a Python PD on paper_square")
PYTHON_CONTROLLER = {
    (controller, engine): f"{controller}, {engine} engine"
    for controller in PYTHON_CONTROLLERS
    for engine in ("python", "native")
}
NAMES = (
    "forward_dynamics getter",
    "NativePlant.forward_dynamics",
    "Python evaluation, acceleration",
    "mass_matrix getter",
    "jacobian getter",
    "one closed-loop right-hand side",
    *(f"{run}, whole run" for run in RUNS),
    *PYTHON_CONTROLLER.values(),
)
#: Targets of issue 17, as ratios to ``aba`` (per call, or per right-hand side of a whole run).
TARGETS = {"forward_dynamics getter": 3.0, "paper_square, whole run": 3.0}
#: Issue 17's target for a Python controller: its whole run on the native plant this many times faster.
PYTHON_CONTROLLER_SPEEDUP = 3.0
#: Issue 17's targets of whole runs as multiples of real time.
REAL_TIME_TARGETS = {"paper_square": 5000.0, "paper_square_thrusters": 2000.0}


@dataclass(frozen=True)
class Figure:
    """One figure: ``median`` (us per call or per right-hand side) and its ratio to ``aba``."""

    name: str
    engine: str
    median: float
    ratio: float
    low: float
    high: float
    note: str = ""


def _figure(name, engine, times, baseline, note="") -> Figure:
    """The figure of per-batch ``times`` against the ``baseline`` batches (us, one each)."""
    times, baseline = np.asarray(times), np.asarray(baseline)
    per_batch = times / baseline
    ratio = float(np.median(times) / np.median(baseline))
    target = TARGETS.get(name)
    if target is not None:
        note = f"{note}; " * bool(note) + f"target <= {target:g}: {'met' if ratio <= target else 'NOT met'}"
    return Figure(name, engine, float(np.median(times)), ratio, float(per_batch.min()), float(per_batch.max()), note)


def call_figures(repeats: int, number: int) -> list[Figure]:
    """The getter, the native plant, the Python evaluation and one closed-loop right-hand side, per call."""
    scenario = load_scenario("paper_square")
    robot = scenario.robot
    rng = np.random.default_rng(0)
    q, zeta, tau = seeded_state(robot, rng)
    plant, data, working = robot.native_plant, robot.model.createData(), robot.create_data()
    loop = ClosedLoop(Plant(robot), scenario.controller, scenario.q0)
    state = np.r_[np.zeros(robot.nv), 0.1 * np.ones(robot.nv)]
    calls = {
        "aba": lambda: pin.aba(robot.model, data, q, zeta, tau),
        "forward_dynamics getter": lambda: robot.forward_dynamics(q, zeta, tau),
        "NativePlant.forward_dynamics": lambda: plant.forward_dynamics(q, zeta, tau),
        "Python evaluation, acceleration": lambda: robot.evaluate(q, zeta, data=working).acceleration(tau),
        "mass_matrix getter": lambda: robot.mass_matrix(q),
        "jacobian getter": lambda: robot.jacobian(q),
        "one closed-loop right-hand side": lambda: loop.rhs(0.0, state),
    }
    engines = dict.fromkeys(calls, "native")
    engines["Python evaluation, acceleration"] = engines["one closed-loop right-hand side"] = "python"
    for call in calls.values():  # compile and warm up
        call()
    times = batch_microseconds(calls, repeats, number)
    baseline = times.pop("aba")
    return [_figure(name, engines[name], values, baseline) for name, values in times.items()]


def _engine(result) -> str:
    """The engine a run's result records (``python`` for a result that records none: today's only one)."""
    return str(getattr(result.info, "engine", None) or "python")


def _aba_batch(repeats: int, number: int):
    """A function timing one batch of ``pin.aba`` on ODIN's rigid model: the median of ``repeats`` (us)."""
    robot = uvms_pin.load()
    rng = np.random.default_rng(1)
    q, zeta, tau = robot.neutral_configuration, rng.normal(size=robot.nv), rng.normal(size=robot.nv)
    data = robot.model.createData()

    def aba_batch() -> float:
        return float(
            np.median(
                [
                    timeit.timeit(lambda: pin.aba(robot.model, data, q, zeta, tau), number=number) / number * 1e6
                    for _ in range(repeats)
                ]
            )
        )

    return aba_batch


def run_figures(runs: int, repeats: int, number: int) -> list[Figure]:
    """Whole ``simulate`` calls of the two square runs: per right-hand side against ``aba``, and real time."""
    aba_batch = _aba_batch(repeats, number)
    figures = []
    for name in RUNS:
        scenario = load_scenario(name)
        scenario.run(duration=1.0, progress=False)  # compile and warm up
        per_rhs, baseline, walls = [], [], []
        for _ in range(runs):
            baseline.append(aba_batch())
            start = time.perf_counter()
            result = scenario.run(progress=False)
            walls.append(time.perf_counter() - start)
            per_rhs.append(walls[-1] / result.n_rhs * 1e6)
        wall = float(np.median(walls))
        factor, target = scenario.duration / wall, REAL_TIME_TARGETS[name]
        note = (
            f"{scenario.duration:g} s in {wall:.2f} s: {factor:.0f}x real time "
            f"(target >= {target:g}x: {'met' if factor >= target else 'NOT met'}), {result.n_rhs} rhs"
        )
        figures.append(_figure(f"{name}, whole run", _engine(result), per_rhs, baseline, note))
    return figures


class _PythonRegionLaw(uvms_pin.RegionController):
    """paper_square's region law as a Python controller: a subclass, which the native region law is not."""


class _PosePD(uvms_pin.Controller):
    """A user's PD on the vehicle's pose with g compensation: ``tau = g - J_eta^T K_p (eta - eta_goal) - K_d
    zeta``, reading eta, J, g and zeta (tests/test_controller.py's _HoldDepth without its integral)."""

    def __init__(self, robot, eta_goal):
        self.eta_goal = np.asarray(eta_goal, float)
        self.kp = np.array([200.0, 200.0, 200.0, 400.0, 400.0, 400.0])  # N/m, N m/rad
        self.kd = np.r_[np.full(6, 300.0), np.full(robot.n_joints, 0.5)]  # N s/m, N m s/rad

    def torque(self, terms, state):
        return terms.g - terms.J[:6].T @ (self.kp * (terms.eta - self.eta_goal)) - self.kd * terms.zeta


def _python_controller(name: str, scenario):
    """The controller of :data:`PYTHON_CONTROLLERS` named ``name``, for ``scenario`` (paper_square)."""
    robot, c = scenario.robot, scenario.controller
    if name == PYTHON_CONTROLLERS[0]:
        regions = {"vehicle": c.vehicle_regions.regions, "end_effector": c.end_effector_regions.regions}
        return _PythonRegionLaw(robot, **regions, damping=c.damping)
    return _PosePD(robot, robot.evaluate(scenario.q0).eta + [1.0, 0.0, 0.5, 0.0, 0.0, 0.0])


def python_controller_figures(runs: int, repeats: int, number: int) -> list[Figure]:
    """paper_square's robot under each Python controller, a whole run on each engine, interleaved: per
    right-hand side against ``aba``, and the native plant's speed-up (median wall over median wall)."""
    aba_batch = _aba_batch(repeats, number)
    scenario = load_scenario("paper_square")
    controllers = {name: _python_controller(name, scenario) for name in PYTHON_CONTROLLERS}

    def run(controller, engine: str):
        return uvms_pin.simulate(
            scenario.robot, controller, scenario.q0, None, scenario.duration, progress=False, engine=engine
        )

    for controller, engine in PYTHON_CONTROLLER:  # compile and warm up
        run(controllers[controller], engine)
    per_rhs, walls, results = ({key: [] for key in PYTHON_CONTROLLER} for _ in range(3))
    baseline = []
    for _ in range(runs):
        baseline.append(aba_batch())
        for key in PYTHON_CONTROLLER:
            start = time.perf_counter()
            results[key].append(run(controllers[key[0]], key[1]))
            walls[key].append(time.perf_counter() - start)
            per_rhs[key].append(walls[key][-1] / results[key][-1].n_rhs * 1e6)
    figures = []
    for (controller, engine), name in PYTHON_CONTROLLER.items():
        wall, result = float(np.median(walls[controller, engine])), results[controller, engine][-1]
        note = f"{scenario.duration:g} s in {wall:.2f} s, {result.n_rhs} rhs"
        if engine == "native":
            speedup = float(np.median(walls[controller, "python"])) / wall
            met = "met" if speedup >= PYTHON_CONTROLLER_SPEEDUP else "NOT met"
            note += f": {speedup:.1f}x the python engine's (target >= {PYTHON_CONTROLLER_SPEEDUP:g}x: {met})"
        figures.append(_figure(name, _engine(result), per_rhs[controller, engine], baseline, note))
    return figures


def table(figures: list[Figure]) -> str:
    """The figures as printed."""
    lines = [f"{'figure':<34}{'engine':>8}{'median (us)':>13}{'x aba':>9}{'range':>16}  note"]
    for f in figures:
        spread = f"{f.low:.2f}-{f.high:.2f}"
        lines.append(f"{f.name:<34}{f.engine:>8}{f.median:>13.2f}{f.ratio:>9.2f}{spread:>16}  {f.note}")
    return "\n".join(lines)


def main(argv=None) -> list[Figure]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=31, help="batches per call (default 31)")
    parser.add_argument("--number", type=int, default=1000, help="calls per batch (default 1000)")
    parser.add_argument("--runs", type=int, default=3, help="whole runs per scenario (default 3)")
    parser.add_argument("--json", type=Path, help="also save the figures here, for benchmarks/readme_table.py")
    args = parser.parse_args(argv)
    figures = call_figures(args.repeats, args.number) + run_figures(args.runs, args.repeats, args.number)
    figures += python_controller_figures(args.runs, args.repeats, args.number)
    assert tuple(f.name for f in figures) == NAMES, "NAMES lists the figures in their order"
    aba = "ratios to pinocchio.aba on ODIN's rigid model (nv = 8), from Python, measured in this run"
    print(f"Issue 17's figures: {aba}")
    print(table(figures))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        source = f"bench_figures.py: {args.repeats} batches of {args.number} calls, {args.runs} runs of each scenario"
        record = {"date": time.strftime("%Y-%m-%d"), "source": source, "figures": [asdict(f) for f in figures]}
        args.json.write_text(json.dumps(record, indent=1) + "\n")
        print(f"saved to {args.json}")
    return figures


if __name__ == "__main__":
    main()
