"""Nothing exposed, nothing left running (issue 22, item 5): the meshcat server of a view listens on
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


def test_a_viewer_that_fails_leaves_no_server(odin, monkeypatch):
    """A viewer whose robot cannot be drawn (here, geometry that fails to build) stops the server it started."""
    import pinocchio as pin

    before = {child.pid for child in psutil.Process().children()}

    def broken(*args, **kwargs):
        raise ValueError("assimp: cannot read the mesh")

    monkeypatch.setattr(pin, "buildGeomFromUrdfString", broken)
    for _ in range(3):  # one server per attempt, before
        with pytest.raises(ValueError, match="assimp"):
            Viewer(odin)
    left = [child for child in psutil.Process().children() if child.pid not in before and child.is_running()]
    assert all(child.status() == psutil.STATUS_ZOMBIE for child in left), left
