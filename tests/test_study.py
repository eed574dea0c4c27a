"""Studies: sweep specs, their draws, and sweeps on a Dask cluster against the same runs made one by one."""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
import uuid
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
import tomllib
from conftest import fill, refused

from uvms_pin import errors
from uvms_pin.cli import main
from uvms_pin.errors import ScenarioError, StudyError
from uvms_pin.loader import model_path
from uvms_pin.result import SimulationResult
from uvms_pin.scenario import load_scenario
from uvms_pin.study import Choice, Normal, Uniform, plot_sweep, read_spec, run_case, sweep, worker_stats
from uvms_pin.study.spec import MAX_RUNS
from uvms_pin.study.store import METADATA_KEY, RunStore
from uvms_pin.study.sweep import _outcome

distributed = pytest.importorskip("distributed")
pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")

REPO = Path(__file__).resolve().parents[1]
MASS = "model.added_mass_scale"
#: What the table holds besides the numbers of the run itself.
BOOKKEEPING = ("run", "run_id", "sample", "wall_time")


def spec(**tables):
    """A sweep spec of paper_square (short runs) with the given tables."""
    header = {"scenario": "paper_square", "duration": 4.0, **tables.pop("sweep", {})}
    return {"sweep": header, **tables}


def six_runs():
    return spec(
        sweep={"samples": 2, "seed": 7},
        grid={"controller.damping": [[20.0, 0.1], [35.0, 0.1], [50.0, 0.2]]},
        random={MASS: {"uniform": [0.7, 1.3]}},
    )


# -- specs ----------------------------------------------------------------------
def test_runs_are_cases_times_grid_times_samples():
    plan = read_spec(
        spec(
            sweep={"samples": 2},
            cases={"vehicle.0.gain": [2.5, 3.0], "end_effector.0.gain": [0.6, 0.7]},
            grid={"controller.damping": [[20.0, 0.1], [35.0, 0.1], [50.0, 0.1]]},
            random={MASS: {"uniform": [0.9, 1.1]}},
        )
    )
    runs = plan.runs
    assert len(runs) == 2 * 3 * 2 and [run.index for run in runs] == list(range(12))
    assert plan.parameters == ["vehicle.0.gain", "end_effector.0.gain", "controller.damping", MASS]
    # cases are zipped, not crossed
    assert {(r.parameters["vehicle.0.gain"], r.parameters["end_effector.0.gain"]) for r in runs} == {
        (2.5, 0.6),
        (3.0, 0.7),
    }
    assert [r.sample for r in runs[:4]] == [0, 1, 0, 1]
    assert runs[0].overrides == {**runs[0].parameters, "scenario.duration": 4.0}
    fixed = read_spec(spec(fixed={"simulation.rtol": 1e-6}, grid={"vehicle.0.gain": [2.0, 3.0]}))
    assert fixed.parameters == ["vehicle.0.gain"] and all(
        run.overrides["simulation.rtol"] == 1e-6 for run in fixed.runs
    )
    assert {run.run_id for run in fixed.runs}.isdisjoint(
        run.run_id for run in read_spec(spec(grid={"vehicle.0.gain": [2.0, 3.0]})).runs
    )
    assert len({run.run_id for run in runs}) == 12
    # common random numbers: the cases and grid points of one sample see the same draw
    assert len({r.parameters[MASS] for r in runs if r.sample == 0}) == 1


def test_draws_depend_on_the_seed_sample_and_key_only():
    both = read_spec(
        spec(
            sweep={"samples": 5, "seed": 3},
            random={MASS: {"uniform": [0.7, 1.3]}, "model.damping_scale": {"normal": [1.0, 0.1]}},
        )
    )
    alone = read_spec(spec(sweep={"samples": 3, "seed": 3}, random={MASS: {"uniform": [0.7, 1.3]}}))
    other_seed = read_spec(spec(sweep={"samples": 3, "seed": 4}, random={MASS: {"uniform": [0.7, 1.3]}}))
    draws = [run.parameters[MASS] for run in both.runs]
    assert draws[:3] == [run.parameters[MASS] for run in alone.runs]
    assert draws[:3] != [run.parameters[MASS] for run in other_seed.runs]
    assert both.draws(4) == both.runs[4].parameters
    assert read_spec(six_runs()).runs == read_spec(six_runs()).runs  # the ids too


def test_distributions_draw_within_their_laws():
    rng = np.random.default_rng(11)
    uniform = Uniform(np.array([0.0, 2.0]), np.array([1.0, 2.0]))
    values = np.array([uniform.draw(rng) for _ in range(4000)])
    assert values[:, 0].min() >= 0.0 and values[:, 0].max() <= 1.0 and np.all(values[:, 1] == 2.0)
    # the mean of 4000 uniform draws is within 4 standard errors (4 * 0.289 / sqrt(4000) = 0.018) of 1/2
    assert abs(values[:, 0].mean() - 0.5) < 0.018
    normal = np.array([Normal(np.array(1.0), np.array(0.1)).draw(rng) for _ in range(4000)])
    # the sample standard deviation of 4000 draws is within 5 % of 0.1 (its standard error is 1.1 %)
    assert abs(normal.mean() - 1.0) < 4 * 0.1 / math.sqrt(4000) and abs(normal.std() / 0.1 - 1) < 0.05
    picks = {Choice(("RK45", "DOP853")).draw(rng) for _ in range(50)}
    assert picks == {"RK45", "DOP853"}
    log = read_spec(spec(sweep={"samples": 200}, random={MASS: {"loguniform": [0.5, 2.0]}}))
    scales = np.array([run.parameters[MASS] for run in log.runs])
    assert (
        scales.min() >= 0.5 and scales.max() <= 2.0 and abs(np.mean(scales < 1.0) - 0.5) < 0.15
    )  # half below 1: log-symmetric


