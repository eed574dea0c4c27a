"""Figures of a sweep: one column of its table against one or two swept keys.

* with ``x`` and ``y`` taking few values each (a grid), a heatmap of the
  column's mean over the runs in each cell;
* otherwise (random draws), a scatter of ``x`` against ``y`` coloured by the
  column, or of the column against ``x`` alone.

A key that holds vectors (``controller.damping``) is read one entry at a
time: ``controller.damping[0]``. The column ``ok`` is 1 for the runs whose
``status`` is ``ok`` and 0 for the others, so that its mean is a success rate.

``by`` separates the runs into groups: by a column's values (``by="controller.damping[0]"``),
or ``by="case"``, by the spec's ``[cases]`` (the combination of their keys' values, which the
table's parquet metadata names). A scatter then draws one series per group, with a legend; a
heatmap draws one panel per group.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from ..errors import ModelFileNotFoundError, StudyError
from ..plotting import _finish, _pyplot
from ..validation import choice, figure_file, suggestion
from .store import METADATA_KEY

__all__ = ["HEATMAP_LIMIT", "KINDS", "plot_sweep", "read_table", "save_sweep_plot", "sweep_column"]

KINDS = ("auto", "heatmap", "scatter")
#: Most distinct values of each key for ``kind="auto"`` to draw a heatmap.
HEATMAP_LIMIT = 20
_ENTRY = re.compile(r"^(.*)\[(\d+)\]$")


def read_table(source):
    """A sweep's table: a ``pandas.DataFrame`` as it is, or read from ``DIR`` (its ``runs.parquet``)
    or a ``.parquet`` file."""
    import pandas as pd

    if isinstance(source, pd.DataFrame):
        return source
    import pyarrow.parquet as pq

    path = Path(source)
    path = path / "runs.parquet" if path.is_dir() else path
    if not path.is_file():
        raise ModelFileNotFoundError("no sweep table here (runs.parquet)", source=path, field="path", value=str(path))
    try:
        table = pd.read_parquet(path)
        record = (pq.read_schema(path).metadata or {}).get(METADATA_KEY)
    except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError
        raise StudyError(
            f"is not a sweep table (a parquet file written by uvms-pin sweep): {exc}",
            source=path,
            field="file",
            value=None,
        ) from None
    if record is not None:  # the spec's [cases] keys, for by="case"
        table.attrs["cases"] = json.loads(record).get("study", {}).get("keys", {}).get("cases", [])
    return table


def _groups(table, by: str | None) -> list[tuple[str, np.ndarray]]:
    """``(label, rows)`` of each group of runs (one group of every row without ``by``)."""
    if by is None:
        return [("", np.ones(len(table), dtype=bool))]
    if by == "case":
        keys = table.attrs.get("cases")
        if not keys:
            raise StudyError(
                "needs a spec with [cases] (and a table read from its runs.parquet, which names them)",
                source="plot_sweep",
                field="by",
                value=by,
            )
        missing = [key for key in keys if key not in table]
        if missing:
            raise StudyError(f"names case keys the table lacks: {missing}", source="plot_sweep", field="by", value=by)
        labels = [", ".join(f"{key} = {_value(row[key])}" for key in keys) for _, row in table[keys].iterrows()]
    else:
        labels = [f"{by} = {value:g}" for value in sweep_column(table, by, "by")]
    labels = np.array(labels, dtype=object)
    return [(label, labels == label) for label in dict.fromkeys(labels.tolist())]


def _value(value) -> str:
    """A case key's value in a label: a number, or a vector's numbers."""
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(f"{float(v):g}" for v in value) + "]"
    return f"{value:g}" if isinstance(value, (int, float, np.number)) else str(value)


def sweep_column(table, name: str, field: str) -> np.ndarray:
    """The float values of one column: a numeric column, ``key[i]`` of a vector column, or ``ok``.

    Raises:
        StudyError: no such column, a vector column without an index, or a column of text.
    """
    if name == "ok":
        return (table["status"] == "ok").to_numpy(dtype=float)
    match = _ENTRY.match(name)
    key = match.group(1) if match and match.group(1) in table else name
    if key not in table:
        raise StudyError(
            f"is not a column of the sweep{suggestion(name, [*table.columns, 'ok'])}",
            source="plot_sweep",
            field=field,
            value=name,
        )
    values = table[key].to_numpy()
    vectors = values.dtype == object and len(values) and isinstance(values[0], (list, tuple, np.ndarray))
    if vectors and key == name:
        raise StudyError(f"holds vectors: pick one entry, e.g. {name}[0]", source="plot_sweep", field=field, value=name)
    if key != name and not vectors:
        raise StudyError(
            f"holds one number per run, not vectors: name it {key} (without [{match.group(2)}])",
            source="plot_sweep",
            field=field,
            value=name,
        )
    try:
        return np.array([entry[int(match.group(2))] for entry in values] if vectors else values, dtype=float)
    except (TypeError, ValueError, IndexError):
        raise StudyError(
            "does not hold numbers (or has no such entry)", source="plot_sweep", field=field, value=name
        ) from None


def plot_sweep(table, x: str, metric: str, y: str | None = None, kind: str = "auto", path=None, by=None):
    """Draw ``metric`` against the key ``x`` (and ``y``) of a sweep (module docstring).

    Args:
        table: the sweep's table, or its directory or ``runs.parquet``.
        x, y: swept keys (columns), ``key[i]`` for an entry of a vector.
        metric: the column to show (``ok`` for success).
        kind: ``"auto"``, ``"heatmap"`` (needs ``y``) or ``"scatter"``.
        path: where to write the figure, if anywhere.
        by: ``"case"`` or a column: one series (scatter) or panel (heatmap) per group of runs.

    Returns:
        The matplotlib figure.
    """
    table = read_table(table)
    path = None if path is None else figure_file(path, field="path", source="plot_sweep")
    kind = choice(kind, KINDS, field="kind", source="plot_sweep", error=StudyError)
    if kind == "heatmap" and y is None:
        raise StudyError("needs a y key", source="plot_sweep", field="kind", value=kind)
    if y is not None and y == x:
        raise StudyError("is the x key too: give two different keys (or no y)", source="plot_sweep", field="y", value=y)
    xs, values = sweep_column(table, x, "x"), sweep_column(table, metric, "metric")
    ys = None if y is None else sweep_column(table, y, "y")
    if kind == "auto":
        kind = (
            "heatmap" if ys is not None and max(len(np.unique(xs)), len(np.unique(ys))) <= HEATMAP_LIMIT else "scatter"
        )
    groups = _groups(table, by)
    plt = _pyplot()
    panels = len(groups) if kind == "heatmap" else 1
    figure, axes = plt.subplots(1, panels, figsize=(7 * panels, 5), squeeze=False)
    if kind == "heatmap":
        for ax, (label, rows) in zip(axes[0], groups):
            _heatmap(figure, ax, xs[rows], ys[rows], values[rows], metric)
            _label(ax, x, y, metric, values[rows], label)
    else:
        ax = axes[0, 0]
        for k, (label, rows) in enumerate(groups):
            _scatter(figure, ax, xs[rows], None if ys is None else ys[rows], values[rows], metric, label, k)
        if by is not None:
            ax.legend(loc="best", fontsize=8)
        _label(ax, x, y, metric, values, "")
    figure.tight_layout()
    return _finish(figure, path)


def _label(ax, x, y, metric, values, group: str):
    ax.set_xlabel(x)
    ax.set_ylabel(metric if y is None else y)
    missing = int(np.isnan(values).sum())
    title = f"{metric}: {len(values)} runs" + (f" ({missing} without a value)" if missing else "")
    ax.set_title(f"{group}\n{title}" if group else title, fontsize=9 if group else None)


def _heatmap(figure, ax, xs, ys, values, metric):
    """The mean of ``values`` in each (x, y) cell, with the cell's number of runs when it is not 1."""
    columns, rows = np.unique(xs), np.unique(ys)
    grid, counts = np.full((rows.size, columns.size), np.nan), np.zeros((rows.size, columns.size), dtype=int)
    for i, row in enumerate(rows):
        for j, column in enumerate(columns):
            cell = values[(ys == row) & (xs == column)]
            counts[i, j] = cell.size
            if np.any(np.isfinite(cell)):
                grid[i, j] = np.nanmean(cell)
    import matplotlib

    image = ax.imshow(
        grid, origin="lower", aspect="auto", cmap=matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
    )
    ax.set_xticks(range(columns.size), [f"{v:g}" for v in columns])
    ax.set_yticks(range(rows.size), [f"{v:g}" for v in rows])
    for (i, j), value in np.ndenumerate(grid):
        label = "no value" if np.isnan(value) else f"{value:.3g}"
        ink = (
            "w" if np.isfinite(value) and image.norm(value) < 0.6 else "k"
        )  # dark text on viridis' light end and on grey
        ax.text(
            j,
            i,
            label if counts[i, j] == 1 else f"{label}\n(n = {counts[i, j]})",
            ha="center",
            va="center",
            color=ink,
            fontsize=8,
        )
    figure.colorbar(image, ax=ax, label=metric if counts.max() <= 1 else f"{metric} (mean per cell)")


