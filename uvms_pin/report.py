"""What a run did, in words: entry times, distances, obstacles, rest, V.

Everything here reads a :class:`~uvms_pin.result.SimulationResult` alone,
so a saved result can be summarised anywhere (``uvms-pin run`` prints it).
"""

from __future__ import annotations

import numpy as np

from .controller import is_stall
from .errors import ResultError
from .result import SimulationResult

__all__ = [
    "describe_actuation",
    "describe_current",
    "describe_joint_limits",
    "keep_out_verdict",
    "region_verdict",
    "summary",
    "trend",
]


def _length(value: float, unit: str) -> str:
    if unit == "m" and value < 0.1:
        return f"{value * 100:.3g} cm" if value >= 1e-4 else f"{value:.2g} m"
    return f"{value:.3g} {unit}"


#: A distance outside a region below this (m, or rad) is round-off, and reads as inside: the
#: integrator keeps positions of O(10 m) to its rtol of 1e-8 or so (1e-7 m); 1e-6 is ten times that.
INSIDE_TOLERANCE = 1e-6
#: The last fraction of a run's samples over which a distance's trend is measured.
TREND_WINDOW = 0.1


def trend(t, distance) -> float:
    """How fast ``distance`` (N,) fell over the last :data:`TREND_WINDOW` of the samples at times ``t`` (N,):
    a rate (units per s), > 0 while approaching, < 0 while moving away, 0 when no longer falling: a
    change of at most :data:`INSIDE_TOLERANCE`, round-off. Any slower fall is still a fall: a region
    gain of 1e-6 moves a point by micrometres a second, unopposed, and that is no convergence."""
    n = len(distance)
    if n < 2:
        return 0.0
    k = min(n - 2, int(np.floor((1.0 - TREND_WINDOW) * (n - 1))))
    fall = float(distance[k] - distance[-1])
    if abs(fall) <= INSIDE_TOLERANCE:
        return 0.0
    span = float(t[-1] - t[k])
    return fall / span if span > 0 else 0.0


def region_verdict(record, entered: float, at_rest: bool, stopped: bool = False, *, t=None, held=None) -> str:
    """A goal region's outcome in plain words (``docs/paper_runs.md`` explains the slow last approach).

    A point "converged" only with the evidence for it: at rest at the end, and its distance no longer
    falling (:func:`trend`); otherwise it is "still approaching" (with the rate), "moving away" or
    "still moving". A distance below :data:`INSIDE_TOLERANCE` is inside.

    Args:
        record: the region's :class:`~uvms_pin.result.RegionRecord`.
        entered: when it was first entered (s), NaN if never.
        at_rest: whether the run ended at rest.
        stopped: whether the run was stopped before its end (a partial result): nothing converged then.
        t: the samples' times (N,) (s); one sample per second if None.
        held: what holds the point off when it rests outside (``"the current"``), or None.
    """
    distance = np.asarray(record.distance, dtype=float)
    final = float(distance[-1])
    unit = "rad" if record.uses_attitude else "m"
    inside = final <= INSIDE_TOLERANCE
    if stopped:
        state = "inside" if inside else f"{_length(final, unit)} outside"
        return f"{'entered; ' if np.isfinite(entered) else 'not entered; '}{state} when the run was stopped"
    if inside:
        return "inside at the end"
    rate = trend(np.arange(len(distance), dtype=float) if t is None else np.asarray(t, dtype=float), distance)
    head = "entered, then left: " if np.isfinite(entered) else "not entered: "
    where = f"{_length(final, unit)} outside"
    if rate > 0:
        return f"{head}{where}, still approaching at {_length(rate, unit)}/s"
    if rate < 0:
        return f"{head}{where}, moving away at {_length(-rate, unit)}/s"
    if not at_rest:
        return f"{head}{where}, still moving"
    if held:
        return f"{head}held {where} at rest by {held}"
    return f"{head}converged {where} its boundary (at rest, no longer approaching)"


