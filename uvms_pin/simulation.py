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

Around the integration, and never inside the right-hand side:

* every option is checked by its own name before anything runs, and a run
  whose samples would not fit in memory is refused with an estimate of their
  size (:func:`sample_bytes`);
* a start outside the joints' limits is refused, and a run that leaves them
  is reported in ``metadata["joint_limits"]`` (:mod:`uvms_pin.limits`);
* a step whose state is not finite stops the run with that state;
* progress: a bar on a terminal, otherwise a line on stderr every
  :data:`PROGRESS_INTERVAL` seconds; and a run that looks stiff (more than
  :data:`STIFF_RHS_RATE` right-hand sides per simulated second with an
  explicit method) is told, once and early, to use an implicit one. The
  method is never switched behind the user's back: it is part of what made
  the result (``metadata["method"]``);
* Ctrl-C (SIGINT, in the main thread) stops the run at the end of the
  current step and raises :class:`SimulationInterrupted`, which carries the
  samples simulated so far as a result marked partial
  (``metadata["partial"]``); a second Ctrl-C interrupts at once.
"""

from __future__ import annotations

import inspect
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from numbers import Real
from pathlib import Path

import numpy as np
import pinocchio as pin
import scipy
from scipy.integrate import solve_ivp

from . import limits
from .errors import GainError, SimulationError, StateError
from .result import CURRENT_MONITORS, RegionRecord, SimulationResult
from .validation import choice, number, vector, warn

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_RTOL",
    "IMPLICIT_METHODS",
    "METHODS",
    "PROGRESS_INTERVAL",
    "STIFF_RHS_RATE",
    "SimulationInterrupted",
    "SimulationResult",
    "sample_bytes",
    "simulate",
]

#: Default relative and absolute tolerances of ``solve_ivp``: they keep the
#: positions of the paper's runs within about 1e-6 m of a reference computed
#: at 1e-12 (checked in tests/test_simulation.py).
DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-9
#: The ``solve_ivp`` methods, and those of them for stiff problems.
METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
IMPLICIT_METHODS = ("Radau", "BDF", "LSODA")
#: Right-hand sides per simulated second past which a run with an explicit method is told it
#: looks stiff. Measured here: the bundled scenarios take 120-500 (the paper's square run 121,
#: the work-class ROV with its arm 321), the square run with an arm damping K_vM = 1e3 takes
#: 119,000 with DOP853 against 540 with Radau (0.25 s of wall time for 5 s, not 30 s).
STIFF_RHS_RATE = 5000.0
#: The stiffness check waits for this many right-hand sides (a second or two of wall time),
#: so that the rate is measured past the start's transient.
_STIFF_MIN_CALLS = 20_000
#: Seconds of wall time between two progress lines when stderr is not a terminal.
PROGRESS_INTERVAL = 10.0
#: Right-hand sides between two looks at the clock (the progress object's own work).
_CHECK_EVERY = 200
#: The share of this machine's memory a run's samples may take.
_MEMORY_SHARE = 0.5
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
        state = _initial_state(controller)
        #: whether the controller has a state of its own
        self.stateful = state.size > 0
        if self.stateful:
            _check_stateful(controller)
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
        return (
            self.controller.torque(terms, y[self.control]) if self.stateful else self.controller.torque(terms)
        )  # no tuple: the hot path

    def actuate(self, terms, y) -> Actuated:
        """What the actuators do at an evaluation: the request, the commands, the thrusts, the force applied."""
        actuation, rotors = self.actuation, y[self.rotors]
        if self.direct:
            commands, joints = self.controller.actuator_commands(*self._arguments(terms, y))
            requested, saturated = None, actuation.saturates(commands)
        else:
            requested = self.torque(terms, y)
            command = actuation.command(requested)
            commands, joints, saturated = (
                command.commands,
                command.joint_torques,
                bool(command.allocation.saturated.any()),
            )
        thrusts, applied, rate = actuation.respond(rotors, commands, joints)
        return Actuated(
            applied if requested is None else requested, np.asarray(commands, float), thrusts, applied, rate, saturated
        )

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
            raise SimulationError(
                f"failed at t = {t:.6g} s: {exc}", source="simulate", field="state", value=y
            ) from None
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
    """Progress over simulated time, and the watch for a stiff run (module docstring).

    ``update`` is called once per right-hand side; every ``_CHECK_EVERY``
    calls it looks at the clock: it moves the bar, or writes a line to
    stderr every :data:`PROGRESS_INTERVAL` seconds, and checks the rate of
    right-hand sides per simulated second.

    Args:
        t_final: the run's duration (s).
        mode: ``"bar"`` (tqdm), ``"lines"`` (stderr) or None (nothing shown).
        method: the ``solve_ivp`` method (an implicit one is never told it is stiff).
    """

    def __init__(self, t_final, mode, method):
        self.t_final, self.mode, self.method = t_final, mode, method
        self.bar, self.shown = None, 0.0
        self.restart()
        #: right-hand sides per simulated second when the run was found stiff (None: it was not)
        self.stiff = None
        if mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(
                total=float(t_final), unit="s sim", leave=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s"
            )

    def restart(self):
        """Forget the calls made before the integration (the kernels' first, compiling, call)."""
        self.calls, self.next_check = 0, _CHECK_EVERY
        self.start = self.last_line = time.monotonic()

    def update(self, t):
        self.calls += 1
        if self.calls >= self.next_check:
            self.next_check += _CHECK_EVERY
            self._check(float(t))

    def _check(self, t):
        now = time.monotonic()
        if (
            self.stiff is None
            and self.method not in IMPLICIT_METHODS
            and self.calls >= _STIFF_MIN_CALLS
            and t > 0
            and self.calls / t > STIFF_RHS_RATE
        ):
            self.stiff = self.calls / t
            warn(
                f"simulate: {self.stiff:.0f} right-hand-side evaluations per simulated second with {self.method}: the run looks "
                f"stiff (a large damping or gain, or light links); an implicit method, method='Radau' (or 'BDF', 'LSODA'), "
                "is likely much faster",
                skip=(_SCIPY,),
            )
        if self.bar is not None and t > self.shown:
            self.bar.update(t - self.shown)
            self.shown = t
        if self.mode == "lines" and now - self.last_line >= PROGRESS_INTERVAL:
            self.last_line = now
            wall = now - self.start
            left = f", about {wall * (self.t_final - t) / t:.0f} s to go" if t > 0 else ""
            print(
                f"simulate: {t:.6g} of {self.t_final:g} s simulated ({100 * t / self.t_final:.0f} %) in {wall:.0f} s{left}",
                file=sys.stderr,
                flush=True,
            )

    def close(self):
        if self.bar is not None:
            self.bar.close()


_SCIPY = str(Path(scipy.__file__).resolve().parent)


def _progress_mode(progress) -> str | None:
    """``progress`` (True, False or None) as a :class:`_Progress` mode."""
    if progress is None:
        return "bar" if sys.stderr.isatty() else "lines"
    return "bar" if progress else None


class SimulationInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped :func:`simulate`; ``result`` holds what was simulated until then.

    A ``KeyboardInterrupt``, so that a script stops as it always does; the
    result is marked ``metadata["partial"] = True``, with the time it
    reached in ``metadata["interrupted_at"]`` (s).

    Attributes:
        result: the partial :class:`SimulationResult`.
    """

    def __init__(self, result):
        super().__init__(f"simulate: interrupted at t = {result.t[-1]:.6g} s of {result.metadata['t_final']:g} s")
        self.result = result


class _Interrupt:
    """Ctrl-C as a terminal event: the run stops at the end of the step in which it came.

    While installed (in the main thread, over Python's default SIGINT
    handler only), the first SIGINT sets a flag and the second raises
    ``KeyboardInterrupt`` at once. The event is 1 until the flag is seen;
    then it is ``t_seen - t``: zero at the step's end and positive before it,
    so scipy's root finder puts the event at that step's end.
    """

    def __init__(self):
        self.requested = False
        self.seen = None
        self.previous = None

    def __enter__(self):
        if (
            threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler
        ):
            self.previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def event(self):
        def event(t, y):
            if not self.requested:
                return 1.0
            if self.seen is None:
                self.seen = t
            return self.seen - t

        event.terminal = True
        return event


def sample_bytes(
    robot, t_final: float, sample_rate: float, states: int = 0, monitors: int = 0, regions: int = 0, thrusters: int = 0
) -> float:
    """An estimate of the memory (bytes) a run's samples take while its result is made.

    Per sample: ``t``, ``q``, ``eta``, ``p_e``, ``zeta``, ``tau`` and ``V``
    with their solver copy (``states`` extra state entries each), the
    ``monitors`` and ``regions`` series (the monitors first kept in a dict
    per sample, about 100 bytes an entry), the thrusters' series, and
    Python's overhead for the arrays kept per sample (about 400 bytes).
    """
    samples = t_final * sample_rate + 1.0
    nq, nv = robot.nq, robot.nv
    numbers = (
        1 + nq + 12 + 2 * nv + 1 + (2 * nv + states) + (nv + states) + monitors + regions + 2 * nv + 3 * thrusters + 1
    )
    return samples * (8.0 * numbers + 100.0 * monitors + 400.0)


def _memory_budget() -> float:
    """The bytes a run's samples may take: a share of this machine's memory (8 GiB if unknown)."""
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        memory = 16 * 2**30
    return _MEMORY_SHARE * memory


def _check_memory(run, start_terms, options, regions: int):
    """Refuse a run whose samples would not fit in memory, before anything is allocated."""
    record = getattr(run.controller, "record", None)
    monitors = len(_checked_record(record(*run._arguments(start_terms, run.y0)))) if record else 0
    thrusters = 0 if run.actuation is None else len(run.actuation.thrusters)
    states = run.y0.size - 2 * run.robot.nv
    needed = sample_bytes(
        run.robot,
        options["t_final"],
        options["sample_rate"],
        states,
        monitors + 3 * (run.current is not None),
        regions,
        thrusters,
    )
    budget = _memory_budget()
    if needed > budget:
        samples = options["t_final"] * options["sample_rate"] + 1
        raise SimulationError(
            f"asks for {samples:.3g} samples ({options['t_final']:g} s at {options['sample_rate']:g} Hz), about {_size(needed)} to keep "
            f"them, more than the {_size(budget)} this machine can give a run: lower t_final or sample_rate",
            source="simulate",
            field="sample_rate",
            value=options["sample_rate"],
        )


def _blame_gains(controller, start_terms) -> None:
    """After a failure at t = 0: name the region gain whose potential gradient overflows there, if one does.

    Raises:
        GainError: an objective's ``k max(0, f) df/dx`` is not finite at the start.
    """
    for region_set in getattr(controller, "region_sets", ()):
        x = start_terms.eta if region_set.point == "vehicle" else start_terms.p_e
        for objective in region_set.objectives:
            with np.errstate(all="ignore"):
                finite = np.all(np.isfinite(objective.potential_gradient(x)))
            if not finite:
                raise GainError(
                    f"makes the potential gradient of {objective.name!r} overflow at the start (f = {objective.value(x):.3g}): the force would not be finite",
                    source="simulate",
                    field=f"{region_set.point}:{objective.name} gain",
                    value=objective.gain,
                ) from None


def _initial_state(controller) -> np.ndarray:
    """The controller's own state at the start (k,), from its optional ``initial_state()``; empty without one."""
    initial = getattr(controller, "initial_state", None)
    if initial is None:
        return np.zeros(0)
    field = "controller.initial_state()"
    if not callable(initial):
        raise StateError(
            "must be a method returning the controller's state (k,)",
            source="simulate",
            field=field,
            value=type(initial).__name__,
        )
    state = initial()
    try:
        length = None if isinstance(state, (str, bytes, dict)) else len(state)
    except TypeError:  # a number, a 0-d array
        length = None
    if length is None:
        raise StateError("must return a vector of numbers (k,)", source="simulate", field=field, value=state)
    return vector(state, length, field=field, source="simulate")


def _check_stateful(controller) -> None:
    """A controller with a state needs ``state_rate(terms, state)`` and a ``torque(terms, state)`` that takes it."""
    if not callable(getattr(controller, "state_rate", None)):
        raise StateError(
            "is missing: a controller with a state (initial_state()) must give its rate",
            source="simulate",
            field="controller.state_rate",
            value=None,
        )
    try:
        inspect.signature(controller.torque).bind(None, None)
    except TypeError:
        raise StateError(
            "must take the controller's state: torque(terms, state) (it has an initial_state())",
            source="simulate",
            field="controller.torque",
            value=str(inspect.signature(controller.torque)),
        ) from None
    except ValueError:  # a builtin without a signature: it is called as it is
        pass


def _entry_conditions(controller) -> dict:
    """The controller's optional ``entry_conditions()``: names to callables."""
    conditions = getattr(controller, "entry_conditions", dict)()
    if not isinstance(conditions, dict):
        raise StateError(
            "must return a dict of name -> condition(terms)",
            source="simulate",
            field="controller.entry_conditions()",
            value=type(conditions).__name__,
        )
    for name, condition in conditions.items():
        if not isinstance(name, str) or not callable(condition):
            raise StateError(
                "must map names to functions condition(terms)",
                source="simulate",
                field=f"controller.entry_conditions()[{name!r}]",
                value=type(condition).__name__,
            )
    return conditions


def _checked_record(values) -> dict:
    """``record()``'s values at the start: a dict of names to numbers (each becomes a series)."""
    field = "controller.record()"
    if not isinstance(values, dict):
        raise StateError(
            "must return a dict of name -> number", source="simulate", field=field, value=type(values).__name__
        )
    for name, value in values.items():
        if not (
            isinstance(value, (Real, np.number))
            or (isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "biuf")
        ):
            raise StateError(
                "must be a number (each value becomes a series of the result)",
                source="simulate",
                field=f"{field}[{name!r}]",
                value=value,
            )
    return values


def _size(count: float) -> str:
    """A number of bytes in words (``"72.8 TiB"``)."""
    units = ("bytes", "KiB", "MiB", "GiB", "TiB")
    for unit in units[:-1]:
        if count < 1024:
            return f"{count:.3g} {unit}"
        count /= 1024
    return f"{count:.3g} {units[-1]}"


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
        progress: True for a progress bar, False for none; None (the
            default) for a bar on a terminal and a line on stderr every
            :data:`PROGRESS_INTERVAL` s of wall time otherwise.
        current: an ocean current (:mod:`uvms_pin.currents`), or None for still water.
        actuation: an :class:`~uvms_pin.actuation.Actuation` (or the name of
            an allocator, for the robot's own thrusters): the controller's
            force then goes through the allocation, the thruster commands,
            the rotors' dynamics (their states join the integrated state,
            starting at rest) and the thrust, and the arm's torques are
            clipped to their effort limits; None to apply the force as it is.

    Returns:
        A :class:`SimulationResult`; ``metadata["joint_limits"]`` says
        whether the joints stayed within their limits (:mod:`uvms_pin.limits`).

    Raises:
        StateError: a bad option (named), a bad initial state, or a start
            outside the joints' limits.
        SimulationError: samples that would not fit in memory (with an
            estimate), a non-finite state or divergence during the run (with
            the time and the state), or an integrator that gave up.
        SimulationInterrupted: Ctrl-C; it carries the partial result.
    """
    options = _options(robot, controller, t_final, rtol, atol, method, sample_rate, rest_speed, max_speed, progress)
    controller = _ZeroTorque() if controller is None else controller
    actuation = _actuation(robot, actuation)
    try:
        start_terms = robot.evaluate(robot.neutral_configuration if q0 is None else q0, zeta0, current=current)
    except StateError as exc:
        field = {"q": "q0", "zeta": "zeta0"}.get(exc.field, exc.field)
        raise StateError(exc.reason, source="simulate", field=field, value=exc.value) from None
    q0, zeta0 = start_terms.q, start_terms.zeta
    limits.check_within(robot, q0, source="simulate", field="q0")
    bar = _Progress(t_final, _progress_mode(progress), method)
    run = _Integration(robot, controller, q0, zeta0, rest_speed, max_speed, bar, current, actuation)
    conditions = {
        name: (lambda terms, condition=condition: condition(terms) + _ENTRY_MARGIN)
        for name, condition in _entry_conditions(controller).items()
    }
    region_count = sum(len(region_set.regions) for region_set in getattr(controller, "region_sets", ()))
    _check_memory(run, start_terms, options, region_count)
    samples = np.linspace(0.0, t_final, round(t_final * sample_rate) + 1)
    names = list(conditions)
    # a region already reached at the start counts as entered at t = 0
    entry = {name: 0.0 if condition(start_terms) <= 0 else float("nan") for name, condition in conditions.items()}
    try:
        run.rhs(0.0, run.y0)  # compiles the kernels on a first use, outside the timed integration
    except SimulationError:
        _blame_gains(controller, start_terms)
        raise
    run.n_rhs = 0
    bar.restart()
    start = time.perf_counter()
    try:
        with _Interrupt() as interrupt:
            events = [run.rebase_event(), run.rest_event(), *run.entry_events(conditions), interrupt.event()]
            times, configurations, velocities, rest_time, stopped = _integrate(
                run, samples, t_final, events, names, entry, options
            )
    except SystemError as exc:  # a second Ctrl-C inside a compiled kernel, as numba reports it
        if isinstance(exc.__cause__, KeyboardInterrupt):
            raise KeyboardInterrupt from None
        raise
    finally:
        bar.close()
    wall = time.perf_counter() - start
    options["current"] = None if current is None else current.describe()
    options["actuation"] = None if actuation is None else actuation.describe()
    t, q = np.concatenate(times), np.array(configurations)
    options["joint_limits"] = limits.excursions(robot, t, q)
    if bar.stiff is not None:
        options["stiff"] = bar.stiff
    if stopped is not None:
        options.update(partial=True, interrupted_at=stopped)
    result = _record(run, t, q, np.vstack(velocities), entry, rest_time, wall, options)
    _check_finite(result)
    if stopped is not None:
        raise SimulationInterrupted(result)
    return result


def _integrate(run, samples, t_final, events, names, entry, options):
    """The solve loop: ``solve_ivp`` from event to event (re-basing the tangent coordinates), to ``t_final``
    or to Ctrl-C.

    Returns:
        ``(times, configurations, velocities, rest_time, stopped)``: the
        samples segment by segment, the rest time, and the time Ctrl-C stopped
        the run (None if it was not).
    """
    robot = run.robot
    rest_time = float("nan")
    times, configurations, velocities = [], [], []
    t, y = 0.0, run.y0
    while True:
        grid = samples[(samples >= t) & (samples <= t_final)]
        solution = _solve(run, (t, t_final), y, grid, events, options)
        times.append(solution.t)
        configurations.extend(run.configuration(yk) for yk in solution.y.T)
        velocities.append(solution.y[robot.nv :].T)  # zeta, then the controller's state
        if np.isnan(rest_time) and solution.t_events[1].size:
            rest_time = float(solution.t_events[1][0])
        for name, event_times in zip(names, solution.t_events[2:-1]):
            if np.isnan(entry[name]) and event_times.size:
                entry[name] = float(event_times[0])
        if solution.status != 1:  # reached t_final
            return times, configurations, velocities, rest_time, None
        if solution.t_events[-1].size:  # Ctrl-C: keep the samples so far, and the state it stopped at
            stopped = float(solution.t_events[-1][0])
            if not times[-1].size or times[-1][-1] < stopped:
                times.append(np.array([stopped]))
                configurations.append(run.configuration(solution.y_events[-1][0]))
                velocities.append(solution.y_events[-1][0][None, robot.nv :])
            return times, configurations, velocities, rest_time, stopped
        # re-base on the manifold and carry on from the event
        t, y_end = float(solution.t_events[0][0]), solution.y_events[0][0]
        run.q_ref, y = run.configuration(y_end), np.r_[np.zeros(robot.nv), y_end[robot.nv :]]  # delta back to zero
        samples = samples[samples > t]


def _solve(run, span, y, grid, events, options):
    """One ``solve_ivp`` segment; its failures as :class:`SimulationError` s with the time and the state."""
    method = options["method"]
    try:
        solution = solve_ivp(
            run.rhs, span, y, method=method, t_eval=grid, events=events, rtol=options["rtol"], atol=options["atol"]
        )
    except ValueError as exc:
        if not _raised_in(exc, "solve_event_equation"):
            raise  # the controller's own error (a typed one, for uvms-pin's)
        # scipy's event locator: an interpolant that disagrees with its own step
        raise SimulationError(
            f"solve_ivp could not locate an event after t = {span[0]:.6g} s ({exc}); try another method",
            source="simulate",
            field="method",
            value=method,
        ) from None
    if not len(solution.t):  # scipy gives lists when no sample was reached
        solution.t, solution.y = np.zeros(0), np.zeros((np.size(y), 0))
    finite = np.isfinite(solution.y).all(axis=0)
    if not finite.all():
        k = int(np.argmin(finite))
        raise SimulationError(
            f"the state is not finite at t = {solution.t[k]:.6g} s (last finite sample: {_last(solution, k)})",
            source="simulate",
            field="state",
            value=solution.y[:, k],
        )
    if not solution.success:
        t_end = float(solution.t[-1]) if solution.t.size else span[0]
        state = solution.y[:, -1] if solution.t.size else y
        raise SimulationError(
            f"solve_ivp gave up after the sample at t = {t_end:.6g} s ({solution.message}); a state that grows without bound, "
            "or a stiff run (try method='Radau')",
            source="simulate",
            field="state",
            value=state,
        )
    return solution


def _raised_in(exc: BaseException, function: str) -> bool:
    """Whether ``exc`` was raised inside a call of ``function`` (by name)."""
    frame = exc.__traceback__
    while frame is not None:
        if frame.tb_frame.f_code.co_name == function:
            return True
        frame = frame.tb_next
    return False


def _last(solution, k: int) -> str:
    return "none" if k == 0 else f"t = {solution.t[k - 1]:.6g} s"


def _check_finite(result):
    """Refuse a result with a NaN or infinite sample (a controller's force, a monitor), naming the series."""
    for name in ("eta", "p_e", "tau", "zeta"):
        values = getattr(result, name)
        bad = ~np.isfinite(values).all(axis=tuple(range(1, values.ndim)))
        if bad.any():
            k = int(np.argmax(bad))
            raise SimulationError(
                f"is not finite at t = {result.t[k]:.6g} s", source="simulate", field=name, value=values[k]
            )


def _actuation(robot, actuation):
    """The run's :class:`~uvms_pin.actuation.Actuation` (built from an allocator's name), or None."""
    from .actuation import Actuation

    if actuation is None or isinstance(actuation, Actuation):
        if actuation is not None and actuation.robot is not robot and actuation.robot.nv != robot.nv:
            raise StateError(
                f"is for a robot with nv = {actuation.robot.nv}, not {robot.nv}",
                source="simulate",
                field="actuation",
                value=actuation.robot.name,
            )
        return actuation
    if isinstance(actuation, str):
        return Actuation(robot, actuation)
    raise StateError(
        "must be an Actuation, the name of an allocator, or None",
        source="simulate",
        field="actuation",
        value=type(actuation).__name__,
    )


def _options(robot, controller, t_final, rtol, atol, method, sample_rate, rest_speed, max_speed, progress) -> dict:
    """The simulation's options, each checked by its own name before anything runs."""
    from .robot import Robot

    where = "simulate"
    if not isinstance(robot, Robot):
        raise StateError("must be a uvms_pin Robot", source=where, field="robot", value=type(robot).__name__)
    if controller is not None and not callable(getattr(controller, "torque", None)):
        raise StateError(
            "must have a torque(terms) method (uvms_pin.controller.Controller)",
            source=where,
            field="controller",
            value=type(controller).__name__,
        )
    if progress is not None and not isinstance(progress, bool):
        raise StateError(
            "must be True, False or None (a bar on a terminal, lines otherwise)",
            source=where,
            field="progress",
            value=progress,
        )
    duration, rate = (
        number(t_final, field="t_final", source=where, positive=True),
        number(sample_rate, field="sample_rate", source=where, positive=True),
    )
    if duration * rate < 1:
        raise StateError(
            f"gives no sample after t = 0 in t_final = {duration:g} s: it must be at least 1 / t_final = {1 / duration:g} Hz",
            source=where,
            field="sample_rate",
            value=sample_rate,
        )
    options = {
        "t_final": duration,
        "rtol": _relative_tolerance(rtol, where),
        "atol": number(atol, field="atol", source=where, positive=True),
        "method": choice(method, METHODS, field="method", source=where),
        "sample_rate": rate,
        "rest_speed": number(rest_speed, field="rest_speed", source=where, positive=True),
        "max_speed": number(max_speed, field="max_speed", source=where, positive=True),
    }
    return {"robot": robot.name, **options}


def _relative_tolerance(rtol, where: str) -> float:
    """``rtol`` in (0, 1): a relative error of 1 or more allows any answer (the run then "diverges" for no reason of its own)."""
    value = number(rtol, field="rtol", source=where, positive=True)
    if value >= 1.0:
        raise StateError(
            "must be < 1: a relative tolerance of 1 or more accepts any step (try 1e-6 to 1e-9)",
            source=where,
            field="rtol",
            value=rtol,
        )
    return value


def _record(run, t, q, states, entry, rest_time, wall, options) -> SimulationResult:
    """Evaluate everything worth keeping at the samples (``states``: ``y`` without ``delta``)."""
    robot, controller = run.robot, run.controller
    nv = robot.nv
    record = getattr(controller, "record", None)
    told = record is not None and _takes_keyword(record, "tau")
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
        values = (record(*arguments, tau=tau[-1]) if told else record(*arguments)) if record else {}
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


def _takes_keyword(function, name: str) -> bool:
    """True when ``function`` accepts the keyword argument ``name`` (the optional ``record(..., tau=)``)."""
    try:
        parameters = inspect.signature(function).parameters
    except (TypeError, ValueError):  # a builtin without a signature
        return False
    return name in parameters and parameters[name].kind in (
        inspect.Parameter.KEYWORD_ONLY,
        inspect.Parameter.POSITIONAL_OR_KEYWORD,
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
