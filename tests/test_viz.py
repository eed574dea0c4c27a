"""The meshcat view, and its replay page rendered in a real headless browser."""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO

import uvms_pin
from uvms_pin import errors
from uvms_pin.regions import Drawable
from uvms_pin.scenario import load_scenario
from uvms_pin.viz import NED_TO_MESHCAT, Viewer, export_html, scene
from uvms_pin.viz.browser import find_chromium, screenshot
from uvms_pin.viz.server import PARENT_POLL
from uvms_pin.viz.shapes import arrow_transform, region_objects

meshcat = pytest.importorskip("meshcat")
psutil = pytest.importorskip("psutil")
Image = pytest.importorskip("PIL.Image")

#: ODIN's hull colour in the URDF, rgba (0.95, 0.75, 0.10): pixels near it are the vehicle
#: (lighting darkens and brightens it, hence the loose box around it).
HULL = np.array([242, 191, 26])


def hull_pixels(png) -> np.ndarray:
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    return (rgb[..., 0] > 150) & (rgb[..., 1] > 100) & (rgb[..., 2] < 90) & (rgb[..., 0] - rgb[..., 2] > 120)


def test_ned_meets_meshcat_at_one_rotation():
    # north stays ahead, depth points down on screen (meshcat is z-up), and it is a rotation
    R = NED_TO_MESHCAT[:3, :3]
    np.testing.assert_array_equal(R @ [1, 0, 0], [1, 0, 0])
    np.testing.assert_array_equal(R @ [0, 0, 1], [0, 0, -1])
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_planar_regions_are_flat_in_their_plane():
    circle = Drawable("sphere", (0, 2), np.array([5.5, 5.3]), np.array([0.1]))
    [(geometry, _, transform)] = region_objects(circle, np.zeros(3), 4.0)
    assert type(geometry).__name__ == "Cylinder"  # a disc, its axis along y (east): the x-z plane
    np.testing.assert_allclose(transform[:3, 3], [5.5, 0.0, 5.3])
    attitude = Drawable("box", (3, 4), np.zeros(2), np.array([0.1, 0.1]))
    assert region_objects(attitude, np.zeros(3), 4.0) == []


def test_arrow_points_along_the_force():
    T, length = arrow_transform(np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.0, -2.0]))
    np.testing.assert_allclose(T[:3, 1], [0, 0, -1])  # the arrow's y axis
    assert length == pytest.approx(2.0) and np.allclose(T[:3, :3].T @ T[:3, :3], np.eye(3))


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    scenario = load_scenario("paper_square")
    result = scenario.run(duration=40.0, progress=False)
    page = tmp_path_factory.mktemp("replay") / "replay.html"
    export_html(result, page, speed=8.0)  # a 5 s replay
    return page


def test_replay_page_is_standalone(replay):
    """The viewer's code and the scene are inlined: no script, style or socket from elsewhere."""
    html = replay.read_text()
    assert "MeshCat" in html and "<script>" in html
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", html)
    assert "viewer.handle_command_bytearray" in html  # the scene's commands are embedded
    assert "viewer.connect(" not in html  # and no socket to a server is opened


def browser():
    found = find_chromium()
    if found is None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("chromium is missing on CI: .ci/run installs Debian's chromium")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    return found


def test_replay_renders_in_a_headless_browser(replay, tmp_path):
    chromium = browser()
    with contextlib.redirect_stdout(io.StringIO()):
        empty = meshcat.Visualizer()
    try:
        empty_page = tmp_path / "empty.html"
        empty_page.write_text(empty.static_html())
    finally:
        empty.window.server_proc.kill()
        empty.window.server_proc.wait()
    background = hull_pixels(screenshot(empty_page, tmp_path / "empty.png", 500, browser=chromium))
    first = screenshot(replay, tmp_path / "first.png", 300, browser=chromium)
    later = screenshot(replay, tmp_path / "later.png", 4000, browser=chromium)
    vehicle_first, vehicle_later = hull_pixels(first), hull_pixels(later)
    # the scene drew: the vehicle's pixels are there, and the empty scene has none of them
    assert background.sum() == 0
    assert vehicle_first.sum() > 200 and vehicle_later.sum() > 200
    # and the animation moved it
    centre = [np.argwhere(mask).mean(axis=0) for mask in (vehicle_first, vehicle_later)]
    assert np.linalg.norm(centre[1] - centre[0]) > 20  # pixels
    a, b = (np.asarray(Image.open(p).convert("RGB")).astype(int) for p in (first, later))
    assert (np.abs(a - b).sum(axis=2) > 30).sum() > 500


