"""Closed-loop (or free) simulation on the configuration manifold.

The state is integrated with scipy's ``solve_ivp``. The configuration is not
a vector space (it holds a unit quaternion), so the integrator never adds to
it: it integrates ``delta``, the tangent vector from a reference
configuration ``q_ref``, with

    q = integrate(q_ref, delta),    delta_dot = dDifference(q_ref, q) zeta,

both from Pinocchio, and re-bases (``q_ref <- q``, ``delta <- 0``) whenever
the rotation part of ``delta`` grows past one radian, far from the
exponential map's singularity at 2 pi.

The controller is anything with ``torque(terms) -> tau``
(:mod:`uvms_pin.controller` states the protocol): at each evaluation of the
right-hand side the model is evaluated once (:meth:`Robot.evaluate
<uvms_pin.robot.Robot.evaluate>`), the controller reads that evaluation,
and its force goes into the same evaluation's forward dynamics. That is the
one closed-loop path. A controller with a state of its own (an integrator)
adds it to the integrated state: ``y = [delta, zeta, controller state]``.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .errors import SimulationError, StateError
from .result import CURRENT_MONITORS, RegionRecord, SimulationResult
from .validation import choice, number

__all__ = ["simulate", "SimulationResult", "DEFAULT_RTOL", "DEFAULT_ATOL", "METHODS"]

#: Default relative and absolute tolerances of ``solve_ivp``: they keep the
#: positions of the paper's runs within about 1e-6 m of a reference computed
#: at 1e-12 (checked in tests/test_simulation.py).
DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-9
#: The ``solve_ivp`` methods.
METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
#: Rotation (rad) of the tangent coordinates past which the integrator re-bases.
_REBASE_ANGLE = 1.0
#: A region counts as entered once its condition (``max_j f_j``, in the
#: objectives' own units: m^2 for a sphere or box) is below minus this. Far
#: below the integration accuracy, and above the round-off (~1e-17) at which
#: the condition hovers when a point creeps up to a boundary from outside,
#: where an exact zero crossing would be ill-posed for the event locator.
_ENTRY_MARGIN = 1e-12


@dataclass(frozen=True)
class Actuated:
    """What the actuators did at one evaluation (N, N m; commands in the thrusters' units).

    Attributes:
        requested: (nv,) the controller's force (for a controller that
            commands the thrusters itself, the applied force).
        commands: (m,) the thruster commands.
        thrusts: (m,) the thrusts the rotors deliver.
        applied: (nv,) the generalized force that reaches the plant.
        rotor_rate: the rotor states' rates.
        saturated: True when the allocation put a thrust at a limit (or the
            controller's own commands ask for more than a thruster gives).
    """

    requested: np.ndarray
    commands: np.ndarray
    thrusts: np.ndarray
    applied: np.ndarray
    rotor_rate: np.ndarray
    saturated: bool


class _ZeroTorque:
    """Free motion: no control force."""

    def torque(self, terms):
        return terms.robot.data.zero_v


class _Integration:
    """The ODE on the manifold, its events and its bookkeeping.

    The state is ``y = [delta (nv), zeta (nv), controller state (k), rotor states (r)]``:
    the controller's own state if it has one, the thrusters' rotors with an actuation.
    """

    def __init__(self, robot, controller, q0, zeta0, rest_speed, max_speed, progress, current=None, actuation=None):
        self.robot, self.controller, self.current, self.actuation = robot, controller, current, actuation
        self.q_ref = q0
        initial = getattr(controller, "initial_state", None)
        state = np.zeros(0) if initial is None else np.asarray(initial(), dtype=float).reshape(-1)
        #: whether the controller has a state of its own
        self.stateful = state.size > 0
        rotors = np.zeros(0 if actuation is None else actuation.state_size)  # the rotors start at rest
        nv = robot.nv
        self.control = slice(2 * nv, 2 * nv + state.size)
        self.rotors = slice(self.control.stop, self.control.stop + rotors.size)
        #: the controller gives thruster commands itself (actuator_commands) instead of a force to allocate
        self.direct = actuation is not None and callable(getattr(controller, "actuator_commands", None))
        self.y0 = np.r_[np.zeros(nv), zeta0, state, rotors]
        self.rest_speed, self.max_speed, self.max_speed_squared = rest_speed, max_speed, max_speed**2
        self.n_rhs = 0
        self.progress = progress
        self._last = (None, None, None)  # (t, y, terms) of the last event evaluation

    def configuration(self, y):
        return pin.integrate(self.robot.model, self.q_ref, y[: self.robot.nv])

    def evaluate(self, t, y):
        """The model at ``(t, y)``; the events of one step share one evaluation."""
        last_t, last_y, terms = self._last
        if t != last_t or y is not last_y:
            nv = self.robot.nv
            terms = self.robot.evaluate(self.configuration(y), y[nv : 2 * nv], t=float(t), current=self.current)
            self._last = (t, y, terms)
        return terms

    def _arguments(self, terms, y):
        return (terms, y[self.control]) if self.stateful else (terms,)

    def torque(self, terms, y):
        """The controller's requested force at an evaluation (and its state, taken from ``y``)."""
        return self.controller.torque(terms, y[self.control]) if self.stateful else self.controller.torque(terms)

    def actuate(self, terms, y) -> Actuated:
        """What the actuators do at an evaluation: the request, the commands, the thrusts, the force applied."""
        actuation, rotors = self.actuation, y[self.rotors]
        if self.direct:
            commands, joints = self.controller.actuator_commands(*self._arguments(terms, y))
            requested, saturated = None, actuation.saturates(commands)
        else:
            requested = self.torque(terms, y)
            command = actuation.command(requested)
            commands, joints, saturated = command.commands, command.joint_torques, bool(command.allocation.saturated.any())
        thrusts = actuation.thrusts(rotors, commands)
        applied = actuation.generalized_force(thrusts, joints)
        rate = actuation.state_rate(rotors, commands)
        return Actuated(applied if requested is None else requested, np.asarray(commands, float), thrusts, applied, rate, saturated)

    def rhs(self, t, y):
        self.n_rhs += 1
        robot = self.robot
        nv = robot.nv
        zeta = y[nv : 2 * nv]
        if zeta.dot(zeta) > self.max_speed_squared:
            raise SimulationError(
                f"diverged at t = {t:.6g} s: |zeta| > {self.max_speed:g}", source="simulate", field="zeta", value=zeta
            )
        q = pin.integrate(robot.model, self.q_ref, y[:nv])
        try:
            terms = robot.evaluate(q, zeta, t=float(t), current=self.current, copy=False)  # q and zeta are fresh
            if self.actuation is None:
                zeta_dot, rotor_rate = terms.acceleration(self.torque(terms, y)), None
            else:
                actuated = self.actuate(terms, y)
                zeta_dot, rotor_rate = terms.acceleration(actuated.applied), actuated.rotor_rate
        except StateError as exc:
            raise SimulationError(f"failed at t = {t:.6g} s: {exc}", source="simulate", field="state", value=y) from None
        if self.progress is not None:
            self.progress.update(t)
        parts = [pin.dDifference(robot.model, self.q_ref, q, pin.ARG1).dot(zeta), zeta_dot]
        if self.stateful:
            parts.append(self.controller.state_rate(terms, y[self.control]))
        if rotor_rate is not None:
            parts.append(rotor_rate)
        return np.concatenate(parts)

    def rebase_event(self):
        def event(t, y):
            return _REBASE_ANGLE - np.linalg.norm(y[3:6])

        event.terminal = True
        return event

    def entry_events(self, conditions):
        events = []
        for condition in conditions.values():

            def event(t, y, condition=condition):
                return condition(self.evaluate(t, y))

            event.direction = -1.0
            events.append(event)
        return events

    def rest_event(self):
        nv = self.robot.nv

        def event(t, y):
            return np.linalg.norm(y[nv : 2 * nv]) - self.rest_speed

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
    current=None,
    actuation=None,
) -> SimulationResult:
    """Integrate the robot under a controller (or free) from ``(q0, zeta0)``.

    Args:
        robot: a :class:`uvms_pin.robot.Robot`.
        controller: anything with ``torque(terms) -> tau``
            (:class:`uvms_pin.controller.Controller`); None for free motion
            (``tau = 0``).
        q0: initial configuration (nq,); the robot's neutral one if None.
        zeta0: initial velocity (nv,); zero if None.
        t_final: duration (s), > 0.
        rtol, atol: ``solve_ivp`` tolerances.
        method: ``solve_ivp`` method (an explicit Runge-Kutta by default).
        sample_rate: output samples per second (Hz).
        rest_speed: ``|zeta|`` below which the system counts as at rest.
        max_speed: ``|zeta|`` above this stops the run as diverged.
        progress: show a progress bar; by default only on a terminal.
        current: an ocean current (:mod:`uvms_pin.currents`), or None for still water.
        actuation: an :class:`~uvms_pin.actuation.Actuation` (or the name of
            an allocator, for the robot's own thrusters): the controller's
            force then goes through the allocation, the thruster commands,
            the rotors' dynamics (their states join the integrated state,
            starting at rest) and the thrust, and the arm's torques are
            clipped to their effort limits; None to apply the force as it is.

    Returns:
        A :class:`SimulationResult`.

    Raises:
        StateError: bad initial state.
        SimulationError: NaN or divergence during the run (with time and state).
    """
    options = _options(robot, controller, t_final, rtol, atol, method, sample_rate, rest_speed, max_speed)
    controller = _ZeroTorque() if controller is None else controller
    actuation = _actuation(robot, actuation)
    try:
        start_terms = robot.evaluate(robot.neutral_configuration if q0 is None else q0, zeta0, current=current)
    except StateError as exc:
        field = {"q": "q0", "zeta": "zeta0"}.get(exc.field, exc.field)
        raise StateError(exc.reason, source="simulate", field=field, value=exc.value) from None
    q0, zeta0 = start_terms.q, start_terms.zeta
    show = sys.stderr.isatty() if progress is None else progress
    bar = _Progress(t_final, show)
    run = _Integration(robot, controller, q0, zeta0, rest_speed, max_speed, bar, current, actuation)
    conditions = {
        name: (lambda terms, condition=condition: condition(terms) + _ENTRY_MARGIN)
        for name, condition in getattr(controller, "entry_conditions", dict)().items()
    }
    samples = np.linspace(0.0, t_final, int(round(t_final * sample_rate)) + 1)
    events = [run.rebase_event(), run.rest_event(), *run.entry_events(conditions)]
    names = list(conditions)
    # a region already reached at the start counts as entered at t = 0
    entry = {name: 0.0 if condition(start_terms) <= 0 else float("nan") for name, condition in conditions.items()}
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
            velocities.append(solution.y[robot.nv :].T)  # zeta, then the controller's state
            if np.isnan(rest_time) and solution.t_events[1].size:
                rest_time = float(solution.t_events[1][0])
            for name, event_times in zip(names, solution.t_events[2:]):
                if np.isnan(entry[name]) and event_times.size:
                    entry[name] = float(event_times[0])
            if solution.status != 1:  # reached t_final
                break
            # re-base on the manifold and carry on from the event
            t, y_end = float(solution.t_events[0][0]), solution.y_events[0][0]
            run.q_ref, y = run.configuration(y_end), np.r_[np.zeros(robot.nv), y_end[robot.nv :]]  # delta back to zero
            samples = samples[samples > t]
    finally:
        bar.close()
    wall = time.perf_counter() - start
    options["current"] = None if current is None else current.describe()
    options["actuation"] = None if actuation is None else actuation.describe()
    return _record(run, np.concatenate(times), np.array(configurations), np.vstack(velocities), entry, rest_time, wall, options)


