"""What a run did, in words: entry times, distances, obstacles, rest, V.

Everything here reads a :class:`~uvms_pin.result.SimulationResult` alone,
so a saved result can be summarised anywhere (``uvms-pin run`` prints it).
"""

from __future__ import annotations

import numpy as np

from .controller import is_stall
from .errors import ResultError
from .result import SimulationResult

__all__ = ["describe_actuation", "describe_current", "describe_joint_limits", "region_verdict", "summary"]


def _length(value: float, unit: str) -> str:
    if unit == "m" and value < 0.1:
        return f"{value * 100:.3g} cm" if value >= 1e-4 else f"{value:.2g} m"
    return f"{value:.3g} {unit}"


def region_verdict(record, entered: float, at_rest: bool, stopped: bool = False) -> str:
    """A goal region's outcome in plain words (``docs/paper_runs.md`` explains the slow last approach).

    Args:
        record: the region's :class:`~uvms_pin.result.RegionRecord`.
        entered: when it was first entered (s), NaN if never.
        at_rest: whether the run ended at rest.
        stopped: whether the run was stopped before its end (a partial result): nothing converged then.
    """
    final = float(record.distance[-1])
    unit = "rad" if record.uses_attitude else "m"
    if stopped:
        state = "inside" if final == 0.0 else f"{_length(final, unit)} outside"
        return f"{'entered; ' if np.isfinite(entered) else 'not entered; '}{state} when the run was stopped"
    if final == 0.0:
        return "inside at the end"
    where = f"ends {_length(final, unit)} outside"
    if np.isfinite(entered):
        return f"entered, then left: {where}"
    if at_rest:
        return f"not entered: converged to within {_length(final, unit)} of its boundary"
    return f"not entered: {where}, still moving"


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
            f"  simulated {result.t[-1]:g} s in {result.wall_time:.2f} s ({result.real_time_factor:.0f}x real time), "
            f"{result.n_rhs} right-hand-side evaluations"
        ),
    ]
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
    goals = [r for r in result.regions if not r.repulsive]
    obstacles = [r for r in result.regions if r.repulsive]
    if goals:
        lines.append(f"  {'region':<44}{'entered at':>12}   outcome")
    for record in goals:
        entered = result.entry_times.get(record.key, float("nan"))
        lines.append(
            f"  {record.key:<44}{_time(entered):>12}   {region_verdict(record, entered, at_rest, result.partial)}"
        )
    if obstacles:
        lines.append(f"  {'keep-out region':<44}{'entered at':>12}")
    for record in obstacles:
        inside = record.distance > 0
        lines.append(
            f"  {record.key:<44}{_time(result.entry_times.get(record.key, float('nan'))):>12}   inside for "
            f"{inside.mean() * duration:.1f} s, "
            f"deepest {record.distance.max():.4f} m, {'INSIDE' if inside[-1] else 'clear'} at the end"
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


def describe_current(description: dict, series) -> str:
    """A current in words: its kind, and the velocity (N, 3) the vehicle met (NED, m/s)."""
    names = ("north", "east", "down")
    kind = _kind(description)
    if series is None:
        return kind
    series = series.T
    mean = series.mean(axis=1)
    words = ", ".join(f"{v:.3g} m/s {n}" for v, n in zip(mean, names) if abs(v) > 1e-12) or "still"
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
    return f"{words} (reported, not enforced: docs/architecture.md)"


def _time(value: float) -> str:
    return "never" if np.isnan(value) else f"{value:.2f} s"
