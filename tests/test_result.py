"""Result files (uvms_pin.result): saving, loading, and the damaged or foreign files they refuse."""

from __future__ import annotations

import errno
import json
import warnings

import numpy as np
import pytest
from conftest import _array_bytes, _info_of, _npy, _rewritten, fill

import uvms_pin
from uvms_pin import cli, errors
from uvms_pin.errors import ResultError, UsageError
from uvms_pin.result import SimulationResult
from uvms_pin.scenario import load_scenario

# -- result files --------------------------------------------------------------------------------


RESULT_CASES = {
    "truncated": (
        lambda path, target: target.write_bytes(path.read_bytes()[: path.stat().st_size // 2]) and target,
        "file",
    ),
    "not_a_zip": (lambda path, target: target.write_text("t,q\n0,1\n") and target, "file"),
    "a_key_missing": (
        lambda path, target: _rewritten(path, target, lambda m: {k: v for k, v in m.items() if k != "zeta.npy"}),
        "zeta: is missing",
    ),
    "info_missing": (
        lambda path, target: _rewritten(path, target, lambda m: {k: v for k, v in m.items() if k != "info.npy"}),
        "info: is missing",
    ),
    "info_not_json": (
        lambda path, target: _rewritten(path, target, lambda m: {**m, "info.npy": _array_bytes(np.array("{not json"))}),
        "info: is not the JSON",
    ),
    "info_without_regions": (
        lambda path, target: _rewritten(
            path,
            target,
            lambda m: {
                **m,
                "info.npy": _array_bytes(
                    np.array(json.dumps({k: v for k, v in _info_of(m).items() if k != "regions"}))
                ),
            },
        ),
        "info.regions: is missing",
    ),
    "entry_time_a_string": (
        lambda path, target: _rewritten(
            path,
            target,
            lambda m: {
                **m,
                "info.npy": _array_bytes(
                    np.array(json.dumps({**_info_of(m), "entry_times": {"vehicle:circle": "soon"}}))
                ),
            },
        ),
        "info.entry_times['vehicle:circle']",
    ),
    "pickled_objects": (
        lambda path, target: _rewritten(
            path, target, lambda m: {**m, "V.npy": _array_bytes(np.array([object()], dtype=object))}
        ),
        "V: cannot be read",
    ),
    "shapes_that_disagree": (
        lambda path, target: _rewritten(path, target, lambda m: {**m, "tau.npy": _array_bytes(np.zeros((3, 8)))}),
        "tau: has shape (3, 8)",
    ),
    "times_that_go_back": (
        lambda path, target: _rewritten(
            path, target, lambda m: {**m, "t.npy": _array_bytes(np.load(_npy(m["t.npy"]))[::-1].copy())}
        ),
        "t: must be",
    ),
    "a_region_without_its_distances": (
        lambda path, target: _rewritten(
            path, target, lambda m: {k: v for k, v in m.items() if not k.startswith("distance:")}
        ),
        "distance:",
    ),
}


@pytest.mark.parametrize("damage,field", RESULT_CASES.values(), ids=RESULT_CASES.keys())
def test_bad_result_file(saved, tmp_path, damage, field):
    _, path = saved
    target = damage(path, tmp_path / "damaged.npz")
    with pytest.raises(errors.ResultError) as caught:
        uvms_pin.SimulationResult.load(target)
    assert field in str(caught.value) and "damaged.npz" in str(caught.value)


def test_a_result_does_not_fit_another_robot(saved):
    from uvms_pin.viz import scene

    pytest.importorskip("meshcat")
    result, _ = saved
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        other = uvms_pin.load("workclass_rov")
    with pytest.raises(
        errors.ResultError,
        match="viz.scene: robot = 'workclass_rov': has nq = 7 and nv = 6; the result's q has 9 columns",
    ):
        scene(result, other)


def test_a_result_is_saved_only_where_it_can_be(saved, tmp_path):
    from uvms_pin.plotting import save_figures

    result, _ = saved
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    with pytest.raises(errors.UsageError, match="save_figures: directory = .*: is a file, not a directory"):
        save_figures(result, a_file)
    with pytest.raises(errors.UsageError, match="path = .*: is in .*nowhere.*, which is not a directory"):
        result.save(tmp_path / "nowhere" / "result.npz")
    with pytest.raises(errors.UsageError, match="path = .*: is a directory, not a file"):
        result.save(tmp_path)


def _with_info(change):
    return lambda m: {**m, "info.npy": _array_bytes(np.array(json.dumps(change(_info_of(m)))))}


def _with_metadata(**values):
    return _with_info(lambda info: {**info, "metadata": {**info["metadata"], **values}})


def _with_drawable(**values):
    def change(info):
        region = info["regions"][0]
        return {
            **info,
            "regions": [{**region, "drawables": [{**region["drawables"][0], **values}]}, *info["regions"][1:]],
        }

    return _with_info(change)


def _with_array(name, change):
    return lambda m: {**m, f"{name}.npy": _array_bytes(change(np.load(_npy(m[f"{name}.npy"]))))}


def _nan_at_end(values):
    values = values.copy()
    values[-1, 0] = np.nan
    return values


CONTENT_CASES = {
    "rest_speed_a_string": (_with_metadata(rest_speed="fast"), "info.metadata.rest_speed = 'fast'"),
    "stiff_a_string": (_with_metadata(stiff="very"), "info.metadata.stiff"),
    "partial_a_number": (_with_metadata(partial=1), "info.metadata.partial"),
    "interrupted_at_a_string": (_with_metadata(partial=True, interrupted_at="x"), "info.metadata.interrupted_at"),
    "current_a_string": (_with_metadata(current="tidal"), "info.metadata.current"),
    "actuation_a_list": (_with_metadata(actuation=[1]), "info.metadata.actuation"),
    "joint_limits_a_list": (_with_metadata(joint_limits=[1]), "info.metadata.joint_limits"),
    "a_joint_limit_entry_a_string": (
        _with_metadata(joint_limits={"arm_joint_1": "x"}),
        "info.metadata.joint_limits['arm_joint_1']",
    ),
    "a_drawable_of_unknown_kind": (_with_drawable(kind="cube"), "drawables.kind = 'cube'"),
    "a_drawable_on_axis_99": (_with_drawable(indices=[99, 100]), "drawables.indices = [99, 100]"),
    "a_drawable_with_a_short_centre": (_with_drawable(center=[1.0]), "drawables.center"),
    "a_drawable_without_a_size": (_with_drawable(size=[]), "drawables.size = []"),
    "a_drawable_with_a_nan_size": (_with_drawable(size=[float("nan")]), "drawables.size"),
    "a_region_on_the_elbow": (
        _with_info(lambda info: {**info, "regions": [{**info["regions"][0], "point": "elbow"}]}),
        "point = 'elbow'",
    ),
    "a_nan_in_eta": (_with_array("eta", _nan_at_end), "eta: has a NaN"),
    "a_nan_in_tau": (_with_array("tau", _nan_at_end), "tau: has a NaN"),
    "a_boolean_q": (_with_array("q", lambda q: q > 0), "q: must hold numbers, not bool"),
}


@pytest.mark.parametrize("change,field", CONTENT_CASES.values(), ids=CONTENT_CASES.keys())
def test_bad_result_content(saved, tmp_path, change, field):
    _, path = saved
    target = _rewritten(path, tmp_path / "damaged.npz", change)
    with pytest.raises(errors.ResultError) as caught:
        uvms_pin.SimulationResult.load(target)
    assert field in str(caught.value) and "damaged.npz" in str(caught.value)


def test_a_result_drawn_with_another_arm_of_the_same_nq_is_refused():
    """The result's description edited to a longer upper arm (same nq): its end-effector positions,
    recomputed on the first, middle and last samples, are not the recorded ones."""
    result = load_scenario("paper_square").run(duration=2.0, progress=False)
    result.check_robot(result.robot(), "test")  # its own robot fits
    other = result.model["urdf"].replace(
        '<origin xyz="0.35 0 0" rpy="0 0 0"/>', '<origin xyz="0.45 0 0" rpy="0 0 0"/>', 1
    )
    assert other != result.model["urdf"]
    result.model = {**result.model, "urdf": other}
    robot = result.robot()
    assert (robot.nq, robot.nv) == (result.q.shape[1], result.zeta.shape[1])
    with pytest.raises(
        ResultError, match=r"puts the end effector 0\.\d+ m from where the result recorded it at t = 0 s"
    ):
        result.check_robot(robot, "test")
    pytest.importorskip("meshcat")
    from uvms_pin.viz import scene

    with pytest.raises(ResultError, match="not the robot the run was made with"):
        scene(result)  # refused before any server starts


# -- saving on a full or failing disk ----------------------------------------------------------------
# A result file is written whole or not at all, and the files beside it belong to it. The full
# disk is a 1 MB tmpfs (conftest.small_disk): a result of paper_square over 1 s is about 75 kB,
# its three figures about 175 kB, so a first run fits and a filled disk takes nothing more.


RUN = ["run", "paper_square", "--duration", "1"]


@pytest.fixture(scope="module")
def result():
    return load_scenario("paper_square").run(duration=0.5, progress=False)


def _temporaries(folder):
    return [path for path in folder.rglob("*") if ".tmp" in path.name]


def test_save_on_a_full_disk_keeps_the_old_file_and_says_so_in_one_line(small_disk, result):
    path = result.save(small_disk / "result.npz")
    before = path.read_bytes()
    fill(small_disk)
    with pytest.raises(
        UsageError, match=r"cannot be written: the disk is full .*; the file there is unchanged"
    ) as caught:
        result.save(path)
    assert "\n" not in str(caught.value) and path.read_bytes() == before and not _temporaries(small_disk)
    (small_disk / "filler").unlink()
    with pytest.raises(UsageError, match="nothing was written"):
        fill(small_disk)
        result.save(small_disk / "other.npz")
    assert not (small_disk / "other.npz").exists()


def test_save_is_atomic_the_old_file_until_the_rename(tmp_path, result, monkeypatch):
    """A write that fails half-way (as a kill would leave it) leaves the old file, whole, and no temporary."""
    path = result.save(tmp_path / "result.npz")
    before = path.read_bytes()

    def half_then_fail(file, **arrays):
        file.write(b"PK\x03\x04 half an archive")
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(np, "savez", half_then_fail)
    with pytest.raises(UsageError, match="Input/output error"):
        result.save(path)
    assert path.read_bytes() == before and not _temporaries(tmp_path)


def test_run_into_a_full_disk_keeps_the_old_result_and_its_files(small_disk, capsys):
    out = small_disk / "out"
    assert cli.main([*RUN, "--out", str(out)]) == 0
    files = {path.name: path.read_bytes() for path in out.iterdir()}
    assert {"result.npz", "summary.txt", "positions.png"} <= set(files)
    fill(small_disk)
    capsys.readouterr()
    assert cli.main([*RUN, "--out", str(out), "--duration", "2"]) == cli.EXIT_ERROR
    said = capsys.readouterr().err.strip()
    assert said.count("\n") == 0 and "UsageError: uvms-pin run: --out" in said and "the disk is full" in said, said
    assert f"{out / 'result.npz'} and the files beside it are as they were" in said
    assert {path.name: path.read_bytes() for path in out.iterdir()} == files and not _temporaries(small_disk)


def test_files_that_cannot_be_written_after_the_result_are_all_removed(tmp_path, capsys, monkeypatch):
    """The old run's summary and figures go with it; if the new figures fail, no figure or summary is left."""
    out = tmp_path / "out"
    assert cli.main([*RUN, "--out", str(out)]) == 0
    old = SimulationResult.load(out / "result.npz")

    def full(result, folder):
        (folder / "positions.png").write_bytes(b"half a PNG")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(cli, "_figures", full)
    capsys.readouterr()
    assert cli.main([*RUN, "--out", str(out), "--duration", "2"]) == cli.EXIT_ERROR
    said = capsys.readouterr().err.strip()
    assert "the disk is full" in said and "result.npz is written, and no summary, figure or page is left" in said
    assert sorted(path.name for path in out.iterdir()) == ["result.npz"]
    new = SimulationResult.load(out / "result.npz")
    assert new.t[-1] == 2.0 and old.t[-1] == 1.0
    # a run without figures removes the old ones: what is left belongs to the result beside it
    monkeypatch.undo()
    assert cli.main([*RUN, "--out", str(out)]) == 0
    assert cli.main([*RUN, "--out", str(out), "--no-figures"]) == 0
    assert sorted(path.name for path in out.iterdir()) == ["result.npz", "summary.txt"]


def test_a_result_prints_as_one_short_line(saved):
    result, _ = saved
    text = repr(result)
    # one line, what a reader needs to know which run it is, and none of the URDF it carries
    assert "\n" not in text and len(text) < 300 and "<robot" not in text
    assert f"{result.t.size} samples" in text and "complete" in text and result.metadata["scenario"] in text
