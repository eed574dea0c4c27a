"""Objective functions ``f(x) <= 0`` and their potentials (paper eqs. 7-22).

An objective acts on chosen components of a 6-vector ``x``: the vehicle's
``eta = [x y z phi theta psi]`` or the end effector's ``p_e`` (same layout).
Its potential is ``P = k/2 max(0, f)^2`` (eqs. 15-16), with gradient
``k max(0, f) df/dx`` (eqs. 19-20), zero inside.

Every built-in objective is a quadratic form in ``s = x - c``:

    f(x) = s^T A s + b^T s + d

(spheres, axis bands, ellipsoids, half-spaces and the repulsive exterior of
a sphere), which lets a region set evaluate all of them in one compiled
call. :class:`FunctionObjective` wraps a user's own ``f`` and gradient.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence

import numpy as np

from ..errors import GainError, RegionError
from ..kernels import QuadraticStack, bind, quadratic_potentials
from ..kernels.potentials import DISTANCE, PAPER
from ..validation import choice, number

__all__ = [
    "AXES",
    "SHAPES",
    "FunctionObjective",
    "Objective",
    "QuadraticObjective",
    "axis_indices",
    "check_gain",
    "check_name",
    "stacked",
]

#: The potential shapes (:mod:`uvms_pin.kernels.potentials`): the paper's ``k/2 max(0, f)^2``,
#: or ``k/2 e^2`` with ``e`` the distance outside the boundary.
SHAPES = {"paper": PAPER, "distance": DISTANCE}

#: Names of the six components of ``eta`` and ``p_e``, in order.
AXES = ("x", "y", "z", "phi", "theta", "psi")


def axis_indices(axes: Sequence[str], source: str = "region") -> tuple[int, ...]:
    """Indices of named axes in the 6-vector, e.g. ``("x", "z") -> (0, 2)``.

    Raises:
        RegionError: not a list of names, or an unknown or repeated axis name.
    """
    if isinstance(axes, (str, bytes)) or not isinstance(axes, Sequence):
        raise RegionError(
            f"must be a list of axis names, e.g. ['x', 'z'] (axes: {', '.join(AXES)})",
            source=source,
            field="axes",
            value=axes,
        )
    axes = tuple(axes)
    for axis in axes:
        if axis not in AXES:
            raise RegionError(f"is not an axis (axes: {', '.join(AXES)})", source=source, field="axes", value=axis)
    if len(set(axes)) != len(axes) or not axes:
        raise RegionError("must name one or more distinct axes", source=source, field="axes", value=list(axes))
    return tuple(AXES.index(axis) for axis in axes)


def check_name(name, source: str) -> str:
    """A region's or an objective's name: a non-empty string (it keys results and reports).

    Raises:
        RegionError: anything else.
    """
    if not isinstance(name, str) or not name.strip():
        raise RegionError("must be a name (a non-empty string)", source=source, field="name", value=name)
    return name


def check_gain(gain: float, source: str, field: str = "gain") -> float:
    """A positive, finite gain as a float.

    Raises:
        GainError: the gain is not a positive finite number (a boolean is not one).
    """
    if isinstance(gain, (bool, np.bool_, str, bytes)):
        raise GainError("must be a positive number", source=source, field=field, value=gain)
    try:
        value = float(gain)
    except (TypeError, ValueError):
        raise GainError("must be a positive number", source=source, field=field, value=gain) from None
    if not (np.isfinite(value) and value > 0):
        raise GainError("must be a positive number", source=source, field=field, value=gain)
    return value


class Objective(ABC):
    """One scalar objective ``f(x) <= 0`` with its gain.

    Attributes:
        name: label used in reports and results.
        indices: the components of ``x`` it depends on.
        gain: ``k_p`` of its potential, > 0.
    """

    #: The potential's shape, a key of :data:`SHAPES`.
    shape = "paper"

    def __init__(self, name: str, indices: tuple[int, ...], gain: float):
        self.name = check_name(name, "objective")
        self.indices = indices
        self.gain = check_gain(gain, name)

    @abstractmethod
    def value(self, x: np.ndarray) -> float:
        """``f(x)`` (units of the objective, e.g. m^2 for a sphere)."""

    @abstractmethod
    def gradient(self, x: np.ndarray) -> np.ndarray:
        """``df/dx`` (6,), zero on the components it ignores."""

    @abstractmethod
    def excess(self, x: np.ndarray):
        """How far ``x`` lies outside (m or rad); 0 inside. For ``x`` of shape
        (N, 6), the (N,) distances of every row."""

    def potential(self, x: np.ndarray) -> float:
        """``k/2 max(0, f)^2`` (eqs. 15-16)."""
        return 0.5 * self.gain * max(0.0, self.value(x)) ** 2

    def potential_gradient(self, x: np.ndarray) -> np.ndarray:
        """``k max(0, f) df/dx`` (eqs. 19-20), (6,)."""
        return self.gain * max(0.0, self.value(x)) * self.gradient(x)

    @property
    def uses_attitude(self) -> bool:
        """True if ``f`` depends on an Euler angle."""
        return any(index >= 3 for index in self.indices)


def offset(x, c) -> np.ndarray:
    """``x - c`` (6,) (or (N, 6), row by row), its Euler-angle components (3-5) wrapped to [-pi, pi).

    An attitude bound is measured the short way round: a yaw band centred
    on pi contains psi = -pi + 0.01 rad.
    """
    s = np.asarray(x, float) - c
    s[..., 3:] -= 2.0 * np.pi * np.floor((s[..., 3:] + np.pi) / (2.0 * np.pi))
    return s


class QuadraticObjective(Objective):
    """``f(x) = s^T A s + b^T s + d`` with ``s = x - c`` (see :func:`offset`).

    Args:
        name: label.
        indices: components it depends on.
        gain: ``k_p``.
        A: (6, 6) symmetric, zero outside ``indices``.
        b: (6,), zero outside ``indices``.
        c: (6,) reference point (eq. 7's ``eta_o``).
        d: constant.
        excess: ``s -> distance outside`` for this shape, from the offset
            ``s`` (6,) or the offsets (N, 6) of several points.
        shape: ``"paper"`` or ``"distance"`` (:data:`SHAPES`).
    """

    def __init__(self, name, indices, gain, A, b, c, d, excess: Callable[[np.ndarray], float], shape: str = "paper"):
        super().__init__(name, indices, gain)
        self.A, self.b, self.c, self.d = np.asarray(A, float), np.asarray(b, float), np.asarray(c, float), float(d)
        self._excess = excess
        self.shape = choice(shape, SHAPES, field="potential", source=name, error=RegionError)
        #: this objective alone, stacked for :func:`~uvms_pin.kernels.quadratic_potentials`
        self.stack = stacked([self])
        self._kernel = None

    def _potential(self, x) -> tuple[float, float, np.ndarray]:
        """``(P, f, dP/dx)`` at ``x`` (6,), by the compiled kernel the region sets and the control law use."""
        x = np.array(x, dtype=float).reshape(6)
        value, potential, gradient = np.zeros(1), np.zeros(1), np.zeros(6)
        if self._kernel is None:
            self._kernel = bind(quadratic_potentials, x, self.stack, value, potential, gradient)
        P = self._kernel(x, self.stack, value, potential, gradient)
        return P, float(value[0]), gradient

    def value(self, x):
        return self._potential(x)[1]

    def gradient(self, x):
        return 2.0 * self.A @ offset(x, self.c) + self.b

    def excess(self, x):
        distance = self._excess(offset(x, self.c))
        return float(distance) if np.ndim(distance) == 0 else distance

    def potential(self, x):
        return self._potential(x)[0]

    def potential_gradient(self, x):
        return self._potential(x)[2]


class FunctionObjective(Objective):
    """A user-supplied ``f`` and gradient on chosen components.

    The gradient is checked against central finite differences at the given
    sample points when the objective is built.

    Args:
        name: label.
        indices: components ``f`` takes, in order.
        gain: ``k_p``.
        function: ``f(y)`` of the selected components ``y = x[indices]``.
        gradient: ``df/dy``, same length as ``indices``.
        samples: points (in ``y``) where the gradient is checked.

    Raises:
        RegionError: no finite sample point, an ``f`` that is not a finite
            number there, or a gradient that is not finite or disagrees
            with finite differences.
    """

    #: Step and tolerance of the gradient check: central differences are
    #: accurate to O(h^2) ~ 1e-10 on smooth f, far below 1e-6.
    STEP, TOLERANCE = 1e-5, 1e-6

    def __init__(self, name, indices, gain, function, gradient, samples):
        super().__init__(name, indices, gain)
        self.function, self.user_gradient = function, gradient
        for y in self._samples(samples, len(indices)):
            self._check_gradient(y)

    def _samples(self, samples, n: int) -> np.ndarray:
        """The sample points (N, n), N >= 1, all finite: without one the gradient would go unchecked."""
        reason = f"must be one or more points of {n} finite numbers"
        if samples is None or isinstance(samples, (str, bytes, dict)):
            raise RegionError(reason, source=self.name, field="samples", value=samples)
        try:
            points = np.atleast_2d(np.asarray(samples, dtype=float))
        except (TypeError, ValueError):
            raise RegionError(reason, source=self.name, field="samples", value=samples) from None
        if points.ndim != 2 or points.shape[1] != n:
            raise RegionError(
                f"has shape {points.shape}, expected (N, {n})", source=self.name, field="samples", value=points.tolist()
            )
        if points.shape[0] == 0 or not np.all(np.isfinite(points)):
            raise RegionError(reason, source=self.name, field="samples", value=points.tolist())
        return points

    def _f(self, y) -> float:
        """The user's ``f(y)``, which must be a finite number (a 0-d array is one)."""
        value = self.function(y)
        if isinstance(value, np.ndarray) and value.shape == ():
            value = value[()]
        return number(value, field="function", source=self.name, error=RegionError)

    def _check_gradient(self, y):
        try:
            analytic = np.asarray(self.user_gradient(y), dtype=float)
        except (TypeError, ValueError):
            raise RegionError(
                f"must return {y.size} numbers", source=self.name, field="gradient", value=repr(self.user_gradient(y))
            ) from None
        if analytic.shape != y.shape:
            raise RegionError(
                f"returned shape {analytic.shape}, expected {y.shape}",
                source=self.name,
                field="gradient",
                value=analytic.tolist(),
            )
        if not np.all(np.isfinite(analytic)):
            raise RegionError(
                f"is not finite at {y.tolist()}", source=self.name, field="gradient", value=analytic.tolist()
            )
        self._f(y)
        numeric = np.array(
            [(self._f(y + self.STEP * e) - self._f(y - self.STEP * e)) / (2 * self.STEP) for e in np.eye(y.size)]
        )
        error = np.abs(analytic - numeric).max()
        if error > self.TOLERANCE * max(1.0, np.abs(numeric).max()):
            raise RegionError(
                f"disagrees with finite differences by {error:.3g} at {y.tolist()} (numeric {numeric.tolist()})",
                source=self.name,
                field="gradient",
                value=analytic.tolist(),
            )

    def value(self, x):
        return float(self.function(np.asarray(x, float)[list(self.indices)]))

    def gradient(self, x):
        full = np.zeros(6)
        full[list(self.indices)] = self.user_gradient(np.asarray(x, float)[list(self.indices)])
        return full

    def excess(self, x):
        """First-order estimate ``f / |grad f|`` outside, 0 inside."""
        if np.ndim(x) == 2:
            return np.array([self.excess(row) for row in x])
        f = self.value(x)
        return 0.0 if f <= 0 else f / max(np.linalg.norm(self.gradient(x)), 1e-300)


def stacked(objectives: Sequence[QuadraticObjective]) -> QuadraticStack:
    """The quadratic ``objectives``, in their order, as one :class:`~uvms_pin.kernels.QuadraticStack` for the
    compiled kernels (and, through :func:`uvms_pin.native.quadratic_stack`, the native ones)."""
    return QuadraticStack(
        A=np.array([o.A for o in objectives]).reshape(-1, 6, 6),
        b=np.array([o.b for o in objectives]).reshape(-1, 6),
        c=np.array([o.c for o in objectives]).reshape(-1, 6),
        d=np.array([o.d for o in objectives], dtype=float),
        gain=np.array([o.gain for o in objectives], dtype=float),
        shape=np.array([SHAPES[o.shape] for o in objectives], dtype=np.int64),
    )
