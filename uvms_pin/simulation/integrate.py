"""Integration on the manifold: :func:`integrate`, scipy's ``solve_ivp`` from event to event.

The events of a run (:class:`Events`) are evaluated by ``solve_ivp`` on
accepted steps only, never on trial stages:

* re-basing: the rotation part of ``delta`` reaches :data:`REBASE_ANGLE`
  (terminal: the loop re-bases and the integration carries on);
* rest: ``|zeta|`` falls below ``rest_speed`` (recorded);
* divergence: ``|zeta|`` rises past ``max_speed`` (the run stops with a
  :class:`~uvms_pin.errors.SimulationError`);
* region entry: a controller's entry condition falls below
  ``-ENTRY_MARGIN`` (recorded);
* Ctrl-C (:class:`~uvms_pin.simulation.watch.Interrupt`; terminal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SimulationError

__all__ = ["ENTRY_MARGIN", "REBASE_ANGLE", "Events", "Integral", "integrate"]

#: Rotation (rad) of the tangent coordinates past which the integrator re-bases.
REBASE_ANGLE = 1.0
#: A region counts as entered once its condition (``max_j f_j``, in the
#: objectives' own units: m^2 for a sphere or box) is below minus this. Far
#: below the integration accuracy, and above the round-off (~1e-17) at which
#: the condition hovers when a point creeps up to a boundary from outside,
#: where an exact zero crossing would be ill-posed for the event locator.
ENTRY_MARGIN = 1e-12


@dataclass
class Integral:
    """What the integration gives: the samples, segment by segment, and when the events happened.

    Attributes:
        times, configurations, states: the samples' times (s), configurations (nq,) and ``y`` without ``delta``.
        entry: ``"<point>:<region>"`` -> first entry time (s), NaN if never.
        rest_time: first time ``|zeta|`` fell below ``rest_speed`` (s), NaN if never.
        stopped: the time Ctrl-C stopped the run (s), None if it did not.
    """

    times: list
    configurations: list
    states: list
    entry: dict
    rest_time: float = float("nan")
    stopped: float | None = None


class Events:
    """The event functions of one run, in ``solve_ivp``'s form (module docstring).

    Args:
        loop: the :class:`~uvms_pin.simulation.ClosedLoop`.
        options: the run's :class:`~uvms_pin.options.SimOptions`.
        conditions: ``"<point>:<region>"`` -> ``condition(terms)``.
        interrupt: the Ctrl-C event function.
    """

    def __init__(self, loop, options, conditions: dict, interrupt):
        self.names = list(conditions)
        velocity = loop.velocity
        rest, limit = options.rest_speed, options.max_speed

        def rebase(t, y):
            return REBASE_ANGLE - np.linalg.norm(y[3:6])

        def at_rest(t, y):
            return np.linalg.norm(y[velocity]) - rest

        def diverging(t, y):
            return limit - np.linalg.norm(y[velocity])

        rebase.terminal = diverging.terminal = True
        at_rest.direction = diverging.direction = -1.0
        entries = []
        for condition in conditions.values():

            def entered(t, y, condition=condition):
                return condition(loop.evaluate(t, y)) + ENTRY_MARGIN

            entered.direction = -1.0
            entries.append(entered)
        self.functions = [rebase, at_rest, diverging, *entries, interrupt]


def integrate(loop, y0, samples: np.ndarray, t_final: float, events: Events, options, entry: dict) -> Integral:
    """Integrate ``loop.rhs`` from ``y0`` at ``t = 0`` to ``t_final`` or Ctrl-C, re-basing on the way.

    Args:
        loop: the :class:`~uvms_pin.simulation.ClosedLoop` (its ``q_ref`` moves at each re-basing).
        y0: the state at the start.
        samples: the sample times (s).
        events: the run's :class:`Events`.
        options: the :class:`~uvms_pin.options.SimOptions`.
        entry: the entry times known at the start (0 for a region already entered), completed here.

    Raises:
        SimulationError: divergence, a non-finite state, or an integrator that gave up (with the time and the state).
    """
    nv = loop.robot.nv
    found = Integral([], [], [], entry)
    t, y = 0.0, y0
    while True:
        grid = samples[(samples >= t) & (samples <= t_final)]
        solution = _solve(loop.rhs, (t, t_final), y, grid, events.functions, options)
        found.times.append(solution.t)
        found.configurations.extend(loop.configuration(yk) for yk in solution.y.T)
        found.states.append(solution.y[nv:].T)
        _, rest, diverged, *entries, interrupted = solution.t_events
        if np.isnan(found.rest_time) and rest.size:
            found.rest_time = float(rest[0])
        if diverged.size:
            raise SimulationError(
                f"diverged at t = {diverged[0]:.6g} s: |zeta| > {options.max_speed:g}",
                source="simulate",
                field="zeta",
                value=solution.y_events[2][0][loop.velocity],
            )
        for name, event_times in zip(events.names, entries):
            if np.isnan(entry[name]) and event_times.size:
                entry[name] = float(event_times[0])
        if solution.status != 1:  # reached t_final
            return found
        if interrupted.size:  # Ctrl-C: keep the samples so far, and the state it stopped at
            found.stopped = float(interrupted[0])
            if not found.times[-1].size or found.times[-1][-1] < found.stopped:
                state = solution.y_events[-1][0]
                found.times.append(np.array([found.stopped]))
                found.configurations.append(loop.configuration(state))
                found.states.append(state[None, nv:])
            return found
        # re-base on the manifold and carry on from the event
        t, y = float(solution.t_events[0][0]), loop.rebase(solution.y_events[0][0])
        samples = samples[samples > t]


def _solve(rhs, span, y, grid, events, options):
    """One ``solve_ivp`` segment; its failures as :class:`SimulationError` s with the time and the state."""
    method = options.method
    try:
        solution = solve_ivp(
            rhs, span, y, method=method, t_eval=grid, events=events, rtol=options.rtol, atol=options.atol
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
            f"solve_ivp gave up after the sample at t = {t_end:.6g} s ({solution.message}); a state that grows "
            "without bound, or a stiff run (try method='Radau')",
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