def test_run_ids_follow_the_scenario_content(tmp_path):
    copy = tmp_path / "square.toml"
    copy.write_text((REPO / "scenarios" / "paper_square.toml").read_text())
    first = read_spec(spec(sweep={"scenario": str(copy)}, grid={"vehicle.0.gain": [2.5]})).runs[0].run_id
    assert first == read_spec(spec(sweep={"scenario": str(copy)}, grid={"vehicle.0.gain": [2.5]})).runs[0].run_id
    copy.write_text(copy.read_text().replace("gain = 0.6", "gain = 0.65"))
    assert first != read_spec(spec(sweep={"scenario": str(copy)}, grid={"vehicle.0.gain": [2.5]})).runs[0].run_id


def test_a_spec_file_finds_its_scenario_beside_it(tmp_path):
    (tmp_path / "square.toml").write_text((REPO / "scenarios" / "paper_square.toml").read_text())
    path = tmp_path / "study.toml"
    path.write_text('[sweep]\nscenario = "square.toml"\nduration = 2.0\n\n[grid]\n"vehicle.0.gain" = [2.5, 3.0]\n')
    plan = read_spec(path)
    assert plan.scenario == (tmp_path / "square.toml").resolve() and len(plan.runs) == 2 and plan.source == str(path)


@pytest.mark.parametrize(
    "tables,field,message",
    [
        ({"grids": {}}, "grids", r"is not a key here .*did you mean 'grid'\?"),
        ({"sweep": {"sample": 3}}, "sweep.sample", r"did you mean 'samples'\?"),
        ({"sweep": {"samples": 2.5}}, "sweep.samples", "must be an integer"),
        (
            {"sweep": {"samples": 2, "seed": -1}, "random": {MASS: {"uniform": [0.7, 1.3]}}},
            "sweep.seed",
            "must be >= 0",
        ),
        ({"sweep": {"duration": 0.0}, "grid": {"vehicle.0.gain": [1.0]}}, "sweep.duration", "must be > 0"),
        ({}, "sweep.samples", "is 0 and there is no \\[grid\\] or \\[cases\\]: the sweep has no runs"),
        ({"grid": {}, "sweep": {"samples": 0}}, "sweep.samples", "the sweep has no runs"),
        ({"random": {MASS: {"uniform": [0.7, 1.3]}}}, "sweep.samples", "must be > 0 to draw"),
        ({"sweep": {"samples": 4}}, "sweep.samples", "the \\[random\\] table is empty"),
        (
            {"grid": {"controller.dampin": [[20.0, 0.1]]}},
            'grid."controller.dampin"',
            r"is not a key of the scenario .*did you mean 'controller.damping'\?",
        ),
        ({"grid": {"vehicle.3.gain": [1.0]}}, 'grid."vehicle.3.gain"', "is not a key of the scenario"),
        ({"grid": {"vehicle.0.gain": 2.5}}, 'grid."vehicle.0.gain"', "must be a non-empty list"),
        ({"grid": {"vehicle.0.gain": []}}, 'grid."vehicle.0.gain"', "must be a non-empty list"),
        ({"grid": {"vehicle.0.gain": [1.0, "high"]}}, 'grid."vehicle.0.gain"', "must all be of one kind"),
        (
            {"grid": {"vehicle.0.gain": [1.0]}, "cases": {"vehicle.0.gain": [2.0]}},
            'grid."vehicle.0.gain"',
            "is in \\[cases\\] too",
        ),
        ({"grid": {"scenario.duration": [5.0, 6.0]}}, 'grid."scenario.duration"', "is set by \\[sweep\\] duration too"),
        ({"fixed": {"scenario.duration": 5.0}}, 'fixed."scenario.duration"', "is set by \\[sweep\\] duration too"),
        (
            {"fixed": {"simulation.rtol": {"value": 1e-6}}, "grid": {"vehicle.0.gain": [1.0]}},
            'fixed."simulation.rtol"',
            "must all be of one kind",
        ),
        (
            {"fixed": {"simulation.rtol": 1e-6}, "grid": {"simulation.rtol": [1e-7]}},
            'grid."simulation.rtol"',
            "is in \\[fixed\\] too",
        ),
        (
            {"cases": {"vehicle.0.gain": [1.0, 2.0], "end_effector.0.gain": [0.5]}},
            "cases",
            "must all have as many values",
        ),
        ({"grid": ["vehicle.0.gain"]}, "grid", "must be a table of scenario keys"),
        (
            {"sweep": {"samples": 2}, "random": {MASS: {"uniforn": [0.7, 1.3]}}},
            'random."model.added_mass_scale".uniforn',
            r"is not a distribution .*did you mean 'uniform'\?",
        ),
        (
            {"sweep": {"samples": 2}, "random": {MASS: {"uniform": [1.3, 0.7]}}},
            'random."model.added_mass_scale".uniform',
            "low <= high",
        ),
        (
            {"sweep": {"samples": 2}, "random": {MASS: {"uniform": [1.0, 1.0]}}},
            'random."model.added_mass_scale".uniform',
            "not all equal",
        ),
        (
            {"sweep": {"samples": 2}, "random": {MASS: {"uniform": [0.7, 1.0, 1.3]}}},
            'random."model.added_mass_scale".uniform',
            "must be two numbers",
        ),
        (
            {"sweep": {"samples": 2}, "random": {"initial.eta": {"uniform": [[0.0, 1.0], [1.0]]}}},
            'random."initial.eta".uniform',
            "of one length",
        ),
        (
            {"sweep": {"samples": 2}, "random": {MASS: {"normal": [1.0, -0.1]}}},
            'random."model.added_mass_scale".normal',
            "std >= 0",
        ),
        (
            {"sweep": {"samples": 2}, "random": {MASS: {"loguniform": [0.0, 2.0]}}},
            'random."model.added_mass_scale".loguniform',
            "0 < low",
        ),
        (
            {"sweep": {"samples": 2}, "random": {MASS: {"choice": []}}},
            'random."model.added_mass_scale".choice',
            "non-empty list",
        ),
        (
            {"sweep": {"samples": 2}, "random": {MASS: {"uniform": [0.7, 1.3], "normal": [1.0, 0.1]}}},
            'random."model.added_mass_scale"',
            "one distribution",
        ),
        (
            {"sweep": {"samples": 2}, "random": {MASS: [0.7, 1.3]}},
            'random."model.added_mass_scale"',
            "one distribution",
        ),
    ],
)
def test_malformed_specs(tables, field, message):
    with pytest.raises(errors.StudyError, match=message) as caught:
        read_spec(spec(**tables))
    assert caught.value.field == field and caught.value.source == "<sweep spec>"


