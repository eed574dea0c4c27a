"""The path from a controller's generalized force to what the actuators produce.

For a robot with thrusters, :class:`Actuation` splits ``tau`` (nv,) into

* the vehicle's body wrench ``tau[:6]``, allocated to thrusts within their
  ranges (:mod:`uvms_pin.actuation.allocation`), and each thrust turned into
  the command that holds it once the rotor has settled
  (:meth:`Thruster.command_for <uvms_pin.actuation.Thruster.command_for>`);
* the arm's joint torques ``tau[6:]``, clipped to the URDF's
  ``<limit effort>`` (:attr:`Robot.effort_limits <uvms_pin.robot.Robot.effort_limits>`);

and then, for a simulation, gives the rotor states' rates under those
commands and the thrusts the rotors actually deliver, so that the wrench
reaching the plant lags and saturates as the thrusters do::

    command = actuation.command(tau)                      # allocation, once per evaluation
    s_dot = actuation.state_rate(s, command.commands)     # rotor states join the ODE state
    thrusts = actuation.thrusts(s, command.commands)
    tau_applied = actuation.generalized_force(thrusts, command.joint_torques)

The rotor states are stacked thruster by thruster (``state_size`` entries in
all; a ``ZeroOrder`` thruster has none). Thrusters with the same chain
(:meth:`Thruster.same_chain <uvms_pin.actuation.Thruster.same_chain>`), as
all eight of each bundled vehicle's are, are computed together, on arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from ..errors import ParameterError, StateError
from ..robot import Robot
from ..validation import choice, vector
from .allocation import ALLOCATORS, Allocation, Allocator

__all__ = ["Actuation", "ActuatorCommand"]


@dataclass(frozen=True)
class ActuatorCommand:
    """What the actuators are asked for, for one generalized force.

    Attributes:
        allocation: the thrust allocation of the body wrench.
        commands: (m,) the thruster commands that hold the allocated thrusts at steady state.
        joint_torques: (n,) the arm's torques, clipped to their effort limits (N m or N).
        tau: (nv,) ``[B f; joint torques]``: the generalized force once the rotors have settled.
        unrealised: (nv,) the requested ``tau`` minus :attr:`tau`.
    """

    allocation: Allocation
    commands: np.ndarray
    joint_torques: np.ndarray
    tau: np.ndarray
    unrealised: np.ndarray

    @property
    def thrusts(self) -> np.ndarray:
        """(m,) the allocated thrusts (N)."""
        return self.allocation.thrusts


class Actuation:
    """A robot's thrusters, their allocation and its arm's effort limits.

    Args:
        robot: a :class:`~uvms_pin.robot.Robot` with thrusters.
        allocator: an :class:`~uvms_pin.actuation.Allocator` built for
            ``robot``, or the name of one (:data:`~uvms_pin.actuation.ALLOCATORS`),
            built with :meth:`Allocator.for_robot`.

    Raises:
        ParameterError: not a robot, a robot without thrusters, or an
            allocator built for another number of thrusters.
    """

    def __init__(self, robot, allocator: Allocator | str = "bounded_least_squares"):
        if not isinstance(robot, Robot):
            raise ParameterError(
                "must be a uvms_pin Robot", source="Actuation", field="robot", value=type(robot).__name__
            )
        self.robot = robot
        self.thrusters = robot.thrusters
        if not self.thrusters:
            raise ParameterError(
                "has no thrusters (no thruster plugin in its description)",
                source="Actuation",
                field="robot",
                value=robot.name,
            )
        if isinstance(allocator, str):
            allocator = ALLOCATORS[
                choice(allocator, ALLOCATORS, field="allocator", source="Actuation", error=ParameterError)
            ].for_robot(robot)
        if not isinstance(allocator, Allocator) or allocator.matrix.shape != (6, len(self.thrusters)):
            shape = getattr(getattr(allocator, "matrix", None), "shape", type(allocator).__name__)
            raise ParameterError(
                f"must be an Allocator for this robot's {len(self.thrusters)} thrusters",
                source="Actuation",
                field="allocator",
                value=shape,
            )
        self.allocator = allocator
        self.matrix = robot.thruster_matrix()
        self.effort_limits = robot.effort_limits
        ends = np.cumsum([0, *(thruster.state_size for thruster in self.thrusters)]).tolist()
        #: thruster i's rotor states are ``state[slices[i]]``
        self.slices = tuple(slice(a, b) for a, b in pairwise(ends))
        self.state_size = ends[-1]
        #: (a thruster, the indices of the thrusters with its chain, and of their rotor states)
        self.groups = tuple(
            (
                self.thrusters[members[0]],
                np.array(members),
                np.array([self.slices[i].start for i in members if self.thrusters[i].state_size], dtype=int),
            )
            for members in _same_chains(self.thrusters)
        )

    def describe(self) -> dict:
        """A JSON-able description (kept in results): the allocator and each thruster's range."""
        name = next(
            (key for key, kind in ALLOCATORS.items() if type(self.allocator) is kind), type(self.allocator).__name__
        )
        return {
            "allocator": name,
            "thrusters": [thruster.name for thruster in self.thrusters],
            "thrust_range": [list(map(float, thruster.thrust_range)) for thruster in self.thrusters],
        }

    def command(self, tau) -> ActuatorCommand:
        """Allocate a generalized force ``tau`` (nv,) (module docstring).

        Raises:
            StateError: a ``tau`` of the wrong size, or not finite.
        """
        tau = vector(tau, self.robot.nv, field="tau", source="Actuation.command", error=StateError)
        allocation = self.allocator.allocate(tau[:6])
        commands = np.empty(len(self.thrusters))
        for thruster, members, _ in self.groups:
            commands[members] = thruster.command_for(allocation.thrusts[members])
        joints = np.clip(tau[6:], -self.effort_limits, self.effort_limits)
        applied = np.r_[allocation.realised_wrench, joints]
        return ActuatorCommand(allocation, commands, joints, applied, tau - applied)

    def saturates(self, commands) -> bool:
        """True when held ``commands`` (m,) would put a thruster's steady thrust at a limit of its range."""
        commands = self._commands(commands, "Actuation.saturates")
        for thruster, members, _ in self.groups:
            low, high = thruster.thrust_range
            thrust = thruster.steady_thrust(commands[members])
            if np.any((thrust <= low) | (thrust >= high)):
                return True
        return False

    def steady_state(self, commands) -> np.ndarray:
        """(state_size,) the rotor states at rest under held ``commands`` (m,): a start that needs no spin-up."""
        commands = self._commands(commands, "Actuation.steady_state")
        state = np.empty(self.state_size)
        for thruster, members, states in self.groups:
            if states.size:
                state[states] = thruster.steady_state(commands[members])
        return state

    def state_rate(self, state, commands) -> np.ndarray:
        """(state_size,) the rotor states' rates (rad/s^2) under ``commands`` (m,)."""
        return self._response(state, commands, "Actuation.state_rate")[1]

    def thrusts(self, state, commands) -> np.ndarray:
        """(m,) the thrusts (N) the rotors deliver at ``state`` under ``commands``."""
        return self._response(state, commands, "Actuation.thrusts")[0]

    def respond(self, state, commands, joint_torques) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(thrusts, generalized force, state rate)`` at once: :meth:`thrusts`, :meth:`generalized_force`
        and :meth:`state_rate` on one response of the rotors (the closed loop's right-hand side)."""
        thrusts, rate = self._response(state, commands, "Actuation.thrusts")
        return thrusts, self.generalized_force(thrusts, joint_torques), rate

    def _response(self, state, commands, where: str) -> tuple[np.ndarray, np.ndarray]:
        """``(thrusts (m,), rotor state rates (state_size,))``: each thruster chain's one response."""
        state, commands = self._state(state, where), self._commands(commands, where)
        thrusts, rate = np.empty(len(self.thrusters)), np.empty(self.state_size)
        for thruster, members, states in self.groups:
            if states.size:
                thrusts[members], rate[states] = thruster.response(state[states], commands[members])
            else:
                thrusts[members] = thruster.thrust(np.zeros(members.size), commands[members])
        return thrusts, rate

    def generalized_force(self, thrusts, joint_torques) -> np.ndarray:
        """(nv,) ``[B f; joint torques]``: the thrusts' body wrench and the arm's torques."""
        where = "Actuation.generalized_force"
        thrusts = vector(thrusts, len(self.thrusters), field="thrusts", source=where)
        joints = vector(joint_torques, self.robot.n_joints, field="joint_torques", source=where)
        return np.r_[self.matrix @ thrusts, joints]

    def _commands(self, commands, where: str) -> np.ndarray:
        return vector(commands, len(self.thrusters), field="commands", source=where)

    def _state(self, state, where: str) -> np.ndarray:
        return vector(state, self.state_size, field="state", source=where)


def _same_chains(thrusters) -> list[list[int]]:
    """The thrusters' indices, grouped by chain (:meth:`Thruster.same_chain`), in order of first appearance."""
    groups: list[list[int]] = []
    for index, thruster in enumerate(thrusters):
        group = next((g for g in groups if thrusters[g[0]].same_chain(thruster)), None)
        if group is None:
            groups.append([index])
        else:
            group.append(index)
    return groups
