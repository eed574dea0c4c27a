"""Intersections of regions (paper eq. 10)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from ..errors import RegionError, UnreachableRegionError
from .base import Region

__all__ = ["Intersection"]

#: A point counts as inside every part when sum max(0, f)^2 is below this.
_EMPTY_TOLERANCE = 1e-12


def _start(part: Region) -> np.ndarray:
    """Where to look for a common point: the part's centre or boundary point, else the origin."""
    x0 = np.zeros(6)
    anchor = getattr(part, "center", getattr(part, "point", None))
    if anchor is not None and hasattr(part, "indices"):
        x0[list(part.indices)] = anchor
    return x0


class Intersection(Region):
    """All of several regions at once, e.g. the lens between two spheres (Fig. 2).

    Args:
        regions: the parts.
        name: label.

    Raises:
        RegionError: no parts, or a part that is not a region.
        UnreachableRegionError: the parts have no common point.
    """

    def __init__(self, *regions: Region, name: str = "intersection"):
        if not regions:
            raise RegionError("needs at least one region to intersect", source=str(name), field="parts", value=[])
        for i, part in enumerate(regions):
            if not isinstance(part, Region):
                raise RegionError("must be a region", source=str(name), field=f"parts[{i}]", value=type(part).__name__)
        self.parts = regions
        super().__init__(name, tuple(objective for region in regions for objective in region.objectives))
        self._check_not_empty()

    def _check_not_empty(self):
        def violation(x):
            return sum(max(0.0, objective.value(x)) ** 2 for objective in self.objectives)

        def gradient(x):
            return sum(2 * max(0.0, o.value(x)) * o.gradient(x) for o in self.objectives)

        best = None
        for x0 in map(_start, self.parts):
            result = minimize(violation, x0, jac=gradient, method="BFGS", options={"gtol": 1e-14})
            best = result if best is None or result.fun < best.fun else best
        if best.fun > _EMPTY_TOLERANCE:
            raise UnreachableRegionError(
                f"its parts ({', '.join(part.name for part in self.parts)}) have no common point "
                f"(smallest violation {best.fun:.3g} near {np.round(best.x, 4).tolist()})",
                source=self.name,
                field="regions",
                value=[part.name for part in self.parts],
            )

    def drawables(self):
        return [drawable for part in self.parts for drawable in part.drawables()]