def test_spec_files_that_cannot_be_read(tmp_path):
    with pytest.raises(errors.ModelFileNotFoundError, match="nowhere.toml"):
        read_spec(tmp_path / "nowhere.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("[sweep\n")
    with pytest.raises(errors.StudyError, match="is not valid TOML") as caught:
        read_spec(broken)
    assert caught.value.field == "file" and caught.value.source == str(broken)
    with pytest.raises(errors.StudyError, match="is required") as caught:
        read_spec({"sweep": {"samples": 0}})
    assert caught.value.field == "sweep.scenario"
    with pytest.raises(errors.ModelFileNotFoundError, match="no such scenario file"):
        read_spec(spec(sweep={"scenario": "no_such_scenario"}, grid={"vehicle.0.gain": [1.0]}))


def test_sweep_arguments_are_checked():
    with pytest.raises(errors.StudyError, match="not both") as caught:
        sweep(six_runs(), workers=2, scheduler="tcp://127.0.0.1:1")
    assert caught.value.field == "workers"
    with pytest.raises(errors.StudyError, match="must be >= 1") as caught:
        sweep(six_runs(), workers=0)
    assert caught.value.field == "workers"
    import dask

    with (
        dask.config.set({"distributed.comm.timeouts.connect": "1s"}),
        pytest.raises(errors.StudyError, match="cannot reach the scheduler") as caught,
    ):
        sweep(six_runs(), scheduler="tcp://127.0.0.1:1")
    assert caught.value.field == "scheduler"


def test_without_dask_a_sweep_says_what_to_install(monkeypatch):
    from uvms_pin.study.sweep import require_study

    monkeypatch.setitem(sys.modules, "distributed", None)  # as if it were not installed
    with pytest.raises(ImportError, match=r"pip install 'uvms-pin\[study\]'"):
        require_study()


# -- figures --------------------------------------------------------------------
def test_plot_sweep_heatmap_scatter_and_errors(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    table = pd.DataFrame(
        {
            "controller.damping": [[20.0, 0.1], [20.0, 0.1], [35.0, 0.1], [35.0, 0.1]],
            "vehicle.0.gain": [2.5, 3.0, 2.5, 3.0],
            "status": ["ok", "ok", "ok", "SimulationError: diverged"],
            "n_rhs": [10.0, 20.0, 30.0, np.nan],
        }
    )
    figure = plot_sweep(table, "controller.damping[0]", "n_rhs", y="vehicle.0.gain", path=tmp_path / "heat.png")
    image = figure.axes[0].images[0].get_array()
    np.testing.assert_array_equal(image.filled(np.nan), [[10.0, 30.0], [20.0, np.nan]])  # rows: gain, columns: damping
    assert (tmp_path / "heat.png").stat().st_size > 0
    scatter = plot_sweep(table, "vehicle.0.gain", "ok", kind="scatter")
    np.testing.assert_array_equal(scatter.axes[0].collections[0].get_offsets()[:, 1], [1.0, 1.0, 1.0, 0.0])
    for x, metric, y, kind, field in [
        ("controller.damping", "n_rhs", None, "auto", "x"),
        ("vehicle.0.gain", "n_rhz", None, "auto", "metric"),
        ("vehicle.0.gain", "status", None, "auto", "metric"),
        ("vehicle.0.gain", "n_rhs", None, "heatmap", "kind"),
        ("vehicle.0.gain", "n_rhs", None, "contour", "kind"),
        ("controller.damping[2]", "n_rhs", None, "auto", "x"),
    ]:
        with pytest.raises(errors.StudyError) as caught:
            plot_sweep(table, x, metric, y=y, kind=kind)
        assert caught.value.field == field, (x, metric, kind)
    with pytest.raises(errors.ModelFileNotFoundError, match="runs.parquet"):
        plot_sweep(tmp_path / "empty", "vehicle.0.gain", "n_rhs")


# -- sweeps on a cluster ----------------------------------------------------------
@pytest.fixture(scope="module")
def cluster():
    """Two single-threaded worker processes, shared by the tests below."""
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as local,
        distributed.Client(local) as client,
    ):
        yield local, client


def serial_row(run) -> dict:
    """The columns of one run made here, one by one, on the native engine, read off its result directly."""
    result = load_scenario("paper_square", run.overrides).run(progress=False, engine="native")
    assert result.info.engine == "native"
    row = {f"entry_time:{key}": value for key, value in result.entry_times.items()}
    row.update({f"final_distance:{record.key}": record.distance[-1] for record in result.regions})
    row.update(
        {
            "rest_time": result.rest_time,
            "V_final / V_initial": result.V[-1] / result.V[0],
            "max_abs_tau": np.abs(result.tau).max(),
            "n_rhs": result.n_rhs,
        }
    )
    row["saturation_fraction"] = float("nan")  # no thrusters in this scenario
    return {"status": "ok", **run.parameters, **row}


def test_a_run_through_thrusters_reports_how_often_they_saturated():
    from uvms_pin.study.run import result_row

    result = load_scenario("paper_square_thrusters").run(duration=10.0, progress=False)
    row = result_row(result)
    assert (
        row["saturation_fraction"] == pytest.approx(result.actuators["saturated"].mean())
        and 0.05 < row["saturation_fraction"] < 0.5
    )
    assert math.isnan(
        result_row(load_scenario("paper_square").run(duration=1.0, progress=False))["saturation_fraction"]
    )


def _same(a, b) -> bool:
    if isinstance(a, (list, tuple, np.ndarray)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b)) or a == b


def test_a_sweep_on_two_workers_equals_the_runs_made_one_by_one(cluster, tmp_path, capsys):
    """On the native engine, bit for bit (issue 17)."""
    local, client = cluster
    plan = read_spec(six_runs())
    table = sweep(plan, scheduler=local.scheduler_address, out=tmp_path, engine="native")
    assert "6 runs on 2 workers; dashboard: http" in capsys.readouterr().out
    assert list(table["run"]) == list(range(6)) and list(table["run_id"]) == [run.run_id for run in plan.runs]
    for run, (_, row) in zip(plan.runs, table.iterrows()):
        expected = serial_row(run)
        assert set(row.index) - set(BOOKKEEPING) == set(expected), run.index
        for column, value in expected.items():
            assert _same(row[column], value), (run.index, column, row[column], value)  # equal, not close
        assert row["wall_time"] > 0
    # the file holds the same table
    saved = pd.read_parquet(tmp_path / "runs.parquet")
    assert list(saved.columns) == list(table.columns) and len(saved) == 6
    assert all(_same(list(saved[c]), list(table[c])) for c in saved.columns if c not in ("controller.damping", "n_rhs"))
    assert [list(v) for v in saved["controller.damping"]] == list(table["controller.damping"])
    # each worker loaded the one robot of these runs once, not once per run
    stats = client.run(worker_stats)
    assert sum(s["runs"] for s in stats.values()) >= 6 and {s["robots_loaded"] for s in stats.values()} == {1}


def test_a_rerun_skips_the_runs_already_done(cluster, tmp_path, capsys):
    local, client = cluster
    first = sweep(
        spec(sweep={"samples": 2}, random={MASS: {"uniform": [0.8, 1.2]}}),
        scheduler=local.scheduler_address,
        out=tmp_path,
    )
    before = sum(s["runs"] for s in client.run(worker_stats).values())
    more = sweep(
        spec(sweep={"samples": 3}, random={MASS: {"uniform": [0.8, 1.2]}}),
        scheduler=local.scheduler_address,
        out=tmp_path,
    )
    assert sum(s["runs"] for s in client.run(worker_stats).values()) - before == 1
    assert "1 run to make (2 already in" in capsys.readouterr().out
    pd.testing.assert_frame_equal(more.iloc[:2].reset_index(drop=True), first)
    again = sweep(
        spec(sweep={"samples": 3}, random={MASS: {"uniform": [0.8, 1.2]}}),
        scheduler=local.scheduler_address,
        out=tmp_path,
    )
    assert "all 3 runs are already in" in capsys.readouterr().out
    pd.testing.assert_frame_equal(again, more)
    # without an output directory, the same numbers, in memory only
    memory = sweep(
        spec(sweep={"samples": 3}, random={MASS: {"uniform": [0.8, 1.2]}}), scheduler=local.scheduler_address
    )
    pd.testing.assert_frame_equal(memory.drop(columns="wall_time"), again.drop(columns="wall_time"))


def part_rows(out: Path) -> list[dict]:
    """The rows in a sweep's parts."""
    import pyarrow.parquet as pq

    return [row for part in (out / "parts").glob("*.parquet") for row in pq.read_table(part).to_pylist()]


def _idle(client, timeout=60.0):
    """Wait until no worker has a task (the runs of a client that was killed finish on their own)."""
    deadline = time.monotonic() + timeout
    while any(client.processing().values()) and time.monotonic() < deadline:
        time.sleep(0.1)


def hold_runs(allowed: int, event: str):
    """Run on a worker (``client.run``): its runs after its first ``allowed`` set the Dask event
    ``event`` and wait, before they load their scenario, until :func:`release_runs`.

    A test then acts while a run is certainly under way, whatever the machine's load.
    """
    from uvms_pin.study import run

    gate, original, started = threading.Event(), run.load_scenario, [0]

    def held(*args, **kwargs):
        started[0] += 1
        if started[0] > allowed:
            distributed.Event(event).set()
            gate.wait()
        return original(*args, **kwargs)

    held.release = (gate, original)
    run.load_scenario = held


def release_runs():
    """Undo :func:`hold_runs` on a worker, letting its held runs go on (nothing to do on a fresh worker)."""
    from uvms_pin.study import run

    gate, original = getattr(run.load_scenario, "release", (threading.Event(), run.load_scenario))
    run.load_scenario = original
    gate.set()


@contextmanager
def held_runs(client, first: int):
    """Every run held (:func:`hold_runs`) but the first ``first`` of the first worker; the holds go on exit.

    Yields the Dask event that the first held run sets.
    """
    workers = sorted(client.scheduler_info()["workers"])
    event = f"held-{uuid.uuid4().hex}"
    client.run(hold_runs, first, event, workers=workers[:1])
    client.run(hold_runs, 0, event, workers=workers[1:])
    try:
        yield distributed.Event(event, client=client)
    finally:
        client.run(release_runs, on_error="ignore")  # a worker killed inside has nothing to release


def stopped_sweep(client, scheduler: str, tmp_path: Path, how: int) -> tuple[Path, int, str]:
    """A command-line sweep of 8 runs, sent ``how`` (a signal) once its first run is written:
    its spec, its exit code and what it wrote to stderr.

    Every run but the first waits (:func:`held_runs`) until the signal has been sent, so exactly
    one run is finished when it comes, on any machine: the wait for that run's part races nothing.
    """
    path = tmp_path / "study.toml"
    path.write_text(
        '[sweep]\nscenario = "paper_square"\nduration = 2.0\nsamples = 8\nseed = 5\n\n'
        '[random]\n"model.damping_scale" = { uniform = [0.8, 1.2] }\n'
    )
    out = tmp_path / "out"
    command = [sys.executable, "-m", "uvms_pin.cli", "sweep", str(path), "--out", str(out), "--scheduler", scheduler]
    with held_runs(client, first=1) as held:
        process = subprocess.Popen(
            command,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "PYTHONPATH": str(REPO)},
        )
        assert held.wait(timeout=120), "no run was held"
        deadline = time.monotonic() + 120
        while not ((out / "parts").is_dir() and list((out / "parts").glob("*.parquet"))):
            assert time.monotonic() < deadline, "the first run was never written"
            time.sleep(0.02)
        process.send_signal(how)
        _, errors_written = process.communicate(timeout=60)
    return path, process.returncode, errors_written


