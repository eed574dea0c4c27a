"""Where a sweep's rows go, so that nothing finished is lost or mixed.

In an output directory ``DIR``:

* ``DIR/parts/*.parquet``: the rows of the runs that finished together
  (one row, unless several arrived at once), written (to a temporary name,
  then renamed) as soon as they arrive, so a killed sweep loses at most the
  runs in flight;
* ``DIR/runs.parquet``: the table of the spec's runs, in the spec's order,
  rebuilt from the parts every few seconds, when the sweep ends, and on
  every sweep of the spec, even one with nothing left to make: a table
  deleted, truncated, stale, or left by a narrower spec of the same study,
  is rebuilt. It is written to a temporary file, then renamed. Its parquet
  metadata (key ``uvms_pin.sweep``, JSON) says what it holds: the spec, the
  scenario's path, SHA-256 and text, the model files' SHA-256, the versions
  of uvms-pin and of the libraries that make the numbers, and how many of
  the spec's runs it has;
* ``DIR/spec.toml``: the same record (less the counts), written when the
  sweep starts;
* ``DIR/results/<run_id>.npz``: each run's full result, when the spec asks
  for it (written before its part, so a part vouches for its result);
* ``DIR/.lock``: held (``flock``) while a sweep writes into ``DIR``.

**One study per folder.** A rerun into the same directory reads the parts
back and skips the runs they hold (by ``run_id``, which covers the scenario's
and the model files' content: :mod:`.spec`). A spec may grow or shrink the
values of its keys or its samples (the table is then that spec's), but a
folder keeps one study: a spec of another scenario, a scenario or model file
edited since, other ``[fixed]`` values, or other swept keys are refused with
a :class:`~uvms_pin.errors.StudyError` that names the difference. Versions
that differ from the recorded ones are a warning: the old rows are kept.

**One sweep at a time.** A second sweep into a folder that another sweep
holds is refused at once, naming the holder's process. The lock is the
kernel's (``fcntl.flock``): it goes with the process that holds it, even one
killed with SIGKILL, so there is no stale lock to clear; the ``.lock`` file
left behind holds nothing. (On a network file system without working locks,
``flock`` may lock nothing: run one sweep per folder there.) Temporary files
that a killed sweep left are removed when the next one takes the lock.

**Damaged parts.** A part that cannot be read (truncated, empty) or that is
not a sweep's (no ``run_id`` or ``status`` column) is renamed
``<name>.set-aside``, with a warning naming it, and its runs are made
again. A row without a ``status`` is not a finished run.

**Disk errors.** A folder that cannot be written (full, read-only) stops the
sweep with one :class:`~uvms_pin.errors.StudyError` naming it; what was
written before stays, and the temporary file is removed.

A run whose worker died too often, or that the sweep never got back, is in
the table with its ``status`` but in no part, so a rerun makes it again.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
import uuid
from importlib import metadata
from pathlib import Path

from ..errors import StudyError
from ..validation import replace_atomically, warn, write_error
from .run import METRICS
from .spec import Run, SweepSpec

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["FLUSH_INTERVAL", "METADATA_KEY", "VERSIONED", "RunStore", "versions"]

#: Seconds between rewrites of runs.parquet while a sweep runs.
FLUSH_INTERVAL = 2.0
#: The parquet metadata key of the table's record.
METADATA_KEY = b"uvms_pin.sweep"
#: The distributions whose versions are recorded: uvms-pin, and what makes or keeps its numbers.
VERSIONED = ("uvms-pin", "pin", "numpy", "scipy", "proxsuite", "numba", "example-robot-data", "pandas", "pyarrow")
_REGION_PREFIXES = ("entry_time:", "final_distance:")
_SPEC_FILE = "spec.toml"
_SET_ASIDE = ".set-aside"


def versions() -> dict[str, str]:
    """The installed versions of :data:`VERSIONED` (those installed)."""
    found = {}
    for name in VERSIONED:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return found


class RunStore:
    """The rows of one sweep, in memory and, with ``out``, on disk (module docstring).

    With ``out``, the store holds the folder's lock until :meth:`close` (or the end of a
    ``with`` block).

    Args:
        spec: the sweep.
        out: the output directory, or None to keep the rows in memory only.

    Raises:
        StudyError: another sweep holds the folder, the folder holds another study, or
            it cannot be written.
    """

    def __init__(self, spec: SweepSpec, out=None):
        self.spec = spec
        self.out = None if out is None else Path(out)
        self.rows: dict[str, dict] = {}
        self._flushed = time.monotonic()
        self._lock = None
        if self.out is None:
            return
        self.record = _record(spec)
        self._writing(lambda: (self.out / "parts").mkdir(parents=True, exist_ok=True))
        self._lock = _locked(self.out)
        try:
            _remove_temporaries(self.out)
            self._check_study()
            self._write(self.out / _SPEC_FILE, lambda path: path.write_text(_toml(self.record)))
            self._resume()
        except BaseException:
            self.close()
            raise

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Let the folder go (its lock)."""
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def _result(self, run_id: str) -> Path:
        return self.out / "results" / f"{run_id}.npz"

    def _check_study(self):
        """Refuse a folder that holds another study (module docstring)."""
        path = self.out / _SPEC_FILE
        if not path.is_file():
            if any((self.out / "parts").glob("*.parquet")):
                raise StudyError(
                    f"holds the runs of a sweep but no {_SPEC_FILE} (made by an older uvms-pin?): their spec "
                    "cannot be checked; give another output folder, or remove this one",
                    source="sweep",
                    field="out",
                    value=str(self.out),
                )
            return
        try:
            old = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise StudyError(
                f"cannot be read ({exc}): the folder's study cannot be checked; give another output folder",
                source=path,
                field="file",
                value=None,
            ) from None
        difference = _difference(old, self.record)
        if difference:
            raise StudyError(
                f"holds the runs of another study ({difference}); give another output folder, or remove this one",
                source="sweep",
                field="out",
                value=str(self.out),
            )
        changed = {
            name: (was, self.record["versions"].get(name))
            for name, was in old.get("versions", {}).items()
            if self.record["versions"].get(name) != was
        }
        if changed:
            told = ", ".join(f"{name} {was} -> {now}" for name, (was, now) in sorted(changed.items()))
            warn(f"{self.out}: its runs were made with other versions ({told}); they are kept, the new runs use these")

    def _resume(self):
        """Read back the rows of the spec's runs that an earlier sweep finished (and, if the
        spec keeps results, whose result is there); set aside the parts that are not a sweep's."""
        wanted = {run.run_id for run in self.spec.runs}
        for part in sorted((self.out / "parts").glob("*.parquet")):
            for row in self._part_rows(part):
                run_id, status = row.get("run_id"), row.get("status")
                if not isinstance(status, str) or run_id not in wanted:
                    continue  # a row without status is not a finished run
                if not self.spec.save_results or self._result(run_id).is_file():
                    self.rows[run_id] = {key: value for key, value in row.items() if value is not None}

    def _part_rows(self, part: Path) -> list[dict]:
        """A part's rows, or none (and the part set aside) if it is not a readable part of a sweep."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(part)
        except (pa.ArrowException, OSError) as exc:
            reason = f"cannot be read ({' '.join(str(exc).split())})"
        else:
            if {"run_id", "status"} <= set(table.column_names):
                return table.to_pylist()
            reason = "has no run_id and status columns: it is not a part of a sweep"
        aside = part.with_name(part.name + _SET_ASIDE)
        self._writing(lambda: os.replace(part, aside))
        warn(f"{part}: {reason}; set aside as {aside.name}, and its runs are made again")
        return []

    def missing(self) -> list[Run]:
        """The spec's runs that have no row yet."""
        return [run for run in self.spec.runs if run.run_id not in self.rows]

    def add(self, finished):
        """Record runs that finished together, ``[(run, row, result or None, durable)]``, in one part.

        ``durable=False`` marks a run that never finished: it is kept in the
        table but not on disk, so that a rerun makes it again.

        Raises:
            StudyError: the folder cannot be written (full, read-only).
        """
        rows = []
        for run, row, result, durable in finished:
            row = self.rows[run.run_id] = {**self._identity(run), **row}
            if self.out is not None and durable:
                if result is not None:
                    self._writing(lambda: (self.out / "results").mkdir(exist_ok=True))
                    self._writing(lambda run=run, result=result: result.save(self._result(run.run_id)))
                rows.append(row)
        if rows:
            self._write(self.out / "parts" / f"{uuid.uuid4().hex}.parquet", lambda path: _write_rows(rows, path))
        self.flush()

    def flush(self, force: bool = False):
        """Rebuild ``runs.parquet`` if ``FLUSH_INTERVAL`` has passed since the last time (or now, with ``force``).

        Raises:
            StudyError: the folder cannot be written (full, read-only).
        """
        if self.out is None or not (force or time.monotonic() - self._flushed >= FLUSH_INTERVAL):
            return
        frame = self.table()
        record = {
            **self.record,
            "table": {"runs": len(self.spec.runs), "rows": len(frame), "complete": len(frame) == len(self.spec.runs)},
        }
        self._write(self.out / "runs.parquet", lambda path: _write_table(frame, record, path))
        self._flushed = time.monotonic()

    def _write(self, path: Path, write):
        """``write(temporary path)``, then rename it to ``path`` (:func:`~uvms_pin.validation.replace_atomically`)."""
        self._writing(lambda: replace_atomically(path, write))

    def _writing(self, action):
        """``action()``, with a failure to write into the folder as a one-line StudyError naming it."""
        try:
            return action()
        except OSError as exc:
            raise _disk_error(self.out, exc) from None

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


