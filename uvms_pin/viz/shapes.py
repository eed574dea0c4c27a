"""Meshcat objects for regions, paths and force arrows.

Everything here is built in the NED earth frame; :mod:`uvms_pin.viz.viewer`
turns the whole scene once, at its root, into meshcat's z-up frame.
"""

from __future__ import annotations

import numpy as np

__all__ = ["arrow_objects", "arrow_transform", "path_object", "region_objects"]

GOAL_COLOUR = 0x2E9E52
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
