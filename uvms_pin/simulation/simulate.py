"""One run, in four steps: :func:`simulate`.

1. Check everything once, by its own name: the plant
   (:class:`~uvms_pin.simulation.Plant`), the controller
   (:func:`~uvms_pin.controller.as_controller`), the start, the options
   (:class:`~uvms_pin.options.SimOptions`), the memory the samples will take.
2. Integrate on the manifold (:func:`~uvms_pin.simulation.integrate.integrate`)
   over the closed loop's right-hand side (:class:`~uvms_pin.simulation.ClosedLoop`)
   and the run's events, watched by the progress display and Ctrl-C
   (:mod:`uvms_pin.simulation.watch`).
3. Record the samples (:class:`~uvms_pin.simulation.record.Recorder`).
   On the native engine (``engine="native"``, the default where
   :func:`~uvms_pin.simulation.native_loop.unsupported` finds nothing), steps 2
   and 3 are one C++ call (:mod:`~uvms_pin.simulation.native_engine`), or, for a
   method other than DOP853, scipy over the native right-hand side; a
   controller other than the region law is called from C++ once per
   right-hand side (``info.controller_engine`` is then ``"python"``).
4. Return a :class:`~uvms_pin.result.SimulationResult` carrying its
   :class:`~uvms_pin.result.RunInfo`.

A start outside the joints' limits is refused, and a run that leaves them
is reported in ``metadata["joint_limits"]`` (:mod:`uvms_pin.limits`).
"""

from __future__ import annotations

import time
from contextlib import contextmanager

import numpy as np

from .. import limits
from ..controller import Controller, as_controller, initial_state
from ..errors import SimulationError, StateError
from ..options import ENGINES, SimOptions
from ..result import RunInfo, SimulationResult
from ..validation import choice, number
from . import native_engine
from .integrate import ENTRY_MARGIN, Events, integrate
from .loop import ClosedLoop
from .native_engine import NATIVE_METHODS
from .native_loop import ScipyLoop, native_loop, region_law, unsupported
from .plant import Plant
from .record import Recorder, checked_record
from .watch import Interrupt, Progress, SimulationInterrupted, check_memory, progress_mode

__all__ = ["simulate"]

_UNSET = object()