#: The markers of a scatter's groups, in turn.
_MARKERS = "os^Dvp*hX"


def _scatter(figure, ax, xs, ys, values, metric, label: str = "", k: int = 0):
    """``x`` against ``y`` coloured by the value (runs without one hollow), or the value against ``x``;
    group ``k`` (named ``label``) takes the k-th marker."""
    known = np.isfinite(values)
    marker = _MARKERS[k % len(_MARKERS)]
    if ys is None:
        ax.scatter(xs[known], values[known], s=14, marker=marker, label=label or None)
        return
    points = ax.scatter(xs[known], ys[known], c=values[known], s=18, cmap="viridis", marker=marker, label=label or None)
    ax.scatter(xs[~known], ys[~known], s=18, marker=marker, facecolors="none", edgecolors="0.5", label="no value")
    if (~known).any() and not label:
        ax.legend(loc="best")
    if k == 0:
        figure.colorbar(points, ax=ax, label=metric)


def save_sweep_plot(
    directory, x: str, metric: str, y: str | None = None, kind: str = "auto", output=None, by=None
) -> Path:
    """:func:`plot_sweep` of ``DIR/runs.parquet``, written to ``output`` (default
    ``DIR/<metric>_by_<x>[_<y>][_per_<by>].png``)."""
    plt = _pyplot()
    directory = Path(directory)
    if output is None:
        name = "_".join(
            re.sub(r"[^A-Za-z0-9.\-]+", "_", part).strip("_")
            for part in (metric, "by", x, *([y] if y else []), *(["per", by] if by else []))
        )
        output = (directory if directory.is_dir() else directory.parent) / f"{name}.png"
    plt.close(plot_sweep(directory, x, metric, y, kind, output, by))
    return Path(output)
