"""Closed-loop (or free) simulation on the configuration manifold.

The state is integrated with scipy's ``solve_ivp``. The configuration is not
a vector space (it holds a unit quaternion), so the integrator never adds to
it: it integrates ``delta``, the tangent vector from a reference
configuration ``q_ref``, with

    q = integrate(q_ref, delta),    delta_dot = dDifference(q_ref, q) zeta,

both from Pinocchio, and re-bases (``q_ref <- q``, ``delta <- 0``) whenever
the rotation part of ``delta`` grows past one radian, far from the
exponential map's singularity at 2 pi.

A controller is any object with ``torque(robot, q, zeta) -> tau`` (called
after ``robot``'s kinematic pass at ``(q, zeta)``, so it may read
``robot.data``). It may also offer ``acceleration(robot, q, zeta) ->
(tau, zeta_dot)``, the closed loop in one call (used instead when present), ``entry_conditions()`` (region name ->
``g(robot, q)``, <= 0 inside: recorded as entry events) and
``record(robot, q, zeta, eta, p_e) -> dict`` (values kept at each sample,
``"V"`` among them), as :class:`uvms_pin.controller.RegionController` does.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .errors import ModelFileNotFoundError, SimulationError, StateError

__all__ = ["simulate", "SimulationResult", "DEFAULT_RTOL", "DEFAULT_ATOL"]

#: Default relative and absolute tolerances of ``solve_ivp``: they keep the
#: positions of the paper's runs within about 1e-6 m of a reference computed
#: at 1e-12 (checked in tests/test_simulation.py).
DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-9
#: Rotation (rad) of the tangent coordinates past which the integrator re-bases.
_REBASE_ANGLE = 1.0
#: A region counts as entered once its condition (``max_j f_j``, in the
#: objectives' own units: m^2 for a sphere or box) is below minus this. Far
#: below the integration accuracy, and above the round-off (~1e-17) at which
#: the condition hovers when a point creeps up to a boundary from outside,
#: where an exact zero crossing would be ill-posed for the event locator.
_ENTRY_MARGIN = 1e-12


@dataclass
class SimulationResult:
    """A simulated run, sampled on a uniform time grid (time along axis 0).

    Attributes:
        t: (N,) time (s).
        q: (N, nq) configuration.
        eta: (N, 6) vehicle pose, NED, ZYX Euler angles (m, rad).
        p_e: (N, 6) end-effector pose, earth frame (m, rad).
        zeta: (N, nv) body twist and joint rates (m/s, rad/s).
        tau: (N, nv) applied generalized force (N, N m).
        V: (N,) the controller's Lyapunov function (J); NaN without one.
        monitors: name -> (N,) series the controller records (objective
            values ``f:<name>`` and potentials ``P:<name>``).
        entry_times: region name -> first time (s) it was entered (NaN: never).
        rest_time: first time (s) the speed ``|zeta|`` fell below
            ``rest_speed`` after the start (NaN: never).
        n_rhs: number of right-hand-side evaluations.
        wall_time: wall-clock time of the integration (s).
        metadata: free-form description (robot, scenario, tolerances).
    """

    t: np.ndarray
    q: np.ndarray
    eta: np.ndarray
    p_e: np.ndarray
    zeta: np.ndarray
    tau: np.ndarray
    V: np.ndarray
    monitors: dict[str, np.ndarray] = field(default_factory=dict)
    entry_times: dict[str, float] = field(default_factory=dict)
    rest_time: float = float("nan")
    n_rhs: int = 0
    wall_time: float = 0.0
    metadata: dict = field(default_factory=dict)

    _ARRAYS = ("t", "q", "eta", "p_e", "zeta", "tau", "V")

    def save(self, path) -> Path:
        """Write the result to ``path`` (``.npz``): arrays ``t q eta p_e zeta tau V``,
        then ``monitor:<name>`` and a JSON ``info`` record."""
        path = Path(path).with_suffix(".npz")  # numpy would add it anyway
        info = {
            "entry_times": self.entry_times,
            "rest_time": self.rest_time,
            "n_rhs": self.n_rhs,
            "wall_time": self.wall_time,
            "metadata": self.metadata,
        }
        arrays = {name: getattr(self, name) for name in self._ARRAYS}
        arrays.update({f"monitor:{name}": values for name, values in self.monitors.items()})
        np.savez(path, info=json.dumps(info), **arrays)
        return path

    @classmethod
    def load(cls, path) -> SimulationResult:
        """Read a result written by :meth:`save`."""
        path = Path(path)
        if not path.is_file():
            raise ModelFileNotFoundError("no such result file", source=path, field="path", value=str(path))
        with np.load(path, allow_pickle=False) as archive:
            info = json.loads(str(archive["info"]))
            arrays = {name: archive[name] for name in cls._ARRAYS}
            monitors = {key.split(":", 1)[1]: archive[key] for key in archive.files if key.startswith("monitor:")}
        return cls(
            **arrays,
            monitors=monitors,
            entry_times={k: float(v) for k, v in info["entry_times"].items()},
            rest_time=float(info["rest_time"]),
            n_rhs=int(info["n_rhs"]),
            wall_time=float(info["wall_time"]),
            metadata=info["metadata"],
        )

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time."""
        return (self.t[-1] - self.t[0]) / self.wall_time if self.wall_time > 0 else float("inf")


