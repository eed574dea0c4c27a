"""The command line (uvms_pin.cli): its errors and warnings are one line, its listings end quietly."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from conftest import REPO, odin_variant

import uvms_pin
from uvms_pin import errors
from uvms_pin.cli import main
from uvms_pin.resources import bundled_scenarios
from uvms_pin.scenario import load_scenario, scenario_document
from uvms_pin.simulation import SimulationResult


# -- the command line ----------------------------------------------------------------------------
def cli_error(arguments, capsys) -> tuple[int, str]:
    code = main(arguments)
    return code, capsys.readouterr().err


CLI_CASES = {
    "duration_zero": (["run", "paper_circle", "--duration", "0"], "UsageError", "--duration = 0.0"),
    "duration_infinite": (["run", "paper_circle", "--duration", "inf"], "UsageError", "--duration = inf"),
    "out_is_a_file": (["run", "paper_circle", "--out", "{file}"], "UsageError", "--out = "),
    "html_in_a_missing_directory": (
        ["run", "paper_circle", "--html", "{tmp}/missing/replay.html"],
        "UsageError",
        "--html = ",
    ),
    "mistyped_scenario": (["run", "paper_cirle"], "ModelFileNotFoundError", "did you mean 'paper_circle'"),
    "mistyped_model": (["info", "workclass_rv"], "ModelFileNotFoundError", "did you mean 'workclass_rov'"),
    "view_speed_zero": (["view", "{file}", "--speed", "0"], "UsageError", "--speed = 0.0"),
    "view_a_file_that_is_not_a_result": (["view", "{file}"], "ResultError", "file: is not a result file"),
}


@pytest.mark.parametrize("arguments,error,field", CLI_CASES.values(), ids=CLI_CASES.keys())
def test_bad_command_line(tmp_path, capsys, arguments, error, field):
    a_file = tmp_path / "a_file.txt"
    a_file.write_text("not a directory, not a result\n")
    arguments = [argument.format(file=a_file, tmp=tmp_path) for argument in arguments]
    code, written = cli_error(arguments, capsys)
    assert code == 2
    assert written.count("\n") == 1 and written.startswith(f"uvms-pin: {error}: ") and field in written, written


def test_a_mistyped_command_is_one_line_with_a_suggestion(capsys):
    with pytest.raises(SystemExit) as caught:
        main(["rnu", "paper_square"])
    written = capsys.readouterr().err
    assert caught.value.code == 2 and written.count("\n") == 1
    assert (
        written.startswith("uvms-pin: UsageError: argument command: invalid choice: 'rnu'")
        and "did you mean 'run'?" in written
    )


def test_debug_shows_the_traceback_instead(capsys):
    with pytest.raises(errors.UsageError, match="--duration = 0.0"):
        main(["run", "paper_circle", "--duration", "0", "--debug"])
    with pytest.raises(errors.UsageError, match="--duration = 0.0"):
        main(["--debug", "run", "paper_circle", "--duration", "0"])


def test_an_unexpected_error_is_one_line_too(monkeypatch, capsys):
    import uvms_pin.loader

    def broken(*args, **kwargs):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(uvms_pin.loader, "load", broken)
    assert main(["info"]) == 1
    written = capsys.readouterr().err
    assert (
        written.count("\n") == 1
        and written.startswith("uvms-pin: ZeroDivisionError: division by zero")
        and "--debug" in written
    )


def test_list_and_version(capsys):
    assert main(["list"]) == 0
    listed = capsys.readouterr().out
    assert (
        "paper_square" in listed and "workclass_bravo" in listed and "odin_arm" in listed and "workclass_rov" in listed
    )
    with pytest.raises(SystemExit) as caught:
        main(["--version"])
    assert caught.value.code == 0 and capsys.readouterr().out.strip() == f"uvms-pin {uvms_pin.__version__}"


def test_a_closed_pipe_ends_the_listing_quietly():
    """``uvms-pin list | head``: the reader is gone before the first write; no traceback, exit 128 + SIGPIPE."""
    command = [sys.executable, "-c", "import sys; from uvms_pin.cli import main; sys.exit(main(['list']))"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()
    _, stderr = process.communicate(timeout=120)
    assert (process.returncode, stderr.decode()) == (141, "")


def test_warnings_are_one_line_at_the_terminal(tmp_path, capsys):
    text = odin_variant(
        '<joint name="arm_joint_2" type="revolute">',
        '<joint name="arm_joint_2" type="revolute"><dynamics damping="0.5"/>',
    )
    path = tmp_path / "rubbing.urdf"
    path.write_text(text)
    assert main(["info", str(path)]) == 0
    written = capsys.readouterr().err
    assert (
        written.startswith("uvms-pin: warning: ")
        and "frictionless: arm_joint_2" in written
        and written.count("\n") == 1
    )


# -- what a failing command leaves behind ----------------------------------------------------------
def test_an_empty_out_is_refused_not_replaced(capsys):
    assert main(["run", "paper_square", "--duration", "0.1", "--out", ""]) == 2
    assert "uvms-pin: UsageError: uvms-pin run: --out = '': must be a directory path" in capsys.readouterr().err


def test_plot_sweep_checks_its_output_and_its_table(tmp_path, capsys):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    pytest.importorskip("matplotlib")
    pd.DataFrame({"controller.damping[0]": [1.0, 2.0], "status": ["ok", "ok"], "n_rhs": [3, 4]}).to_parquet(
        tmp_path / "runs.parquet"
    )
    command = ["plot-sweep", str(tmp_path), "--x", "controller.damping[0]", "--metric", "n_rhs"]
    assert main([*command, "--output", str(tmp_path / "no" / "x.png")]) == 2
    assert "which is not a directory" in capsys.readouterr().err
    assert main([*command, "--output", str(tmp_path / "x.txt")]) == 2
    assert "plot_sweep: path = " in capsys.readouterr().err
    assert main([*command, "--output", str(tmp_path / "x.png")]) == 0 and (tmp_path / "x.png").is_file()
    capsys.readouterr()
    assert main([*command, "--y", "controller.damping[0]"]) == 2
    assert "plot_sweep: y = 'controller.damping[0]': is the x key too" in capsys.readouterr().err
    assert main(["plot-sweep", str(tmp_path), "--x", "n_rhs[0]", "--metric", "n_rhs"]) == 2
    assert "plot_sweep: x = 'n_rhs[0]': holds one number per run" in capsys.readouterr().err
    (tmp_path / "runs.parquet").write_text("not parquet")
    assert main(command) == 2
    assert "runs.parquet: file: is not a sweep table" in capsys.readouterr().err


def test_a_command_that_fails_leaves_no_empty_folder(tmp_path, capsys):
    """The output folder is checked before the run and made only when there is something to write."""
    out = tmp_path / "new" / "run"
    assert main(["run", "paper_square", "--duration", "1e12", "--out", str(out)]) == 2  # refused: too many samples
    assert "SimulationError" in capsys.readouterr().err and not (tmp_path / "new").exists()
    spec = tmp_path / "spec.toml"
    spec.write_text('[sweep]\nscenario = "paper_square"\n\n[grid]\n"controller.dampin" = [[20.0, 0.1]]\n')
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    assert "StudyError" in capsys.readouterr().err and not (tmp_path / "new").exists()


def test_an_output_folder_that_cannot_be_made_is_refused(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    if os.access(locked, os.W_OK):
        pytest.skip("this user (root) can write into a read-only directory: no folder is refused to it")
    assert main(["run", "paper_square", "--duration", "0.1", "--out", str(locked / "x")]) == 2
    assert "cannot be made in" in capsys.readouterr().err


# -- end to end --------------------------------------------------------------------------------------


def test_cli_runs_a_scenario_end_to_end(tmp_path, capsys):
    out = tmp_path / "square"
    assert main(["run", "paper_square", "--out", str(out), "--duration", "20"]) == 0
    printed = capsys.readouterr().out
    assert "vehicle:vehicle square" in printed and "entered at" in printed and "V never increases" in printed
    for name in ("result.npz", "summary.txt", "positions.png", "paths_xz.png", "lyapunov.png"):
        assert (out / name).stat().st_size > 0, name
    result = SimulationResult.load(out / "result.npz")
    assert result.t[-1] == pytest.approx(20.0) and result.q.shape == (result.t.size, 9)


def test_cli_runs_on_the_engine_asked_for(tmp_path, capsys):
    for engine in ("python", "native"):
        out = tmp_path / engine
        assert (
            main(["run", "paper_square", "--out", str(out), "--duration", "2", "--no-figures", "--engine", engine]) == 0
        )
        assert f"{engine} engine" in capsys.readouterr().out
        assert SimulationResult.load(out / "result.npz").info.engine == engine


def test_cli_reports_errors_without_a_traceback(tmp_path, capsys):
    assert main(["run", str(tmp_path / "missing.toml")]) == 2
    assert "ModelFileNotFoundError" in capsys.readouterr().err


def test_cli_info(capsys):
    assert main(["info"]) == 0
    assert "odin_arm" in capsys.readouterr().out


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
