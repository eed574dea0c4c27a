"""Thrust from rotor speed: UUV Simulator's ``<conversion>`` types, and their inverses.

================  =====================================================  ==========================
``<type>``        thrust ``T(w)`` (N) of the rotor speed ``w`` (rad/s)   parameters
================  =====================================================  ==========================
``Basic``         ``k w |w|``                                            ``rotorConstant`` k > 0
``Bessa``         ``kL (b - dL)`` if ``b <= dL``; ``kR (b - dR)`` if     ``rotorConstantL`` kL > 0,
                  ``b >= dR``; 0 between, with ``b = w |w|``             ``rotorConstantR`` kR > 0,
                                                                         ``deltaL`` dL <= 0,
                                                                         ``deltaR`` dR >= 0
``LinearInterp``  linear interpolation in a table, held at its ends      ``inputValues`` (rad/s,
                                                                         increasing),
                                                                         ``outputValues`` (N)
================  =====================================================  ==========================

Source: UUV Simulator, ``uuv_gazebo_plugins/src/ThrusterConversionFcn.cc``;
the dead zone is Bessa, Dutra & Kreuzer (2006). The dead-zone thresholds act
on ``w |w|`` (rad^2/s^2), not on ``w``.

The inverse, :meth:`ThrustConversion.rotor_speed_for`, is what an allocation
uses to turn a thrust into a command. Where several speeds give the same
thrust (the dead zone, a flat stretch of a table), it returns the one closest
to zero, so that no thrust means a stopped rotor.

Every method works elementwise on numpy arrays.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..errors import ParameterError
from .rotor import checked_parameter

__all__ = ["THRUST_CONVERSIONS", "BasicConversion", "DeadZoneConversion", "LinearInterpConversion", "ThrustConversion"]


def _signed_root(b):
    """``w`` with ``w |w| = b``."""
    return np.sign(b) * np.sqrt(np.abs(b))


@dataclass(frozen=True)
class ThrustConversion(ABC):
    """A thrust curve ``T(w)``, non-decreasing, and its inverse.

    Class attributes:
        uuv_type: the ``<conversion><type>`` that names it in a URDF.
        tags: its parameter tags, in the constructor's order.
        table_tags: those of them that hold a list of numbers.
    """

    uuv_type: ClassVar[str]
    tags: ClassVar[tuple[str, ...]]
    table_tags: ClassVar[frozenset[str]] = frozenset()

    source: str = field(default="<memory>", kw_only=True, compare=False, repr=False)
    where: str = field(default="", kw_only=True, compare=False, repr=False)

    def _parameter(self, name: str, tag: str, **bounds):
        object.__setattr__(self, name, checked_parameter(getattr(self, name), tag, self.source, self.where, **bounds))

    @abstractmethod
    def thrust(self, rotor_speed):
        """Thrust (N) at rotor speed ``rotor_speed`` (rad/s); ``+-inf`` speeds give the curve's ends."""

    @abstractmethod
    def rotor_speed_for(self, thrust):
        """A rotor speed (rad/s) that gives ``thrust`` (N), the one closest to 0 where several do.

        A thrust beyond the curve's range gives the speed of the nearest end.
        """


@dataclass(frozen=True)
class BasicConversion(ThrustConversion):
    """``T = k w |w|`` (``Basic``).

    Args:
        rotor_constant: ``k`` (N s^2/rad^2), > 0 (``<rotorConstant>``).
    """

    uuv_type: ClassVar[str] = "Basic"
    tags: ClassVar[tuple[str, ...]] = ("rotorConstant",)

    rotor_constant: float

    def __post_init__(self):
        self._parameter("rotor_constant", "rotorConstant", positive=True)

    def thrust(self, rotor_speed):
        rotor_speed = np.asarray(rotor_speed, dtype=float)
        return self.rotor_constant * rotor_speed * np.abs(rotor_speed)

    def rotor_speed_for(self, thrust):
        return _signed_root(np.asarray(thrust, dtype=float) / self.rotor_constant)


@dataclass(frozen=True)
class DeadZoneConversion(ThrustConversion):
    """Bessa's dead zone (``Bessa``): no thrust while ``dL < w |w| < dR``.

    Args:
        rotor_constant_l: ``kL`` (N s^2/rad^2), > 0, below the dead zone (``<rotorConstantL>``).
        rotor_constant_r: ``kR`` (N s^2/rad^2), > 0, above it (``<rotorConstantR>``).
        delta_l: ``dL`` (rad^2/s^2), <= 0 (``<deltaL>``).
        delta_r: ``dR`` (rad^2/s^2), >= 0 (``<deltaR>``).
    """

    uuv_type: ClassVar[str] = "Bessa"
    tags: ClassVar[tuple[str, ...]] = ("rotorConstantL", "rotorConstantR", "deltaL", "deltaR")

    rotor_constant_l: float
    rotor_constant_r: float
    delta_l: float
    delta_r: float

    def __post_init__(self):
        self._parameter("rotor_constant_l", "rotorConstantL", positive=True)
        self._parameter("rotor_constant_r", "rotorConstantR", positive=True)
        self._parameter("delta_l", "deltaL")
        self._parameter("delta_r", "deltaR", minimum=0.0)
        if self.delta_l > 0:
            raise ParameterError(
                "must be <= 0 (the lower edge of the dead zone, in rad^2/s^2)",
                source=self.source,
                field=f"{self.where}<deltaL>",
                value=self.delta_l,
            )

    def thrust(self, rotor_speed):
        rotor_speed = np.asarray(rotor_speed, dtype=float)
        b = rotor_speed * np.abs(rotor_speed)
        below = self.rotor_constant_l * (np.minimum(b, self.delta_l) - self.delta_l)
        above = self.rotor_constant_r * (np.maximum(b, self.delta_r) - self.delta_r)
        return below + above

    def rotor_speed_for(self, thrust):
        thrust = np.asarray(thrust, dtype=float)
        b = np.where(
            thrust > 0,
            thrust / self.rotor_constant_r + self.delta_r,
            np.where(thrust < 0, thrust / self.rotor_constant_l + self.delta_l, 0.0),
        )
        return _signed_root(b)


