"""The meshcat view of a UVMS run.

The robot is drawn by Pinocchio's ``MeshcatVisualizer`` from the URDF's
visual geometry; regions, paths and force arrows are added here. Everything
is built in the NED earth frame under one node, ``/uvms``, whose transform
(a half turn about north, then a shift that centres the run for meshcat's
orbiting camera) is the single place where NED meets meshcat's z-up world:
depth points down on screen.
"""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin

from ..conventions import STANDARD_GRAVITY
from ..errors import DescriptionError
from .server import LOOPBACK, start
from .shapes import arrow_objects, arrow_transform, path_object, region_objects, surface_strip, surface_transforms

__all__ = ["CURRENT_SCALE", "NED_TO_MESHCAT", "Viewer", "visual_model"]

#: From the NED earth frame to meshcat's z-up frame: a half turn about x (north).
NED_TO_MESHCAT = np.diag([1.0, -1.0, -1.0, 1.0])

VEHICLE_COLOUR, END_EFFECTOR_COLOUR, FORCE_COLOUR, BUOYANCY_COLOUR, CURRENT_COLOUR = (
    0x1F5FA8,
    0xC8611A,
    0xD62728,
    0x17BECF,
    0x6A3D9A,
)
#: Length of the current's arrow per unit speed (m per m/s): 0.2 m/s draws 1 m.
CURRENT_SCALE = 5.0


def _meshcat():
    try:
        import meshcat
        import meshcat.animation
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the 3-D view needs meshcat: pip install 'uvms-pin[viz]'") from exc
    return meshcat


def visual_model(robot) -> pin.GeometryModel:
    """The robot's visual geometry, its meshes read (as the 3-D view and a replay page read them).

    Raises:
        DescriptionError: a mesh that is missing or that assimp cannot read, named with assimp's reason
            (instead of assimp's raw ``ValueError``).
    """
    try:
        return pin.buildGeomFromUrdfString(
            robot.model, robot.urdf, pin.GeometryType.VISUAL, package_dirs=list(robot.package_dirs)
        )
    except ValueError as exc:
        said = str(exc)
        said = said[said.find("message:") :].removeprefix("message:") if "message:" in said else said
        reason = "; ".join(line.strip() for line in said.splitlines() if line.strip())
        mesh = re.search(r"Could not load resource (\S+)", said)
        raise DescriptionError(
            f"has a mesh that the 3-D view cannot read ({reason})",
            source=robot.source,
            field="<visual><mesh>",
            value=mesh.group(1) if mesh else None,
        ) from None


