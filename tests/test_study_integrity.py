"""A study's table is never lost or mixed: rebuilt tables, the study's record,
one study and one sweep per folder, run ids that cover the model files, damaged parts, full and
read-only disks, and xacro model files refused unless allowed.

Most cases need no cluster: the runs are made here (``run_case``, as a worker makes them) and
put in the folder through the store, after which ``sweep`` has nothing left to make. One test
makes a run on a local cluster of one worker, to check that a damaged part is remade, to the
same numbers.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
import tomllib
from conftest import fill

from uvms_pin.errors import ScenarioError, StudyError
from uvms_pin.loader import model_path
from uvms_pin.scenario import load_scenario
from uvms_pin.study import read_spec, run_case, sweep
from uvms_pin.study.store import METADATA_KEY, RunStore
from uvms_pin.study.sweep import _outcome

pd = pytest.importorskip("pandas")
pq = pytest.importorskip("pyarrow.parquet")
pytest.importorskip("distributed")

REPO = Path(__file__).resolve().parents[1]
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
def odin_text() -> str:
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
    import hashlib

    assert record["model_files"] == {odin: hashlib.sha256(Path(odin).read_bytes()).hexdigest()}
    assert {"uvms-pin", "pin", "numpy", "scipy", "proxsuite"} <= set(record["versions"])
    beside = tomllib.loads((out / "spec.toml").read_text())
    assert {key: beside[key] for key in ("spec", "study", "model_files", "versions", "scenario_text")} == {
        key: record[key] for key in ("spec", "study", "model_files", "versions", "scenario_text")
    }


# -- run ids ----------------------------------------------------------------------
def test_run_ids_cover_the_model_files(tmp_path, odin_text):
    """Byte-identical scenarios naming their own robot.urdf share ids only if the robots are byte-identical
    too; an edited model file, or another file set by an override, gives other ids."""
    a = local_robot_scenario(tmp_path / "a", odin_text)
    b = local_robot_scenario(tmp_path / "b", odin_text.replace("</robot>", "<!-- b -->\n</robot>"))
    same = local_robot_scenario(tmp_path / "same", odin_text)
    assert a.read_bytes() == b.read_bytes()
    ids = {
        name: [run.run_id for run in read_spec(study(path)).runs] for name, path in (("a", a), ("b", b), ("same", same))
    }
    assert ids["a"] == ids["same"] and not set(ids["a"]) & set(ids["b"])
    (tmp_path / "a" / "robot.urdf").write_text(odin_text + "\n")  # edited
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
def test_a_folder_holds_one_study(tmp_path, odin_text):
    a = local_robot_scenario(tmp_path / "a", odin_text)
    b = local_robot_scenario(tmp_path / "b", odin_text)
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
    (tmp_path / "a" / "robot.urdf").write_text(odin_text + "\n")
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
def test_xacro_models_are_refused_in_scenarios_and_sweeps_unless_allowed(tmp_path, odin_text):
    pytest.importorskip("xacro")
    scenario = local_robot_scenario(tmp_path, odin_text)
    (tmp_path / "robot.xacro").write_text(odin_text)  # plain XML is a xacro file too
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