@dataclass(frozen=True)
class LinearInterpConversion(ThrustConversion):
    """A thrust table, interpolated linearly and held at its ends (``LinearInterp``).

    UUV Simulator sorts the table by input itself (a ``std::map``) and keeps
    the last of two equal inputs; here the inputs must be given increasing,
    so that a typing error is caught rather than reordered. The outputs must
    be monotonic (a thrust curve that folds back has no inverse for the
    allocation); flat stretches, such as a dead zone, are allowed.

    Args:
        input_values: rotor speeds (rad/s), at least two, strictly increasing (``<inputValues>``).
        output_values: thrusts (N), as many, monotonic (``<outputValues>``).
    """

    uuv_type: ClassVar[str] = "LinearInterp"
    tags: ClassVar[tuple[str, ...]] = ("inputValues", "outputValues")
    table_tags: ClassVar[frozenset[str]] = frozenset(tags)

    input_values: np.ndarray
    output_values: np.ndarray

    def __post_init__(self):
        inputs, outputs = (self._table(name, tag) for name, tag in zip(("input_values", "output_values"), self.tags))
        if inputs.size != outputs.size:
            raise self._error(
                "outputValues",
                outputs,
                f"has {outputs.size} values and <inputValues> {inputs.size}: a table needs one thrust per speed",
            )
        if inputs.size < 2:
            raise self._error("inputValues", inputs, "needs at least two points")
        if np.any(np.diff(inputs) <= 0):
            raise self._error("inputValues", inputs, "must be strictly increasing (sorted rotor speeds, each once)")
        steps = np.diff(outputs)
        if np.any(steps > 0) and np.any(steps < 0):
            raise self._error(
                "outputValues", outputs, "must be monotonic: a thrust curve that folds back has no inverse"
            )
        # an increasing curve is stored as it is, a decreasing one mirrored (T -> -T) for the inverse
        object.__setattr__(self, "_sign", -1.0 if np.any(steps < 0) else 1.0)

    def _error(self, tag, values, reason) -> ParameterError:
        return ParameterError(
            reason, source=self.source, field=f"{self.where}<{tag}>", value=np.asarray(values).tolist()
        )

    def _table(self, name: str, tag: str) -> np.ndarray:
        try:
            values = np.array(getattr(self, name), dtype=float).ravel()
        except (TypeError, ValueError):
            raise self._error(tag, getattr(self, name), "is not a list of numbers") from None
        if not np.all(np.isfinite(values)):
            raise self._error(tag, values, "has a NaN or infinite value")
        values.setflags(write=False)
        object.__setattr__(self, name, values)
        return values

    def thrust(self, rotor_speed):
        return np.interp(np.asarray(rotor_speed, dtype=float), self.input_values, self.output_values)

    def rotor_speed_for(self, thrust):
        x, y = self.input_values, self._sign * self.output_values
        target = np.clip(self._sign * np.asarray(thrust, dtype=float), y[0], y[-1])
        # the preimage of a thrust is an interval [low, high] of speeds, a point but on a flat stretch:
        # low on the segment that ends at the first knot >= target, high on the one that starts at the last <= it
        first = np.searchsorted(y, target, side="left")
        last = np.searchsorted(y, target, side="right") - 1
        low = np.where(y[first] == target, x[first], _crossing(x, y, np.maximum(first - 1, 0), first, target))
        high = np.where(y[last] == target, x[last], _crossing(x, y, last, np.minimum(last + 1, y.size - 1), target))
        return np.clip(0.0, low, high)

    def __eq__(self, other):
        return (
            type(other) is type(self)
            and np.array_equal(self.input_values, other.input_values)
            and np.array_equal(self.output_values, other.output_values)
        )

    __hash__ = None


def _crossing(x, y, i, j, target):
    """The speed where segment ``(i, j)`` of the table crosses ``target`` (used where ``y[i] < target < y[j]``)."""
    rise = np.where(y[j] > y[i], y[j] - y[i], 1.0)
    return x[i] + (target - y[i]) / rise * (x[j] - x[i])


#: The conversions by their ``<conversion><type>``.
THRUST_CONVERSIONS: dict[str, type[ThrustConversion]] = {
    cls.uuv_type: cls for cls in (BasicConversion, DeadZoneConversion, LinearInterpConversion)
}