def test_an_interrupted_sweep_saves_its_table(cluster, tmp_path):
    local, client = cluster
    _, code, written = stopped_sweep(client, local.scheduler_address, tmp_path, signal.SIGINT)  # Ctrl-C
    assert code == 130 and "interrupted; the finished runs are in" in written
    saved = pd.read_parquet(tmp_path / "out" / "runs.parquet")
    assert len(saved) == 1 and sorted(saved["run_id"]) == sorted(row["run_id"] for row in part_rows(tmp_path / "out"))
    _idle(client)


def test_a_killed_sweep_resumes_with_only_the_missing_runs(cluster, tmp_path):
    local, client = cluster
    path, _, _ = stopped_sweep(client, local.scheduler_address, tmp_path, signal.SIGKILL)  # no clean-up at all
    out = tmp_path / "out"
    parts = out / "parts"
    kept = {p: p.stat().st_mtime_ns for p in parts.glob("*.parquet")}
    finished = len(part_rows(out))
    assert finished == 1
    _idle(client)
    before = sum(s["runs"] for s in client.run(worker_stats).values())
    table = sweep(path, scheduler=local.scheduler_address, out=out)
    assert sum(s["runs"] for s in client.run(worker_stats).values()) - before == 8 - finished
    assert len(table) == 8 and set(table["status"]) == {"ok"}
    assert {p: p.stat().st_mtime_ns for p in kept} == kept  # the finished runs were not made again
    assert (
        sorted(row["run_id"] for row in part_rows(out)) == sorted(table["run_id"])
        and len(pd.read_parquet(out / "runs.parquet")) == 8
    )


