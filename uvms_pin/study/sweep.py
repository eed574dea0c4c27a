"""Running a sweep on Dask: a local cluster by default, or an existing one.

:func:`sweep` reads the spec (:mod:`.spec`), skips the runs already in the
output directory (:mod:`.store`), sends the others to the workers
(:func:`.run.run_case`), and records each row as it arrives. By default it
starts a ``distributed.LocalCluster`` of one single-threaded process per
core; ``scheduler="tcp://host:8786"`` uses a running cluster instead (one
started by dask-jobqueue on a batch system, or on Kubernetes), whose
workers must be able to import uvms-pin and read the scenario's files.
The local cluster's scheduler, workers and Dask dashboard (port 8787, or the
next free one) listen on loopback only: the dashboard shows the runs' code
and lets its viewer stop them. For a dashboard seen from elsewhere, start a
cluster yourself and pass its scheduler.

A worker that dies takes its runs with it; the scheduler hands them to
another worker, and gives up on a run (``KilledWorker``) only after it has
taken down ``allowed-failures`` workers: :data:`ALLOWED_FAILURES` for the
local cluster, the scheduler's own setting (``distributed.scheduler.allowed-failures``,
3 by default) for an existing one. Dask's per-task ``retries`` are for tasks
that raise, which a run never does: it records its error instead.

Progress: a bar on a terminal; piped (stderr not a terminal), a line every
:data:`~uvms_pin.simulation.watch.PROGRESS_INTERVAL` s of wall time, as
``uvms-pin run`` writes, and one at the end. Ctrl-C cancels the runs in
flight; a local cluster's workers log only errors (a cancelled run would
log a ``CancelledError`` warning each), and this process's Dask loggers are
quieted while the cluster shuts down.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from contextlib import contextmanager

from ..errors import StudyError
from ..options import ENGINES
from ..simulation.watch import PROGRESS_INTERVAL, progress_mode
from ..validation import choice, integer, string
from .run import run_case, status_of
from .spec import SweepSpec, read_spec
from .store import RunStore

__all__ = ["ALLOWED_FAILURES", "LOOPBACK", "MAX_WORKERS_PER_CORE", "require_study", "sweep"]

#: How many workers one run may take down with it before the local cluster gives up on it.
ALLOWED_FAILURES = 3
#: The most local worker processes per core (:func:`sweep`).
MAX_WORKERS_PER_CORE = 4
#: Where the local cluster's scheduler, workers and dashboard listen: this machine only.
LOOPBACK = "127.0.0.1"
#: The loggers that report an interrupted sweep's cancelled futures, one line each.
_DASK_LOGGERS = ("distributed", "asyncio", "tornado")


def require_study():
    """Import the study layer's optional dependencies, or say how to install them."""
    try:
        import distributed  # noqa: F401
        import pandas  # noqa: F401
        import pyarrow  # noqa: F401
        import tomli_w  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            f"studies need Dask, pandas, pyarrow and tomli-w ({exc}): pip install 'uvms-pin[study]'"
        ) from None


def sweep(
    spec,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    out=None,
    progress: bool | None = None,
    allow_xacro: bool = False,
    engine: str = "native",
):
    """Make every run of a sweep spec on a Dask cluster and return one row per run.

    Args:
        spec: a sweep spec file (``.toml``), its mapping, or a :class:`~uvms_pin.study.spec.SweepSpec`.
        workers: processes of the local cluster (one thread each); as many
            as the cores by default.
        scheduler: the address of an existing cluster's scheduler
            (``"tcp://host:8786"``) to use instead of a local one.
        out: the output directory (``runs.parquet``, the parts, the results);
            None to keep the rows in memory only. A rerun into the same
            directory makes only the runs it does not hold yet.
        progress: True for a progress bar, False for none; None (the default) for a bar on a
            terminal and a line on stderr every ``PROGRESS_INTERVAL`` s otherwise.
        allow_xacro: build ``.xacro`` model files (expanding one runs the Python code
            it holds: trust it as a program); refused by default.
        engine: each run's engine (:func:`uvms_pin.simulate`'s ``engine``).

    Returns:
        A ``pandas.DataFrame``, one row per run in the spec's order: ``run``,
        ``run_id``, ``sample`` (with random draws), the parameters by key,
        ``status``, ``entry_time:<region>`` and ``final_distance:<region>``
        for each region, ``rest_time``, ``V_final / V_initial``,
        ``max_abs_tau``, ``n_rhs`` and ``wall_time`` (docs/studies.md).

    Raises:
        ImportError: Dask, pandas, pyarrow or tomli-w are not installed.
        StudyError: a bad spec, both ``workers`` and ``scheduler``, a xacro model without
            ``allow_xacro``, an ``out`` that another sweep is writing, that holds another
            study, or that cannot be written (:mod:`.store`).
        ModelFileNotFoundError, ScenarioError: no such spec or scenario, or a malformed scenario.
    """
    require_study()
    workers = _checked_cluster(workers, scheduler)
    plan = spec if isinstance(spec, SweepSpec) else read_spec(spec)
    _refuse_xacro(plan, allow_xacro)
    engine = choice(engine, ENGINES, field="engine", source="sweep", error=StudyError)
    with RunStore(plan, out) as store:
        try:
            _make(plan, store, workers, scheduler, progress_mode(progress), allow_xacro, engine)
        finally:
            store.flush(force=True)  # runs.parquet rebuilt from the runs on disk, even when interrupted
        return store.table()