def test_live_view_serves_the_run_on_localhost(capsys):
    from uvms_pin.viz import view

    scenario = load_scenario("paper_circle")
    result = scenario.run(duration=5.0, progress=False)
    shown = view(result, speed=5.0)
    server = shown.server
    try:
        url = shown.meshcat.url()
        assert url.startswith("http://127.0.0.1:") and url in capsys.readouterr().out
    finally:
        shown.close()
    assert server.poll() is not None and shown.server is None  # the server is stopped


def test_package_meshes_of_an_assembled_arm_are_drawn(tmp_path):
    """The Bravo 7's visuals are package:// meshes from example-robot-data: all found, all exported."""
    import xml.etree.ElementTree as ET

    from uvms_pin.viz import Viewer

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the assembly's collision-default report
        scenario = load_scenario("workclass_bravo")
    robot = scenario.robot
    with contextlib.redirect_stdout(io.StringIO()):
        shown = Viewer(robot)
    try:
        geometries = shown.visualizer.visual_model.geometryObjects
        meshes = [g.meshPath for g in geometries if g.meshPath.endswith(".stl")]
    finally:
        shown.close()
    assert len(geometries) == len(ET.fromstring(robot.urdf).findall(".//visual"))
    assert len(meshes) == 8 and all(os.path.isfile(path) for path in meshes)
    result = scenario.run(duration=1.0, progress=False)
    with contextlib.redirect_stdout(io.StringIO()):
        page = export_html(result, tmp_path / "bravo.html")
    # meshcat ships each mesh file's bytes in the scene, so the page holds at least all of them
    assert page.stat().st_size > sum(os.path.getsize(path) for path in meshes)


WORKCLASS_RUN = """
[scenario]
name = "hold"
description = "the work-class ROV holds a sphere"
duration = 2.0

[model]
vehicle = "workclass_rov"

[initial]
eta = [0.0, 0.0, 10.0, 0.0, 0.0, 0.0]

[controller]
damping = [2000.0, 1.0]

[[vehicle]]
type = "sphere"
name = "station"
axes = ["x", "y", "z"]
center = [0.5, 0.0, 10.0]
radius = 0.2
gain = 200.0

[simulation]
sample_rate = 5.0
"""


