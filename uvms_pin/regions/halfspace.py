"""Half-spaces: ``n . (x - p) <= 0``, the side of a plane through ``p`` that ``n`` points away from."""

from __future__ import annotations

import numpy as np

from ..errors import RegionError
from .base import Drawable, Region, as_point, check_margin
from .objective import QuadraticObjective, axis_indices

__all__ = ["HalfSpace"]


class HalfSpace(Region):
    """``n . (x - p) <= 0`` on the chosen axes, for example a maximum depth.

    ``f`` is linear, so its potential is quadratic in the distance beyond
    the plane. ``n`` is normalized, so ``f`` is the signed distance (m).

    Args:
        normal: ``n`` (one value per axis), pointing out of the region.
        point: a point ``p`` on the boundary.
        axes: e.g. ``("z",)`` for a depth bound.
        gain: ``k_p``.
        name: label.
        margin: the potential acts on the half-space with its plane moved this far (m) inwards.
        potential: ``"paper"`` or ``"distance"`` (the same here: ``f`` is the distance).
    """

    def __init__(
        self,
        normal,
        point,
        axes=("x", "y", "z"),
        gain: float = 1.0,
        name: str = "half-space",
        *,
        margin: float = 0.0,
        potential: str = "paper",
    ):
        indices = axis_indices(axes, name)
        normal = as_point(normal, len(indices), name, "normal")
        length = np.linalg.norm(normal)
        if length == 0:
            raise RegionError("must not be zero", source=name, field="normal", value=normal.tolist())
        self.normal, self.point, self.indices = normal / length, as_point(point, len(indices), name, "point"), indices
        b, c = np.zeros(6), np.zeros(6)
        b[list(indices)] = self.normal
        c[list(indices)] = self.point

        self.margin = check_margin(margin, name, np.inf, "plane's reach")

        def plane(shift):
            def excess(s):
                return np.maximum(0.0, s[..., list(indices)] @ self.normal + shift)

            return (QuadraticObjective(name, indices, gain, np.zeros((6, 6)), b, c, shift, excess, potential),)

        super().__init__(name, plane(self.margin), plane(0.0) if self.margin else None)

    def drawables(self):
        return [Drawable("halfspace", self.indices, self.point, self.normal)]