def simulate(
    robot,
    controller=None,
    q0=None,
    zeta0=None,
    t_final: float = 10.0,
    *,
    options: SimOptions | None = None,
    method=_UNSET,
    rtol=_UNSET,
    atol=_UNSET,
    sample_rate=_UNSET,
    rest_speed=_UNSET,
    max_speed=_UNSET,
    progress: bool | None = None,
    current=None,
    actuation=None,
    engine: str = "native",
) -> SimulationResult:
    """Integrate the robot under a controller (or free) from ``(q0, zeta0)``.

    Args:
        robot: a :class:`uvms_pin.robot.Robot`.
        controller: a :class:`uvms_pin.controller.Controller`, an object
            with ``torque(terms)`` (:mod:`uvms_pin.controller.duck`), or
            None for free motion (``tau = 0``).
        q0: initial configuration (nq,); the robot's neutral one if None.
        zeta0: initial velocity (nv,); zero if None.
        t_final: duration (s), > 0.
        options: the :class:`~uvms_pin.options.SimOptions` (its defaults if None).
        method, rtol, atol, sample_rate, rest_speed, max_speed: any field of
            ``options``, given on its own (it overrides ``options``).
        progress: True for a progress bar, False for none; None (the
            default) for a bar on a terminal and a line on stderr every
            :data:`~uvms_pin.simulation.watch.PROGRESS_INTERVAL` s of wall time otherwise.
        current: an ocean current (:mod:`uvms_pin.currents`), or None for still water.
        actuation: an :class:`~uvms_pin.actuation.Actuation` (or the name of
            an allocator, for the robot's own thrusters): the controller's
            force then goes through the allocation, the thruster commands,
            the rotors' dynamics (their states join the integrated state,
            starting at rest) and the thrust, and the arm's torques are
            clipped to their effort limits; None to apply the force as it is.
        engine: ``"native"`` (the default) to run the loop in C++ wherever it
            can (:func:`~uvms_pin.simulation.native_loop.unsupported` says where
            not: the Python path then runs, and the result's
            ``info.engine_fallback`` says why), ``"python"`` for the Python path,
            the reference (:data:`~uvms_pin.options.ENGINES`; ``docs/architecture.md``, "The native core").

    Returns:
        A :class:`SimulationResult`; ``metadata["joint_limits"]`` says
        whether the joints stayed within their limits (:mod:`uvms_pin.limits`).

    Raises:
        StateError: a bad option (named), a bad initial state, a controller
            whose methods cannot work, or a start outside the joints' limits.
        GainError: a region gain whose potential overflows at the start.
        SimulationError: samples that would not fit in memory (with an
            estimate), a non-finite state or divergence during the run (with
            the time and the state), or an integrator that gave up.
        SimulationInterrupted: Ctrl-C; it carries the partial result.
    """
    called = time.perf_counter()
    settings = {"method": method, "rtol": rtol, "atol": atol, "sample_rate": sample_rate}
    settings.update(rest_speed=rest_speed, max_speed=max_speed)
    # 1. check everything once
    plant = Plant.checked(robot, current, actuation)
    controller = as_controller(controller, robot.nv)
    if progress is not None and not isinstance(progress, bool):
        raise StateError(
            "must be True, False or None (a bar on a terminal, lines otherwise)",
            source="simulate",
            field="progress",
            value=progress,
        )
    duration, run_options = _options(options, t_final, settings)
    start = _start(plant, q0, zeta0)
    _check_speed(start, run_options)
    state0 = initial_state(controller)
    loop = ClosedLoop(plant, controller, start.q)
    y0 = loop.initial(start.zeta, state0)
    conditions = _entry_conditions(controller)
    controller.check_start(start, state0)
    _check_memory(loop, start, state0, duration, run_options)
    engine, fallback = _engine(engine, plant, controller)
    # 2. integrate and 3. record, natively or on the Python path
    samples = np.linspace(0.0, duration, round(duration * run_options.sample_rate) + 1)
    # a region already reached at the start counts as entered at t = 0
    entry = {
        name: 0.0 if condition(start) + ENTRY_MARGIN <= 0 else float("nan") for name, condition in conditions.items()
    }
    watch = Progress(duration, progress_mode(progress), run_options.method)
    if engine == "native" and run_options.method in NATIVE_METHODS:
        native = native_loop(plant, controller, start.q, conditions)
        run = _native_run(native, start, state0, samples, duration, run_options, entry, watch)
    else:
        if engine == "native":  # scipy's other methods over the native right-hand side
            loop = ScipyLoop(plant, controller, start.q, conditions)
        run = _python_run(loop, y0, samples, duration, run_options, entry, watch, conditions)
    integral, series, n_rhs, wall, recording = run
    began = time.perf_counter()
    t, q = np.concatenate(integral.times), np.array(integral.configurations)
    regions = controller.region_records(series["eta"], series["p_e"])
    recording += time.perf_counter() - began
    # 4. the result and its record
    description = plant.describe()
    info = RunInfo(
        robot=robot.name,
        t_final=duration,
        options=run_options,
        current=description["current"],
        actuation=description["actuation"],
        joint_limits=limits.excursions(robot, t, q),
        stiff=watch.stiff,
        engine=engine,
        engine_fallback=fallback,
        controller_engine=None if engine == "python" else ("native" if region_law(controller) else "python"),
        interrupted_at=integral.stopped,
        recording_time=recording,
        run_time=time.perf_counter() - called,
    )
    result = SimulationResult(
        t=t,
        q=q,
        **series,
        entry_times=entry,
        rest_time=integral.rest_time,
        n_rhs=n_rhs,
        wall_time=wall,
        metadata=info.metadata(),
        regions=regions,
        model=robot.description,
    )
    _check_finite(result)
    if integral.stopped is not None:
        raise SimulationInterrupted(result)
    return result


def _engine(engine, plant: Plant, controller: Controller) -> tuple[str, str | None]:
    """The engine that runs, and why the native one does not if it was asked for (None if it runs)."""
    engine = choice(engine, ENGINES, field="engine", source="simulate")
    if engine == "python":
        return engine, None
    reason = unsupported(plant, controller)
    return ("python", reason) if reason is not None else ("native", None)


@contextmanager
def _watched(watch):
    """Ctrl-C as the run's terminal event (:class:`Interrupt`, yielded) while ``watch`` shows its progress; a
    second Ctrl-C inside a compiled kernel, as numba reports it (a ``SystemError`` from a
    ``KeyboardInterrupt``: a Python controller's kernels on either engine), raised as what it is."""
    try:
        with Interrupt() as interrupt:
            yield interrupt
    except SystemError as exc:
        if isinstance(exc.__cause__, KeyboardInterrupt):
            raise KeyboardInterrupt from None
        raise
    finally:
        watch.close()


