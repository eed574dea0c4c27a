"""Studies: sweep specs, their draws, and sweeps on a Dask cluster against the same runs made one by one."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
import uuid
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from uvms_pin import errors
from uvms_pin.cli import main
from uvms_pin.result import SimulationResult
from uvms_pin.scenario import load_scenario
from uvms_pin.study import Choice, Normal, Uniform, plot_sweep, read_spec, sweep, worker_stats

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
    """The columns of one run made here, one by one, read off its result directly."""
    result = load_scenario("paper_square", run.overrides).run(progress=False)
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
    local, client = cluster
    plan = read_spec(six_runs())
    table = sweep(plan, scheduler=local.scheduler_address, out=tmp_path)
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
