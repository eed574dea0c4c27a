"""The repulsive exterior of a sphere (paper eq. 12)."""

from __future__ import annotations

import numpy as np

from ..errors import RegionError
from ..validation import number
from .base import Drawable, Region, as_point, check_margin, check_size
from .objective import axis_indices
from .sphere import sphere_objective

__all__ = ["RepulsiveSphere"]


class RepulsiveSphere(Region):
    """``r^2 - |x - c|^2 <= 0``: stay out of a sphere (or circle).

    Its potential pushes the point out while it is inside; outside it is 0.
    The paper's obstacle run uses two: the obstacle itself (r = 0.1 m) and a
    larger zone that pushes back (r = 0.9 m).

    Args:
        center: the centre, one value per axis.
        radius: ``r > 0``.
        axes: e.g. ``("x", "z")``.
        gain: ``k_p`` (the paper's ``K_pr``).
        name: label.
        margin: the potential pushes out to this much (m) beyond the radius.
        potential: ``"paper"`` or ``"distance"`` (:data:`~uvms_pin.regions.objective.SHAPES`).
    """

    repulsive = True

    def __init__(
        self,
        center,
        radius: float,
        axes=("x", "y", "z"),
        gain: float = 1.0,
        name: str = "obstacle",
        *,
        margin: float = 0.0,
        potential: str = "paper",
    ):
        indices = axis_indices(axes, name)
        self.center = as_point(center, len(indices), name, "center")
        self.radius = number(radius, field="radius", source=name, error=RegionError, positive=True)
        self.indices = indices
        self.margin = check_margin(margin, name, np.inf, "radius")
        check_size(self.radius + self.margin, name, "margin")  # the pushing sphere's radius

        def outside(radius):
            return (sphere_objective(name, indices, self.center, radius, gain, sign=-1.0, shape=potential),)

        super().__init__(name, outside(self.radius + self.margin), outside(self.radius) if self.margin else None)

    def drawables(self):
        return [Drawable("sphere", self.indices, self.center, np.array([self.radius]), repulsive=True)]
