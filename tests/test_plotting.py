"""Figures of a result (uvms_pin.plotting): they draw what the run has, as it is (regions in their plane, log
distances, thrusters, a zoom, V); a one-sample result still draws; bad arguments are refused."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import _array_bytes, _npy, _rewritten, refused

pytest.importorskip("matplotlib")
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Circle

import uvms_pin
from uvms_pin import errors
from uvms_pin.cli import main
from uvms_pin.errors import UsageError
from uvms_pin.plotting import (
    FIGURES,
    plot_approach,
    plot_distances,
    plot_lyapunov,
    plot_paths,
    plot_positions,
    plot_thrusters,
    save_figures,
)
from uvms_pin.scenario import load_scenario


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
    with refused(error, field):
        getattr(plotting, f"plot_{name}")(*arguments)


@pytest.fixture(scope="module")
def spatial():
    """odin_3d: a vehicle sphere of r = 1 m on x, y and z."""
    return load_scenario("odin_3d").run(duration=3.0, progress=False)


@pytest.fixture(scope="module")
def thrusters():
    return load_scenario("paper_square_thrusters").run(duration=2.0, progress=False)


class Hover:
    """A home-made controller: it holds the robot against gravity and buoyancy, and records nothing."""

    def torque(self, terms):
        return terms.g


@pytest.fixture(scope="module")
def custom():
    robot = uvms_pin.load("odin_arm")
    return uvms_pin.simulate(robot, Hover(), robot.neutral_configuration, None, 2.0, progress=False)


def _sphere(result):
    record = next(r for r in result.regions if r.drawables[0].kind == "sphere" and len(r.drawables[0].indices) == 3)
    return record.drawables[0]


def test_a_sphere_region_is_a_circle_in_the_plane_and_no_bound_on_an_axis(spatial):
    sphere = _sphere(spatial)
    figure = plot_paths(spatial, plane=("x", "z"))
    circles = [p for p in figure.axes[0].patches if isinstance(p, Circle)]
    centre = (sphere.center[0], sphere.center[2])
    assert any(np.allclose(c.center, centre) and c.radius == pytest.approx(sphere.size[0]) for c in circles)
    plt.close(figure)
    figure = plot_positions(spatial)
    for ax in figure.axes:  # only the position curve: no dashed line at c +- r on x, y or z
        assert len(ax.get_lines()) == 1, [line.get_ydata() for line in ax.get_lines()]
        assert "bounds" not in ax.get_title()
    plt.close(figure)


def test_a_box_still_draws_its_sides_on_the_positions():
    result = load_scenario("paper_square").run(duration=1.0, progress=False)
    figure = plot_positions(result)
    sides = [line.get_ydata()[0] for line in figure.axes[0].get_lines()[1:]]
    assert sides == pytest.approx([5.4, 5.6])  # the vehicle square's x sides, 5.5 +- 0.1
    assert "box bounds dashed" in figure.axes[0].get_title()
    plt.close(figure)


def test_a_custom_controllers_run_writes_no_region_or_lyapunov_figure(custom, tmp_path):
    written = {path.name for path in save_figures(custom, tmp_path)}
    assert written == {"positions.png", "paths_xz.png", "approach.png"}
    assert not any((tmp_path / name).exists() for name in ("lyapunov.png", "distances.png", "thrusters.png"))
    with pytest.raises(UsageError, match="no Lyapunov function"):
        plot_lyapunov(custom)
    with pytest.raises(UsageError, match="no regions"):
        plot_distances(custom)
    figure = plot_positions(custom)
    assert all("region" not in ax.get_title() and "bounds" not in ax.get_title() for ax in figure.axes)
    plt.close(figure)


def test_distances_on_a_log_scale_one_curve_per_region(spatial):
    figure = plot_distances(spatial)
    ax = figure.axes[0]
    assert ax.get_yscale() == "log"
    curves = [line for line in ax.get_lines() if len(line.get_xdata()) == len(spatial.t)]
    assert len(curves) == len(spatial.regions)
    assert {text.get_text().split(" (")[0] for text in ax.get_legend().get_texts()} == {r.key for r in spatial.regions}
    plt.close(figure)


def test_thrust_per_thruster_with_a_legend_and_the_saturation(thrusters):
    figure = plot_thrusters(thrusters)
    top, bottom = figure.axes
    names = thrusters.metadata["actuation"]["thrusters"]
    assert [text.get_text() for text in top.get_legend().get_texts()] == names
    for k, line in enumerate(top.get_lines()[: len(names)]):
        np.testing.assert_array_equal(line.get_ydata(), thrusters.actuators["thrusts"][:, k])
    assert bottom.get_ylabel() == "saturated" and bottom.collections
    plt.close(figure)
    with pytest.raises(UsageError, match="no thrusters"):
        plot_thrusters(load_scenario("paper_square").run(duration=0.5, progress=False))


def test_final_approach_zooms_on_each_point_with_its_region_in_view(spatial):
    full, zoomed = plot_paths(spatial), plot_approach(spatial)
    width = np.ptp(full.axes[0].get_xlim())
    for ax, series, point in zip(zoomed.axes, (spatial.eta, spatial.p_e), ("vehicle", "end_effector")):
        (x0, x1), (z0, z1) = ax.get_xlim(), ax.get_ylim()
        x, z = series[-1, [0, 2]]
        assert x0 < x < x1 and z1 < z < z0  # z downwards (NED)
        assert x1 - x0 < width  # a zoom
        gap = min(r.distance[-1] for r in spatial.regions if r.point == point and not r.repulsive)
        assert min(x1 - x0, z0 - z1) >= 2 * gap  # the nearest region's boundary within reach of the frame
    assert "final approach" in zoomed.get_suptitle()
    plt.close(full)
    plt.close(zoomed)


def test_lyapunov_rate_on_a_log_scale_with_a_rise_marked(spatial):
    figure = plot_lyapunov(spatial)
    top, bottom = figure.axes
    assert top.get_yscale() == "log" and bottom.get_yscale() == "log"  # no symlog band to read as an event
    assert not any("V rose" in t.get_text() for t in bottom.get_legend().get_texts())
    plt.close(figure)
    risen = spatial.V.copy()
    risen[len(risen) // 2] = 2 * risen[0]  # V at one sample above its start: the rate before it is > 0
    spatial_risen = type(spatial)(**{**spatial.__dict__, "V": risen})
    figure = plot_lyapunov(spatial_risen)
    assert any("V rose" in t.get_text() for t in figure.axes[1].get_legend().get_texts())
    plt.close(figure)


def test_stale_figures_are_removed(thrusters, custom, tmp_path):
    assert "thrusters.png" in {p.name for p in save_figures(thrusters, tmp_path)}
    save_figures(custom, tmp_path)
    assert not (tmp_path / "thrusters.png").exists() and not (tmp_path / "lyapunov.png").exists()
    # the command line: a run into a folder with an older run's figures leaves only its own
    out = tmp_path / "run"
    out.mkdir()
    for name in FIGURES:
        (out / name).write_bytes(b"an older run's figure")
    assert main(["run", "paper_circle", "--duration", "1", "--out", str(out)]) == 0
    left = {path.name for path in out.iterdir() if path.suffix == ".png"}
    assert "thrusters.png" not in left and all((out / name).read_bytes()[:4] == b"\x89PNG" for name in left)
