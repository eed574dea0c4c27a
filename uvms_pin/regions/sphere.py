"""Spheres and circles (paper eq. 9)."""

from __future__ import annotations

import numpy as np

from ..errors import RegionError
from ..validation import number
from .base import Drawable, Region, as_point, check_margin, check_size
from .objective import QuadraticObjective, axis_indices

__all__ = ["Sphere", "sphere_objective"]


def sphere_objective(name, indices, center, radius, gain, sign=1.0, shape="paper") -> QuadraticObjective:
    """``sign * (|x - c|^2 - r^2) <= 0`` on ``indices``: inside (sign +1) or outside (-1)."""
    A = np.zeros((6, 6))
    c = np.zeros(6)
    A[indices, indices] = sign
    c[list(indices)] = center

    def excess(s):
        gap = np.linalg.norm(s[..., list(indices)], axis=-1) - radius
        return np.maximum(0.0, sign * gap)

    return QuadraticObjective(name, indices, gain, A, np.zeros(6), c, -sign * radius**2, excess, shape)


class Sphere(Region):
    """``|x - c|^2 - r^2 <= 0`` on the chosen axes: a sphere, or a circle on two axes.

    Args:
        center: the centre ``c``, one value per axis.
        radius: ``r >= 0`` (0 shrinks the region to a point: setpoint control).
        axes: e.g. ``("x", "y", "z")`` or ``("x", "z")``.
        gain: ``k_p`` of its potential.
        name: label.
        margin: the potential acts on the sphere shrunk by this (m), at most the radius.
        potential: ``"paper"`` or ``"distance"`` (:data:`~uvms_pin.regions.objective.SHAPES`).
    """

    def __init__(
        self,
        center,
        radius: float,
        axes=("x", "y", "z"),
        gain: float = 1.0,
        name: str = "sphere",
        *,
        margin: float = 0.0,
        potential: str = "paper",
    ):
        indices = axis_indices(axes, name)
        self.center = as_point(center, len(indices), name, "center")
        self.radius = check_size(
            number(radius, field="radius", source=name, error=RegionError, minimum=0.0), name, "radius"
        )
        self.indices = indices
        self.margin = check_margin(margin, name, self.radius, "radius")

        def ball(radius):
            return (sphere_objective(name, indices, self.center, radius, gain, shape=potential),)

        super().__init__(name, ball(self.radius - self.margin), ball(self.radius) if self.margin else None)

    def drawables(self):
        return [Drawable("sphere", self.indices, self.center, np.array([self.radius]))]