def _actuation(robot, actuation):
    """The run's :class:`~uvms_pin.actuation.Actuation` (built from an allocator's name), or None."""
    from .actuation import Actuation

    if actuation is None or isinstance(actuation, Actuation):
        if actuation is not None and actuation.robot is not robot and actuation.robot.nv != robot.nv:
            raise StateError(f"is for a robot with nv = {actuation.robot.nv}, not {robot.nv}", source="simulate", field="actuation", value=actuation.robot.name)
        return actuation
    if isinstance(actuation, str):
        return Actuation(robot, actuation)
    raise StateError("must be an Actuation, the name of an allocator, or None", source="simulate", field="actuation", value=type(actuation).__name__)


def _options(robot, controller, t_final, rtol, atol, method, sample_rate, rest_speed, max_speed) -> dict:
    """The simulation's options, each checked by its own name before anything runs."""
    from .robot import Robot

    where = "simulate"
    if not isinstance(robot, Robot):
        raise StateError("must be a uvms_pin Robot", source=where, field="robot", value=type(robot).__name__)
    if controller is not None and not callable(getattr(controller, "torque", None)):
        raise StateError("must have a torque(terms) method (uvms_pin.controller.Controller)", source=where, field="controller", value=type(controller).__name__)
    options = {
        "t_final": number(t_final, field="t_final", source=where, positive=True),
        "rtol": number(rtol, field="rtol", source=where, positive=True),
        "atol": number(atol, field="atol", source=where, positive=True),
        "method": choice(method, METHODS, field="method", source=where),
        "sample_rate": number(sample_rate, field="sample_rate", source=where, positive=True),
        "rest_speed": number(rest_speed, field="rest_speed", source=where, positive=True),
        "max_speed": number(max_speed, field="max_speed", source=where, positive=True),
    }
    return {"robot": robot.name, **options}


