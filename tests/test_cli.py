"""The command line as the README and docs say: --html inside a new --out, info on a scenario's model,
list's descriptions, missing files named, the viewer's server stopped on SIGHUP."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from conftest import REPO

from uvms_pin import errors
from uvms_pin.cli import main
from uvms_pin.resources import bundled_scenarios
from uvms_pin.scenario import load_scenario, scenario_document


def test_run_writes_its_page_inside_an_out_that_does_not_exist_yet(tmp_path, capsys):
    pytest.importorskip("meshcat")
    out = tmp_path / "new" / "run"
    assert main(["run", "paper_circle", "--duration", "1", "--out", str(out), "--html", str(out / "replay.html")]) == 0
    assert (out / "replay.html").stat().st_size > 0 and (out / "result.npz").is_file()
    assert str(out / "replay.html") in capsys.readouterr().out


def test_run_refuses_a_page_outside_out_in_a_missing_folder_before_the_run(tmp_path, capsys):
    out = tmp_path / "out"
    page = tmp_path / "elsewhere" / "replay.html"
    assert main(["run", "paper_circle", "--duration", "1", "--out", str(out), "--html", str(page)]) == 2
    assert "which is not a directory" in capsys.readouterr().err
    assert not out.exists()  # refused before the run: nothing written


def test_info_describes_a_scenarios_assembled_model(capsys):
    assert main(["info", "workclass_bravo"]) == 0
    printed = capsys.readouterr().out
    assert "example-robot-data:bravo7_no_ee" in printed and "nq = 16, nv = 12" in printed


def test_list_tells_the_thruster_scenarios_apart(capsys):
    assert main(["list"]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines() if line.startswith("  ")}
    thrusters = [name for name in bundled_scenarios() if name.endswith("_thrusters")]
    assert len(thrusters) == 3
    shown = [lines[name].split(None, 1)[1] for name in thrusters]
    assert len(set(shown)) == 3
    # each one's shown (shortened) description names its own figure of the paper, before the thrusters
    for name, text in zip(thrusters, shown):
        plain = scenario_document(name.removesuffix("_thrusters"))[1]["scenario"]["description"]
        figure = plain[plain.index("(paper") : plain.index(")") + 1]
        assert figure in text.split("thrusters")[0], (name, text)


def test_missing_scenario_and_result_files_are_model_file_not_found(tmp_path, capsys):
    with pytest.raises(errors.ModelFileNotFoundError, match=r"load_scenario: path = 'nowhere\.toml': no such scenario"):
        load_scenario("nowhere.toml")
    assert main(["run", str(tmp_path / "missing.toml")]) == 2
    assert "ModelFileNotFoundError" in capsys.readouterr().err
    assert main(["view", str(tmp_path / "missing.npz")]) == 2
    err = capsys.readouterr().err
    assert "ModelFileNotFoundError" in err and "no such result file" in err


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="no SIGHUP on this system")
def test_the_viewer_stops_its_server_on_sighup(tmp_path):
    """Closing the terminal (SIGHUP) stops view and its meshcat server, as SIGTERM does."""
    pytest.importorskip("meshcat")
    psutil = pytest.importorskip("psutil")
    path = load_scenario("paper_circle").run(duration=1.0, progress=False).save(tmp_path / "result.npz")
    view = subprocess.Popen(
        [sys.executable, "-m", "uvms_pin.cli", "view", str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    servers = []
    try:
        line = view.stdout.readline()
        servers = psutil.Process(view.pid).children(recursive=True)
        assert line.startswith("meshcat viewer: http://127.0.0.1:") and "SIGHUP" in line, line + view.stderr.read()
        assert servers
    finally:
        view.send_signal(signal.SIGHUP)
        view.wait(timeout=60)
    _, alive = psutil.wait_procs(servers, timeout=10)
    for server in alive:  # never leave one behind, even when the test fails
        server.kill()
    assert view.returncode == 0  # stopped as by Ctrl-C, not killed by the signal
    assert not alive


def _readme_commands() -> list[list[str]]:
    """The README's shell lines of ``uvms-pin`` commands, as argument lists."""
    text = (REPO / "README.md").read_text()
    return [
        line.split("#")[0].split()[1:]
        for block in text.split("```sh")[1:]
        for line in block.split("```")[0].splitlines()
        if line.startswith(".venv/bin/uvms-pin ")
    ]


def test_every_readme_command_works_from_a_fresh_folder(tmp_path, monkeypatch, capsys):
    """Each command of the README's shell block, as a new user types it in a fresh clone (no out/ yet);
    runs shortened to 1 s, and ``view`` (which blocks) checked by the SIGHUP and SIGTERM tests instead."""
    pytest.importorskip("meshcat")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sys.argv", ["uvms-pin"])
    commands = _readme_commands()
    assert {command[0] for command in commands} >= {"list", "run", "view", "info", "--version"}
    for command in commands:
        if command[0] == "view":
            continue
        arguments = [REPO / a if a.startswith("scenarios/") else a for a in command]
        arguments = [str(a) for a in arguments] + (["--duration", "1"] if command[0] == "run" else [])
        try:
            code = main(arguments)
        except SystemExit as stop:  # --version exits through argparse
            code = stop.code
        assert code == 0, (command, capsys.readouterr().err)
    assert (tmp_path / "out" / "obstacle" / "result.npz").is_file() and (tmp_path / "out" / "square.html").is_file()
