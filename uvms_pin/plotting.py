"""Figures like the paper's Figs. 5-9 (matplotlib, an optional dependency).

* :func:`plot_positions`: positions against time, with the bounds of the
  regions that are bounds on one axis (a box's side, a one-axis band); a
  sphere or an ellipsoid is no bound on any one axis, and is drawn as what
  it is, a disc, in the plane of :func:`plot_paths`;
* :func:`plot_paths`: paths in a vertical or horizontal plane with the
  regions and obstacles drawn (depth pointing down, as in NED);
* :func:`plot_approach`: the final approach of each point, zoomed;
* :func:`plot_distances`: each region's distance against time, on a log
  scale (inside reads as a gap);
* :func:`plot_thrusters`: thrust per thruster, its limits and the
  saturation, against time (a run with thrusters);
* :func:`plot_lyapunov`: ``V(t)`` and the power it loses, ``-dV/dt``,
  measured and predicted (eqs. 25 and 30), both on log scales: a rise of V
  is marked, not folded into a symlog axis whose linear band reads as an
  event.

Each returns the matplotlib figure and writes it when given a path.
:func:`save_figures` draws only what the run has: no region figure without
regions, no Lyapunov figure without ``V``, no thrust figure without thrusters.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

from .errors import UsageError
from .regions import AXES
from .result import SimulationResult
from .validation import choice, figure_file, output_directory

__all__ = [
    "FIGURES",
    "plot_approach",
    "plot_distances",
    "plot_lyapunov",
    "plot_paths",
    "plot_positions",
    "plot_thrusters",
    "save_figures",
]

#: The files :func:`save_figures` may write (``paths_xy.png`` only for a run that leaves the x-z plane;
#: the others as :func:`save_figures` says). Any of them it does not write is removed, so that every figure
#: in a folder belongs to the last run drawn there.
FIGURES = (
    "positions.png",
    "paths_xz.png",
    "lyapunov.png",
    "paths_xy.png",
    "distances.png",
    "approach.png",
    "thrusters.png",
)
#: The final approach (:func:`plot_paths` with ``zoom``): the last fraction of the samples.
APPROACH = 0.2

_VEHICLE, _END_EFFECTOR, _REGION, _REPULSIVE, _CURRENT = "#1f5fa8", "#c8611a", "#2e9e52", "#d62728", "#17becf"


def _pyplot():
    """matplotlib.pyplot, imported on first use (headless machines get its Agg backend)."""
    try:
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("figures need matplotlib: pip install 'uvms-pin[plot]'") from exc
    return plt


def _checked(result, path, source: str):
    """The figure's file, checked before anything is drawn (None: no file), for a result that is one."""
    if not isinstance(result, SimulationResult):
        raise UsageError(
            "must be a SimulationResult (SimulationResult.load reads a saved one)",
            source=source,
            field="result",
            value=type(result).__name__,
        )
    return None if path is None else figure_file(path, field="path", source=source)


def _finish(figure, path):
    if path is not None:
        figure.savefig(path, dpi=130, bbox_inches="tight")
    return figure


def _position_axes(result) -> list[int]:
    """Position components the run's regions act on (x and z for the paper's runs)."""
    used = sorted({i for r in result.regions for d in r.drawables for i in d.indices if i < 3})
    return used or [0, 1, 2]


def _bounds(result, point, index):
    """(low, high, repulsive) extents of each drawable region of one point on one axis."""
    out = []
    for region in result.regions:
        if region.point != point:
            continue
        for drawable in region.drawables:
            # a box's side bounds its axis; a sphere bounds one axis only when it has only that one
            one_axis = drawable.kind == "box" or (drawable.kind == "sphere" and len(drawable.indices) == 1)
            if index not in drawable.indices or not one_axis:
                continue
            k = drawable.indices.index(index)
            half = drawable.size[k] if drawable.kind == "box" else drawable.size[0]
            out.append((drawable.center[k] - half, drawable.center[k] + half, drawable.repulsive))
    return out


def plot_positions(result, path=None):
    """Vehicle and end-effector positions against time, with the region bounds (Figs. 5, 7)."""
    path = _checked(result, path, "plot_positions")
    plt = _pyplot()
    axes_used = _position_axes(result)
    figure, grid = plt.subplots(len(axes_used), 2, figsize=(10, 2.6 * len(axes_used)), sharex=True, squeeze=False)
    for row, index in enumerate(axes_used):
        for column, (series, point, colour, label) in enumerate(
            ((result.eta, "vehicle", _VEHICLE, "vehicle"), (result.p_e, "end_effector", _END_EFFECTOR, "end effector"))
        ):
            ax = grid[row, column]
            ax.plot(result.t, series[:, index], color=colour, lw=1.6, label=f"{label} {AXES[index]}")
            for low, high, repulsive in _bounds(result, point, index):
                style = {"color": _REPULSIVE if repulsive else _REGION, "ls": ":" if repulsive else "--", "lw": 1.0}
                ax.axhline(low, **style)
                ax.axhline(high, **style)
            ax.set_ylabel(f"{AXES[index]} (m)")
            ax.grid(alpha=0.3)
            ax.legend(loc="lower right", fontsize=8)
            if row == 0:
                bounded = any(_bounds(result, point, i) for i in axes_used)
                ax.set_title(f"{label} position" + (", box bounds dashed" if bounded else ""))
    for ax in grid[-1]:
        ax.set_xlabel("time (s)")
    figure.tight_layout()
    return _finish(figure, path)


