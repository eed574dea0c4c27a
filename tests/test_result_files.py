"""A result file is written whole or not at all, and the files beside it belong to it.

The full disk is a 1 MB tmpfs (conftest.small_disk): a result of paper_square over 1 s is about
75 kB, its three figures about 175 kB, so a first run fits and a filled disk takes nothing more.
"""

from __future__ import annotations

import errno

import numpy as np
import pytest
from conftest import fill

from uvms_pin import cli
from uvms_pin.errors import UsageError
from uvms_pin.result import SimulationResult
from uvms_pin.scenario import load_scenario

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