def test_view_needs_only_the_result(tmp_path):
    """`uvms-pin view RESULT.npz` after the scenario file is gone: the robot and regions come from the result."""
    import signal
    import subprocess
    import sys

    from uvms_pin.cli import main
    from uvms_pin.simulation import SimulationResult

    scenario = tmp_path / "hold.toml"
    scenario.write_text(WORKCLASS_RUN)
    assert main(["run", str(scenario), "--out", str(tmp_path / "out"), "--no-figures"]) == 0
    scenario.unlink()
    result = SimulationResult.load(tmp_path / "out" / "result.npz")
    assert result.robot().name == "workclass_rov"  # never the bundled ODIN
    assert [r.key for r in result.regions] == ["vehicle:station"]
    view = subprocess.Popen(
        [sys.executable, "-m", "uvms_pin.cli", "view", str(tmp_path / "out" / "result.npz")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = view.stdout.readline()
        assert line.startswith("meshcat viewer: http://127.0.0.1:"), line + view.stderr.read()
    finally:
        view.send_signal(signal.SIGINT)
        view.wait(timeout=60)
    assert view.returncode == 0


def test_a_result_draws_its_own_robot_and_regions(tmp_path):
    from uvms_pin.viz import scene

    scenario = load_scenario("paper_circle")
    result = scenario.run(duration=2.0, progress=False)
    shown = scene(result)
    try:
        assert shown.robot.name == "odin_arm" and shown.robot.nq == result.q.shape[1]
    finally:
        shown.close()


# -- views of a result (and arrows="no") ----------------------------------------------------
@pytest.fixture(scope="module")
def result(odin):
    q0 = odin.configuration([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], [0.0, 0.0])
    return uvms_pin.simulate(odin, None, q0, np.zeros(odin.nv), 0.1, progress=False)


VIEW_CASES = {
    "robot_a_model_name": (
        lambda res, path: export_html(res, path, robot="odin_arm"),
        errors.ResultError,
        r"export_html: robot = 'odin_arm': must be a uvms_pin Robot",
    ),
    "result_a_dict": (
        lambda res, path: export_html({"t": [0]}, path),
        errors.ResultError,
        r"export_html: result = 'dict': must be a SimulationResult",
    ),
    "scene_viewer_a_string": (
        lambda res, path: scene(res, viewer="x"),
        errors.UsageError,
        r"viz\.scene: viewer = 'str': must be a meshcat\.Visualizer",
    ),
    "arrows_a_string": (
        lambda res, path: export_html(res, path, arrows="no"),
        errors.UsageError,
        r"viz\.scene: arrows = 'no': must be true or false",
    ),
}


@pytest.mark.parametrize("call,error,field", VIEW_CASES.values(), ids=VIEW_CASES.keys())
def test_bad_view_argument(result, tmp_path, call, error, field):
    with pytest.raises(error, match=field):
        call(result, tmp_path / "replay.html")
    assert not (tmp_path / "replay.html").exists()


# -- the meshcat server's exposure -------------------------------------------------------------------
# Nothing exposed, nothing left running: the server of a view listens on loopback unless told
# otherwise, dies with its owner however the owner dies, and is not left behind by a view that fails.


#: How long a server may take to notice that its owner is gone: its poll period, plus the
#: seconds a loaded, shared machine (2 cores, ~7 sessions) may take to schedule it.
GONE_WITHIN = PARENT_POLL + 10.0


def _listening(pid: int) -> list[tuple[str, int]]:
    return sorted(
        (c.laddr.ip, c.laddr.port) for c in psutil.Process(pid).net_connections(kind="inet") if c.status == "LISTEN"
    )


def _gone(pid: int, within: float) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize(("host", "web"), [("127.0.0.1", "127.0.0.1"), ("0.0.0.0", "0.0.0.0")])
def test_the_server_listens_on_loopback_unless_told_otherwise(odin, host, web):
    """Two sockets: ZeroMQ's commands always on loopback, the web viewer on ``host``; no IPv6 wildcard."""
    shown = Viewer(odin, host=host)
    try:
        listening = _listening(shown.server.pid)
        zmq_port = int(shown.meshcat.window.zmq_url.rsplit(":", 1)[1])
        web_port = int(shown.meshcat.url().split(":")[2].split("/")[0])
        assert sorted(listening) == sorted([("127.0.0.1", zmq_port), (web, web_port)]), listening
        assert shown.meshcat.url().startswith("http://127.0.0.1:")
    finally:
        server = shown.server
        shown.close()
    assert server.poll() is not None


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGHUP])
def test_the_server_dies_with_its_owner(how):
    """An owner killed with SIGKILL (no clean-up at all), or hung up (a closed terminal), takes its server along."""
    owner = subprocess.Popen(
        [
            sys.executable,
            "-c",
            (
                "import time, uvms_pin; from uvms_pin.viz import Viewer; shown = Viewer(uvms_pin.load()); "
                "print(f'server {shown.server.pid}', flush=True); time.sleep(120)"
            ),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        line = ""
        while not line.startswith("server "):  # meshcat prints its URL first
            line = owner.stdout.readline()
            assert line, "the owner ended before it said its server's pid"
        server = int(line.split()[1])
        assert psutil.Process(server).status() != psutil.STATUS_ZOMBIE
        owner.send_signal(how)
        owner.wait(timeout=30)
        assert _gone(server, GONE_WITHIN), f"the meshcat server {server} outlived its owner"
    finally:
        owner.kill()
        owner.wait()


def _new_children(before: set[int]) -> list:
    return [
        child
        for child in psutil.Process().children()
        if child.pid not in before and child.is_running() and child.status() != psutil.STATUS_ZOMBIE
    ]


def test_a_viewer_that_fails_leaves_no_server(odin, monkeypatch):
    """A viewer that fails once its server runs (here, drawing the robot) stops that server: three
    failed attempts in one long-lived process leave none."""
    from pinocchio.visualize import MeshcatVisualizer

    before = {child.pid for child in psutil.Process().children()}

    def broken(self, *args, **kwargs):
        raise RuntimeError("the browser's scene could not be loaded")

    monkeypatch.setattr(MeshcatVisualizer, "loadViewerModel", broken)
    for _ in range(3):
        with pytest.raises(RuntimeError, match="could not be loaded"):
            Viewer(odin)
    assert _new_children(before) == []


BAD_MESH = '<visual><geometry><mesh filename="{}"/></geometry></visual>'


@pytest.mark.parametrize("content", [None, b"solid nothing but garbage"])
def test_a_mesh_the_view_cannot_read_is_a_typed_error_before_any_server_or_run(tmp_path, content, capsys):
    """A missing or unreadable mesh: DescriptionError naming the robot's file and the mesh, before a server
    starts (view, export_html) and before a run (uvms-pin run --html), not assimp's raw ValueError."""
    from conftest import ODIN_URDF, scenario_variant

    from uvms_pin import load
    from uvms_pin.cli import EXIT_ERROR, main
    from uvms_pin.errors import DescriptionError

    mesh = tmp_path / "hull.stl"
    if content is not None:
        mesh.write_bytes(content)
    urdf = tmp_path / "odin.urdf"
    urdf.write_text(ODIN_URDF.read_text().replace("<visual>", BAD_MESH.format(mesh) + "<visual>", 1))
    robot = load(urdf)
    before = {child.pid for child in psutil.Process().children()}
    with pytest.raises(
        DescriptionError, match=r"has a mesh that the 3-D view cannot read \(Could not load resource"
    ) as e:
        Viewer(robot)
    assert str(e.value).startswith(f"{urdf}: <visual><mesh> = '{mesh}'") and "\n" not in str(e.value)
    assert _new_children(before) == []
    scenario = scenario_variant(tmp_path, 'vehicle = "odin_arm"', f'vehicle = "{urdf}"')
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--html", str(tmp_path / "page.html")]) == EXIT_ERROR
    said = capsys.readouterr()
    assert "DescriptionError" in said.err and "hull.stl" in said.err and not out.exists()  # no run was made


def _stopped_view(tmp_path, how):
    """Run ``uvms-pin view`` on a short result, stop it with the signal ``how`` once it has said where it
    serves; ``(its first line, its exit code, the servers it started, the ones still alive after 10 s)``.
    Never leaves a server behind, whatever the test then finds."""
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
    finally:
        view.send_signal(how)
        _, errors_written = view.communicate(timeout=60)
    _, alive = psutil.wait_procs(servers, timeout=10)
    for server in alive:
        server.kill()
    return line + errors_written, view.returncode, servers, alive


def test_the_viewer_stops_its_server_on_sigterm(tmp_path):
    pytest.importorskip("meshcat")
    line, code, servers, alive = _stopped_view(tmp_path, signal.SIGTERM)
    assert line.startswith("meshcat viewer: http://127.0.0.1:") and "Ctrl-C (or SIGTERM) stops it" in line, line
    assert servers  # meshcat's server, a process of its own
    assert code == 0
    assert not alive  # the server went with the view: the next view does not need another port


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="no SIGHUP on this system")
def test_the_viewer_stops_its_server_on_sighup(tmp_path):
    """Closing the terminal (SIGHUP) stops view and its meshcat server, as SIGTERM does."""
    pytest.importorskip("meshcat")
    line, code, servers, alive = _stopped_view(tmp_path, signal.SIGHUP)
    assert line.startswith("meshcat viewer: http://127.0.0.1:") and "SIGHUP" in line, line
    assert servers
    assert code == 0  # stopped as by Ctrl-C, not killed by the signal
    assert not alive


def test_the_view_refuses_a_bad_speed_before_starting_a_server():
    from uvms_pin.viz import view

    pytest.importorskip("meshcat")
    result = load_scenario("paper_circle").run(duration=0.5, progress=False)
    with pytest.raises(errors.UsageError, match="view: speed = -1.0: must be > 0"):
        view(result, speed=-1.0)


def test_export_html_checks_its_path_first(tmp_path):
    from uvms_pin.viz import export_html

    result = load_scenario("paper_circle").run(duration=0.5, progress=False)
    with pytest.raises(errors.UsageError, match=r"export_html: path = .*: is in .*missing.*, which is not a directory"):
        export_html(result, Path(tmp_path) / "missing" / "replay.html")