def test_a_failing_run_is_recorded_and_the_sweep_completes(cluster, tmp_path):
    local, _ = cluster
    table = sweep(
        spec(cases={"vehicle.0.gain": [2.5, -1.0, 2.5], "initial.zeta": [[0.0] * 8, [0.0] * 8, [2000.0] + [0.0] * 7]}),
        scheduler=local.scheduler_address,
        out=tmp_path,
    )
    assert list(table["status"][:1]) == ["ok"]
    assert (
        table["status"][1].startswith("ScenarioError: ")
        and "vehicle[0].gain" in table["status"][1]
        and "set by the override" in table["status"][1]
    )
    assert table["status"][2].startswith("SimulationError: ") and "diverged" in table["status"][2]
    assert (
        np.isfinite(table["max_abs_tau"][0])
        and table["max_abs_tau"][1:].isna().all()
        and table["n_rhs"][1:].isna().all()
    )
    # failed runs are done too: a rerun does not make them again
    assert sorted(row["run_id"] for row in part_rows(tmp_path)) == sorted(table["run_id"])


def test_results_are_kept_on_request(cluster, tmp_path):
    local, _ = cluster
    table = sweep(
        spec(sweep={"save_results": True}, grid={"model.volume_scale": [1.0, 1.01]}),
        scheduler=local.scheduler_address,
        out=tmp_path,
    )
    nominal, heavy = (SimulationResult.load(tmp_path / "results" / f"{run_id}.npz") for run_id in table["run_id"])
    assert nominal.t[-1] == 4.0 and "perturbation" not in nominal.model
    assert heavy.model["perturbation"]["volume"] == 1.01
    entries = [column for column in table if column.startswith("entry_time:")]
    assert len(entries) == 2 and all(
        _same(heavy.entry_times[column.split(":", 1)[1]], table[column][1]) for column in entries
    )


