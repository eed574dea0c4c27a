"""Studies a researcher can read: plot-sweep separates cases, a piped sweep reports progress, Ctrl-C is quiet."""

from __future__ import annotations

import importlib
import json
import os
import signal
import subprocess
import sys
import time

import pytest
from conftest import REPO

pd = pytest.importorskip("pandas")
pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")
distributed = pytest.importorskip("distributed")
pytest.importorskip("matplotlib")

from uvms_pin.cli import main
from uvms_pin.errors import StudyError
from uvms_pin.study import plot_sweep, sweep
from uvms_pin.study.plot import read_table
from uvms_pin.study.store import METADATA_KEY

sweep_module = importlib.import_module("uvms_pin.study.sweep")  # the module, which the function's name hides

CASE = "vehicle.0.half_widths"


def _table(tmp_path, cases=(CASE,)):
    """A sweep table as ``uvms-pin sweep`` writes it: two cases of three damping values each."""
    frame = pd.DataFrame(
        {
            "run": range(6),
            "status": ["ok"] * 6,
            CASE: [[0.1, 0.1]] * 3 + [[0.01, 0.01]] * 3,
            "controller.damping[0]": [20.0, 35.0, 50.0] * 2,
            "rest_time": [150.0, 120.0, 110.0, 400.0, 380.0, 350.0],
        }
    )
    table = pa.Table.from_pandas(frame, preserve_index=False)
    record = {"study": {"keys": {"cases": list(cases), "grid": [], "random": []}}}
    table = table.replace_schema_metadata({**table.schema.metadata, METADATA_KEY: json.dumps(record).encode()})
    pq.write_table(table, tmp_path / "runs.parquet")
    return tmp_path


def test_plot_sweep_by_case_draws_one_series_per_case(tmp_path):
    folder = _table(tmp_path)
    assert read_table(folder).attrs["cases"] == [CASE]
    figure = plot_sweep(folder, "controller.damping[0]", "rest_time", by="case")
    ax = figure.axes[0]
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert labels == [f"{CASE} = [0.1, 0.1]", f"{CASE} = [0.01, 0.01]"]
    assert [len(collection.get_offsets()) for collection in ax.collections] == [3, 3]


def test_plot_sweep_by_a_column_and_the_command_line(tmp_path, capsys):
    folder = _table(tmp_path)
    figure = plot_sweep(folder, "controller.damping[0]", "rest_time", by="controller.damping[0]")
    assert len(figure.axes[0].get_legend().get_texts()) == 3
    command = ["plot-sweep", str(folder), "--x", "controller.damping[0]", "--metric", "rest_time", "--by", "case"]
    assert main(command) == 0
    assert (folder / "rest_time_by_controller.damping_0_per_case.png").is_file()
    assert "per_case" in capsys.readouterr().out


def test_plot_sweep_by_case_needs_cases(tmp_path):
    folder = _table(tmp_path, cases=())
    with pytest.raises(StudyError, match=r"plot_sweep: by = 'case': needs a spec with \[cases\]"):
        plot_sweep(folder, "controller.damping[0]", "rest_time", by="case")


def test_piped_progress_lines(monkeypatch, capsys):
    monkeypatch.setattr(sweep_module, "PROGRESS_INTERVAL", 0.0)
    lines = sweep_module._Lines(3)
    lines.update([{"status": "ok"}])
    lines.update([{"status": "ok"}, {"status": "StateError: bad"}])
    written = capsys.readouterr().err.splitlines()
    assert written[0].startswith("uvms-pin sweep: 1/3 runs done (")
    assert written[1].startswith("uvms-pin sweep: 3/3 runs done, 1 failed (")


@pytest.fixture(scope="module")
def cluster():
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as local,
        distributed.Client(local),
    ):
        yield local


def test_a_piped_sweep_reports_progress_as_run_does(cluster, tmp_path, capfd):
    spec = {"sweep": {"scenario": "paper_square", "duration": 1.0, "samples": 2, "seed": 1}}
    spec["random"] = {"model.damping_scale": {"uniform": [0.9, 1.1]}}
    table = sweep(spec, scheduler=cluster.scheduler_address, out=tmp_path / "out")  # stderr is captured: a pipe
    assert list(table["status"]) == ["ok", "ok"]
    assert "uvms-pin sweep: 2/2 runs done (" in capfd.readouterr().err


def test_ctrl_c_prints_no_cancelled_error(tmp_path):
    """A sweep on its own local cluster, interrupted with runs in flight, says where its rows are, and
    nothing of Dask's cancellations (its workers' warnings once were a CancelledError per run in flight)."""
    path = tmp_path / "study.toml"
    path.write_text(
        '[sweep]\nscenario = "paper_square"\nduration = 120.0\nsamples = 40\nseed = 5\n\n'
        '[random]\n"model.damping_scale" = { uniform = [0.8, 1.2] }\n'
    )
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-m", "uvms_pin.cli", "sweep", str(path), "--out", str(out), "--workers", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    # 40 runs of 120 s, about a second of CPU each on 2 workers: when the first part is written some 20 s of
    # runs are still to go, so the signal finds runs in flight even on a loaded machine (with 8, all of them
    # once finished in the first batch, and the sweep ended before the signal)
    deadline = time.monotonic() + 120
    while not ((out / "parts").is_dir() and list((out / "parts").glob("*.parquet"))) and time.monotonic() < deadline:
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    _, written = process.communicate(timeout=60)
    assert process.returncode == 130 and "interrupted; the finished runs are in" in written
    assert "CancelledError" not in written, written
