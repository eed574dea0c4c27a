"""The native plant's forward dynamics on ODIN, as ratios to Pinocchio's own ``aba``.

Times, each around the whole public call, in many short batches interleaved
so that the shared machine's noise falls on all of them alike:

* ``pinocchio.aba`` on the rigid model, from Python: the baseline;
* :meth:`NativePlant.forward_dynamics <uvms_pin.native.NativePlant.forward_dynamics>`
  in still water and in a uniform current;
* the Python evaluation's forward dynamics, ``robot.evaluate(q, zeta,
  data=...).acceleration(tau)`` (the reference the native plant is held to;
  :meth:`Robot.forward_dynamics <uvms_pin.robot.Robot.forward_dynamics>` is
  the native plant's call), in still water.

Each ratio compares two medians of the same run; the range is that of the
per-batch ratios (batch ``i`` of a call against batch ``i`` of ``aba``).

Usage: python benchmarks/bench_native.py [--repeats N] [--number N]
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin
from timing import batch_microseconds, seeded_state

import uvms_pin
from uvms_pin.currents import Uniform
from uvms_pin.native import NativePlant

#: Target of the compiled-loop issue (17): the native forward dynamics within 3x ``aba``.
TARGET_FORWARD_DYNAMICS = 3.0
BASELINE = "pinocchio.aba (rigid)"


def main(argv=None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=41, help="batches per call (default 41)")
    parser.add_argument("--number", type=int, default=2000, help="calls per batch (default 2000)")
    args = parser.parse_args(argv)

    robot = uvms_pin.load()
    plant = NativePlant(robot)
    rng = np.random.default_rng(0)
    q, zeta, tau = seeded_state(robot, rng)
    current = Uniform([0.3, -0.2, 0.1])
    rigid_data, working = robot.model.createData(), robot.create_data()
    calls = {
        BASELINE: lambda: pin.aba(robot.model, rigid_data, q, zeta, tau),
        "native forward_dynamics": lambda: plant.forward_dynamics(q, zeta, tau),
        "native, uniform current": lambda: plant.forward_dynamics(q, zeta, tau, current=current),
        "Python evaluation": lambda: robot.evaluate(q, zeta, data=working).acceleration(tau),
    }
    for call in calls.values():  # compile and warm up
        call()
    times = batch_microseconds(calls, args.repeats, args.number)
    baseline = times[BASELINE]
    print(f"ODIN + 2-link arm (nv = {robot.nv}); medians of {args.repeats} batches of {args.number} calls")
    print(f"{'call':<28}{'median (us)':>12}{'x aba':>9}{'range of x aba':>18}")
    ratios = {}
    for name, values in times.items():
        ratios[name] = float(np.median(values) / np.median(baseline))
        per_batch = values / baseline
        spread = f"{per_batch.min():.2f}-{per_batch.max():.2f}"
        print(f"{name:<28}{np.median(values):>12.2f}{ratios[name]:>9.2f}{spread:>18}")
    ratio = ratios["native forward_dynamics"]
    verdict = "met" if ratio <= TARGET_FORWARD_DYNAMICS else "NOT met"
    print(f"native forward_dynamics / aba = {ratio:.2f} (target <= {TARGET_FORWARD_DYNAMICS:g}: {verdict})")
    speedup = ratios["Python evaluation"] / ratio
    print(f"native forward_dynamics is {speedup:.1f}x faster than the Python evaluation")
    return ratios


if __name__ == "__main__":
    main()
