"""Rotor dynamics of a thruster: UUV Simulator's ``<dynamics>`` types as continuous-time models.

Each model takes the *dynamics input* ``u`` (the thruster command after its
clamp and gain, :class:`~uvms_pin.actuation.thruster.Thruster`) and has a
state ``s``, by convention the rotor's angular velocity (rad/s), which the
conversion turns into thrust (:mod:`uvms_pin.actuation.conversion`):

================  ===========================================  =============
``<type>``        model                                        state
================  ===========================================  =============
``ZeroOrder``     ``s = u`` (no lag)                           none
``FirstOrder``    ``tau s' = u - s``                           ``s`` (rad/s)
``Yoerger``       ``s' = beta u - alpha s |s|``                ``s`` (rad/s)
``Bessa``         ``Jmsp s' = (Kt/Rm) u - Kv1 s - Kv2 s |s|``  ``s`` (rad/s)
================  ===========================================  =============

Sources: UUV Simulator, ``uuv_gazebo_plugins/src/Dynamics.cc``; Yoerger,
Cooke & Slotine, "The influence of thruster dynamics on underwater vehicle
behavior and their incorporation into control system design", IEEE J.
Oceanic Eng. 15(3), 1990 (the one-state model); Bessa, Dutra & Kreuzer,
"Thruster dynamics compensation for the positioning of underwater robotic
vehicles through a fuzzy sliding mode based approach", ABCM Symposium Series
in Mechatronics 2, 2006 (the motor model: ``u`` a voltage, ``Kt`` the torque
constant, ``Rm`` the winding resistance, ``Jmsp`` the inertia of motor, shaft
and propeller, ``Kv1`` and ``Kv2`` the linear and quadratic drag of the rotor).

Here every model is an ODE whose state joins the simulation's state, so the
integrator's own step control applies to it. UUV Simulator instead steps
each model once per physics step: ``FirstOrder`` with its exact step for a
held input, ``Yoerger`` and ``Bessa`` with an explicit Euler step whose length
is the time since the *first* call (their previous time is never updated),
which is too fast at first and unstable later (docs/thrusters.md).

Every method works elementwise on numpy arrays, so one model can serve
several thrusters at once.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field, fields
from typing import ClassVar

import numpy as np

from ..errors import ParameterError
from ..validation import number

__all__ = [
    "ROTOR_DYNAMICS",
    "BessaDynamics",
    "FirstOrderDynamics",
    "RotorDynamics",
    "YoergerDynamics",
    "ZeroOrderDynamics",
]


def checked_parameter(value, tag: str, source: str, where: str, *, positive: bool = False, minimum=None) -> float:
    """A finite parameter, or a ParameterError naming the file (``source``) and the tag (``where <tag>``)."""
    return number(
        value, field=f"{where}<{tag}>", source=source, error=ParameterError, positive=positive, minimum=minimum
    )


@dataclass(frozen=True)
class RotorDynamics(ABC):
    """A rotor model: the state's rate, the rotor speed, and the steady state.

    Class attributes:
        uuv_type: the ``<dynamics><type>`` that names it in a URDF.
        tags: its parameter tags, in the constructor's order.
        table_tags: those of them that hold a list of numbers (none).
        state_size: 0 (no state) or 1 (the rotor speed).

    Attributes:
        source, where: where the parameters came from (a file, and the
            plugin and tag path in it), for error messages only.
    """

    uuv_type: ClassVar[str]
    tags: ClassVar[tuple[str, ...]]
    table_tags: ClassVar[frozenset[str]] = frozenset()
    state_size: ClassVar[int] = 1

    source: str = field(default="<memory>", kw_only=True, compare=False, repr=False)
    where: str = field(default="", kw_only=True, compare=False, repr=False)

    def _parameter(self, name: str, tag: str, **bounds):
        object.__setattr__(self, name, checked_parameter(getattr(self, name), tag, self.source, self.where, **bounds))

    @abstractmethod
    def rate(self, state, command):
        """``ds/dt`` (rad/s^2) at rotor state ``state`` (rad/s) under the dynamics input ``command``."""

    def rotor_speed(self, state, command):
        """The rotor speed (rad/s): the state (the input itself when there is none)."""
        return np.asarray(state, dtype=float)

    def steady_state(self, command):
        """The state at rest under a held input, ``s`` with ``rate(s, u) = 0``; ``+-inf`` for an infinite input."""
        command = np.asarray(command, dtype=float)
        finite = np.isfinite(command)
        return np.where(finite, self._steady_state(np.where(finite, command, 0.0)), command)

    @abstractmethod
    def _steady_state(self, command):
        """:meth:`steady_state` for finite inputs."""

    @abstractmethod
    def steady_input(self, rotor_speed):
        """The held input whose steady state is ``rotor_speed`` (the inverse of :meth:`steady_state`)."""

    def parameters(self) -> dict[str, float]:
        """``{tag: value}``, as a URDF block writes them."""
        return {tag: getattr(self, name) for tag, name in zip(self.tags, self._names())}

    def _names(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self) if f.name not in ("source", "where"))


@dataclass(frozen=True)
class ZeroOrderDynamics(RotorDynamics):
    """No lag: the rotor speed is the input (``ZeroOrder``, Dynamics.cc)."""

    uuv_type: ClassVar[str] = "ZeroOrder"
    tags: ClassVar[tuple[str, ...]] = ()
    state_size: ClassVar[int] = 0

    def rate(self, state, command):
        return np.zeros(np.shape(command))

    def rotor_speed(self, state, command):
        return np.asarray(command, dtype=float)

    def _steady_state(self, command):
        return command

    def steady_input(self, rotor_speed):
        return np.asarray(rotor_speed, dtype=float)


@dataclass(frozen=True)
class FirstOrderDynamics(RotorDynamics):
    """``tau ds/dt = u - s`` (``FirstOrder``, Dynamics.cc): a unit-gain lag.

    Args:
        time_constant: ``tau`` (s), > 0 (``<timeConstant>``; ``ZeroOrder`` is the lag-free model).
    """

    uuv_type: ClassVar[str] = "FirstOrder"
    tags: ClassVar[tuple[str, ...]] = ("timeConstant",)

    time_constant: float

    def __post_init__(self):
        self._parameter("time_constant", "timeConstant", positive=True)

    def rate(self, state, command):
        return (np.asarray(command, dtype=float) - state) / self.time_constant

    def _steady_state(self, command):
        return command

    def steady_input(self, rotor_speed):
        return np.asarray(rotor_speed, dtype=float)


@dataclass(frozen=True)
class YoergerDynamics(RotorDynamics):
    """``ds/dt = beta u - alpha s |s|`` (``Yoerger``; Yoerger, Cooke & Slotine 1990).

    ``u`` is torque-like; at rest ``beta u = alpha s |s|``.

    Args:
        alpha: ``alpha`` (1/rad), > 0 (``<alpha>``).
        beta: ``beta`` (rad/s^2 per unit input), > 0 (``<beta>``).
    """

    uuv_type: ClassVar[str] = "Yoerger"
    tags: ClassVar[tuple[str, ...]] = ("alpha", "beta")

    alpha: float
    beta: float

    def __post_init__(self):
        self._parameter("alpha", "alpha", positive=True)
        self._parameter("beta", "beta", positive=True)

    def rate(self, state, command):
        state = np.asarray(state, dtype=float)
        return self.beta * np.asarray(command, dtype=float) - self.alpha * state * np.abs(state)

    def _steady_state(self, command):
        return np.sign(command) * np.sqrt(self.beta * np.abs(command) / self.alpha)

    def steady_input(self, rotor_speed):
        rotor_speed = np.asarray(rotor_speed, dtype=float)
        return self.alpha * rotor_speed * np.abs(rotor_speed) / self.beta


@dataclass(frozen=True)
class BessaDynamics(RotorDynamics):
    """``Jmsp ds/dt = (Kt/Rm) u - Kv1 s - Kv2 s |s|`` (``Bessa``; Bessa, Dutra & Kreuzer 2006).

    ``u`` is the motor voltage (V).

    Args:
        Jmsp: inertia of motor, shaft and propeller (kg m^2), > 0.
        Kv1: linear rotor drag (N m s/rad), >= 0.
        Kv2: quadratic rotor drag (N m s^2/rad^2), >= 0; ``Kv1 + Kv2 > 0``,
            or the rotor would accelerate for ever.
        Kt: motor torque constant (N m/A), > 0.
        Rm: winding resistance (ohm), > 0.
    """

    uuv_type: ClassVar[str] = "Bessa"
    tags: ClassVar[tuple[str, ...]] = ("Jmsp", "Kv1", "Kv2", "Kt", "Rm")

    Jmsp: float
    Kv1: float
    Kv2: float
    Kt: float
    Rm: float

    def __post_init__(self):
        for name in ("Jmsp", "Kt", "Rm"):
            self._parameter(name, name, positive=True)
        for name in ("Kv1", "Kv2"):
            self._parameter(name, name, minimum=0.0)
        if self.Kv1 + self.Kv2 == 0:
            raise ParameterError(
                "and <Kv2> are both 0: the rotor would have no drag and no steady speed",
                source=self.source,
                field=f"{self.where}<Kv1>",
                value=self.Kv1,
            )

    def rate(self, state, command):
        state = np.asarray(state, dtype=float)
        torque = (
            self.Kt / self.Rm * np.asarray(command, dtype=float) - self.Kv1 * state - self.Kv2 * state * np.abs(state)
        )
        return torque / self.Jmsp

    def _steady_state(self, command):
        # Kv2 s|s| + Kv1 s = c, solved in the form without cancellation (and valid for Kv2 = 0)
        c = self.Kt / self.Rm * command
        denominator = self.Kv1 + np.sqrt(self.Kv1**2 + 4.0 * self.Kv2 * np.abs(c))  # 0 only for Kv1 = 0 at rest
        return np.where(denominator > 0, 2.0 * c / np.where(denominator > 0, denominator, 1.0), 0.0)

    def steady_input(self, rotor_speed):
        rotor_speed = np.asarray(rotor_speed, dtype=float)
        return self.Rm / self.Kt * (self.Kv1 * rotor_speed + self.Kv2 * rotor_speed * np.abs(rotor_speed))


#: The models by their ``<dynamics><type>``.
ROTOR_DYNAMICS: dict[str, type[RotorDynamics]] = {
    cls.uuv_type: cls for cls in (ZeroOrderDynamics, FirstOrderDynamics, YoergerDynamics, BessaDynamics)
}
