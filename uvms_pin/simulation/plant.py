"""The plant: the robot, the water it moves in, and its actuators (:class:`Plant`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..actuation import Actuation
from ..currents import Current
from ..currents import checked as checked_current
from ..errors import StateError
from ..robot import Robot

__all__ = ["Actuated", "Plant"]


@dataclass(frozen=True)
class Plant:
    """What a controller drives: a robot, in a current or still water, through its actuators or directly.

    Attributes:
        robot: the :class:`~uvms_pin.robot.Robot`.
        current: an ocean current (:mod:`uvms_pin.currents`), or None for still water.
        actuation: an :class:`~uvms_pin.actuation.Actuation` between the
            controller and the robot (allocation, rotor dynamics, effort
            limits), or None to apply the controller's force as it is.
    """

    robot: Robot
    current: Current | None = None
    actuation: Actuation | None = None

    @classmethod
    def checked(cls, robot, current=None, actuation=None, source: str = "simulate") -> Plant:
        """The plant of these arguments, each checked by its name; ``actuation`` may name an allocator.

        Raises:
            StateError: not a robot, not a current, or an actuation that is not one, or is for another robot.
        """
        if not isinstance(robot, Robot):
            raise StateError("must be a uvms_pin Robot", source=source, field="robot", value=type(robot).__name__)
        return cls(robot, checked_current(current, source), _actuation(robot, actuation, source))

    @property
    def rotor_size(self) -> int:
        """The rotor and fin states the actuation adds to the integrated state (0 without one)."""
        return 0 if self.actuation is None else self.actuation.state_size

    def describe(self) -> dict:
        """The current and the actuation, JSON-able (a result's metadata holds them)."""
        return {
            "current": None if self.current is None else self.current.describe(),
            "actuation": None if self.actuation is None else self.actuation.describe(),
        }


@dataclass(frozen=True)
class Actuated:
    """What the actuators did at one evaluation (N, N m; commands in the thrusters' units, fin angles in rad).

    Attributes:
        requested: (nv,) the controller's force (for a controller that
            commands the actuators itself, the applied force).
        commands: (m,) the thruster commands.
        thrusts: (m,) the thrusts the rotors deliver.
        applied: (nv,) the generalized force that reaches the plant.
        rotor_rate: the rotor and fin states' rates.
        saturated: True when the allocation put a thrust or a fin angle at a
            limit (or the controller's own commands ask for more than an actuator gives).
        fin_commands: (k,) the fin commands (rad).
        fin_angles: (k,) the fins' angles (rad).
        fin_forces: (k, 3) each fin's lift and drag in the body frame (N, FRD), acting at the fin.
    """

    requested: np.ndarray
    commands: np.ndarray
    thrusts: np.ndarray
    applied: np.ndarray
    rotor_rate: np.ndarray
    saturated: bool
    fin_commands: np.ndarray
    fin_angles: np.ndarray
    fin_forces: np.ndarray


def _actuation(robot, actuation, source: str):
    """The run's :class:`~uvms_pin.actuation.Actuation` (built from an allocator's name), or None."""
    if actuation is None or isinstance(actuation, Actuation):
        if actuation is not None and actuation.robot is not robot and actuation.robot.nv != robot.nv:
            raise StateError(
                f"is for a robot with nv = {actuation.robot.nv}, not {robot.nv}",
                source=source,
                field="actuation",
                value=actuation.robot.name,
            )
        return actuation
    if isinstance(actuation, str):
        return Actuation(robot, actuation)
    raise StateError(
        "must be an Actuation, the name of an allocator, or None",
        source=source,
        field="actuation",
        value=type(actuation).__name__,
    )