def _draw_region(ax, drawable, plane):
    from matplotlib.patches import Circle, Ellipse, Rectangle

    i, j = plane
    if not {i, j} <= set(drawable.indices):
        if drawable.kind == "halfspace" and (i in drawable.indices or j in drawable.indices):
            k = drawable.indices.index(i if i in drawable.indices else j)
            line = ax.axvline if i in drawable.indices else ax.axhline
            line(drawable.center[k], color=_REGION, ls="--", lw=1.2)
        return
    a, b = drawable.indices.index(i), drawable.indices.index(j)
    centre = (drawable.center[a], drawable.center[b])
    colour = _REPULSIVE if drawable.repulsive else _REGION
    style = {
        "facecolor": colour,
        "alpha": 0.18 if not drawable.repulsive else 0.12,
        "edgecolor": colour,
        "lw": 1.3,
        "hatch": "//" if drawable.repulsive else None,
    }
    if drawable.kind == "sphere":
        ax.add_patch(Circle(centre, drawable.size[0], **style))
    elif drawable.kind == "box":
        w, h = drawable.size[a], drawable.size[b]
        ax.add_patch(Rectangle((centre[0] - w, centre[1] - h), 2 * w, 2 * h, **style))
    elif drawable.kind == "ellipsoid":
        S = drawable.size[np.ix_([a, b], range(drawable.size.shape[1]))]
        values, vectors = np.linalg.eigh(S @ S.T)  # silhouette of the ellipsoid in the plane
        angle = np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1]))
        ax.add_patch(Ellipse(centre, 2 * np.sqrt(values[1]), 2 * np.sqrt(values[0]), angle=angle, **style))


def _draw_current(ax, result, plane):
    """An arrow for the run's mean current at the vehicle (if it had one), from the vehicle's start."""
    if result.current is None:
        return
    mean = result.current.mean(axis=0)
    arrow = mean[list(plane)]
    speed = float(np.linalg.norm(mean))
    if np.linalg.norm(arrow) < 1e-9:
        return
    start = result.eta[0, list(plane)]
    scale = (
        0.25
        * float(np.ptp(np.r_[result.eta[:, list(plane)], result.p_e[:, list(plane)]], axis=0).max() or 1.0)
        / np.linalg.norm(arrow)
    )
    ax.annotate(
        "", xy=start + scale * arrow, xytext=start, arrowprops={"arrowstyle": "->", "color": _CURRENT, "lw": 1.6}
    )
    ax.annotate(f"current {speed:.3g} m/s", xy=start + scale * arrow, color=_CURRENT, fontsize=8)


def _plane(plane, source: str) -> tuple[int, int]:
    """The indices of two different position axes (``("x", "z")``)."""
    if not isinstance(plane, (tuple, list)) or len(plane) != 2 or plane[0] == plane[1]:
        raise UsageError("must be two different axes, e.g. ('x', 'z')", source=source, field="plane", value=plane)
    i, j = (AXES.index(choice(axis, AXES[:3], field="plane", source=source, error=UsageError)) for axis in plane)
    return i, j


def _draw_paths(ax, result, plane, points=(("vehicle", _VEHICLE), ("end effector", _END_EFFECTOR))):
    """The regions, the paths of ``points`` (start o, end *) and the current, on one axis of the plane."""
    i, j = plane
    for region in result.regions:
        for drawable in region.drawables:
            _draw_region(ax, drawable, plane)
    for label, colour in points:
        series = result.eta if label == "vehicle" else result.p_e
        ax.plot(series[:, i], series[:, j], color=colour, lw=1.6, label=label)
        ax.plot(*series[0, [i, j]], "o", color=colour, ms=5)
        ax.plot(*series[-1, [i, j]], "*", color=colour, ms=10)
    _draw_current(ax, result, plane)
    ax.set_xlabel(f"{AXES[i]} (m)")
    ax.set_ylabel(f"{AXES[j]} (m)" + (" (down)" if AXES[j] == "z" else ""))
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=9)