def _record(spec: SweepSpec) -> dict:
    """What a folder's table and spec.toml say about the study (module docstring)."""
    try:
        text = spec.scenario.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(f"cannot be read ({exc})", source=spec.scenario, field="file", value=None) from None
    record = {
        "spec": spec.document,
        "study": {
            "scenario": str(spec.scenario),
            "scenario_sha256": spec.scenario_digest,
            "fixed": spec.fixed,
            "keys": {"cases": list(spec.cases), "grid": list(spec.grid), "random": list(spec.random)},
        },
        "model_files": spec.model_files,
        "versions": versions(),
        "scenario_text": text,
    }
    return json.loads(json.dumps(record, allow_nan=False))  # as spec.toml reads back: tuples as lists


def _difference(old: dict, new: dict) -> str:
    """What makes ``new``'s study another than ``old``'s, in words ("" for none)."""
    was, now = old.get("study", {}), new["study"]
    if was.get("scenario") != now["scenario"]:
        return f"of the scenario {was.get('scenario')}, not {now['scenario']}"
    if was.get("scenario_sha256") != now["scenario_sha256"]:
        return f"the scenario {now['scenario']} was edited since"
    for name, digest in old.get("model_files", {}).items():
        if new["model_files"].get(name, digest) != digest:
            return f"the model file {name} was edited since"
    if was.get("fixed") != now["fixed"]:
        return f"[fixed] was {json.dumps(was.get('fixed'))}, now {json.dumps(now['fixed'])}"
    if was.get("keys") != now["keys"]:
        return f"its swept keys were {json.dumps(was.get('keys'))}, now {json.dumps(now['keys'])}"
    return ""