class _ZeroTorque:
    """Free motion: no control force."""

    def torque(self, robot, q, zeta):
        return robot._zero_v


class _Integration:
    """The ODE on the manifold, its events and its bookkeeping."""

    def __init__(self, robot, controller, q0, zeta0, rest_speed, max_speed, progress):
        self.robot, self.controller = robot, controller
        self.q_ref = q0
        self.y0 = np.r_[np.zeros(robot.nv), zeta0]
        self.rest_speed, self.max_speed = rest_speed, max_speed
        self.n_rhs = 0
        self.progress = progress

    def _acceleration(self, robot, q, zeta):
        fused = getattr(self.controller, "acceleration", None)
        if fused is not None:
            return fused(robot, q, zeta)[1]
        return robot._forward_dynamics_after_kinematics(q, zeta, self.controller.torque(robot, q, zeta))

    def configuration(self, y):
        return pin.integrate(self.robot.model, self.q_ref, y[: self.robot.nv])

    def rhs(self, t, y):
        self.n_rhs += 1
        robot, nv = self.robot, self.robot.nv
        zeta = y[nv:]
        if zeta.dot(zeta) > self.max_speed**2:
            raise SimulationError(
                f"diverged at t = {t:.6g} s: |zeta| > {self.max_speed:g}", source="simulate", field="zeta", value=zeta
            )
        q = self.configuration(y)
        robot._kinematics(q, zeta)
        try:  # the compiled dynamics check q and zeta for NaN themselves
            zeta_dot = self._acceleration(robot, q, zeta)
        except StateError as exc:
            raise SimulationError(f"failed at t = {t:.6g} s: {exc}", source="simulate", field="state", value=y) from None
        if self.progress is not None:
            self.progress.update(t)
        return np.concatenate((pin.dDifference(robot.model, self.q_ref, q, pin.ARG1).dot(zeta), zeta_dot))

    def rebase_event(self):
        def event(t, y):
            return _REBASE_ANGLE - np.linalg.norm(y[3:6])

        event.terminal = True
        return event

    def entry_events(self, conditions):
        events = []
        for condition in conditions.values():

            def event(t, y, condition=condition):
                return condition(self.robot, self.configuration(y))

            event.direction = -1.0
            events.append(event)
        return events

    def rest_event(self):
        nv = self.robot.nv

        def event(t, y):
            return np.linalg.norm(y[nv:]) - self.rest_speed

        event.direction = -1.0
        return event


class _Progress:
    """A tqdm bar over simulated time, shown only on a terminal."""

    def __init__(self, t_final, enabled):
        self.bar = None
        self.shown = 0.0
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=float(t_final), unit="s sim", leave=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s")

    def update(self, t):
        if self.bar is not None and t > self.shown + 0.05:
            self.bar.update(t - self.shown)
            self.shown = t

    def close(self):
        if self.bar is not None:
            self.bar.close()


