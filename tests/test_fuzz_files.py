"""Bad input in files and at the command line, second round: scenarios, sweep specs, result files, figures.

The cases an adversarial probe found after tests/test_fuzz.py (each asserts the error's class and
that its message names the field), and the valid edge cases next to them that must keep working.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from conftest import SQUARE_SCENARIO, scenario_variant
from test_fuzz import _array_bytes, _info_of, _npy, _rewritten

import uvms_pin
from uvms_pin import errors
from uvms_pin.cli import main
from uvms_pin.scenario import load_scenario
from uvms_pin.study import read_spec, sweep
from uvms_pin.study.spec import MAX_RUNS

SQUARE = SQUARE_SCENARIO.read_text()


# -- scenarios -----------------------------------------------------------------------------------
SCENARIO_FILES = {
    "a_region_type_that_is_a_list": ('type = "box"', 'type = ["box"]', "vehicle[0].type = ['box']: must be one of"),
    "a_region_type_that_is_a_table": ('type = "box"', "type = {a = 1}", "vehicle[0].type = {'a': 1}: must be one of"),
    "a_region_without_its_centre": (
        "center = [5.5, 5.3]\n",
        "",
        "is missing center (a box region needs center, half_widths)",
    ),
    "intersection_parts_not_a_list": (
        "[[vehicle]]",
        '[[vehicle]]\ntype = "intersection"\nparts = 3\n\n[[vehicle]]',
        "vehicle[0].parts = 3: must be an array of region tables",
    ),
    "check_reachability_named_once": (
        "[controller]",
        "[controller]\ncheck_reachability = 1",
        "bad.toml: controller.check_reachability = 1: must be true or false",
    ),
    "rtol_of_one_or_more": ("[simulation]", "[simulation]\nrtol = 2.5", "simulation.rtol = 2.5: must be below 1"),
    "a_name_that_is_a_path": (
        'name = "paper_square"',
        'name = "../../etc/x"',
        "scenario.name = '../../etc/x': must be a plain name",
    ),
    "a_volume_scale_that_overflows": (
        'vehicle = "odin_arm"',
        'vehicle = "odin_arm"\nvolume_scale = 1e308',
        "model.volume_scale = 1e+308: leaves the model without finite dynamics",
    ),
}


@pytest.mark.parametrize("old,new,message", SCENARIO_FILES.values(), ids=SCENARIO_FILES.keys())
def test_bad_scenario_file(tmp_path, old, new, message):
    with pytest.raises(errors.ScenarioError) as caught:
        load_scenario(scenario_variant(tmp_path, old, new))
    assert message in str(caught.value)


def test_keys_that_place_an_arm_need_one(tmp_path):
    text = (
        "[scenario]\nduration = 1.0\n\n"
        '[model]\nvehicle = "workclass_rov"\nmount_xyz = "abc"\n\n'
        "[initial]\neta = [0, 0, 10, 0, 0, 0]\n\n[controller]\ndamping = [20.0, 0.1]\n"
    )
    path = tmp_path / "alone.toml"
    path.write_text(text)
    with pytest.raises(errors.ScenarioError, match=r"alone.toml: model.mount_xyz = 'abc': needs model.arm"):
        load_scenario(path)
    path.write_text(text.replace('mount_xyz = "abc"', "prefix = 3"))
    with pytest.raises(errors.ScenarioError, match=r"model.prefix = 3: needs model.arm"):
        load_scenario(path)


def test_a_scenario_and_a_spec_that_are_not_utf8(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(SQUARE.replace("Region control", "R\xe9gion control").encode("latin-1"))
    with pytest.raises(errors.ScenarioError, match=r"latin.toml: file: is not UTF-8 text"):
        load_scenario(path)
    spec = tmp_path / "spec.toml"
    spec.write_bytes(b"[sweep]\nscenario = 'paper_square' # \xe9\n")
    with pytest.raises(errors.StudyError, match=r"spec.toml: file: is not UTF-8 text"):
        read_spec(spec)


def test_a_valid_scale_and_name_still_load():
    scenario = load_scenario("paper_square", {"model.volume_scale": 1.3, "scenario.name": "square_heavier"})
    assert scenario.name == "square_heavier" and scenario.robot is not load_scenario("paper_square").robot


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


# -- result files ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    result = load_scenario("paper_circle").run(duration=1.0, progress=False)
    return result, result.save(tmp_path_factory.mktemp("result") / "result.npz")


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


RESULT_CASES = {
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


@pytest.mark.parametrize("change,field", RESULT_CASES.values(), ids=RESULT_CASES.keys())
def test_bad_result_file(saved, tmp_path, change, field):
    _, path = saved
    target = _rewritten(path, tmp_path / "damaged.npz", change)
    with pytest.raises(errors.ResultError) as caught:
        uvms_pin.SimulationResult.load(target)
    assert field in str(caught.value) and "damaged.npz" in str(caught.value)


def test_a_one_sample_result_makes_its_figures(saved, tmp_path):
    pytest.importorskip("matplotlib")
    from uvms_pin.plotting import save_figures

    _, path = saved
    first = lambda values: values[:1]
    members = ("t", "q", "eta", "p_e", "zeta", "tau", "V")
    target = _rewritten(
        path,
        tmp_path / "one.npz",
        lambda m: {
            k: (_array_bytes(first(np.load(_npy(v)))) if k.endswith(".npy") and (k[:-4] in members or ":" in k) else v)
            for k, v in m.items()
        },
    )
    one = uvms_pin.SimulationResult.load(target)
    assert one.t.size == 1
    assert all(path.is_file() for path in save_figures(one, tmp_path / "figures"))


# -- figures ----------------------------------------------------------------------------------------
FIGURE_CASES = {
    "a_plane_with_no_such_axis": (
        lambda result, tmp: ("paths", result, None, ("x", "q")),
        errors.UsageError,
        "plane = 'q'",
    ),
    "a_plane_of_one_axis": (
        lambda result, tmp: ("paths", result, None, ("x", "x")),
        errors.UsageError,
        "plane = ('x', 'x')",
    ),
    "a_missing_folder": (lambda result, tmp: ("positions", result, tmp / "no" / "a.png"), errors.UsageError, "path = "),
    "a_text_file": (
        lambda result, tmp: ("lyapunov", result, tmp / "a.txt"),
        errors.UsageError,
        "must end in a figure format",
    ),
    "not_a_result": (
        lambda result, tmp: ("positions", {"t": [0]}, None),
        errors.UsageError,
        "plot_positions: result = 'dict'",
    ),
}


@pytest.mark.parametrize("call,error,field", FIGURE_CASES.values(), ids=FIGURE_CASES.keys())
def test_bad_figure_argument(saved, tmp_path, call, error, field):
    pytest.importorskip("matplotlib")
    from uvms_pin import plotting

    name, *arguments = call(saved[0], tmp_path)
    with pytest.raises(error) as caught:
        getattr(plotting, f"plot_{name}")(*arguments)
    assert field in str(caught.value)


# -- the command line -----------------------------------------------------------------------------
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
