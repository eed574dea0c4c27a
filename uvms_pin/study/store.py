"""Where a sweep's rows go, so that nothing finished is lost.

In an output directory ``DIR``:

* ``DIR/parts/*.parquet``: the rows of the runs that finished together
  (one row, unless several arrived at once), written (to a temporary name,
  then renamed) as soon as they arrive, so a killed sweep loses at most the
  runs in flight;
* ``DIR/runs.parquet``: the whole table, in the spec's order, rewritten the
  same way every few seconds and when the sweep ends;
* ``DIR/results/<run_id>.npz``: each run's full result, when the spec asks
  for it (written before its part, so a part vouches for its result).

A rerun into the same directory reads the parts back and skips the runs
they hold (by ``run_id``). A run whose worker died too often, or that the
sweep never got back, is in the table with its ``status`` but in no part, so
a rerun makes it again.
"""

from __future__ import annotations

import os
import time
import uuid
from pathlib import Path

from .run import METRICS
from .spec import Run, SweepSpec

__all__ = ["FLUSH_INTERVAL", "RunStore"]

#: Seconds between rewrites of runs.parquet while a sweep runs.
FLUSH_INTERVAL = 2.0
_REGION_PREFIXES = ("entry_time:", "final_distance:")


class RunStore:
    """The rows of one sweep, in memory and, with ``out``, on disk (module docstring).

    Args:
        spec: the sweep.
        out: the output directory, or None to keep the rows in memory only.
    """

    def __init__(self, spec: SweepSpec, out=None):
        self.spec = spec
        self.out = None if out is None else Path(out)
        self.rows: dict[str, dict] = {}
        self._flushed = time.monotonic()
        if self.out is not None:
            (self.out / "parts").mkdir(parents=True, exist_ok=True)
            self._resume()

    def _result(self, run_id: str) -> Path:
        return self.out / "results" / f"{run_id}.npz"

    def _resume(self):
        """Read back the rows of the spec's runs that an earlier sweep finished (and, if the
        spec keeps results, whose result is there)."""
        import pyarrow.parquet as pq

        wanted = {run.run_id for run in self.spec.runs}
        for part in (self.out / "parts").glob("*.parquet"):
            for row in pq.read_table(part).to_pylist():
                run_id = row["run_id"]
                if run_id in wanted and (not self.spec.save_results or self._result(run_id).is_file()):
                    self.rows[run_id] = {
                        key: value for key, value in row.items() if value is not None
                    }  # None: not in that row

    def missing(self) -> list[Run]:
        """The spec's runs that have no row yet."""
        return [run for run in self.spec.runs if run.run_id not in self.rows]

    def add(self, finished):
        """Record runs that finished together, ``[(run, row, result or None, durable)]``, in one part.

        ``durable=False`` marks a run that never finished: it is kept in the
        table but not on disk, so that a rerun makes it again.
        """
        rows = []
        for run, row, result, durable in finished:
            row = self.rows[run.run_id] = {**self._identity(run), **row}
            if self.out is not None and durable:
                if result is not None:
                    (self.out / "results").mkdir(exist_ok=True)
                    result.save(self._result(run.run_id))
                rows.append(row)
        if rows:
            _atomic(self.out / "parts" / f"{uuid.uuid4().hex}.parquet", lambda path: _write_rows(rows, path))
        self.flush()

    def flush(self, force: bool = False):
        """Rewrite ``runs.parquet`` if ``FLUSH_INTERVAL`` has passed since the last time (or now, with ``force``)."""
        if self.out is None or not self.rows or not (force or time.monotonic() - self._flushed >= FLUSH_INTERVAL):
            return
        table = self.table()
        _atomic(self.out / "runs.parquet", lambda path: table.to_parquet(path, engine="pyarrow", index=False))
        self._flushed = time.monotonic()

    def _identity(self, run: Run) -> dict:
        sample = {"sample": run.sample} if self.spec.samples else {}
        return {"run": run.index, "run_id": run.run_id, **sample, **run.parameters}

    def table(self):
        """The rows of the spec's runs made so far, in the spec's order, as a ``pandas.DataFrame``."""
        import pandas as pd

        rows = [{**self.rows[run.run_id], **self._identity(run)} for run in self.spec.runs if run.run_id in self.rows]
        frame = pd.DataFrame(rows)
        if frame.empty:
            return frame
        frame = frame[_column_order(frame.columns, list(self._identity(self.spec.runs[0])))]
        if "n_rhs" in frame:
            frame["n_rhs"] = frame["n_rhs"].astype("Int64")  # NaN for the runs that failed
        return frame


def _column_order(columns, identity: list[str]) -> list[str]:
    """Identity and parameters, status, the region columns, the metrics, anything else, wall time."""
    regions = [c for prefix in _REGION_PREFIXES for c in columns if c.startswith(prefix)]
    known = [*identity, "status", *regions, *METRICS]
    others = [c for c in columns if c not in known and c != "wall_time"]
    return [c for c in known if c in columns] + others + (["wall_time"] if "wall_time" in columns else [])


def _write_rows(rows: list[dict], path: Path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.Table.from_pylist(rows), path)


def _atomic(path: Path, write):
    """``write(temporary path)``, then rename it to ``path``: readers see the old file or the new one."""
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    write(temporary)
    os.replace(temporary, path)
