"""Figures like the paper's Figs. 5-9 (matplotlib, an optional dependency).

* :func:`plot_positions`: positions against time with the region bounds;
* :func:`plot_paths`: paths in a vertical or horizontal plane with the
  regions and obstacles drawn (depth pointing down, as in NED);
* :func:`plot_lyapunov`: ``V(t)`` and the measured against the predicted
  ``dV/dt`` (eqs. 25 and 30).

Each returns the matplotlib figure and writes it when given a path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import UsageError
from .regions import AXES
from .result import SimulationResult
from .validation import choice, figure_file, output_directory

__all__ = ["FIGURES", "plot_lyapunov", "plot_paths", "plot_positions", "save_figures"]

#: The files :func:`save_figures` may write (``paths_xy.png`` only for a run that leaves the x-z plane).
FIGURES = ("positions.png", "paths_xz.png", "lyapunov.png", "paths_xy.png")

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
            if index not in drawable.indices or drawable.kind not in ("box", "sphere"):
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
                ax.set_title(f"{label} position, region bounds dashed")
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


def plot_paths(result, path=None, plane=("x", "z")):
    """Paths of the vehicle and the end effector in a plane, with the regions (Figs. 6, 8, 9).

    Args:
        plane: two of ``"x"``, ``"y"``, ``"z"`` (earth frame, NED): the page's horizontal and vertical axes.
    """
    path = _checked(result, path, "plot_paths")
    if not isinstance(plane, (tuple, list)) or len(plane) != 2 or plane[0] == plane[1]:
        raise UsageError("must be two different axes, e.g. ('x', 'z')", source="plot_paths", field="plane", value=plane)
    i, j = (AXES.index(choice(axis, AXES[:3], field="plane", source="plot_paths", error=UsageError)) for axis in plane)
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(6.2, 6.0))
    for region in result.regions:
        for drawable in region.drawables:
            _draw_region(ax, drawable, (i, j))
    ax.plot(result.eta[:, i], result.eta[:, j], color=_VEHICLE, lw=1.6, label="vehicle")
    ax.plot(result.p_e[:, i], result.p_e[:, j], color=_END_EFFECTOR, lw=1.6, label="end effector")
    for series, colour in ((result.eta, _VEHICLE), (result.p_e, _END_EFFECTOR)):
        ax.plot(*series[0, [i, j]], "o", color=colour, ms=5)
        ax.plot(*series[-1, [i, j]], "*", color=colour, ms=10)
    _draw_current(ax, result, (i, j))
    ax.set_xlabel(f"{plane[0]} (m)")
    ax.set_ylabel(f"{plane[1]} (m)" + (" (down)" if plane[1] == "z" else ""))
    if plane[1] == "z":
        ax.invert_yaxis()  # NED: depth grows downwards on the page
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    ax.set_title(f"paths in the {plane[0]}-{plane[1]} plane: start o, end *")
    figure.tight_layout()
    return _finish(figure, path)


def plot_lyapunov(result, path=None):
    """``V(t)`` and the measured ``dV/dt`` against the predicted one: the power balance of
    :meth:`~uvms_pin.controller.RegionController.record`, ``-zeta^T (K_v + D) zeta`` (eq. 30)
    in still water with the paper's law."""
    path = _checked(result, path, "plot_lyapunov")
    plt = _pyplot()
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    top.semilogy(result.t, np.maximum(result.V, 1e-300), color="k", lw=1.4)
    top.set_ylabel("V (J)")
    top.grid(alpha=0.3, which="both")
    top.set_title("Lyapunov function (eq. 25) and its rate (eq. 30)")
    measured = (
        np.gradient(result.V, result.t) if result.t.size > 1 else np.full(result.t.size, np.nan)
    )  # one sample: no rate
    bottom.plot(result.t, measured, color="k", lw=1.2, label="dV/dt from V(t)")
    if "dV/dt predicted" in result.monitors:
        bottom.plot(
            result.t,
            result.monitors["dV/dt predicted"],
            color=_END_EFFECTOR,
            lw=1.0,
            ls="--",
            label="power balance (eq. 30 in still water)",
        )
    bottom.set_yscale("symlog", linthresh=1e-4)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("dV/dt (W)")
    bottom.grid(alpha=0.3)
    bottom.legend(fontsize=8)
    figure.tight_layout()
    return _finish(figure, path)


def save_figures(result, directory) -> list[Path]:
    """Positions, paths (x-z, and x-y when the run leaves the plane) and V(t) as PNG files.

    Raises:
        UsageError: a ``directory`` that is a file, or cannot be made or written.
    """
    plt = _pyplot()
    directory = output_directory(directory, field="directory", source="save_figures")
    written = [directory / name for name in FIGURES[:3]]
    figures = [
        plot_positions(result, written[0]),
        plot_paths(result, written[1], ("x", "z")),
        plot_lyapunov(result, written[2]),
    ]
    if np.ptp(result.eta[:, 1]) > 1e-6 or np.ptp(result.p_e[:, 1]) > 1e-6:
        written.append(directory / FIGURES[3])
        figures.append(plot_paths(result, written[-1], ("x", "y")))
    for figure in figures:
        plt.close(figure)
    return written
