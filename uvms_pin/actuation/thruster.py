"""One thruster: where it pushes, and the chain from its command to its thrust.

The chain is UUV Simulator's (``uuv_gazebo_plugins/src/ThrusterPlugin.cc``,
``ThrusterPlugin::Update``), for a command ``c`` and rotor state ``s``:

1. clamp: ``c`` to ``command_clamp`` (in command units, before the gain);
2. gain: the dynamics input ``u = gain * clamp(c)``;
3. rotor dynamics: ``ds/dt = rate(s, u)`` (:mod:`uvms_pin.actuation.rotor`);
4. rotor speed ``w = propeller_efficiency * rotor_speed(s, u)`` (rad/s);
5. thrust ``T = thrust_efficiency * conversion(w)`` (:mod:`uvms_pin.actuation.conversion`),
   clamped to ``thrust_limits`` (N);
6. the force ``T * direction`` at ``position``, both in the vehicle's body
   frame (FRD, about the body origin): the thruster link's origin and the
   thruster joint's axis there, which is the link's x axis in every UUV
   Simulator description.

:func:`thruster_matrix` stacks the thrusters' unit wrenches into the (6, m)
map from thrusts to the body wrench ``[F; M]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ParameterError
from ..validation import integer, number, string, vector
from .conversion import ThrustConversion
from .rotor import RotorDynamics

__all__ = ["UNLIMITED", "Thruster", "thruster_matrix"]

#: The limits of a clamp that the description does not give (UUV Simulator's default: none).
UNLIMITED = (-np.inf, np.inf)
#: How far from unit length a direction may be (it is normalised when read; this is round-off).
_UNIT_TOLERANCE = 1e-9


def _scaled(efficiency: float, value):
    """``efficiency * value``, with 0 for a zero efficiency even where ``value`` is infinite."""
    value = np.asarray(value, dtype=float)
    return np.zeros_like(value) if efficiency == 0 else efficiency * value


@dataclass(frozen=True, eq=False)
class Thruster:
    """A thruster on the vehicle's body.

    Attributes:
        name: the plugin's name (``rexrov_0_thruster_model``).
        link: the thruster link, which carries the force.
        joint: the thruster joint (a fixed frame in the model: not a degree of freedom).
        thruster_id: ``<thrusterID>``.
        position: (3,) the link's origin in the body frame (FRD), from the body origin (m).
        direction: (3,) the unit thrust axis in the body frame (FRD).
        dynamics: the rotor model.
        conversion: the thrust curve.
        command_clamp: ``(min, max)`` of the command, before the gain
            (``<clampMin>``, ``<clampMax>``); unlimited by default.
        gain: ``<gain>``, non-zero (1 by default).
        thrust_limits: ``(min, max)`` of the thrust (N) (``<thrustMin>``,
            ``<thrustMax>``); unlimited by default.
        thrust_efficiency: ``<thrust_efficiency>`` in [0, 1]: scales the thrust.
        propeller_efficiency: ``<propeller_efficiency>`` in [0, 1]: scales the
            rotor speed that reaches the conversion.
        source: the file it was read from, for messages.
    """

    name: str
    link: str
    joint: str
    thruster_id: int
    position: np.ndarray
    direction: np.ndarray
    dynamics: RotorDynamics
    conversion: ThrustConversion
    command_clamp: tuple[float, float] = UNLIMITED
    gain: float = 1.0
    thrust_limits: tuple[float, float] = UNLIMITED
    thrust_efficiency: float = 1.0
    propeller_efficiency: float = 1.0
    source: str = "<memory>"

    def __post_init__(self):
        string(self.name, field="thruster name", source=self.source, error=ParameterError)
        where = f"thruster '{self.name}'"
        set_ = object.__setattr__
        set_(
            self,
            "thruster_id",
            integer(self.thruster_id, field=f"{where} <thrusterID>", source=self.source, error=ParameterError),
        )
        for name, kind in (("dynamics", RotorDynamics), ("conversion", ThrustConversion)):
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(
                    f"must be a {kind.__name__}",
                    source=self.source,
                    field=f"{where} {name}",
                    value=type(getattr(self, name)).__name__,
                )
        for name in ("position", "direction"):
            value = vector(getattr(self, name), 3, field=f"{where} {name}", source=self.source, error=ParameterError)
            value.setflags(write=False)
            set_(self, name, value)
        if abs(np.linalg.norm(self.direction) - 1.0) > _UNIT_TOLERANCE:
            raise ParameterError(
                "must be a unit vector", source=self.source, field=f"{where} direction", value=self.direction.tolist()
            )
        set_(self, "command_clamp", self._interval("command_clamp", "<clampMin>", "<clampMax>"))
        set_(self, "thrust_limits", self._interval("thrust_limits", "<thrustMin>", "<thrustMax>"))
        set_(self, "gain", number(self.gain, field=f"{where} <gain>", source=self.source, error=ParameterError))
        if self.gain == 0:
            raise ParameterError(
                "must be non-zero (a zero gain makes the thruster deaf to its command)",
                source=self.source,
                field=f"{where} <gain>",
                value=self.gain,
            )
        for name in ("thrust_efficiency", "propeller_efficiency"):
            value = number(
                getattr(self, name), field=f"{where} <{name}>", source=self.source, error=ParameterError, minimum=0.0
            )
            if value > 1.0:
                raise ParameterError("must be in [0, 1]", source=self.source, field=f"{where} <{name}>", value=value)
            set_(self, name, value)

    def _interval(self, name: str, low_tag: str, high_tag: str) -> tuple[float, float]:
        where = f"thruster '{self.name}'"
        pair = getattr(self, name)
        if isinstance(pair, (str, bytes, dict)) or not isinstance(pair, Sequence) or len(pair) != 2:
            raise ParameterError(
                f"must be a pair (min, max) ({low_tag}, {high_tag})",
                source=self.source,
                field=f"{where} {name}",
                value=pair,
            )
        low, high = pair
        low = number(low, field=f"{where} {low_tag}", source=self.source, error=ParameterError, finite=False)
        high = number(high, field=f"{where} {high_tag}", source=self.source, error=ParameterError, finite=False)
        if low > high:
            raise ParameterError(
                f"is above {high_tag} = {high:g}", source=self.source, field=f"{where} {low_tag}", value=low
            )
        return low, high

    # -- the chain, stage by stage (elementwise on arrays) ----------------------
    def same_chain(self, other: Thruster) -> bool:
        """Whether ``other`` turns commands into thrust as this one does (wherever it sits):
        the chain's methods then serve both at once, on arrays."""
        return all(
            getattr(self, name) == getattr(other, name)
            for name in (
                "dynamics",
                "conversion",
                "command_clamp",
                "gain",
                "thrust_limits",
                "thrust_efficiency",
                "propeller_efficiency",
            )
        )

    @property
    def state_size(self) -> int:
        """Rotor states this thruster adds to a simulation's state (0 or 1)."""
        return self.dynamics.state_size

    @property
    def command_limits(self) -> tuple[float, float]:
        """``(min, max)`` of the dynamics input, after the clamp and the gain."""
        ends = sorted(self.gain * bound for bound in self.command_clamp)
        return float(ends[0]), float(ends[1])

    def dynamics_input(self, command):
        """``u = gain * clamp(command)``: what the rotor dynamics see."""
        return self.gain * np.clip(np.asarray(command, dtype=float), *self.command_clamp)

    def state_rate(self, state, command):
        """``ds/dt`` (rad/s^2) of the rotor state under ``command``."""
        return self.dynamics.rate(state, self.dynamics_input(command))

    def rotor_speed(self, state, command):
        """The rotor speed (rad/s) that reaches the conversion (after the propeller efficiency)."""
        return _scaled(self.propeller_efficiency, self.dynamics.rotor_speed(state, self.dynamics_input(command)))

    def thrust(self, state, command):
        """The thrust (N) at rotor state ``state`` under ``command``, clamped to ``thrust_limits``."""
        return self._thrust_of_speed(self.rotor_speed(state, command))

    def response(self, state, command):
        """``(thrust(state, command), state_rate(state, command))``, the dynamics input worked out once."""
        u = self.dynamics_input(command)
        speed = _scaled(self.propeller_efficiency, self.dynamics.rotor_speed(state, u))
        return self._thrust_of_speed(speed), self.dynamics.rate(state, u)

    def _thrust_of_speed(self, rotor_speed):
        return np.clip(_scaled(self.thrust_efficiency, self.conversion.thrust(rotor_speed)), *self.thrust_limits)

    # -- steady state and its inverse ---------------------------------------------
    def steady_state(self, command):
        """The rotor state at rest under a held ``command``."""
        return self.dynamics.steady_state(self.dynamics_input(command))

    def steady_thrust(self, command):
        """The thrust (N) once the rotor has settled under a held ``command``."""
        speed = _scaled(self.propeller_efficiency, self.dynamics.steady_state(self.dynamics_input(command)))
        return self._thrust_of_speed(speed)

    @cached_property
    def thrust_range(self) -> tuple[float, float]:
        """``(min, max)`` steady thrust (N): the thrust limits, narrowed by what the command clamp
        and the conversion can reach (every stage of the chain is monotonic)."""
        ends = sorted(float(self.steady_thrust(bound)) for bound in self.command_clamp)
        return ends[0], ends[1]

    def command_for(self, thrust):
        """The held command whose steady thrust is ``thrust`` (N), clipped to :attr:`thrust_range`.

        This is the inverse an allocation uses to turn thrusts into commands
        (UUV Simulator's thruster manager inverts the thrust curve alone; here
        the gain, the efficiencies and the rotor's steady state are inverted
        too). A thruster whose efficiencies leave it no thrust gets command 0.
        """
        low, high = self.thrust_range
        thrust = np.clip(np.asarray(thrust, dtype=float), low, high)
        if low == high:
            return np.clip(np.zeros_like(thrust), *self.command_clamp)
        speed = self.conversion.rotor_speed_for(thrust / self.thrust_efficiency) / self.propeller_efficiency
        return np.clip(self.dynamics.steady_input(speed) / self.gain, *self.command_clamp)

    # -- the wrench ------------------------------------------------------------------
    @property
    def unit_wrench(self) -> np.ndarray:
        """``[d; p x d]`` (6,): the body wrench of 1 N of thrust, about the body origin (FRD)."""
        return np.r_[self.direction, np.cross(self.position, self.direction)]


def thruster_matrix(thrusters) -> np.ndarray:
    """The (6, m) map from thrusts (N) to the body wrench ``[F; M]`` (N, N m) about the body origin, FRD.

    Column ``i`` is thruster ``i``'s unit wrench ``[d_i; p_i x d_i]``: the
    thrust configuration matrix ``T`` of ``tau = T K u`` (Fossen, *Guidance and
    Control of Ocean Vehicles*, 1994). UUV Simulator's thruster manager builds
    the same columns in the FLU base link.

    Args:
        thrusters: a sequence of :class:`Thruster` s (``robot.thrusters``).

    Raises:
        ParameterError: not a sequence of thrusters.
    """
    if not isinstance(thrusters, Sequence) or not all(isinstance(thruster, Thruster) for thruster in thrusters):
        raise ParameterError(
            "must be a sequence of Thruster (robot.thrusters)",
            source="thruster_matrix",
            field="thrusters",
            value=thrusters,
        )
    columns = [thruster.unit_wrench for thruster in thrusters]
    return np.array(columns, dtype=float).reshape(len(columns), 6).T.copy()
