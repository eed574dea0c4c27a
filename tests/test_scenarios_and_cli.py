"""Scenario files (and their errors) and the command line, end to end."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario_variant as variant

from uvms_pin import errors
from uvms_pin.cli import main
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import SimulationResult


def test_bundled_scenarios_load():
    for name in ("paper_square", "paper_circle", "paper_repulsive", "odin_3d"):
        scenario = load_scenario(name)
        assert scenario.duration > 0 and scenario.controller.vehicle_regions.regions


def test_scenario_holds_the_papers_numbers():
    scenario = load_scenario("paper_repulsive")
    c = scenario.controller
    gains = {o.name: o.gain for o in c.vehicle_regions.objectives + c.end_effector_regions.objectives}
    assert gains["obstacle"] == gains["keep-out zone"] == 500.0  # K_pr
    assert gains["vehicle square.x"] == 0.7 and gains["end-effector square.z"] == 0.007
    np.testing.assert_array_equal(c.damping, [28.0] * 6 + [0.001] * 2)
    np.testing.assert_allclose(scenario.robot.eta(scenario.q0)[[0, 2]], [0.5, 0.5])


@pytest.mark.parametrize(
    "old,new,message",
    [
        ("sample_rate = 10.0", "sample_rates = 10.0", r"bad.toml: simulation.sample_rates = 10.0: is not a key here"),
        ("[simulation]", "[simulations]", r"bad.toml: simulations = .*is not a key here"),
        (
            "half_widths = [0.1, 0.1]\ngain = 2.5",
            'half_widths = [0.1, 0.1]\ngain = 2.5\ncolour = "red"',
            r"vehicle\[0\].colour = 'red': is not a key here",
        ),
        (
            "center = [5.5, 5.3]",
            "center = [5.5, 5.3, 1.0]",
            r"bad.toml: vehicle\[0\].center = \[5.5, 5.3, 1.0\]: has 3 values, expected 2",
        ),
        ("gain = 2.5", "gain = -2.5", r"bad.toml: vehicle\[0\].gain = -2.5: must be a positive number"),
        ('axes = ["x", "z"]', 'axes = ["x", "depth"]', r"bad.toml: vehicle\[0\].axes = 'depth': is not an axis"),
        ('type = "box"', 'type = "cube"', r"bad.toml: vehicle\[0\].type = 'cube': must be one of box, sphere"),
        (
            "damping = [35.0, 0.1]",
            "damping = [35.0, 0.0]",
            r"bad.toml: controller.damping\[6\] = 0.0: must be a positive number",
        ),
        (
            "eta = [0.5, 0.0, 0.5, 0.0, 0.0, 0.0]",
            "eta = [0.5, 0.5]",
            r"bad.toml: initial.eta = \[0.5, 0.5\]: has 2 values, expected 6",
        ),
        (
            "eta = [0.5, 0.0, 0.5, 0.0, 0.0, 0.0]",
            "eta = [0.5, 0.0, nan, 0.0, 0.0, 0.0]",
            r"bad.toml: initial.eta = \[0.5, 0.0, nan, .*: has a NaN or infinite entry",
        ),
        ("duration = 600.0", "duration = -1.0", r"bad.toml: scenario.duration = -1.0: must be > 0"),
        (
            "gravity_compensation = true",
            "gravity_compensation = 1",
            r"controller.gravity_compensation = 1: must be true or false",
        ),
        ("[initial]", "[initial", r"bad.toml: file: is not valid TOML"),
    ],
)
def test_malformed_scenarios(tmp_path, old, new, message):
    with pytest.raises(errors.ScenarioError, match=message):
        load_scenario(variant(tmp_path, old, new))


def test_unreachable_scenario(tmp_path):
    path = variant(tmp_path, "center = [6.0, 6.0]", "center = [9.0, 6.0]")
    with pytest.raises(
        errors.ScenarioError, match=r"bad.toml: controller.regions = .*no configuration puts the vehicle"
    ):
        load_scenario(path)


def test_missing_scenario_file(tmp_path):
    with pytest.raises(errors.ModelFileNotFoundError, match="nowhere.toml"):
        load_scenario(tmp_path / "nowhere.toml")


def test_cli_runs_a_scenario_end_to_end(tmp_path, capsys):
    out = tmp_path / "square"
    assert main(["run", "paper_square", "--out", str(out), "--duration", "20"]) == 0
    printed = capsys.readouterr().out
    assert "vehicle:vehicle square" in printed and "entered at" in printed and "V never increases" in printed
    for name in ("result.npz", "summary.txt", "positions.png", "paths_xz.png", "lyapunov.png"):
        assert (out / name).stat().st_size > 0, name
    result = SimulationResult.load(out / "result.npz")
    assert result.t[-1] == pytest.approx(20.0) and result.q.shape == (result.t.size, 9)


def test_cli_reports_errors_without_a_traceback(tmp_path, capsys):
    assert main(["run", str(tmp_path / "missing.toml")]) == 2
    assert "ModelFileNotFoundError" in capsys.readouterr().err


def test_cli_info(capsys):
    assert main(["info"]) == 0
    assert "odin_arm" in capsys.readouterr().out
