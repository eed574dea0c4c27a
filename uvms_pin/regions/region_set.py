"""The regions one point must reach: the vehicle's or the end effector's."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import RegionError
from ..kernels import bind, quadratic_potentials
from .base import Region, point
from .objective import FunctionObjective, QuadraticObjective, stacked

__all__ = ["POINTS", "RegionReport", "RegionSet"]

#: The points a region set can act on: the vehicle's ``eta`` or the end effector's ``p_e``.
POINTS = ("vehicle", "end_effector")


@dataclass(frozen=True)
class RegionReport:
    """Where a point stands with respect to one region."""

    name: str
    inside: bool
    distance: float
    potential: float


class RegionSet:
    """Regions acting on one point, with their summed potential ``P`` (eqs. 13-14).

    Built-in (quadratic) objectives are evaluated together in one compiled
    call; user functions in Python.

    Args:
        regions: the regions (each an intersection of objectives).
        point: ``"vehicle"`` (objectives on ``eta``; the paper calls them
            secondary) or ``"end_effector"`` (on ``p_e``; the paper's primary).

    Raises:
        RegionError: an unknown point, an entry that is not a region, or two objectives with one name.
    """

    def __init__(self, regions: Sequence[Region], point: str):
        if point not in POINTS:
            raise RegionError(f"must be one of {', '.join(POINTS)}", source="RegionSet", field="point", value=point)
        if isinstance(regions, (str, bytes, dict)) or not isinstance(regions, Sequence):
            raise RegionError("must be a list of regions", source="RegionSet", field=point, value=regions)
        for i, region in enumerate(regions):
            if not isinstance(region, Region):
                raise RegionError(
                    "must be a region (uvms_pin.regions)",
                    source="RegionSet",
                    field=f"{point}[{i}]",
                    value=type(region).__name__,
                )
        self.regions, self.point = tuple(regions), point
        self.objectives = tuple(objective for region in self.regions for objective in region.objectives)
        names = [objective.name for objective in self.objectives]
        for name in names:
            if names.count(name) > 1:
                raise RegionError(
                    "names two objectives; give the regions distinct names", source=point, field="name", value=name
                )
        quadratic = [o for o in self.objectives if isinstance(o, QuadraticObjective)]
        self.function_objectives = [o for o in self.objectives if isinstance(o, FunctionObjective)]
        #: The quadratic objectives, stacked for the compiled kernels.
        self.quadratic_stack = stacked(quadratic)
        self._order = np.argsort([self.objectives.index(o) for o in quadratic + self.function_objectives])
        self._values, self._potentials_of = np.zeros(len(quadratic)), np.zeros(len(quadratic))
        self._gradient = np.zeros(6)
        self._x = np.zeros(6)  # the point, copied into one buffer of the bound kernel's type
        self._potentials = None  # :func:`quadratic_potentials` bound to these types on first use

    @property
    def uses_attitude(self) -> bool:
        """True if any objective depends on an Euler angle."""
        return any(region.uses_attitude for region in self.regions)

    def evaluate(self, x) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Potential ``P(x)`` (J), its gradient (6,), and every objective's ``f`` and potential (J), in order,
        at ``x`` (6,)."""
        self._x[:] = point(x, f"RegionSet({self.point}).evaluate")  # a NaN would read as potential 0, "not inside"
        x, stack, parts = self._x, self.quadratic_stack, self._potentials_of
        if self._potentials is None:
            self._potentials = bind(quadratic_potentials, x, stack, self._values, parts, self._gradient)
        P = self._potentials(x, stack, self._values, parts, self._gradient)
        x = x.copy()  # the user functions get their own
        gradient = self._gradient.copy()
        values, potentials = [self._values], [parts]
        for objective in self.function_objectives:
            potential = objective.potential(x)
            P += potential
            gradient += objective.potential_gradient(x)
            values.append([objective.value(x)])
            potentials.append([potential])
        return P, gradient, np.concatenate(values)[self._order], np.concatenate(potentials)[self._order]

    def function_gradient(self, x) -> np.ndarray | None:
        """Potential gradient (6,) of the user-function objectives only; None if there are none."""
        if not self.function_objectives:
            return None
        return sum((objective.potential_gradient(x) for objective in self.function_objectives), np.zeros(6))

    def potential(self, x) -> float:
        return self.evaluate(x)[0]

    def gradient(self, x) -> np.ndarray:
        return self.evaluate(x)[1]

    def values(self, x) -> np.ndarray:
        return self.evaluate(x)[2]

    def contains(self, x) -> bool:
        """True when ``x`` is in every region (their boundaries, margins aside)."""
        x = point(x, f"RegionSet({self.point}).contains")
        return all(region.contains(x) for region in self.regions)

    def report(self, x) -> list[RegionReport]:
        """Inside or not, distance outside and potential, region by region."""
        x = point(x, f"RegionSet({self.point}).report")
        return [RegionReport(r.name, r.contains(x), r.distance(x), r.potential(x)) for r in self.regions]