def _python_run(loop, y0, samples, duration, options, entry, watch, conditions):
    """Integrate ``loop`` over scipy (:func:`integrate`) and record its samples (:class:`Recorder`): the
    integral, the series, the right-hand sides, and the wall times (s) of the integration and the recording."""
    loop.on_rhs = watch.update
    loop.rhs(0.0, y0)  # compiles the kernels on a first use, outside the timed integration
    loop.n_rhs = 0
    watch.restart()
    began = time.perf_counter()
    with _watched(watch) as interrupt:
        events = Events(loop, options, conditions, interrupt.event())
        integral = integrate(loop, y0, samples, duration, events, options, entry)
    wall = time.perf_counter() - began
    t, q = np.concatenate(integral.times), np.array(integral.configurations)
    series = Recorder(loop).series(t, q, np.vstack(integral.states))
    return integral, series, loop.n_rhs, wall, time.perf_counter() - began - wall


def _native_run(loop, start, state0, samples, duration, options, entry, watch):
    """The same in one native call (:func:`native_engine.run <uvms_pin.simulation.native_engine.run>`) of
    ``loop`` (:func:`~uvms_pin.simulation.native_loop.native_loop`'s), whose recording is part of the
    integration's wall time."""
    watch.restart()
    began = time.perf_counter()
    with _watched(watch) as interrupt:

        def check(t, calls):
            watch.reached(t, calls)
            return interrupt.requested

        integral, series = native_engine.run(loop, start, state0, samples, duration, options, entry, check)
    return integral, series, loop.n_rhs, time.perf_counter() - began, 0.0


def _options(options, t_final, settings: dict) -> tuple[float, SimOptions]:
    """The duration and the :class:`SimOptions`, each field checked by its own name."""
    where = "simulate"
    if options is not None and not isinstance(options, SimOptions):
        raise StateError(
            "must be a uvms_pin.SimOptions, or None for its defaults",
            source=where,
            field="options",
            value=type(options).__name__,
        )
    given = (options or SimOptions()).as_dict()
    given.update({name: value for name, value in settings.items() if value is not _UNSET})
    duration = number(t_final, field="t_final", source=where, positive=True)
    checked = SimOptions.read(given, source=where)
    if duration * checked.sample_rate < 1:
        raise StateError(
            f"gives no sample after t = 0 in t_final = {duration:g} s: it must be at least 1 / t_final = "
            f"{1 / duration:g} Hz",
            source=where,
            field="sample_rate",
            value=given["sample_rate"],
        )
    return duration, checked


def _start(plant: Plant, q0, zeta0):
    """The start's evaluation, its state checked (errors named ``q0`` and ``zeta0``), within the joints' limits."""
    robot = plant.robot
    try:
        start = robot.evaluate(robot.neutral_configuration if q0 is None else q0, zeta0, current=plant.current)
    except StateError as exc:
        field = {"q": "q0", "zeta": "zeta0"}.get(exc.field, exc.field)
        raise StateError(exc.reason, source="simulate", field=field, value=exc.value) from None
    limits.check_within(robot, start.q, source="simulate", field="q0")
    return start


def _check_speed(start, options: SimOptions) -> None:
    """A start already past the speed bound has diverged at t = 0 (the event sees only crossings)."""
    if np.linalg.norm(start.zeta) > options.max_speed:
        raise SimulationError(
            f"diverged at t = 0 s: |zeta| > {options.max_speed:g}", source="simulate", field="zeta", value=start.zeta
        )


def _entry_conditions(controller: Controller) -> dict:
    """The controller's ``entry_conditions()``, checked: names to callables."""
    conditions = controller.entry_conditions()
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


def _check_memory(loop: ClosedLoop, start, state0, duration: float, options: SimOptions) -> None:
    """Refuse a run whose samples would not fit in memory, from what the start records."""
    robot, controller, plant = loop.robot, loop.controller, loop.plant
    monitors = len(checked_record(controller.record(start, state0, robot.zero_v)))
    regions = len(controller.region_records(start.eta[None], start.p_e[None]))
    actuation = plant.actuation
    thrusters, fins = (0, 0) if actuation is None else (len(actuation.thrusters), len(actuation.fins))
    states = state0.size + plant.rotor_size
    check_memory(
        robot,
        duration,
        options.sample_rate,
        states,
        monitors + 3 * (plant.current is not None),
        regions,
        thrusters,
        fins,
    )


def _check_finite(result: SimulationResult) -> None:
    """Refuse a result with a NaN or infinite sample (a controller's force, a monitor), naming the series."""
    for name in ("eta", "p_e", "tau", "zeta"):
        values = getattr(result, name)
        bad = ~np.isfinite(values).all(axis=tuple(range(1, values.ndim)))
        if bad.any():
            k = int(np.argmax(bad))
            raise SimulationError(
                f"is not finite at t = {result.t[k]:.6g} s", source="simulate", field=name, value=values[k]
            )
