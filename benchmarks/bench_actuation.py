"""One actuation step on ODIN's eight thrusters, native and Python, as ratios to Pinocchio's own ``aba``.

A step is what the closed loop's right-hand side asks of the actuation:
``command(tau)`` (allocation, and each thrust's steady command) then
``respond(rotor states, commands, joint torques)`` (thrusts, applied
generalized force, rotor rates), with the bounded least-squares allocator,
for a ``tau`` the thrusters can produce (the pseudo-inverse answer) and for
one beyond their reach (the two ProxQP stages). Timed, in interleaved
batches (``timing.batch_microseconds``):

* ``pinocchio.aba`` on the rigid model, from Python: the baseline;
* the C++ ``Actuation`` called from Python with its reused ``Command`` and
  ``Response`` (what a native loop runs, plus two calls' crossing);
* :class:`~uvms_pin.native_actuation.NativeActuation`, the checked Python boundary;
* the Python :class:`~uvms_pin.actuation.Actuation`.

Usage: python benchmarks/bench_actuation.py [--repeats N] [--number N]
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin
from bench_native import BASELINE
from timing import batch_microseconds, seeded_state

import uvms_pin
from uvms_pin import _native
from uvms_pin.actuation import Actuation
from uvms_pin.native_actuation import NativeActuation


def step_calls(robot, tau, state) -> dict:
    """The three ways to run one command + respond on ``tau`` at rotor ``state``."""
    python = Actuation(robot)
    native = NativeActuation(Actuation(robot))
    core, command, response = native.native, _native.Command(), _native.Response()
    still = np.zeros(6)  # the fins' flow: read with fins only

    def core_step():
        core.command(tau, state, still, None, command)
        core.respond_to(state, command, still, None, response)

    def boundary_step():
        out = native.command(tau)
        native.respond(state, out.commands, out.joint_torques)

    def python_step():
        out = python.command(tau)
        python.respond(state, out.commands, out.joint_torques)

    return {"C++ Actuation": core_step, "NativeActuation": boundary_step, "Python Actuation": python_step}


def main(argv=None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21, help="batches per call (default 21)")
    parser.add_argument("--number", type=int, default=500, help="calls per batch (default 500)")
    args = parser.parse_args(argv)

    robot = uvms_pin.load()
    rng = np.random.default_rng(0)
    q, zeta, tau = seeded_state(robot, rng)
    rigid_data = robot.model.createData()
    state = rng.normal(scale=50.0, size=Actuation(robot).state_size)
    calls = {BASELINE: lambda: pin.aba(robot.model, rigid_data, q, zeta, tau)}
    for regime, size in (("within reach", 10.0), ("saturated", 1e4)):
        wrench = np.r_[size * rng.normal(size=6), 5.0, -5.0]
        calls |= {f"{name}, {regime}": call for name, call in step_calls(robot, wrench, state).items()}
    for call in calls.values():  # warm up
        call()
    times = batch_microseconds(calls, args.repeats, args.number)
    baseline = np.median(times[BASELINE])
    print(f"ODIN's 8 thrusters, bounded least squares; medians of {args.repeats} batches of {args.number} steps")
    print(f"{'command + respond':<40}{'median (us)':>12}{'x aba':>9}")
    ratios = {}
    for name, values in times.items():
        ratios[name] = float(np.median(values) / baseline)
        print(f"{name:<40}{np.median(values):>12.2f}{ratios[name]:>9.2f}")
    for regime in ("within reach", "saturated"):
        speedup = ratios[f"Python Actuation, {regime}"] / ratios[f"C++ Actuation, {regime}"]
        print(f"{regime}: the C++ step is {speedup:.0f}x faster than the Python one")
    return ratios


if __name__ == "__main__":
    main()
