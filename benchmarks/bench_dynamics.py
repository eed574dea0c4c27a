"""Cost of the model's main calls on ODIN, as ratios to Pinocchio's own ``aba``.

The machine is shared and noisy, so each call is timed in many short
batches, interleaved with the ``aba`` baseline, and medians are reported:
a ratio compares the two medians measured in the same run.

Usage: python benchmarks/bench_dynamics.py [--repeats N]
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin
from timing import batch_microseconds, seeded_state

import uvms_pin

#: Target of the model issue: forward dynamics within 10x ``aba``.
TARGET_FORWARD_DYNAMICS = 10.0


def main(argv=None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=41, help="batches per call (default 41)")
    parser.add_argument("--number", type=int, default=2000, help="calls per batch (default 2000)")
    args = parser.parse_args(argv)

    robot = uvms_pin.load()
    rng = np.random.default_rng(0)
    q, zeta, tau = seeded_state(robot, rng)
    rigid_data = robot.model.createData()
    calls = {
        "pinocchio.aba (rigid)": lambda: pin.aba(robot.model, rigid_data, q, zeta, tau),
        "forward_dynamics": lambda: robot.forward_dynamics(q, zeta, tau),
        "mass_matrix": lambda: robot.mass_matrix(q),
        "bias_forces": lambda: robot.bias_forces(q, zeta),
        "jacobian": lambda: robot.jacobian(q),
    }
    for call in calls.values():  # compile and warm up
        call()
    batches = batch_microseconds(calls, args.repeats, args.number)
    medians = {name: float(np.median(times)) for name, times in batches.items()}
    baseline = medians["pinocchio.aba (rigid)"]
    print(f"ODIN + 2-link arm (nv = {robot.nv}); median of {args.repeats} batches of {args.number} calls")
    print(f"{'call':<24}{'median (us)':>12}{'x aba':>9}")
    for name, value in medians.items():
        print(f"{name:<24}{value:>12.2f}{value / baseline:>9.2f}")
    ratio = medians["forward_dynamics"] / baseline
    verdict = "met" if ratio <= TARGET_FORWARD_DYNAMICS else "NOT met"
    print(f"forward_dynamics / aba = {ratio:.2f} (target <= {TARGET_FORWARD_DYNAMICS:g}: {verdict})")
    return {name: value / baseline for name, value in medians.items()}


if __name__ == "__main__":
    main()