def _real_time(simulated: float, wall: float) -> str:
    """``"12.3x real time"``, or ``"4.5x slower than real time"``."""
    if wall <= 0:
        return "faster than the clock measures"
    factor = simulated / wall
    return f"{factor:.3g}x real time" if factor >= 1 else f"{1 / factor:.3g}x slower than real time"


def _timing(result) -> str:
    """The run's wall time, whole, with the integration and the recording apart (when the result has them)."""
    meta, simulated = result.metadata, float(result.t[-1] - result.t[0])
    run, recording = meta.get("run_time"), meta.get("recording_time")
    if run is None or recording is None:  # a result saved before these were kept
        return f"in {result.wall_time:.3g} s of integration ({_real_time(simulated, result.wall_time)})"
    return (
        f"in {run:.3g} s of wall time (integration {result.wall_time:.3g} s, recording {recording:.3g} s; "
        f"{_real_time(simulated, run)})"
    )


def summary(result) -> str:
    """The run's summary: one line per region, then rest, stalls and ``V``.

    Raises:
        ResultError: ``result`` is not a :class:`~uvms_pin.result.SimulationResult`.
    """
    if not isinstance(result, SimulationResult):
        raise ResultError(
            "must be a SimulationResult (simulate's, or SimulationResult.load's)",
            source="summary",
            field="result",
            value=type(result).__name__,
        )
    meta = result.metadata
    duration = result.t[-1] - result.t[0]
    title = meta.get("scenario", meta.get("robot", "run"))
    lines = [
        f"{title}: {meta.get('description', '')}".rstrip(": "),
        (
            f"  simulated {result.t[-1]:g} s {_timing(result)}, {result.n_rhs} right-hand-side evaluations, "
            f"{meta.get('engine', 'python')} engine"
            + (" (the controller in Python)" if meta.get("controller_engine") == "python" else "")
        ),
    ]
    if meta.get("engine_fallback"):
        lines.append(f"  the Python path ran: {meta['engine_fallback']}")
    if result.partial:
        lines.append(
            f"  PARTIAL: interrupted (Ctrl-C) at t = {meta.get('interrupted_at', result.t[-1]):.6g} s of "
            f"{meta.get('t_final', float('nan')):g} s"
        )
    if meta.get("stiff"):
        lines.append(
            f"  stiff: {meta['stiff']:.0f} right-hand sides per simulated second with {meta.get('method')}; "
            "an implicit method (method = 'Radau', 'BDF' or 'LSODA') is likely much faster"
        )
    if meta.get("current"):
        lines.append(f"  current: {describe_current(meta['current'], result.current)}")
    if result.actuators:
        lines.append(f"  thrusters: {describe_actuation(meta.get('actuation') or {}, result)}")
    rest_speed = float(meta.get("rest_speed", 1e-3))
    final_speed = float(np.linalg.norm(result.zeta[-1]))
    at_rest = final_speed < rest_speed
    held = "the current" if meta.get("current") else None
    goals = [r for r in result.regions if not r.repulsive]
    obstacles = [r for r in result.regions if r.repulsive]
    if goals:
        lines.append(f"  {'region':<44}{'entered at':>12}   outcome")
    for record in goals:
        entered = result.entry_times.get(record.key, float("nan"))
        lines.append(
            f"  {record.key:<44}{_time(entered):>12}   "
            + region_verdict(record, entered, at_rest, result.partial, t=result.t, held=held)
        )
    if obstacles:
        lines.append(f"  {'keep-out region':<44}{'entered at':>12}")
    for record in obstacles:
        lines.append(
            f"  {record.key:<44}{_time(result.entry_times.get(record.key, float('nan'))):>12}   "
            + keep_out_verdict(record, duration)
        )
    if meta.get("joint_limits"):
        lines.append(f"  joint limits: {describe_joint_limits(meta['joint_limits'])}")
    rest = "never" if np.isnan(result.rest_time) else f"from {result.rest_time:.1f} s"
    lines.append(f"  at rest (|zeta| < {rest_speed:g}): {rest}; final |zeta| = {final_speed:.3g}")
    monitors = result.monitors
    if at_rest and "|grad P|" in monitors and is_stall(monitors["|grad P|"][-1], monitors["|J^T grad P|"][-1]):
        lines.append(
            "  STALLED: the potentials' pulls cancel through J^T outside the regions (docs/paper_errata.md, erratum 4)"
        )
    if np.all(np.isfinite(result.V)):
        increase = float(np.max(np.diff(result.V))) if result.V.size > 1 else 0.0
        verdict = "V never increases" if increase <= 0 else "V increased"
        lines.append(
            f"  V: {result.V[0]:.6g} J -> {result.V[-1]:.3g} J; largest increase between samples {increase:.3g} J "
            f"({verdict})"
        )
    return "\n".join(lines)