def test_cli_sweep_on_its_own_local_cluster_and_plot(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    path = tmp_path / "gains.toml"
    path.write_text(
        '[sweep]\nscenario = "paper_square"\nduration = 2.0\n\n'
        '[grid]\n"vehicle.0.gain" = [2.0, 3.0]\n"end_effector.0.gain" = [0.5, 0.7]\n'
    )
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "4 runs on 1 worker;" in printed and "4 runs: 4 ok, 0 failed" in printed
    assert (
        main(["plot-sweep", str(out), "--x", "vehicle.0.gain", "--y", "end_effector.0.gain", "--metric", "max_abs_tau"])
        == 0
    )
    assert (out / "max_abs_tau_by_vehicle.0.gain_end_effector.0.gain.png").stat().st_size > 0
    assert main(["plot-sweep", str(out), "--x", "vehicle.0.gain", "--metric", "max_abs_taus"]) == 2
    assert "StudyError" in capsys.readouterr().err


def test_a_worker_that_dies_has_its_run_retried(cluster, tmp_path):
    """Kills a worker process while it makes a run; its nanny starts another, and the run is made again."""
    local, client = cluster
    plan = read_spec(spec(sweep={"samples": 2}, random={MASS: {"uniform": [0.9, 1.1]}}))
    outcome = {}
    thread = threading.Thread(
        target=lambda: outcome.update(table=sweep(plan, scheduler=local.scheduler_address, out=tmp_path))
    )
    with held_runs(client, first=0) as held:  # both runs wait: the worker is killed mid-run, on any machine
        thread.start()
        assert held.wait(timeout=60), "no run was held"
        victim = next(address for address, tasks in client.processing().items() if tasks)
        pid = client.run(os.getpid, workers=[victim])[victim]
        os.kill(pid, signal.SIGKILL)
    thread.join(timeout=180)
    table = outcome["table"]
    assert len(table) == 2 and set(table["status"]) == {"ok"}
    assert pid not in client.run(os.getpid).values()  # a new process took the dead one's place


# -- studies -----------------------------------------------------------------------------------
STUDY_CASES = {
    "spec_none": (None, errors.StudyError, "spec"),
    "scenario_missing": ({"sweep": {}}, errors.StudyError, "sweep.scenario"),
    "negative_samples": (
        {"sweep": {"scenario": "paper_square", "samples": -1}},
        errors.StudyError,
        "sweep.samples = -1",
    ),
    "seed_a_string": (
        {
            "sweep": {"scenario": "paper_square", "samples": 2, "seed": "a"},
            "random": {"model.damping_scale": {"uniform": [0.8, 1.2]}},
        },
        errors.StudyError,
        "sweep.seed = 'a'",
    ),
    "mistyped_key": (
        {"sweep": {"scenario": "paper_square"}, "grid": {"controller.dampin": [[1, 1]]}},
        errors.StudyError,
        "did you mean 'controller.damping'",
    ),
    "unknown_distribution": (
        {"sweep": {"scenario": "paper_square", "samples": 2}, "random": {"model.damping_scale": {"gauss": [1, 2]}}},
        errors.StudyError,
        "gauss",
    ),
    "zero_duration": (
        {"sweep": {"scenario": "paper_square", "duration": 0}, "grid": {"controller.damping": [[1, 1]]}},
        errors.StudyError,
        "sweep.duration = 0",
    ),
}


@pytest.mark.parametrize("spec,error,field", STUDY_CASES.values(), ids=STUDY_CASES.keys())
def test_bad_study_spec(spec, error, field):
    with refused(error, field):
        read_spec(spec)


# -- sweep specs and the cluster -----------------------------------------------------------------
BASE = {"sweep": {"scenario": "paper_square", "duration": 5.0, "samples": 4, "seed": 1}}


DAMPING = {"model.damping_scale": {"uniform": [0.7, 1.3]}}


SPECS = {
    "a_range_that_overflows": (
        {**BASE, "random": {"model.damping_scale": {"uniform": [-1e308, 1e308]}}},
        "uniform = [-1e+308, 1e+308]: has a range",
    ),
    "a_loguniform_range_that_overflows": (
        {**BASE, "random": {"model.damping_scale": {"loguniform": [1e-308, 1e308]}}},
        "loguniform = [1e-308, 1e+308]: has a range",
    ),
    "too_many_samples": (
        {**BASE, "sweep": {**BASE["sweep"], "samples": 10**8}, "random": DAMPING},
        "sweep.samples = 100000000: makes 100,000,000 runs",
    ),
    "too_large_a_grid": (
        {
            "sweep": {"scenario": "paper_square"},
            "grid": {"scenario.duration": list(range(1, 1001)), "simulation.sample_rate": list(range(1, 1001))},
        },
        "grid = 1000000: makes 1,000,000 runs",
    ),
    "an_integer_beyond_64_bits": (
        {"sweep": {"scenario": "paper_square"}, "grid": {"scenario.duration": [10**20]}},
        'grid."scenario.duration" = [100000000000000000000]: must all be',
    ),
    "an_integer_beyond_a_double": (
        {"sweep": {"scenario": "paper_square"}, "grid": {"scenario.duration": [10**400]}},
        'grid."scenario.duration" = [1000',
    ),
}


@pytest.mark.parametrize("spec,message", SPECS.values(), ids=SPECS.keys())
def test_bad_sweep_spec(spec, message):
    with pytest.raises(errors.StudyError) as caught:
        read_spec(spec)
    assert message in str(caught.value)


def test_the_largest_sweep_allowed_is_read_without_building_its_runs():
    spec = read_spec({**BASE, "sweep": {**BASE["sweep"], "samples": MAX_RUNS}, "random": DAMPING})
    assert spec.samples == MAX_RUNS and "runs" not in vars(spec)  # the run list is made when asked for


@pytest.mark.parametrize(
    "options,field",
    [
        ({"workers": 0}, "workers = 0"),
        ({"workers": -1}, "workers = -1"),
        ({"workers": 10**6}, "workers = 1000000: is more than"),
        ({"scheduler": 3}, "scheduler = 3"),
    ],
)
def test_cluster_options_are_checked_first(tmp_path, options, field):
    """Before the spec is read, so also on an output directory that holds every run already."""
    with pytest.raises(errors.StudyError, match=field):
        sweep({"sweep": {"scenario": "no_such_scenario"}}, out=tmp_path, **options)


# -- the study folder's integrity --------------------------------------------------------------------
# A study's table is never lost or mixed. Most cases need no cluster: the runs are made here
# (``run_case``, as a worker makes them) and put in the folder through the store, after which
# ``sweep`` has nothing left to make. One test makes a run on a local cluster of one worker, to
# check that a damaged part is remade, to the same numbers.


SQUARE = REPO / "scenarios" / "paper_square.toml"


GAIN = "vehicle.0.gain"


def study(scenario=SQUARE, gains=(2.5, 3.0), **sweep_keys) -> dict:
    """A spec of ``len(gains)`` half-second runs of a scenario."""
    return {"sweep": {"scenario": str(scenario), "duration": 0.5, **sweep_keys}, "grid": {GAIN: list(gains)}}


def made(spec, out: Path):
    """The spec's missing runs made here and recorded in ``out`` (as a sweep's client records them)."""
    plan = read_spec(spec)
    with RunStore(plan, out) as store:
        for run in store.missing():
            store.add([(run, *_outcome(run_case(str(plan.scenario), run.overrides, plan.save_results)))])
        store.flush(force=True)
    return plan


def record_of(out: Path) -> dict:
    return json.loads(pq.read_schema(out / "runs.parquet").metadata[METADATA_KEY])


def local_robot_scenario(folder: Path, urdf_text: str) -> Path:
    """``folder/square.toml``: paper_square naming ``robot.urdf`` beside it, which holds ``urdf_text``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "robot.urdf").write_text(urdf_text)
    scenario = folder / "square.toml"
    scenario.write_text(SQUARE.read_text().replace('vehicle = "odin_arm"', 'vehicle = "robot.urdf"', 1))
    return scenario


@pytest.fixture(scope="module")
def odin_urdf_text() -> str:
    return model_path("odin_arm").read_text()


# -- the table ------------------------------------------------------------------
def test_a_table_deleted_truncated_stale_or_narrowed_is_rebuilt(tmp_path, capsys):
    out = tmp_path / "out"
    plan = made(study(), out)
    table = out / "runs.parquet"
    reference = pd.read_parquet(table)
    assert len(reference) == 2 and list(reference["run_id"]) == [run.run_id for run in plan.runs]

    def rebuilt():
        again = sweep(study(), out=out)
        assert "all 2 runs are already in" in capsys.readouterr().out
        pd.testing.assert_frame_equal(pd.read_parquet(table), reference)
        pd.testing.assert_frame_equal(again.astype(reference.dtypes.to_dict()), reference)

    table.unlink()  # deleted
    rebuilt()
    table.write_bytes(table.read_bytes()[:40])  # truncated
    rebuilt()
    reference.iloc[:1].to_parquet(table, index=False)  # stale: a SIGTERM just after the last run kept 1 of 2 rows
    rebuilt()
    narrow = sweep(study(gains=(3.0,)), out=out)  # a narrower spec of the same study: its table is its own
    assert list(narrow["run_id"]) == [plan.runs[1].run_id] and len(pd.read_parquet(table)) == 1
    assert record_of(out)["table"] == {"runs": 1, "rows": 1, "complete": True}
    rebuilt()  # and the wider one's again, with nothing made
    assert not list(out.glob(".*.tmp")) and not list((out / "parts").glob(".*.tmp"))


def test_the_table_and_spec_toml_say_what_they_hold(tmp_path):
    out = tmp_path / "out"
    made(study(), out)
    record = record_of(out)
    odin = str(model_path("odin_arm").resolve())
    assert record["table"] == {"runs": 2, "rows": 2, "complete": True}
    assert record["study"]["scenario"] == str(SQUARE.resolve()) and record["scenario_text"] == SQUARE.read_text()
    assert record["study"]["fixed"] == {"scenario.duration": 0.5} and record["study"]["keys"]["grid"] == [GAIN]
    assert record["spec"]["grid"] == {GAIN: [2.5, 3.0]}

    assert record["model_files"] == {odin: hashlib.sha256(Path(odin).read_bytes()).hexdigest()}
    assert {"uvms-pin", "pin", "numpy", "scipy", "proxsuite"} <= set(record["versions"])
    beside = tomllib.loads((out / "spec.toml").read_text())
    assert {key: beside[key] for key in ("spec", "study", "model_files", "versions", "scenario_text")} == {
        key: record[key] for key in ("spec", "study", "model_files", "versions", "scenario_text")
    }


# -- run ids ----------------------------------------------------------------------
def test_run_ids_cover_the_model_files(tmp_path, odin_urdf_text):
    """Byte-identical scenarios naming their own robot.urdf share ids only if the robots are byte-identical
    too; an edited model file, or another file set by an override, gives other ids."""
    a = local_robot_scenario(tmp_path / "a", odin_urdf_text)
    b = local_robot_scenario(tmp_path / "b", odin_urdf_text.replace("</robot>", "<!-- b -->\n</robot>"))
    same = local_robot_scenario(tmp_path / "same", odin_urdf_text)
    assert a.read_bytes() == b.read_bytes()
    ids = {
        name: [run.run_id for run in read_spec(study(path)).runs] for name, path in (("a", a), ("b", b), ("same", same))
    }
    assert ids["a"] == ids["same"] and not set(ids["a"]) & set(ids["b"])
    (tmp_path / "a" / "robot.urdf").write_text(odin_urdf_text + "\n")  # edited
    assert not set(ids["a"]) & {run.run_id for run in read_spec(study(a)).runs}
    # a swept vehicle: each run's id covers its own file
    swept = read_spec(
        {
            "sweep": {"scenario": str(a), "duration": 0.5},
            "grid": {"model.vehicle": ["robot.urdf", str(b.parent / "robot.urdf")]},
        }
    )
    assert len({run.run_id for run in swept.runs}) == 2 and len(swept.model_files) == 2


# -- one study, one sweep per folder ---------------------------------------------------
def test_a_folder_holds_one_study(tmp_path, odin_urdf_text):
    a = local_robot_scenario(tmp_path / "a", odin_urdf_text)
    b = local_robot_scenario(tmp_path / "b", odin_urdf_text)
    out = tmp_path / "out"
    made(study(a), out)
    cases = [
        (study(b), "of the scenario"),
        ({**study(a), "fixed": {"simulation.rtol": 1e-7}}, r"\[fixed\] was"),
        ({"sweep": {"scenario": str(a), "duration": 0.5}, "grid": {"controller.damping": [[35.0]]}}, "its swept keys"),
    ]
    for spec, message in cases:
        with pytest.raises(StudyError, match=rf"holds the runs of another study \({message}") as caught:
            sweep(spec, out=out)
        assert "\n" not in str(caught.value) and caught.value.value == str(out)
    (tmp_path / "a" / "robot.urdf").write_text(odin_urdf_text + "\n")
    with pytest.raises(StudyError, match=r"the model file .*robot.urdf was edited since"):
        sweep(study(a), out=out)  # an edited model file does not resume into the old rows
    a.write_text(a.read_text() + "\n")
    with pytest.raises(StudyError, match=r"the scenario .*square.toml was edited since"):
        sweep(study(a), out=out)


def test_a_folder_of_runs_without_spec_toml_is_refused(tmp_path):
    out = tmp_path / "out"
    made(study(), out)
    (out / "spec.toml").unlink()
    with pytest.raises(StudyError, match="holds the runs of a sweep but no spec.toml"):
        sweep(study(), out=out)


def test_a_second_sweep_of_a_folder_is_refused_and_a_killed_one_leaves_no_lock(tmp_path):
    out = tmp_path / "out"
    made(study(), out)
    with (
        RunStore(read_spec(study()), out),
        pytest.raises(StudyError, match=rf"is being written by another sweep \(pid {os.getpid()} on "),
    ):
        sweep(study(), out=out)
    # a holder killed with SIGKILL: the kernel drops its lock with it; its temporary files are removed
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            (
                "import time; from uvms_pin.study import read_spec; from uvms_pin.study.store import RunStore; "
                f"store = RunStore(read_spec({study()!r}), {str(out)!r}); print('held', flush=True); time.sleep(60)"
            ),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(StudyError, match=rf"another sweep \(pid {holder.pid} on "):
        sweep(study(), out=out)
    (out / f".runs.parquet.{holder.pid}.tmp").write_bytes(b"half a table")
    (out / "parts" / f".x.parquet.{holder.pid}.tmp").write_bytes(b"half a part")
    holder.send_signal(signal.SIGKILL)
    holder.wait(timeout=30)
    assert len(sweep(study(), out=out)) == 2
    assert not list(out.glob(".*.tmp")) and not list((out / "parts").glob(".*.tmp"))


# -- damaged parts ------------------------------------------------------------------
def _parts(out: Path) -> dict[str, Path]:
    return {pq.read_table(part).to_pylist()[0]["run_id"]: part for part in (out / "parts").glob("*.parquet")}


def test_damaged_parts_are_set_aside_and_their_runs_made_again(tmp_path):
    gains = (2.5, 3.0, 3.5, 4.0)
    out = tmp_path / "out"
    plan = made(study(gains=gains), out)
    reference = pd.read_parquet(out / "runs.parquet")
    parts = [_parts(out)[run.run_id] for run in plan.runs]
    parts[0].write_bytes(parts[0].read_bytes()[:100])  # truncated
    parts[1].write_bytes(b"")  # empty
    pd.DataFrame({"a": [1], "b": ["x"]}).to_parquet(parts[2], index=False)  # a foreign schema
    row = pq.read_table(parts[3]).to_pylist()[0]
    pq.write_table(pq.read_table(parts[3]).from_pylist([{**row, "status": None}]), parts[3])  # no status
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with RunStore(plan, out) as store:
            assert [run.index for run in store.missing()] == [0, 1, 2, 3]
    said = [str(w.message) for w in caught]
    assert len(said) == 3 and all("\n" not in text for text in said), said
    for part, reason in zip(parts, ("cannot be read", "cannot be read", "has no run_id and status columns")):
        assert any(text.startswith(f"{part}: {reason}") for text in said), (part, said)
        assert part.with_name(part.name + ".set-aside").is_file() and not part.exists()
    made(study(gains=gains), out)  # made again, to the same numbers
    again = pd.read_parquet(out / "runs.parquet")
    pd.testing.assert_frame_equal(again.drop(columns="wall_time"), reference.drop(columns="wall_time"))


def test_a_damaged_part_is_remade_by_a_sweep_on_a_local_cluster(tmp_path, capsys):
    out = tmp_path / "out"
    plan = made(study(), out)
    reference = pd.read_parquet(out / "runs.parquet")
    part = _parts(out)[plan.runs[1].run_id]
    part.write_bytes(part.read_bytes()[:64])
    with pytest.warns(UserWarning, match="cannot be read"):
        table = sweep(study(), out=out, workers=1, progress=False)
    said = capsys.readouterr().out
    assert "1 run to make (1 already in" in said and "dashboard: http://127.0.0.1:" in said  # loopback only
    pd.testing.assert_frame_equal(
        table.drop(columns="wall_time").astype(reference.dtypes.drop("wall_time").to_dict()),
        reference.drop(columns="wall_time"),
    )


# -- full and read-only disks ----------------------------------------------------------
def test_a_full_disk_stops_a_sweep_with_one_line_naming_the_folder(small_disk):
    out = small_disk / "out"
    plan = read_spec(study())
    outcome = _outcome(run_case(str(plan.scenario), plan.runs[0].overrides))
    with RunStore(plan, out) as store:
        fill(small_disk)
        with pytest.raises(
            StudyError, match=rf"{re.escape(str(out))}'?: cannot be written: the disk is full"
        ) as caught:
            store.add([(plan.runs[0], *outcome)])
    assert "\n" not in str(caught.value)
    leftovers = [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    assert leftovers == []
    (small_disk / "filler").unlink()
    assert len(made(study(), out).runs) == 2 and len(pd.read_parquet(out / "runs.parquet")) == 2


def test_a_read_only_disk_stops_a_sweep_with_one_line_naming_the_folder(small_disk):
    out = small_disk / "out"
    made(study(), out)
    subprocess.run(["mount", "-o", "remount,ro", str(small_disk)], check=True)
    with pytest.raises(StudyError, match=rf"{re.escape(str(out))}'?: cannot be written: it is read-only") as caught:
        sweep(study(), out=out)
    assert "\n" not in str(caught.value)


# -- xacro --------------------------------------------------------------------------------
def test_xacro_models_are_refused_in_scenarios_and_sweeps_unless_allowed(tmp_path, odin_urdf_text):
    pytest.importorskip("xacro")
    scenario = local_robot_scenario(tmp_path, odin_urdf_text)
    (tmp_path / "robot.xacro").write_text(odin_urdf_text)  # plain XML is a xacro file too
    scenario.write_text(scenario.read_text().replace('"robot.urdf"', '"robot.xacro"'))
    with pytest.raises(ScenarioError, match=r"model.vehicle = .*robot.xacro.*: is a xacro file.*allow_xacro=True"):
        load_scenario(scenario)
    assert load_scenario(scenario, allow_xacro=True).robot.nv == 8
    with pytest.raises(
        StudyError, match=r"names a xacro model file.*allow_xacro=True \(uvms-pin sweep --allow-xacro\)"
    ):
        sweep(study(scenario), out=tmp_path / "out")
    assert not (tmp_path / "out").exists()  # refused before anything is written
    from uvms_pin.cli import main

    assert main(["run", str(scenario), "--out", str(tmp_path / "run"), "--duration", "0.1", "--no-figures"]) == 2
    assert (
        main(
            ["run", str(scenario), "--out", str(tmp_path / "run"), "--duration", "0.1", "--no-figures", "--allow-xacro"]
        )
        == 0
    )


def test_a_sweep_of_thruster_runs_equals_the_runs_made_alone(tmp_path):
    """The issue's sweep: its rows differed from the same runs made alone. Two 3 s runs on a local worker."""
    pytest.importorskip("distributed")
    from uvms_pin.study import read_spec, sweep

    spec = {
        "sweep": {"scenario": "paper_square_thrusters", "duration": 3.0},
        "grid": {"vehicle.0.gain": [2.5, 3.5]},
    }
    table = sweep(spec, out=tmp_path / "out", workers=1, progress=False)
    for run, n_rhs, tau in zip(read_spec(spec).runs, table["n_rhs"], table["max_abs_tau"]):
        alone = load_scenario("paper_square_thrusters", run.overrides).run(progress=False)
        assert (int(n_rhs), float(tau)) == (alone.n_rhs, float(np.abs(alone.tau).max()))


pq = pytest.importorskip("pyarrow.parquet")