def _toml(record: dict) -> str:
    import tomli_w

    head = "# The study in this folder, as uvms-pin sweep wrote it (uvms_pin/study/store.py).\n"
    return head + tomli_w.dumps(record, multiline_strings=True)


def _locked(out: Path) -> int:
    """The folder's lock, taken (module docstring): an open descriptor of ``out/.lock``."""
    import fcntl

    path = out / ".lock"
    try:
        descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise _disk_error(out, exc) from None
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(descriptor, 200, 0).decode(errors="replace").strip() or "another process"
        os.close(descriptor)
        raise StudyError(
            f"is being written by another sweep ({holder}): wait for it to end, or give another output folder",
            source="sweep",
            field="out",
            value=str(out),
        ) from None
    except OSError as exc:  # no locks on this file system
        warn(f"{out}: cannot be locked ({exc.strerror}): make sure no other sweep writes into it")
        return descriptor
    os.ftruncate(descriptor, 0)
    os.pwrite(descriptor, f"pid {os.getpid()} on {socket.gethostname()}, since {time.ctime()}".encode(), 0)
    return descriptor


def _remove_temporaries(out: Path):
    """Remove the temporary files a killed sweep left (the caller holds the lock, so none is being written)."""
    for folder in (out, out / "parts", out / "results"):
        for temporary in folder.glob(".*.tmp"):
            temporary.unlink(missing_ok=True)


def _disk_error(out: Path, exc: OSError) -> StudyError:
    return StudyError(f"cannot be written: {write_error(exc)} ({exc})", source="sweep", field="out", value=str(out))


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


def _write_table(frame, record: dict, path: Path):
    """The table as parquet, with ``record`` (JSON) in its metadata under :data:`METADATA_KEY`."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    metadata = {**(table.schema.metadata or {}), METADATA_KEY: json.dumps(record, allow_nan=False).encode()}
    pq.write_table(table.replace_schema_metadata(metadata), path)
