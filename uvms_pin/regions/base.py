"""The region family's small abstract base."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field

import numpy as np

from ..errors import RegionError, StateError
from ..kernels import all_finite
from ..validation import matrix, number, plain_vector, vector
from .objective import Objective, check_name

__all__ = ["Drawable", "Region", "as_point", "check_margin", "check_size", "point", "points"]

#: The largest size (m or rad) of a region: its square, which the objectives hold, must be a float (~1.3e154).
_LARGEST_SIZE = float(np.sqrt(np.finfo(float).max))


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


def check_size(value: float, name: str, field_name: str) -> float:
    """A size (m or rad) whose square the objectives can hold: at most ~1.3e154.

    Raises:
        RegionError: a size whose square overflows a float.
    """
    if abs(value) > _LARGEST_SIZE:
        raise RegionError(
            f"is too large: its square overflows a float (at most {_LARGEST_SIZE:.3g})",
            source=name,
            field=field_name,
            value=value,
        )
    return value


def point(x, source: str) -> np.ndarray:
    """The point ``x`` (6,) a region is asked about.

    Finite (a NaN would read as 'outside, no pull'), else a StateError naming ``x``.
    """
    x = plain_vector(x, 6, field="x", source=source)
    if not all_finite(x):
        raise StateError("has a NaN or infinite entry", source=source, field="x", value=x)
    return x


def points(x, source: str) -> np.ndarray:
    """A point (6,) or points (N, 6), finite (see :func:`point`)."""
    if np.ndim(x) == 2 and not isinstance(x, (str, bytes)):
        return matrix(x, (len(x), 6), field="x", source=source)
    return point(x, source)


class Region(ABC):
    """A region: the intersection of its objectives ``f_j(x) <= 0``.

    Subclasses build the objectives of one shape (paper eqs. 9-12) and say
    how to draw it. With a ``margin``, the potential acts on the region
    shrunk by it (its ``objectives``), while entering, containing and the
    distance refer to the region itself (its ``boundary``): the paper's
    theorem then holds for the shrunk region, whose boundary lies inside the
    real one (docs/currents.md). Every method refuses a point ``x`` that is
    not 6 finite numbers with a StateError naming ``x``: a NaN would read as
    "outside, no pull".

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
        x = point(x, f"{self.name}.values")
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
        x = points(x, f"{self.name}.distance")
        distance = np.sqrt(sum(np.square(objective.excess(x)) for objective in self.boundary))
        return float(distance) if np.ndim(distance) == 0 else distance

    def potential(self, x) -> float:
        """Sum of the objectives' potentials (eqs. 13-14, or the distance shape)."""
        x = point(x, f"{self.name}.potential")
        return sum(objective.potential(x) for objective in self.objectives)

    def potential_gradient(self, x) -> np.ndarray:
        """Gradient of :meth:`potential` (6,), eqs. (21)-(22)."""
        x = point(x, f"{self.name}.potential_gradient")
        return sum((objective.potential_gradient(x) for objective in self.objectives), np.zeros(6))

    @property
    def uses_attitude(self) -> bool:
        return any(objective.uses_attitude for objective in self.boundary)

    #: True for a region to stay out of (its objectives hold outside a shape).
    repulsive = False

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, {len(self.objectives)} objective(s))"