def _record(run, t, q, states, entry, rest_time, wall, options) -> SimulationResult:
    """Evaluate everything worth keeping at the samples (``states``: ``y`` without ``delta``)."""
    robot, controller = run.robot, run.controller
    nv = robot.nv
    record = getattr(controller, "record", None)
    eta, p_e, tau, records, actuated = [], [], [], [], []
    for tk, qk, yk in zip(t, q, states):
        terms = robot.evaluate(qk, yk[:nv], t=float(tk), current=run.current)
        y = np.concatenate((robot.data.zero_v, yk))
        arguments = run._arguments(terms, y)
        eta.append(terms.eta)
        p_e.append(terms.p_e)
        if run.actuation is None:
            tau.append(np.array(run.torque(terms, y), dtype=float))
        else:
            actuated.append(run.actuate(terms, y))
            tau.append(actuated[-1].applied)
        values = record(*arguments) if record else {}
        if run.current is not None:
            values.update(zip(CURRENT_MONITORS, run.current.velocity(float(tk), terms.eta[:3])))
        records.append(values)
    monitors = {name: np.array([r[name] for r in records], dtype=float) for name in (records[0] if records else {})}
    V = monitors.pop("V", np.full(len(t), np.nan))
    eta, p_e = np.array(eta), np.array(p_e)
    regions = [
        RegionRecord.of(region_set, region, eta if region_set.point == "vehicle" else p_e)
        for region_set in getattr(controller, "region_sets", ())
        for region in region_set.regions
    ]
    return SimulationResult(
        t=t,
        q=q,
        eta=eta,
        p_e=p_e,
        zeta=states[:, :nv],
        tau=np.array(tau),
        V=V,
        monitors=monitors,
        entry_times=entry,
        rest_time=rest_time,
        n_rhs=run.n_rhs,
        wall_time=wall,
        metadata=options,
        regions=regions,
        model=robot.description,
        actuators=_actuator_series(run.actuation, actuated, states[:, run.rotors.start - nv : run.rotors.stop - nv]),
    )


def _actuator_series(actuation, actuated, rotors) -> dict:
    """The thrusters' series of a run with an actuation (:attr:`SimulationResult.actuators`)."""
    if actuation is None:
        return {}
    requested, applied = np.array([a.requested for a in actuated]), np.array([a.applied for a in actuated])
    thrusts = np.array([a.thrusts for a in actuated])
    return {
        "tau requested": requested,
        "unrealised": requested - applied,
        "commands": np.array([a.commands for a in actuated]),
        "thrusts": thrusts,
        "rotors": rotors,
        "saturated": np.array([a.saturated for a in actuated], dtype=float),
    }