class Viewer:
    """A meshcat scene with a robot, its regions, its paths and force arrows.

    Args:
        robot: a :class:`uvms_pin.robot.Robot`.
        viewer: an existing ``meshcat.Visualizer``; if None, a new one, with a
            server of its own (:mod:`.server`) that this viewer owns: it stops
            with :meth:`close`, or when this process ends, however it ends.
        force_scale: arrow length per newton (m/N); by default 1 m for the
            largest buoyancy force.
        host: the address the new server's web viewer listens on: loopback by
            default (this machine only); ``"0.0.0.0"`` lets every machine that
            reaches this one watch the scene, without a password.

    Raises:
        DescriptionError: a mesh the view cannot read (:func:`visual_model`), found before a server starts.
    """

    def __init__(self, robot, viewer=None, force_scale: float | None = None, host: str = LOOPBACK):
        meshcat = _meshcat()

        self.robot = robot
        largest = max((self._lift(b) for b in robot.hydrodynamics.bodies), default=0.0)
        self.force_scale = force_scale if force_scale is not None else 1.0 / max(largest, 1.0)
        self._visual = visual_model(robot)  # its meshes read before a server starts
        #: the meshcat server process this viewer started and owns (None with a ``viewer`` given, or once closed)
        self.server, zmq_url = start(host) if viewer is None else (None, None)
        try:
            self.meshcat = meshcat.Visualizer(zmq_url=zmq_url) if viewer is None else viewer
            self._build()
        except BaseException:
            self.close()  # the server is a process of its own: never leave it behind
            raise

    def _build(self):
        from pinocchio.visualize import MeshcatVisualizer

        robot = self.robot
        self.visualizer = MeshcatVisualizer(robot.model, pin.GeometryModel(), self._visual)
        self.visualizer.initViewer(viewer=self.meshcat)
        self.visualizer.loadViewerModel(rootNodeName="uvms/robot")
        self.root = self.meshcat["uvms"]
        self.root.set_transform(NED_TO_MESHCAT)
        # meshcat's grid and axes sit at its origin, which the camera set-up moves: hide them
        self.meshcat["/Grid"].set_property("visible", False)
        self.meshcat["/Axes"].set_property("visible", False)
        self._arrows: dict = {}  # name -> None (the control force) or (body, its frame id)
        self._surface = None  # (waves, strip centres (n, 2), heading) once draw_surface has run
        self._data = robot.model.createData()

    # -- static content --------------------------------------------------------
    def draw_regions(self, regions, fill=(0.0, 0.0, 0.0), extent: float = 4.0):
        """Translucent shapes for a run's regions (its :class:`~uvms_pin.result.RegionRecord` s): goals
        green, keep-out regions orange; intersections as their parts; planar regions flat in their plane."""
        for region in regions:
            for k, drawable in enumerate(region.drawables):
                for geometry, material, transform in region_objects(drawable, fill, extent):
                    node = self.root["regions"][region.point][f"{region.name}-{k}"]
                    node.set_object(geometry, material)
                    node.set_transform(transform)

    def draw_paths(self, result):
        """The vehicle's and the end effector's paths as trails."""
        self.root["paths"]["vehicle"].set_object(path_object(result.eta[:, :3], VEHICLE_COLOUR))
        self.root["paths"]["end_effector"].set_object(path_object(result.p_e[:, :3], END_EFFECTOR_COLOUR))

    def add_arrows(self, buoyancy: bool = True, control: bool = True, current: bool = False):
        """Arrows for the control force on the vehicle, the buoyancy at each centre of buoyancy,
        and (with ``current``) the water's velocity at the vehicle, :data:`CURRENT_SCALE` m per m/s."""
        model, bodies = self.robot.model, self.robot.hydrodynamics.bodies
        self._arrows = {"control": None} if control else {}
        if current:
            self._arrows["current"] = "current"
        if buoyancy:
            self._arrows.update(
                {f"buoyancy/{k}": (b, model.getFrameId(b.link, pin.BODY)) for k, b in enumerate(bodies) if b.volume > 0}
            )
        for name, buoyant in self._arrows.items():
            colour = FORCE_COLOUR if buoyant is None else CURRENT_COLOUR if buoyant == "current" else BUOYANCY_COLOUR
            for part, geometry, material, transform in arrow_objects(colour):
                node = self.root["arrows"][name][part]
                node.set_object(geometry, material)
                node.set_transform(transform)

    def draw_surface(self, waves, centre, heading: float, extent: float, strips: int = 16, t: float = 0.0):
        """The sea's surface as a translucent sheet that moves with the waves (see :meth:`animate`).

        Meshcat animates transforms, not vertices, so the sheet is ``strips``
        flat strips stacked along ``heading`` (the waves' mean direction, rad
        from north), each at the elevation of its centre and tilted by the
        slope there: exact for a long-crested sea along ``heading``, the
        centre line's profile for a spread one.

        Args:
            waves: the :class:`~uvms_pin.waves.LinearWaves` of the run (their elevations add).
            centre: (2,) north, east (m) of the sheet's middle.
            heading: rad from north.
            extent: the sheet's side (m).
            strips: how many strips.
            t: the time (s) it is drawn at.
        """
        d = np.array([np.cos(heading), np.sin(heading)])
        offsets = (np.arange(strips) + 0.5) / strips - 0.5
        centres = np.asarray(centre, dtype=float)[:2] + extent * offsets[:, None] * d
        geometry, material = surface_strip(1.02 * extent / strips, extent)  # a little overlap: no seams at slopes
        for k in range(strips):
            self.root["surface"][str(k)].set_object(geometry, material)
        self._surface = (list(waves), centres, float(heading))
        self._show_surface(self.meshcat, t)

    def _show_surface(self, target, t: float):
        if self._surface is None:
            return
        waves, centres, heading = self._surface
        for k, transform in enumerate(surface_transforms(waves, t, centres, heading)):
            target["uvms"]["surface"][str(k)].set_transform(transform)

    def set_camera(self, target_ned, distance: float = 6.0):
        """Look at ``target_ned`` (earth frame) from the east, a little from above: the
        vertical north-down plane faces the viewer, depth down.

        Meshcat's orbiting camera looks at the world origin, so the scene's root
        is shifted to put ``target_ned`` there.
        """
        T = NED_TO_MESHCAT.copy()
        T[:3, 3] = -NED_TO_MESHCAT[:3, :3] @ np.asarray(target_ned, dtype=float)
        self.root.set_transform(T)
        # the camera's own frame is three.js's y-up one: [x, up, towards the viewer]
        self.meshcat["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.2 * distance, distance])

    # -- poses ---------------------------------------------------------------------
    def _arrow_transforms(self, q, tau, current=None):
        robot, data = self.robot, self._data
        pin.framesForwardKinematics(robot.model, data, q)
        transforms = {}
        for name, buoyant in self._arrows.items():
            if buoyant is None:
                placement = data.oMi[1]
                force = placement.rotation @ np.asarray(tau[:3])
                transforms[name] = arrow_transform(placement.translation, self.force_scale * force)
            elif buoyant == "current":
                velocity = np.zeros(3) if current is None else np.asarray(current, dtype=float)
                transforms[name] = arrow_transform(data.oMi[1].translation, CURRENT_SCALE * velocity)
            else:
                body, frame = buoyant
                centre = data.oMf[frame].act(body.center_of_buoyancy)
                transforms[name] = arrow_transform(centre, self.force_scale * np.array([0.0, 0.0, -self._lift(body)]))
        return transforms

    def _lift(self, body) -> float:
        """Buoyancy of one body (N)."""
        return self.robot.hydrodynamics.fluid_density * body.volume * STANDARD_GRAVITY

    def _show(self, target, q, tau, current=None):
        """Place the robot and the arrows, on ``target`` (the viewer or an animation frame)."""
        live = self.visualizer.viewer
        self.visualizer.viewer = target
        try:
            self.visualizer.display(q)
        finally:
            self.visualizer.viewer = live
        for name, (transform, length) in self._arrow_transforms(q, tau, current).items():
            node = target["uvms"]["arrows"][name]
            node.set_transform(transform)
            _set_scale(node, [1.0, length, 1.0])

    def display(self, q, tau=None, current=None):
        """Show one configuration (and, with arrows, the force ``tau`` and the current's velocity, NED m/s)."""
        self._show(self.meshcat, q, np.zeros(self.robot.nv) if tau is None else tau, current)

    def animate(self, result, speed: float = 1.0, fps: float = 30.0, play: bool = True, until: float | None = None):
        """Load ``result`` as a meshcat animation, ``speed`` times real time.

        Frames are interpolated between the result's samples on the
        configuration manifold (``pinocchio.interpolate``), up to ``until``
        (s of simulated time; the whole run by default).
        """
        meshcat = _meshcat()
        animation = meshcat.animation.Animation(default_framerate=fps)
        currents = result.current
        end = result.t[-1] if until is None else min(until, result.t[-1])
        times = np.arange(result.t[0], end + 1e-9, speed / fps)
        last = len(result.t) - 1  # one sample (a run stopped at its start) makes one frame
        for frame, t in enumerate(times):
            k = max(0, min(int(np.searchsorted(result.t, t, side="right")) - 1, last - 1))
            after = min(k + 1, last)
            u = float(np.clip((t - result.t[k]) / (result.t[after] - result.t[k]), 0.0, 1.0)) if after > k else 0.0
            q = pin.interpolate(self.robot.model, result.q[k], result.q[after], u)
            tau = (1 - u) * result.tau[k] + u * result.tau[after]
            water = None if currents is None else (1 - u) * currents[k] + u * currents[after]
            with animation.at_frame(self.meshcat, frame) as target:
                self._show(target, q, tau, water)
                self._show_surface(target, t)
        self.meshcat.set_animation(animation, play=play, repetitions=1)
        return animation

    def close(self):
        """Stop the meshcat server this viewer started, if any (not the server of a ``viewer`` given to it)."""
        if self.server is not None:
            self.server.kill()
            self.server.wait()
            for pipe in (self.server.stdout, self.server.stderr):
                if pipe is not None:
                    pipe.close()
            self.server = None


def _set_scale(node, scale):
    """Scale a node: an animation frame takes a typed property, the live viewer a plain one."""
    from meshcat.animation import AnimationFrameVisualizer

    if isinstance(node, AnimationFrameVisualizer):
        node.set_property("scale", "vector3", scale)
    else:
        node.set_property("scale", scale)