def plot_paths(result, path=None, plane=("x", "z")):
    """Paths of the vehicle and the end effector in a plane, with the regions (Figs. 6, 8, 9).

    A region is drawn as its silhouette in the plane: a sphere as a circle of
    its radius, a box as a rectangle, an ellipsoid as an ellipse.

    Args:
        plane: two of ``"x"``, ``"y"``, ``"z"`` (earth frame, NED): the page's horizontal and vertical axes.
    """
    path = _checked(result, path, "plot_paths")
    i, j = _plane(plane, "plot_paths")
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(6.2, 6.0))
    _draw_paths(ax, result, (i, j))
    if AXES[j] == "z":
        ax.invert_yaxis()  # NED: depth grows downwards on the page
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"paths in the {AXES[i]}-{AXES[j]} plane: start o, end *")
    figure.tight_layout()
    return _finish(figure, path)


def plot_approach(result, path=None, plane=("x", "z")):
    """The final approach: the vehicle's and the end effector's paths over the last :data:`APPROACH`
    of the run, each in a panel of its own, framed on those samples and on how far the point ends from
    its nearest goal region (so that the region's boundary is in view).

    Args:
        plane: as for :func:`plot_paths`.
    """
    path = _checked(result, path, "plot_approach")
    i, j = _plane(plane, "plot_approach")
    plt = _pyplot()
    figure, axes = plt.subplots(1, 2, figsize=(11, 5.2))
    start = min(len(result.t) - 1, int(np.floor((1.0 - APPROACH) * (len(result.t) - 1))))
    for ax, (label, colour) in zip(axes, (("vehicle", _VEHICLE), ("end effector", _END_EFFECTOR))):
        _draw_paths(ax, result, (i, j), points=((label, colour),))
        series = (result.eta if label == "vehicle" else result.p_e)[start:, [i, j]]
        point = "vehicle" if label == "vehicle" else "end_effector"
        gaps = [float(r.distance[-1]) for r in result.regions if r.point == point and not r.repulsive]
        low, high = series.min(axis=0), series.max(axis=0)
        # a fifth of the motion, the distance left to the nearest region, at least 1 mm (a point at rest)
        pad = np.maximum(np.maximum(0.2 * (high - low), 1.5 * min(gaps, default=0.0)), 1e-3)
        ax.set_xlim(low[0] - pad[0], high[0] + pad[0])
        limits = (low[1] - pad[1], high[1] + pad[1])
        ax.set_ylim(*(limits[::-1] if AXES[j] == "z" else limits))  # NED: depth downwards
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(f"{label}: from t = {result.t[start]:.4g} s to the end (*)", fontsize=10)
    figure.suptitle(f"final approach (last {APPROACH:.0%} of the run) in the {AXES[i]}-{AXES[j]} plane")
    figure.tight_layout()
    return _finish(figure, path)


def _masked_positive(values) -> np.ndarray:
    """``values`` with the non-positive ones NaN (a gap on a log axis)."""
    values = np.array(values, dtype=float)
    values[~(values > 0)] = np.nan
    return values


def plot_lyapunov(result, path=None):
    """``V(t)`` and the power it loses, ``-dV/dt``: measured from ``V(t)`` against the predicted power
    balance of :meth:`~uvms_pin.controller.RegionController.record`, ``-zeta^T (K_v + D) zeta``
    (eq. 30) in still water with the paper's law.

    Both on log scales. Where the measured ``V`` rose (``dV/dt > 0``), its rate is marked with a red x at
    ``|dV/dt|``: a log scale has no linear band around zero to invent a kink.

    Raises:
        UsageError: a result without ``V`` (a controller that records none).
    """
    path = _checked(result, path, "plot_lyapunov")
    if not np.isfinite(result.V).any():
        raise UsageError(
            "has no Lyapunov function V (its controller records none)",
            source="plot_lyapunov",
            field="result",
            value="V all NaN",
        )
    plt = _pyplot()
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    top.semilogy(result.t, _masked_positive(result.V), color="k", lw=1.4)
    top.set_ylabel("V (J)")
    top.grid(alpha=0.3, which="both")
    top.set_title("Lyapunov function (eq. 25) and the power it loses (eq. 30)")
    measured = (
        np.gradient(result.V, result.t) if result.t.size > 1 else np.full(result.t.size, np.nan)
    )  # one sample: no rate
    bottom.semilogy(result.t, _masked_positive(-measured), color="k", lw=1.2, label="-dV/dt from V(t)")
    rising = measured > 0
    if rising.any():
        bottom.semilogy(
            result.t[rising], measured[rising], "x", color=_REPULSIVE, ms=4, label="V rose: dV/dt > 0 (|dV/dt|)"
        )
    if "dV/dt predicted" in result.monitors:
        bottom.semilogy(
            result.t,
            _masked_positive(-result.monitors["dV/dt predicted"]),
            color=_END_EFFECTOR,
            lw=1.0,
            ls="--",
            label="power balance (eq. 30 in still water)",
        )
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("-dV/dt (W)")
    bottom.grid(alpha=0.3, which="both")
    bottom.legend(fontsize=8)
    figure.tight_layout()
    return _finish(figure, path)


