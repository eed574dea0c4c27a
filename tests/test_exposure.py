"""Nothing exposed, nothing left running: the meshcat server of a view listens on
loopback unless told otherwise, dies with its owner however the owner dies, and is not left behind
by a view that fails.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("meshcat")
psutil = pytest.importorskip("psutil")

from uvms_pin.viz import Viewer
from uvms_pin.viz.server import PARENT_POLL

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