def simulate(
    robot,
    controller=None,
    q0=None,
    zeta0=None,
    t_final: float = 10.0,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "DOP853",
    sample_rate: float = 50.0,
    rest_speed: float = 1e-3,
    max_speed: float = 1e3,
    progress: bool | None = None,
) -> SimulationResult:
    """Integrate the robot under a controller (or free) from ``(q0, zeta0)``.

    Args:
        robot: a :class:`uvms_pin.robot.Robot`.
        controller: object with ``torque(robot, q, zeta)``; None for free
            motion (``tau = 0``).
        q0: initial configuration (nq,); the robot's neutral one if None.
        zeta0: initial velocity (nv,); zero if None.
        t_final: duration (s), > 0.
        rtol, atol: ``solve_ivp`` tolerances.
        method: ``solve_ivp`` method (an explicit Runge-Kutta by default).
        sample_rate: output samples per second (Hz).
        rest_speed: ``|zeta|`` below which the system counts as at rest.
        max_speed: ``|zeta|`` above this stops the run as diverged.
        progress: show a progress bar; by default only on a terminal.

    Returns:
        A :class:`SimulationResult`.

    Raises:
        StateError: bad initial state.
        SimulationError: NaN or divergence during the run (with time and state).
    """
    controller = _ZeroTorque() if controller is None else controller
    q0 = robot._q(robot._q_neutral if q0 is None else q0, "simulate")
    zeta0 = robot._zero_v.copy() if zeta0 is None else robot._state("simulate", q0, zeta0)[1]
    if not t_final > 0:
        raise StateError("must be > 0 s", source="simulate", field="t_final", value=t_final)
    show = sys.stderr.isatty() if progress is None else progress
    bar = _Progress(t_final, show)
    run = _Integration(robot, controller, q0, zeta0, rest_speed, max_speed, bar)
    conditions = {
        name: (lambda robot, q, condition=condition: condition(robot, q) + _ENTRY_MARGIN)
        for name, condition in getattr(controller, "entry_conditions", dict)().items()
    }
    samples = np.linspace(0.0, t_final, int(round(t_final * sample_rate)) + 1)
    events = [run.rebase_event(), run.rest_event(), *run.entry_events(conditions)]
    names = list(conditions)
    # a region already reached at the start counts as entered at t = 0
    robot._kinematics(q0, zeta0)
    entry = {name: 0.0 if condition(robot, q0) <= 0 else float("nan") for name, condition in conditions.items()}
    rest_time = float("nan")
    times, configurations, velocities = [], [], []
    t, y = 0.0, run.y0
    run.rhs(0.0, y)  # compiles the kernels on a first use, outside the timed integration
    run.n_rhs = 0
    start = time.perf_counter()
    try:
        while True:
            grid = samples[(samples >= t) & (samples <= t_final)]
            try:
                solution = solve_ivp(run.rhs, (t, t_final), y, method=method, t_eval=grid, events=events, rtol=rtol, atol=atol)
            except ValueError as exc:  # scipy's event locator: an interpolant that disagrees with its own step
                raise SimulationError(
                    f"solve_ivp could not locate an event after t = {t:.6g} s ({exc}); try another method",
                    source="simulate", field="method", value=method,
                ) from None
            if not solution.success:
                raise SimulationError(solution.message, source="simulate", field="solve_ivp", value=solution.status)
            times.append(solution.t)
            configurations.extend(run.configuration(yk) for yk in solution.y.T)
            velocities.append(solution.y[robot.nv :].T)
            if np.isnan(rest_time) and solution.t_events[1].size:
                rest_time = float(solution.t_events[1][0])
            for name, event_times in zip(names, solution.t_events[2:]):
                if np.isnan(entry[name]) and event_times.size:
                    entry[name] = float(event_times[0])
            if solution.status != 1:  # reached t_final
                break
            # re-base on the manifold and carry on from the event
            t, y_end = float(solution.t_events[0][0]), solution.y_events[0][0]
            run.q_ref, y = run.configuration(y_end), np.r_[np.zeros(robot.nv), y_end[robot.nv :]]
            samples = samples[samples > t]
    finally:
        bar.close()
    wall = time.perf_counter() - start
    return _record(
        robot, controller, np.concatenate(times), np.array(configurations), np.vstack(velocities),
        entry, rest_time, run.n_rhs, wall, rtol, atol, method,
    )


def _record(robot, controller, t, q, zeta, entry, rest_time, n_rhs, wall, rtol, atol, method) -> SimulationResult:
    """Evaluate everything worth keeping at the samples."""
    record = getattr(controller, "record", None)
    eta, p_e, tau, records = [], [], [], []
    for qk, zk in zip(q, zeta):
        robot._kinematics(qk, zk)  # one pass per sample serves every value below
        eta_k, p_e_k, _ = robot._task_space_from_data(qk)
        eta.append(eta_k.copy())
        p_e.append(p_e_k.copy())
        tau.append(np.array(controller.torque(robot, qk, zk), dtype=float))
        records.append(record(robot, qk, zk, eta[-1], p_e[-1]) if record else {})
    monitors = {name: np.array([r[name] for r in records], dtype=float) for name in (records[0] if records else {})}
    V = monitors.pop("V", np.full(len(t), np.nan))
    return SimulationResult(
        t=t,
        q=q,
        eta=np.array(eta),
        p_e=np.array(p_e),
        zeta=zeta,
        tau=np.array(tau),
        V=V,
        monitors=monitors,
        entry_times=entry,
        rest_time=rest_time,
        n_rhs=n_rhs,
        wall_time=wall,
        metadata={"robot": robot.name, "rtol": rtol, "atol": atol, "method": method},
    )