def _make(plan: SweepSpec, store: RunStore, workers, scheduler, show: str | None, allow_xacro: bool, engine: str):
    """Make the runs the store does not hold yet (``show``: a :func:`progress_mode`)."""
    todo = store.missing()
    done = len(plan.runs) - len(todo)
    if not todo:
        print(f"uvms-pin sweep: all {done} runs are already in {store.out}", flush=True)
        return
    with _client(workers, scheduler) as client:
        count = _plural(len(client.scheduler_info(n_workers=-1)["workers"]), "worker")
        runs = (
            f"{_plural(len(todo), 'run')} to make ({done} already in {store.out})"
            if done
            else _plural(len(todo), "run")
        )
        print(f"uvms-pin sweep: {runs} on {count}; dashboard: {client.dashboard_link}", flush=True)
        with _quiet_when_interrupted():
            _gather(client, plan, todo, store, show, allow_xacro, engine)


def _refuse_xacro(plan: SweepSpec, allow_xacro: bool):
    """A xacro model file is a program: refused before any run unless allowed (docs/studies.md)."""
    xacro = sorted(name for name in plan.model_files if name.endswith(".xacro"))
    if xacro and not allow_xacro:
        raise StudyError(
            "names a xacro model file, and expanding one runs the Python code it holds: pass allow_xacro=True "
            "(uvms-pin sweep --allow-xacro) if you trust it as you would a program",
            source=plan.source,
            field="model",
            value=xacro[0],
        )


def _plural(count: int, word: str) -> str:
    return f"{count} {word}{'' if count == 1 else 's'}"


def _checked_cluster(workers, scheduler) -> int | None:
    """``workers`` checked (with ``scheduler``) before anything runs, even when no run is left to make.

    A local cluster takes at most :data:`MAX_WORKERS_PER_CORE` processes per core: each holds a
    robot (about 300 MB, docs/studies.md), and beyond the cores they only take turns.
    """
    if scheduler is not None:
        if workers is not None:
            raise StudyError(
                "give workers (a local cluster) or scheduler (an existing one), not both",
                source="sweep",
                field="workers",
                value=workers,
            )
        string(scheduler, field="scheduler", source="sweep", error=StudyError)
        return None
    if workers is None:
        return None
    cores = os.cpu_count() or 1
    workers = integer(workers, field="workers", source="sweep", error=StudyError, minimum=1)
    if workers > MAX_WORKERS_PER_CORE * cores:
        raise StudyError(
            f"is more than {MAX_WORKERS_PER_CORE} processes for each of this machine's {cores} cores "
            "(about 300 MB each, and beyond the "
            "cores they only take turns); for more, run a cluster and pass its scheduler",
            source="sweep",
            field="workers",
            value=workers,
        )
    return workers


@contextmanager
def _quiet_when_interrupted():
    """On Ctrl-C, quiet Dask's loggers (:data:`_DASK_LOGGERS`) until the process ends: the cancelled
    futures and the cluster's shutdown would log a ``CancelledError`` each, after the sweep has said
    that it was interrupted and where its rows are."""
    try:
        yield
    except KeyboardInterrupt:
        for name in _DASK_LOGGERS:
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
        raise


class _Lines:
    """Progress as lines on stderr, one every :data:`PROGRESS_INTERVAL` s and one at the end."""

    def __init__(self, total: int):
        self.total, self.done, self.failed = total, 0, 0
        self.began = self.last = time.monotonic()

    def update(self, rows) -> None:
        self.done += len(rows)
        self.failed += sum(row.get("status") != "ok" for row in rows)
        now = time.monotonic()
        if now - self.last >= PROGRESS_INTERVAL or self.done == self.total:
            self.last = now
            failed = f", {self.failed} failed" if self.failed else ""
            print(
                f"uvms-pin sweep: {self.done}/{self.total} runs done{failed} ({now - self.began:.0f} s)",
                file=sys.stderr,
                flush=True,
            )


@contextmanager
def _client(workers, scheduler):
    """A ``distributed.Client`` of an existing scheduler, or of a new local cluster (closed at the end)."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler)
        except (OSError, TimeoutError, ValueError) as exc:
            raise StudyError(
                f"cannot reach the scheduler ({exc})", source="sweep", field="scheduler", value=scheduler
            ) from None
        with client:
            yield client
        return
    n = (os.cpu_count() or 1) if workers is None else workers
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host=LOOPBACK,
            dashboard_address=f"{LOOPBACK}:8787",
            # the workers' own warnings are a cancelled run's CancelledError, one per run in flight on Ctrl-C;
            # a run's failure is in its row (status), and a worker's errors still show
            silence_logs=logging.ERROR,
        )
    with cluster, Client(cluster) as client:
        yield client


def _gather(client, plan: SweepSpec, todo, store: RunStore, show: str | None, allow_xacro: bool, engine: str):
    """Submit the runs, record each as it finishes; cancel what is left if interrupted."""
    from distributed import as_completed
    from tqdm import tqdm

    pending = {
        client.submit(
            run_case, str(plan.scenario), run.overrides, plan.save_results, allow_xacro, engine, pure=False
        ): run
        for run in todo
    }
    bar = tqdm(total=len(todo), unit="run", desc="sweep", disable=show != "bar")
    lines = _Lines(len(todo)) if show == "lines" else None
    # results come with their futures, in batches: no round trip to a worker per run
    completed = as_completed(list(pending), with_results=True, raise_errors=False)
    try:
        for batch in completed.batches():
            outcomes = [(pending.pop(future), *_outcome(value)) for future, value in batch]
            store.add(outcomes)
            bar.update(len(batch))
            if lines is not None:
                lines.update([row for _, row, _, _ in outcomes])
    finally:
        bar.close()
        if pending:
            client.cancel(list(pending))


def _outcome(value):
    """``(row, result, durable)`` of what a finished future gave: ``run_case``'s pair, or the
    error of a run that never finished (its workers died, or the cluster went away)."""
    if isinstance(value, BaseException):
        return {"status": status_of(value)}, None, False
    row, result = value
    return row, result, True