def plot_distances(result, path=None):
    """Each region's distance against time on a log scale (m, or rad for attitude bounds): a goal region's
    distance outside it, a keep-out region's depth inside (dotted). Zero (inside a goal, clear of a
    keep-out) is a gap; a region's entry time is marked.

    Raises:
        UsageError: a result without regions.
    """
    path = _checked(result, path, "plot_distances")
    if not result.regions:
        raise UsageError("has no regions to measure distances to", source="plot_distances", field="result", value=0)
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(8, 4.2))
    for record in result.regions:
        unit = "rad" if record.uses_attitude else "m"
        (line,) = ax.semilogy(
            result.t,
            _masked_positive(record.distance),
            lw=1.3,
            ls=":" if record.repulsive else "-",
            label=f"{record.key} ({'depth inside, ' if record.repulsive else ''}{unit})",
        )
        entered = result.entry_times.get(record.key, float("nan"))
        if np.isfinite(entered):
            ax.axvline(entered, color=line.get_color(), lw=0.8, alpha=0.6)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance outside (m, rad)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("distance to each region (a gap: inside; a vertical line: entered)")
    figure.tight_layout()
    return _finish(figure, path)


def plot_thrusters(result, path=None):
    """Each thruster's thrust against time (N), its limits dashed, and the share of the samples at which
    the allocation saturated.

    Raises:
        UsageError: a run without thrusters.
    """
    path = _checked(result, path, "plot_thrusters")
    if not result.actuators:
        raise UsageError("has no thrusters (simulate(..., actuation=...))", source="plot_thrusters", field="result")
    plt = _pyplot()
    described = result.metadata.get("actuation") or {}
    thrusts = result.actuators["thrusts"]
    names = described.get("thrusters") or [f"thruster {k}" for k in range(thrusts.shape[1])]
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.0), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    for k, name in enumerate(names):
        top.plot(result.t, thrusts[:, k], lw=1.1, label=name)
    for low, high in {tuple(limits) for limits in described.get("thrust_range", [])}:
        for bound in (low, high):
            top.axhline(bound, color="0.4", ls="--", lw=0.9)
    top.set_ylabel("thrust (N)")
    top.grid(alpha=0.3)
    top.legend(fontsize=7, ncol=4, loc="upper right")
    top.set_title("thrust per thruster (limits dashed) and saturation")
    saturated = result.actuators["saturated"]
    bottom.fill_between(result.t, 0, saturated, step="mid", color=_REPULSIVE, alpha=0.5, label="saturated")
    bottom.set_ylim(-0.05, 1.05)
    bottom.set_yticks([0, 1], ["no", "yes"])
    bottom.set_ylabel("saturated")
    bottom.set_xlabel("time (s)")
    bottom.grid(alpha=0.3)
    figure.tight_layout()
    return _finish(figure, path)


def save_figures(result, directory) -> list[Path]:
    """The run's figures as PNG files, only those it has: positions; paths in x-z (and x-y when the run
    leaves the plane) and their final approach; the distances to its regions (with regions); V(t)
    (with a Lyapunov function); thrust and saturation (with thrusters). Any other of :data:`FIGURES`
    in ``directory`` is removed: it belonged to an earlier run.

    Raises:
        UsageError: a ``directory`` that is a file, or cannot be made or written.
    """
    plt = _pyplot()
    _checked(result, None, "save_figures")
    directory = output_directory(directory, field="directory", source="save_figures")
    drawn = {
        "positions.png": plot_positions,
        "paths_xz.png": partial(plot_paths, plane=("x", "z")),
        "approach.png": plot_approach,
    }
    if np.ptp(result.eta[:, 1]) > 1e-6 or np.ptp(result.p_e[:, 1]) > 1e-6:
        drawn["paths_xy.png"] = partial(plot_paths, plane=("x", "y"))
    if result.regions:
        drawn["distances.png"] = plot_distances
    if np.isfinite(result.V).any():
        drawn["lyapunov.png"] = plot_lyapunov
    if result.actuators:
        drawn["thrusters.png"] = plot_thrusters
    for stale in set(FIGURES) - set(drawn):
        (directory / stale).unlink(missing_ok=True)
    written = []
    for name in FIGURES:
        if name in drawn:
            written.append(directory / name)
            plt.close(drawn[name](result, written[-1]))
    return written
