"""Meshcat objects for regions, paths and force arrows.

Everything here is built in the NED earth frame; :mod:`uvms_pin.viz.viewer`
turns the whole scene once, at its root, into meshcat's z-up frame.
"""

from __future__ import annotations

import numpy as np

__all__ = ["arrow_objects", "arrow_transform", "path_object", "region_objects", "surface_strip", "surface_transforms"]

GOAL_COLOUR = 0x2E9E52
SEA_COLOUR = 0x3A8FD9
REPULSIVE_COLOUR = 0xE8590C
#: Thickness (m) of the flat shapes that show a planar region in its plane.
FLAT = 0.01


def _geometry():
    try:
        import meshcat.geometry as mg
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the 3-D view needs meshcat: pip install 'uvms-pin[viz]'") from exc
    return mg


def _material(repulsive: bool):
    mg = _geometry()
    colour = REPULSIVE_COLOUR if repulsive else GOAL_COLOUR
    return mg.MeshLambertMaterial(color=colour, transparent=True, opacity=0.45 if repulsive else 0.3)


def _placement(centre3, rotation=None):
    T = np.eye(4)
    T[:3, 3] = centre3
    if rotation is not None:
        T[:3, :3] = rotation
    return T


# cylinders in three.js lie along y; these turn y onto x or z
_Y_TO_Z = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
_Y_TO_X = np.array([[0, 1.0, 0], [-1.0, 0, 0], [0, 0, 1.0]])


def region_objects(drawable, fill: np.ndarray, extent: float):
    """Meshcat ``(geometry, material, transform)`` triples for one region primitive.

    Position axes the region does not constrain are taken from ``fill`` (the
    middle of the run); a planar region is drawn flat in its plane, and a
    single-axis band as a slab ``extent`` wide. Attitude-only regions give
    nothing.

    Args:
        drawable: a :class:`uvms_pin.regions.Drawable`.
        fill: (3,) earth-frame position for the unconstrained axes.
        extent: side (m) of slabs and planes.
    """
    mg = _geometry()
    axes = [i for i in drawable.indices if i < 3]
    if len(axes) != len(drawable.indices):
        return []  # on Euler angles: nothing to draw in space
    centre = np.array(fill, dtype=float)
    centre[axes] = drawable.center
    material = _material(drawable.repulsive)
    if drawable.kind == "sphere":
        r = float(drawable.size[0])
        if len(axes) == 3:
            return [(mg.Sphere(r), material, _placement(centre))]
        if len(axes) == 2:
            normal = ({0, 1, 2} - set(axes)).pop()
            rotation = {1: None, 2: _Y_TO_Z, 0: _Y_TO_X}[normal]
            return [(mg.Cylinder(FLAT, r), material, _placement(centre, rotation))]
        size = np.full(3, extent)
        size[axes[0]] = 2 * r
        return [(mg.Box(size), material, _placement(centre))]
    if drawable.kind == "box":
        size = np.full(3, FLAT if len(axes) == 2 else extent)
        size[axes] = 2 * np.maximum(drawable.size, FLAT / 2)
        return [(mg.Box(size), material, _placement(centre))]
    if drawable.kind == "ellipsoid":
        S = np.zeros((3, 3))
        S[np.ix_(axes, axes)] = drawable.size
        U, radii, _ = np.linalg.svd(S)
        if np.linalg.det(U) < 0:
            U[:, 0] = -U[:, 0]
        return [(mg.Ellipsoid(np.maximum(radii, FLAT)), material, _placement(centre, U))]
    if drawable.kind == "halfspace":
        normal = np.zeros(3)
        normal[axes] = drawable.size
        size = np.array([extent, extent, FLAT])
        z = normal / np.linalg.norm(normal)
        x = np.cross(z, [0, 1, 0] if abs(z[1]) < 0.9 else [1, 0, 0])
        x /= np.linalg.norm(x)
        return [(mg.Box(size), material, _placement(centre, np.c_[x, np.cross(z, x), z]))]
    return []


def path_object(points: np.ndarray, colour: int):
    """A meshcat line through (N, 3) earth-frame points."""
    mg = _geometry()
    return mg.Line(
        mg.PointsGeometry(np.asarray(points, dtype=float).T), mg.LineBasicMaterial(color=colour, linewidth=2)
    )


def arrow_objects(colour: int):
    """A unit arrow along +y: ``[(name, geometry, material, transform)]`` for its shaft and head."""
    mg = _geometry()
    material = mg.MeshLambertMaterial(color=colour)
    return [
        ("shaft", mg.Cylinder(0.8, 0.02), material, _placement([0, 0.4, 0])),
        ("head", mg.Cylinder(0.2, radiusTop=0.0, radiusBottom=0.05), material, _placement([0, 0.9, 0])),
    ]


def arrow_transform(origin: np.ndarray, vector: np.ndarray) -> tuple[np.ndarray, float]:
    """The rigid 4x4 transform that turns the unit +y arrow onto ``vector`` at ``origin``,
    and the length to stretch it to along its own y (meshcat animates scale separately)."""
    length = float(np.linalg.norm(vector))
    y = np.asarray(vector, dtype=float) / length if length > 1e-12 else np.array([0.0, 1.0, 0.0])
    helper = np.array([1.0, 0, 0]) if abs(y[0]) < 0.9 else np.array([0, 0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.c_[x, y, np.cross(x, y)]
    T[:3, 3] = origin
    return T, max(length, 1e-6)


def surface_strip(width: float, length: float):
    """One strip of the sea's surface: a translucent thin box ``width`` along its x, ``length`` along its y (m)."""
    mg = _geometry()
    material = mg.MeshLambertMaterial(color=SEA_COLOUR, transparent=True, opacity=0.35)
    return mg.Box([width, length, FLAT]), material


def surface_transforms(waves, t: float, centres: np.ndarray, heading: float) -> np.ndarray:
    """(n, 4, 4) transforms that lay the strips (centred at ``centres`` (n, 2), north and east, m) on the
    surface at time ``t``: each at the depth ``-eta`` of its centre and tilted by the slope along ``heading``
    (rad from north), the direction the strips are stacked along. ``waves`` is a list of
    :class:`~uvms_pin.waves.LinearWaves`, their elevations added.
    """
    centres = np.asarray(centres, dtype=float)
    d = np.array([np.cos(heading), np.sin(heading)])
    step = 0.05  # m: the shortest component of a sea (at 3 omega_p) is metres long

    def elevation(points):
        return sum(wave.elevation(t, points[:, 0], points[:, 1]) for wave in waves)

    eta = elevation(centres)
    slope = (elevation(centres + step * d) - elevation(centres - step * d)) / (2 * step)  # d eta / d s
    transforms = np.tile(np.eye(4), (len(centres), 1, 1))
    for T, centre, height, rise in zip(transforms, centres, eta, slope):
        along = np.r_[d, -rise] / np.hypot(1.0, rise)  # NED: the surface rises (z falls) where eta grows
        across = np.array([d[1], -d[0], 0.0])  # so that the third axis, the normal, points up (-z)
        T[:3, :3] = np.c_[along, across, np.cross(along, across)]
        T[:3, 3] = [centre[0], centre[1], -height]
    return transforms