def keep_out_verdict(record, duration: float) -> str:
    """A keep-out region's outcome: never entered, or for how long, how deep, and whether inside at the end."""
    unit = "rad" if record.uses_attitude else "m"
    inside = record.distance > INSIDE_TOLERANCE
    if not inside.any():
        return "never entered: clear throughout"
    return (
        f"inside for {inside.mean() * duration:.3g} s, deepest {_length(float(record.distance.max()), unit)}, "
        f"{'INSIDE' if inside[-1] else 'clear'} at the end"
    )


#: Each NED axis's names for a positive and a negative component.
_DIRECTIONS = (("north", "south"), ("east", "west"), ("down", "up"))


def describe_current(description: dict, series) -> str:
    """A current in words: its kind, and the velocity (N, 3) the vehicle met (NED, m/s)."""
    kind = _kind(description)
    if series is None:
        return kind
    series = series.T
    mean = series.mean(axis=1)
    words = (
        ", ".join(f"{abs(v):.3g} m/s {names[int(v < 0)]}" for v, names in zip(mean, _DIRECTIONS) if abs(v) > 1e-12)
        or "still"
    )
    if np.ptp(series, axis=1).max() > 1e-9:
        speed = np.linalg.norm(series, axis=0)
        return f"{kind}, mean {words} at the vehicle, speed {speed.min():.3g} to {speed.max():.3g} m/s"
    return f"{kind}, {words}"


def _kind(description: dict) -> str:
    """A current's kind in words; a sum's as its parts' (``uniform + irregular-sea``)."""
    if description.get("type") == "sum":
        return " + ".join(_kind(part) for part in description.get("parts", []))
    return str(description.get("type", "current")).replace("_", "-")


def describe_actuation(description: dict, result) -> str:
    """The thrusters of a run in words: how often they saturated, what they left undone."""
    actuators = result.actuators
    duration = result.t[-1] - result.t[0]
    saturated = float(actuators["saturated"].mean())
    unrealised = np.linalg.norm(actuators["unrealised"][:, :6], axis=1)
    worst = float(np.abs(actuators["thrusts"]).max())
    text = f"{len(description.get('thrusters', []))} through {description.get('allocator', 'an allocator')}, "
    if saturated == 0:
        return text + f"never saturated; largest thrust {worst:.4g} N"
    first = result.t[np.argmax(actuators["saturated"] > 0)]
    return (
        text + f"saturated in {100 * saturated:.3g} % of the samples (first at {first:.3g} s, about "
        f"{saturated * duration:.3g} s in all); "
        f"largest thrust {worst:.4g} N, unrealised body wrench up to {unrealised.max():.4g} (N, N m)"
    )


def describe_joint_limits(report: dict) -> str:
    """``metadata["joint_limits"]`` (:func:`uvms_pin.limits.excursions`) in words: every joint within
    its limits, or which left them, when and by how much (reported, not enforced)."""
    left = {joint: entry for joint, entry in report.items() if entry["first_outside"] is not None}
    if not left:
        return "every joint stayed within its limits"
    words = "; ".join(
        f"{joint} left [{entry['lower']:g}, {entry['upper']:g}] {entry['unit']} at {entry['first_outside']:.2f} s, "
        f"by up to {entry['largest_excess']:.3g} {entry['unit']}"
        for joint, entry in left.items()
    )
    return f"{words} (reported, not enforced: joint_limits = True, a scenario's [joints] table, keeps them in)"


def _time(value: float) -> str:
    return "never" if np.isnan(value) else f"{value:.2f} s"
