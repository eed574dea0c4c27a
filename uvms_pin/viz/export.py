"""Replay pages and live views of a simulation result."""

from __future__ import annotations

import contextlib
import io
import signal
import threading
import time
from pathlib import Path

import numpy as np

from ..errors import ResultError, UsageError
from ..validation import boolean, number, output_file
from ..waves import waves_in
from .server import LOOPBACK
from .viewer import Viewer, _meshcat

__all__ = ["REPLAY_SECONDS", "default_speed", "export_html", "motion_end", "scene", "view"]

#: Longest replay (s) of an exported page when no speed is given: shorter runs play at
#: real time, longer ones faster, so that their motion (up to 1.5 times the time the
#: system came to rest) fits in this.
REPLAY_SECONDS = 60.0


def scene(result, robot=None, viewer=None, arrows: bool = True, host: str = LOOPBACK) -> Viewer:
    """A :class:`Viewer` holding a run: robot, regions, paths, arrows, camera, and the sea's surface if it had waves.

    Args:
        result: a :class:`uvms_pin.result.SimulationResult`; its robot and
            regions come from the result itself.
        robot: the robot, to draw it from another description than the one
            the result holds (it must have the result's ``nq`` and put the end
            effector where the result recorded it).
        viewer: an existing ``meshcat.Visualizer``.
        arrows: draw the control force and the buoyancy arrows.
        host: without ``viewer``, the address the new server's web viewer
            listens on (:class:`~uvms_pin.viz.viewer.Viewer`; loopback by default).

    Raises:
        ResultError: ``result`` is not a result, or ``robot`` (or the one the
            result describes) is not a robot or does not fit the result.
        UsageError: ``viewer`` is not a ``meshcat.Visualizer``, or ``arrows`` not true or false.
    """
    _check_result(result, robot, "viz.scene")
    if viewer is not None and not isinstance(viewer, _meshcat().Visualizer):
        raise UsageError(
            "must be a meshcat.Visualizer, or None for a new one",
            source="viz.scene",
            field="viewer",
            value=type(viewer).__name__,
        )
    boolean(arrows, field="arrows", source="viz.scene", error=UsageError)
    robot = result.robot() if robot is None else robot
    result.check_robot(robot, "viz.scene")
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
        shown = Viewer(robot, viewer, host=host)
    try:
        middle = 0.5 * (result.eta[:, :3].min(axis=0) + result.eta[:, :3].max(axis=0))
        span = float(np.ptp(np.r_[result.eta[:, :3], result.p_e[:, :3]], axis=0).max())
        shown.draw_regions(result.regions, fill=middle, extent=max(2.0, span))
        shown.draw_paths(result)
        if arrows:
            shown.add_arrows(current=result.current is not None)
        waves = waves_in(result.metadata.get("current"))
        if waves:
            shown.draw_surface(waves, middle, waves[0].direction, extent=max(8.0, 2.0 * span), t=float(result.t[0]))
        shown.set_camera(middle, distance=max(3.0, 1.2 * span))
    except BaseException:
        shown.close()  # the server is a process of its own: never leave it behind
        raise
    return shown


def export_html(result, path, robot=None, speed: float | None = None, arrows: bool = True) -> Path:
    """Write a standalone HTML page that replays ``result`` (no server, no network).

    The page draws with WebGL. A headless browser takes a screenshot of it only
    with software rendering: chromium needs
    :data:`uvms_pin.viz.browser.CHROMIUM_FLAGS` (``--headless --no-sandbox
    --use-angle=swiftshader --enable-unsafe-swiftshader``, and flags that keep
    it off the network), which :func:`uvms_pin.viz.browser.screenshot` passes.

    Args:
        result: the run (it holds its robot and regions).
        path: the ``.html`` file to write.
        robot: as for :func:`scene`.
        speed: playback speed (times real time); by default real time, or
            faster for long runs (see :data:`REPLAY_SECONDS`).
        arrows: draw the control force and buoyancy arrows.

    Raises:
        UsageError: a ``path`` that cannot be written (checked first).
        ResultError: ``robot`` does not fit the result.
    """
    path = output_file(path, field="path", source="export_html")
    _check_result(result, robot, "export_html")
    speed = default_speed(result) if speed is None else _speed(speed, "export_html")
    shown = scene(result, robot, arrows=arrows)
    try:
        shown.animate(result, speed=speed, until=motion_end(result))
        html = shown.meshcat.static_html()
    finally:
        shown.close()
    path.write_text(html)
    return path


