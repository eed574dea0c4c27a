"""The region family's small abstract base."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ..errors import RegionError
from ..validation import number, vector
from .objective import Objective, check_name

__all__ = ["Region", "Drawable", "as_point", "check_margin"]


@dataclass(frozen=True)
class Drawable:
    """A primitive a viewer can draw for a region.

    Attributes:
        kind: ``"sphere"``, ``"box"``, ``"ellipsoid"`` or ``"halfspace"``.
        indices: the components of ``x`` the primitive lives in.
        center: (len(indices),) centre, in those components.
        size: radius, half-widths, semi-axes matrix, or the plane normal.
        repulsive: True for a region to stay out of.
    """

    kind: str
    indices: tuple[int, ...]
    center: np.ndarray
    size: np.ndarray = field(default_factory=lambda: np.zeros(0))
    repulsive: bool = False


def as_point(values, length: int, name: str, field_name: str) -> np.ndarray:
    """A finite vector of ``length`` entries (one per axis), or a RegionError naming it."""
    return vector(values, length, field=field_name, source=name, error=RegionError)


def check_margin(margin, name: str, size: float, what: str) -> float:
    """A margin (m) ``0 <= margin <= size``: how far inside its boundary a region's potential starts.

    Raises:
        RegionError: a margin that is negative, not finite, or beyond ``what`` (= ``size``).
    """
    value = number(margin, field="margin", source=name, error=RegionError, minimum=0.0)
    if value > size:
        raise RegionError(f"must be at most the {what} ({size:g})", source=name, field="margin", value=margin)
    return value


class Region(ABC):
    """A region: the intersection of its objectives ``f_j(x) <= 0``.

    Subclasses build the objectives of one shape (paper eqs. 9-12) and say
    how to draw it. With a ``margin``, the potential acts on the region
    shrunk by it (its ``objectives``), while entering, containing and the
    distance refer to the region itself (its ``boundary``): the paper's
    theorem then holds for the shrunk region, whose boundary lies inside the
    real one (docs/currents.md).

    Attributes:
        name: label in reports and results.
        objectives: the :class:`Objective` s the potential acts on.
        boundary: the objectives of the region itself (the same as
            ``objectives`` without a margin).
    """

    def __init__(self, name: str, objectives: tuple[Objective, ...], boundary: tuple[Objective, ...] | None = None):
        self.name = check_name(name, "region")
        self.objectives = tuple(objectives)
        self.boundary = self.objectives if boundary is None else tuple(boundary)

    @abstractmethod
    def drawables(self) -> list[Drawable]:
        """The primitives that draw this region."""

    def values(self, x) -> np.ndarray:
        """``f_j(x)`` of every objective of the region itself (its boundary)."""
        return np.array([objective.value(x) for objective in self.boundary])

    def contains(self, x) -> bool:
        """True when ``x`` is in the region: every boundary objective satisfied, ``f_j(x) <= 0``."""
        return bool(np.all(self.values(x) <= 0.0))

    def distance(self, x):
        """How far outside (m, or rad on attitude axes): root-sum-square of
        each objective's own distance. Exact for a sphere, a half-space and a
        box; an estimate for other intersections.

        Args:
            x: a point (6,), or (N, 6) points for the (N,) distances of each.
        """
        distance = np.sqrt(sum(np.square(objective.excess(x)) for objective in self.boundary))
        return float(distance) if np.ndim(distance) == 0 else distance

    def potential(self, x) -> float:
        """Sum of the objectives' potentials (eqs. 13-14, or the distance shape)."""
        return sum(objective.potential(x) for objective in self.objectives)

    def potential_gradient(self, x) -> np.ndarray:
        """Gradient of :meth:`potential` (6,), eqs. (21)-(22)."""
        return sum((objective.potential_gradient(x) for objective in self.objectives), np.zeros(6))

    @property
    def uses_attitude(self) -> bool:
        return any(objective.uses_attitude for objective in self.boundary)

    #: True for a region to stay out of (its objectives hold outside a shape).
    repulsive = False

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, {len(self.objectives)} objective(s))"
