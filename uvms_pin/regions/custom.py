"""A region from the user's own objective function."""

from __future__ import annotations

from ..errors import RegionError
from .base import Drawable, Region
from .objective import FunctionObjective, axis_indices

__all__ = ["CustomRegion"]


class CustomRegion(Region):
    """``f(y) <= 0`` for a user function of the chosen components ``y``.

    The analytic gradient is checked against finite differences at
    ``samples`` when the region is built.

    Args:
        function: ``f(y) -> float``.
        gradient: ``df/dy -> array`` of ``len(axes)`` values.
        axes: the components ``y`` is made of, e.g. ``("x", "z")``.
        samples: points (in ``y``) for the gradient check; at least one.
        gain: ``k_p``.
        name: label.

    Raises:
        RegionError: a function or gradient that is not callable, or a
            gradient that disagrees with finite differences.
    """

    def __init__(self, function, gradient, axes, samples, gain: float = 1.0, name: str = "custom"):
        for field, value in (("function", function), ("gradient", gradient)):
            if not callable(value):
                raise RegionError(
                    "must be a function of the chosen components",
                    source=str(name),
                    field=field,
                    value=type(value).__name__,
                )
        self.indices = axis_indices(axes, name)
        super().__init__(name, (FunctionObjective(name, self.indices, gain, function, gradient, samples),))

    def drawables(self) -> list[Drawable]:
        return []  # an arbitrary f has no primitive shape
