"""What the micro-benchmarks share: the interleaved batches that time the calls, and the seeded state they
are timed at (Pinocchio's ``aba`` among the calls, so that every figure is a ratio measured in the same run)."""

from __future__ import annotations

import timeit

import numpy as np


def batch_microseconds(calls: dict, repeats: int, number: int) -> dict[str, np.ndarray]:
    """Time per call (us) of each callable in each batch, batches interleaved across callables (so that the
    machine's load shifts every callable alike)."""
    times = {name: [] for name in calls}
    for _ in range(repeats):
        for name, call in calls.items():
            times[name].append(timeit.timeit(call, number=number) / number * 1e6)
    return {name: np.array(values) for name, values in times.items()}


def seeded_state(robot, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q, zeta, tau)`` drawn from ``rng``: the vehicle near the origin at attitudes within 0.5 rad, the
    joints within 1 rad, and unit-scale velocities and forces."""
    q = robot.configuration(np.r_[rng.normal(size=3), rng.uniform(-0.5, 0.5, 3)], rng.uniform(-1, 1, robot.n_joints))
    zeta, tau = rng.normal(size=(2, robot.nv))
    return q, zeta, tau
