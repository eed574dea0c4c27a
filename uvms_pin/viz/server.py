"""The meshcat server of a live view: a process of its own, on loopback, that dies with its owner.

meshcat's own ``Visualizer()`` starts ``meshcat.servers.zmqserver`` in a new
session. That server's web side (port 7000 or the next free one) listens on
every interface, IPv4 and IPv6, whatever URL it prints. It outlives its
owner when the owner is killed (SIGKILL, or SIGHUP from a closed terminal),
since its only clean-up is an ``atexit`` hook. :func:`start` runs the same
bridge (meshcat's ``ZMQWebSocketBridge``) through this module instead:

* the web server listens on ``host``, loopback (``127.0.0.1``) by default.
  Another address (``"0.0.0.0"``: every interface) lets every machine that
  can reach this one watch the scene (the robot's meshes, the run),
  without a password. The command channel (ZeroMQ, port 6000 or the next
  free one) always stays on loopback;
* the server checks its parent every :data:`PARENT_POLL` seconds, and stops
  when the parent is gone (the server is then re-parented: its parent id
  changes), however the parent died.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

__all__ = ["LOOPBACK", "PARENT_POLL", "start"]

#: The default address of the web viewer: this machine only.
LOOPBACK = "127.0.0.1"
#: Seconds between the server's checks that its owner is alive.
PARENT_POLL = 0.5
#: Seconds the owner waits for the server to say where it listens.
_START_TIMEOUT = 60.0


def start(host: str = LOOPBACK) -> tuple[subprocess.Popen, str]:
    """Start a meshcat server owned by this process: ``(process, zmq_url)`` (module docstring).

    Raises:
        RuntimeError: the server stopped before it said where it listens (its error output is in the message).
    """
    command = [sys.executable, "-u", "-m", __name__, "--host", host, "--parent", str(os.getpid())]
    # its error output goes to a file, not a pipe nobody reads (the bridge logs each browser that connects)
    with tempfile.TemporaryFile() as errors:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=errors, start_new_session=True)
        line = b""
        while not line.startswith(b"zmq_url="):
            line = process.stdout.readline()
            if not line and process.poll() is not None:
                errors.seek(0)
                said = errors.read().decode(errors="replace").strip().splitlines()
                last = said[-1] if said else f"exit status {process.returncode}"
                raise RuntimeError(f"the meshcat server stopped at its start ({last})")
    return process, line.decode().strip().removeprefix("zmq_url=")


def _serve(host: str, parent: int):
    """Run the bridge, its web side on ``host``, until the process ``parent`` is gone."""
    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class Bridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **options: listen(port, address=host, **options)
            return app

    bridge = Bridge(host=LOOPBACK)  # the ZeroMQ commands on loopback; the web side on ``host``
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)

    def check_parent():
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(check_parent, PARENT_POLL * 1000).start()
    check_parent()  # the parent may be gone already
    bridge.run()


def main(argv=None):
    parser = argparse.ArgumentParser(description="A meshcat server that stops when its parent process is gone")
    parser.add_argument("--host", default=LOOPBACK, help="the address the web viewer listens on")
    parser.add_argument("--parent", type=int, required=True, help="the owner's process id")
    args = parser.parse_args(argv)
    _serve(args.host, args.parent)


if __name__ == "__main__":
    main()
