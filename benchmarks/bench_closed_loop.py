"""Closed-loop cost on the paper's square run, and a MuJoCo peer figure.

Reports:

* the wall time to simulate ``paper_square`` at the default accuracy, as a
  multiple of real time, and the number of right-hand-side evaluations;
* the median cost of one closed-loop right-hand side, as a ratio to
  ``pinocchio.aba`` on the same rigid model, measured in the same run, in
  still water, in a uniform current and through ODIN's thrusters (allocation,
  rotor dynamics), also as ratios to still water;
* the real-time factor of the saturated square run (``paper_square_thrusters``);
* for a peer figure, MuJoCo (the ``bench`` extra) stepping a model of the
  same vehicle and arm (same masses, lengths and inertias; MuJoCo's own
  ellipsoid fluid model with water's density and viscosity) over the same
  simulated time at a 1 ms step with its default integrator, with MuJoCo's loop in C (``nstep``) and no
  controller: a lower bound on what a controlled MuJoCo run would cost.

Medians of several repeats: the machine is shared and noisy.

Usage: python benchmarks/bench_closed_loop.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin
from timing import batch_microseconds

from uvms_pin.actuation import Actuation
from uvms_pin.currents import Uniform
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import ClosedLoop, Plant

#: Targets of the region-controller issue.
TARGET_REAL_TIME_FACTOR = 100.0
TARGET_RHS_RATIO = 15.0

MJCF = """
<mujoco model="odin_arm">
  <option timestep="0.001" density="1000" viscosity="0.0009" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="base_link" pos="0 0 0">
      <freejoint/>
      <inertial pos="0 0 -0.02" mass="125" diaginertia="4.805 4.805 4.805"/>
      <geom type="sphere" size="0.31" mass="0" fluidshape="ellipsoid"/>
      <body name="arm_link_1" pos="0.2 0 -0.2">
        <joint name="arm_joint_1" type="hinge" axis="0 -1 0" damping="0"/>
        <inertial pos="0.175 0 0" mass="0.5" diaginertia="1e-4 5.154167e-3 5.154167e-3"/>
        <geom type="cylinder" fromto="0 0 0 0.35 0 0" size="0.02" mass="0" fluidshape="ellipsoid"/>
        <body name="arm_link_2" pos="0.35 0 0">
          <joint name="arm_joint_2" type="hinge" axis="0 -1 0" damping="0"/>
          <inertial pos="0.15 0 0" mass="0.45" diaginertia="9e-5 3.42e-3 3.42e-3"/>
          <geom type="cylinder" fromto="0 0 0 0.30 0 0" size="0.02" mass="0" fluidshape="ellipsoid"/>
          <body name="load" pos="0.30 0 0">
            <inertial pos="0.025 0 0" mass="0.05" diaginertia="5.625e-6 1.322917e-5 1.322917e-5"/>
            <geom type="cylinder" fromto="0 0 0 0.05 0 0" size="0.015" mass="0" fluidshape="ellipsoid"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def median_wall(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def mujoco_wall(duration: float, repeats: int) -> float | None:
    try:
        import mujoco
    except ImportError:
        return None
    model = mujoco.MjModel.from_xml_string(MJCF)
    data = mujoco.MjData(model)

    def run():
        mujoco.mj_resetData(model, data)
        data.qvel[:3] = [0.2, 0.0, -0.1]
        mujoco.mj_step(model, data, nstep=round(duration / model.opt.timestep))

    return median_wall(run, repeats)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="full runs per timing (default 3)")
    parser.add_argument("--batches", type=int, default=31, help="batches for the right-hand side (default 31)")
    args = parser.parse_args(argv)

    scenario = load_scenario("paper_square")
    robot = scenario.robot
    scenario.run(duration=1.0, progress=False)  # compile and warm up
    results = []
    wall = median_wall(lambda: results.append(scenario.run(progress=False)), args.repeats)
    run = results[-1]
    factor = scenario.duration / wall

    controller = scenario.controller
    integration = ClosedLoop(Plant(robot), controller, scenario.q0)
    state = np.r_[np.zeros(robot.nv), 0.1 * np.ones(robot.nv)]
    in_current = ClosedLoop(Plant(robot, Uniform([-0.2, 0.0, 0.0])), controller, scenario.q0)
    actuated = ClosedLoop(Plant(robot, actuation=Actuation(robot)), controller, scenario.q0)
    rotors = np.r_[state, np.zeros(actuated.rotors.stop - state.size)]
    data = robot.model.createData()
    q, zeta, tau = scenario.q0, 0.1 * np.ones(robot.nv), np.ones(robot.nv)
    calls = {
        "aba": lambda: pin.aba(robot.model, data, q, zeta, tau),
        "rhs": lambda: integration.rhs(0.0, state),
        "rhs in a current": lambda: in_current.rhs(0.0, state),
        "rhs with thrusters": lambda: actuated.rhs(0.0, rotors),
    }
    for call in calls.values():
        call()
    times = batch_microseconds(calls, args.batches, 1000)
    aba, rhs, rhs_current, rhs_thrusters = (
        float(np.median(times[name])) for name in ("aba", "rhs", "rhs in a current", "rhs with thrusters")
    )
    saturated = load_scenario("paper_square_thrusters")
    saturated_runs = []
    saturated_wall = median_wall(lambda: saturated_runs.append(saturated.run(progress=False)), args.repeats)

    print(
        f"paper_square, {scenario.duration:g} s simulated, rtol {run.metadata['rtol']:g}, "
        f"atol {run.metadata['atol']:g}, {run.info.engine} engine (the right-hand sides below are the Python loop's)"
    )
    print(
        f"  wall time (median of {args.repeats}), integration plus recording the samples: {wall:.2f} s = "
        f"{factor:.0f}x real time "
        f"(target >= {TARGET_REAL_TIME_FACTOR:g}x: {'met' if factor >= TARGET_REAL_TIME_FACTOR else 'NOT met'})"
    )
    print(f"  of which the integration alone: {run.wall_time:.2f} s = {run.real_time_factor:.0f}x real time")
    print(f"  right-hand-side evaluations: {run.n_rhs}")
    print(
        f"  one closed-loop right-hand side: {rhs:.1f} us = {rhs / aba:.1f}x pinocchio.aba ({aba:.2f} us) "
        f"(target <= {TARGET_RHS_RATIO:g}x: {'met' if rhs / aba <= TARGET_RHS_RATIO else 'NOT met'})"
    )
    print(
        f"  the same in a uniform 0.2 m/s current: {rhs_current:.1f} us = {rhs_current / aba:.1f}x pinocchio.aba, "
        f"{rhs_current / rhs:.2f}x the still-water one"
    )
    print(
        "  the same through ODIN's eight thrusters "
        f"(bounded least squares, first-order rotors): {rhs_thrusters:.1f} us = "
        f"{rhs_thrusters / aba:.1f}x pinocchio.aba, {rhs_thrusters / rhs:.2f}x the direct one"
    )
    print(
        "  paper_square_thrusters (saturated for "
        f"{saturated_runs[-1].actuators['saturated'].mean() * saturated.duration:.1f} s): "
        f"{saturated_wall:.2f} s = {saturated.duration / saturated_wall:.0f}x "
        f"real time, {saturated_runs[-1].n_rhs} right-hand sides"
    )
    peer = mujoco_wall(scenario.duration, args.repeats)
    if peer is None:
        print("  MuJoCo: not installed (pip install 'uvms-pin[bench]')")
    else:
        print(
            f"  MuJoCo, same vehicle and arm, fluid model on, no controller, 1 ms steps: {peer:.2f} s "
            f"= {scenario.duration / peer:.0f}x real time; uvms-pin / MuJoCo wall time = {wall / peer:.2f}"
        )
    return {
        "real_time_factor": factor,
        "n_rhs": run.n_rhs,
        "rhs_ratio": rhs / aba,
        "rhs_current_ratio": rhs_current / aba,
        "rhs_thrusters_ratio": rhs_thrusters / aba,
        "saturated_real_time_factor": saturated.duration / saturated_wall,
        "mujoco_wall": peer,
    }


if __name__ == "__main__":
    main()
