"""Per-axis boxes (paper eq. 11)."""

from __future__ import annotations

import numpy as np

from ..errors import RegionError
from .base import Drawable, Region, as_point, check_margin, check_size
from .objective import QuadraticObjective, axis_indices

__all__ = ["Box"]


def band_objective(name, index, center, half_width, gain, shape="paper") -> QuadraticObjective:
    """``(x_i - c_i)^2 - eps^2 <= 0``: one axis of a box."""
    A = np.zeros((6, 6))
    c = np.zeros(6)
    A[index, index] = 1.0
    c[index] = center

    def excess(s):
        return np.maximum(0.0, np.abs(s[..., index]) - half_width)

    return QuadraticObjective(name, (index,), gain, A, np.zeros(6), c, -(half_width**2), excess, shape)


class Box(Region):
    """``(x_i - c_i)^2 - eps_i^2 <= 0`` on each chosen axis: a rectangle or a block.

    Args:
        center: the centre, one value per axis.
        half_widths: ``eps_i >= 0`` per axis (0 shrinks that axis to a point).
        axes: e.g. ``("x", "z")``.
        gain: ``k_p`` of each objective.
        name: label; the objectives are ``<name>.<axis>``.
        margin: the potential acts on the box shrunk by this on every axis
            (m or rad), at most the smallest half-width.
        potential: ``"paper"`` or ``"distance"`` (:data:`~uvms_pin.regions.objective.SHAPES`).
    """

    def __init__(
        self,
        center,
        half_widths,
        axes=("x", "y", "z"),
        gain: float = 1.0,
        name: str = "box",
        *,
        margin: float = 0.0,
        potential: str = "paper",
    ):
        indices = axis_indices(axes, name)
        self.center = as_point(center, len(indices), name, "center")
        self.half_widths = as_point(half_widths, len(indices), name, "half_widths")
        if np.any(self.half_widths < 0):
            raise RegionError("must be >= 0", source=name, field="half_widths", value=self.half_widths.tolist())
        check_size(float(self.half_widths.max()), name, "half_widths")
        self.indices = indices
        self.margin = check_margin(margin, name, float(self.half_widths.min()), "smallest half-width")

        def bands(widths):
            return tuple(
                band_objective(f"{name}.{axis}", index, c, eps, gain, potential)
                for axis, index, c, eps in zip(axes, indices, self.center, widths)
            )

        super().__init__(name, bands(self.half_widths - self.margin), bands(self.half_widths) if self.margin else None)

    def drawables(self):
        return [Drawable("box", self.indices, self.center, self.half_widths)]
