"""One run of a sweep, as a worker makes it, and the row it gives.

:func:`run_case` is what the sweep sends to the workers: it loads the
scenario with the run's overrides, simulates it and reduces the result to
one row of numbers (:func:`result_row`). A worker keeps the robots it loaded
(one cache per thread, since a robot's working memory is not thread-safe),
so each distinct model is read once per worker, not once per run. A run that
raises gives a row whose ``status`` names the error; the sweep goes on.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from ..scenario import load_scenario

__all__ = ["METRICS", "result_row", "run_case", "status_of", "worker_stats"]

#: The columns every finished run fills after its region columns, in order.
METRICS = ("rest_time", "V_final / V_initial", "max_abs_tau", "n_rhs", "saturation_fraction")
#: Longest ``status`` kept (characters): an error message, not a traceback.
_STATUS_LENGTH = 500

_lock = threading.Lock()
_caches: dict[int, dict] = {}  # thread id -> that thread's robots (uvms_pin.scenario.load_scenario's robot_cache)
_runs = [0]


def run_case(
    scenario: str, overrides: dict, keep_result: bool = False, allow_xacro: bool = False, engine: str = "native"
):
    """Make one run and reduce it to a row.

    Args:
        scenario: the scenario file.
        overrides: its overrides (:func:`uvms_pin.scenario.load_scenario`).
        keep_result: also return the :class:`~uvms_pin.result.SimulationResult`.
        allow_xacro: build a ``.xacro`` model file (:func:`uvms_pin.scenario.load_scenario`).
        engine: the run's engine (:func:`uvms_pin.simulate`'s ``engine``).

    Returns:
        ``(row, result or None)``: ``row`` holds ``status`` (``"ok"`` or the
        error), the result's columns (:func:`result_row`) when it finished,
        and ``wall_time``: the whole run on the worker, loading included (s).
    """
    start = time.perf_counter()
    with _lock:
        _runs[0] += 1
        cache = _caches.setdefault(threading.get_ident(), {})
    try:
        scenario_run = load_scenario(scenario, overrides, robot_cache=cache, allow_xacro=allow_xacro)
        result = scenario_run.run(progress=False, engine=engine)
    except Exception as exc:  # noqa: BLE001 - a run that raises is recorded, and the sweep goes on
        return {"status": status_of(exc), "wall_time": time.perf_counter() - start}, None
    row = {"status": "ok", **result_row(result), "wall_time": time.perf_counter() - start}
    return row, (result if keep_result else None)


def status_of(exc: BaseException) -> str:
    """``"<ErrorClass>: <message>"``, cut to a few hundred characters."""
    text = f"{type(exc).__name__}: {exc}"
    return text if len(text) <= _STATUS_LENGTH else text[: _STATUS_LENGTH - 3] + "..."


def result_row(result) -> dict:
    """A finished run's columns.

    * ``entry_time:<point>:<region>``: the first time (s) the region was
      entered, NaN if never (:attr:`~uvms_pin.result.SimulationResult.entry_times`);
    * ``final_distance:<point>:<region>``: how far outside it the point is at
      the last sample (m, or rad on attitude axes; :class:`~uvms_pin.result.RegionRecord`);
    * ``rest_time``: the first time (s) ``|zeta|`` fell below the rest speed, NaN if never;
    * ``V_final / V_initial``: the Lyapunov function of eq. (25) at the last
      sample over its first value (NaN without one, or if it starts at 0);
    * ``max_abs_tau``: the largest ``|tau_i|`` over the samples and the
      components (N or N m, whichever it is);
    * ``n_rhs``: right-hand-side evaluations of the integration;
    * ``saturation_fraction``: with thrusters (a scenario's ``[actuation]``),
      the fraction of the samples at which the allocation put a thrust at a
      limit; NaN without thrusters.
    """
    row = {f"entry_time:{record.key}": float(result.entry_times.get(record.key, np.nan)) for record in result.regions}
    row.update({f"final_distance:{record.key}": float(record.distance[-1]) for record in result.regions})
    V = result.V
    ratio = float(V[-1] / V[0]) if np.all(np.isfinite(V[[0, -1]])) and V[0] != 0 else float("nan")
    saturated = result.actuators.get("saturated")
    fraction = float("nan") if saturated is None else float(np.mean(saturated))
    return row | dict(
        zip(METRICS, (float(result.rest_time), ratio, float(np.abs(result.tau).max()), int(result.n_rhs), fraction))
    )


def worker_stats() -> dict:
    """This process's counts: ``runs`` started, ``robots_loaded`` (over its threads), resident
    memory ``rss`` (bytes) and ``cpu`` time, user and system (s)."""
    import psutil  # a dependency of distributed

    process = psutil.Process()
    cpu = process.cpu_times()
    with _lock:
        loaded = sum(len(cache) for cache in _caches.values())
        return {
            "runs": _runs[0],
            "robots_loaded": loaded,
            "rss": process.memory_info().rss,
            "cpu": cpu.user + cpu.system,
        }
