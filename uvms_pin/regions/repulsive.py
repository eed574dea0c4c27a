"""The repulsive exterior of a sphere (paper eq. 12)."""

from __future__ import annotations

import numpy as np

from ..errors import RegionError
from .base import Drawable, Region, as_point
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
    """

    repulsive = True

    def __init__(self, center, radius: float, axes=("x", "y", "z"), gain: float = 1.0, name: str = "obstacle"):
        indices = axis_indices(axes, name)
        self.center = as_point(center, len(indices), name, "center")
        self.radius = float(radius)
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise RegionError("must be > 0", source=name, field="radius", value=radius)
        self.indices = indices
        super().__init__(name, (sphere_objective(name, indices, self.center, self.radius, gain, sign=-1.0),))

    def drawables(self):
        return [Drawable("sphere", self.indices, self.center, np.array([self.radius]), repulsive=True)]