def _speed(speed, source: str) -> float:
    return number(speed, field="speed", source=source, error=UsageError, positive=True)


def _check_result(result, robot, source: str):
    """Refuse a ``result`` that is not a :class:`~uvms_pin.result.SimulationResult`, and a ``robot``
    that is neither None nor a :class:`~uvms_pin.robot.Robot` (a model name is not one: load it first).

    Raises:
        ResultError: naming ``result`` or ``robot``.
    """
    from ..result import SimulationResult
    from ..robot import Robot

    if not isinstance(result, SimulationResult):
        raise ResultError(
            "must be a SimulationResult (uvms_pin.simulate's, or SimulationResult.load's)",
            source=source,
            field="result",
            value=type(result).__name__,
        )
    if robot is not None and not isinstance(robot, Robot):
        raise ResultError(
            "must be a uvms_pin Robot (uvms_pin.load(name) gives one), or None for the result's own",
            source=source,
            field="robot",
            value=robot,
        )


def motion_end(result) -> float:
    """End of the part worth replaying: 1.5 times the time the system came to rest, or the end."""
    return min(result.t[-1], 1.5 * result.rest_time) if np.isfinite(result.rest_time) else result.t[-1]


def default_speed(result) -> float:
    """Real time, unless the run's motion would replay for longer than ``REPLAY_SECONDS``."""
    return max(1.0, (motion_end(result) - result.t[0]) / REPLAY_SECONDS)


def view(result, robot=None, speed: float = 1.0, block: bool = False, host: str = LOOPBACK) -> Viewer:
    """Play ``result`` in a live meshcat viewer; print its URL.

    The viewer's server (:mod:`.server`) listens on ``host``: loopback by
    default, this machine only; ``"0.0.0.0"`` lets every machine that can
    reach this one watch the scene, without a password. It is a process of
    its own, and it stops when this process ends, however it ends.
    With ``block``, wait until stopped, by Ctrl-C (SIGINT), SIGTERM or SIGHUP
    (the terminal closed) alike, then stop the server.

    Raises:
        UsageError: a ``speed`` that is not > 0.
        ResultError: ``robot`` does not fit the result.
    """
    speed = _speed(speed, "view")
    if not block:
        shown = _playing(result, robot, speed, host)
        print(f"meshcat viewer: {shown.meshcat.url()}  (playing at {speed:g}x real time)", flush=True)
        return shown
    with _terminate_as_interrupt():
        shown = _playing(result, robot, speed, host)
        try:
            print(
                f"meshcat viewer: {shown.meshcat.url()}  (playing at {speed:g}x real time; "
                "Ctrl-C (or SIGTERM) stops it; so does SIGHUP)",
                flush=True,
            )
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        finally:
            shown.close()
    return shown


def _playing(result, robot, speed: float, host: str) -> Viewer:
    """A scene of ``result`` with its animation loaded; its server stopped if that fails."""
    shown = scene(result, robot, host=host)
    try:
        shown.animate(result, speed=speed, until=motion_end(result))
    except BaseException:
        shown.close()
        raise
    return shown


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM and SIGHUP (a closed terminal) raise KeyboardInterrupt inside the block (in the main
    thread), as Ctrl-C does, so that the ``finally`` that stops the server runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    stops = [signal.SIGTERM] + ([signal.SIGHUP] if hasattr(signal, "SIGHUP") else [])  # no SIGHUP on Windows
    previous = {signum: signal.signal(signum, interrupt) for signum in stops}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
