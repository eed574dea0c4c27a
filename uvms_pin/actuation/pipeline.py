"""The path from a controller's generalized force to what the actuators produce.

For a robot with thrusters (and fins), :class:`Actuation` splits ``tau`` (nv,) into

* the vehicle's body wrench ``tau[:6]``, allocated over the thrusts within
  their ranges and the fin angles within their joints' limits
  (:mod:`uvms_pin.actuation.allocation`), each thrust turned into the command
  that holds it once the rotor has settled
  (:meth:`Thruster.command_for <uvms_pin.actuation.Thruster.command_for>`) and
  each angle into the fin's command (:meth:`Fin.command_for <uvms_pin.actuation.Fin.command_for>`);
* the arm's joint torques ``tau[6:]``, clipped to the URDF's
  ``<limit effort>`` (:attr:`Robot.effort_limits <uvms_pin.robot.Robot.effort_limits>`);

and then, for a simulation, gives the rotor and fin states' rates under those
commands, the thrusts the rotors actually deliver and the lift and drag on
the fins at the angles they actually have, so that the wrench reaching the
plant lags and saturates as the actuators do::

    flow = actuation.fin_flow(terms)                      # the fins' flow: body twist, current at each fin
    command = actuation.command(tau, s, flow)             # allocation, once per evaluation
    response = actuation.respond(s, command.commands, command.joint_torques, command.fin_commands, flow)
    s_dot, tau_applied = response.rate, response.tau      # rotor and fin states join the ODE state

The state ``s`` is the rotor states, thruster by thruster (``rotor_size``
entries; a ``ZeroOrder`` thruster has none), then the fin angles, fin by fin
(a ``ZeroOrder`` fin has none): ``state_size`` entries in all. Thrusters with
the same chain (:meth:`Thruster.same_chain <uvms_pin.actuation.Thruster.same_chain>`),
as all eight of each bundled vehicle's are, are computed together, on arrays.

A fin's force depends on the flow past it, so the effectiveness matrix
depends on the state: ``B(q, zeta) = [B_thrusters, d W_fins / d delta]``
(:meth:`Actuation.effectiveness`), the fins' columns linearised about their
current angles ``delta_0``. The allocation solves, at each evaluation, with
that matrix as it is (:meth:`Allocator.with_matrix
<uvms_pin.actuation.Allocator.with_matrix>`)::

    W_thrusters f + W_fins(delta_0) + B_fins (delta - delta_0)  ~  tau[:6]

for the thrusts ``f`` and the angles' changes ``delta - delta_0``, within
``[lower - delta_0, upper - delta_0]``, ``(lower, upper)`` each fin's
joint limits narrowed to the lift's rising range
(:meth:`Fin.allocation_range <uvms_pin.actuation.Fin.allocation_range>`:
below TwoLines' stall) (the smallest-actuator stage then
takes the smallest change: a request that moves little moves the fins
little). Each fin's change is allocated in units of the force it makes (its
column of ``B`` normalised, ``|B_i| (delta_i - delta_0,i)`` in N), so that
the smallest-actuator stage weighs a fin's change by its force as it weighs
a thrust, the columns are balanced for the bounded least squares' solver,
and a fin's range in those units shrinks with the flow past it. The
allocator sees each fin's column without its part along the thrusters'
columns, ``(I - B_T B_T^+) B_fins``: the fins are allocated the wrench the
thrusters do not span (an AUV's heave, sway and moments), and what the
thrusters cannot give along their own columns (a surge beyond the
propeller's limit) does not steer them. Without it, a saturated propeller's
leftover surge dominated the fins' nearest-wrench objective, the fins traded
their heave and pitch for a few newtons of drag, and their allocation
followed the drag's curvature times that leftover: the closed loop's fin
modes went to ``-4.5e4 /s`` and an explicit integrator crawled (docs/fins.md).
The realised wrench is the linearised one on the whole ``B``. The
directions of ``B`` that the actuators give only at great effort are left
out (:data:`EFFECTIVE_RANK`). At rest no fin can push (``B_fins = 0``): what
the thrusters cannot produce is the unrealised wrench.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np
import pinocchio as pin

from ..errors import ParameterError, StateError
from ..robot import Robot
from ..validation import choice, vector
from .allocation import ALLOCATORS, Allocation, Allocator
from .fin import fin_allocation_ranges, fin_effectiveness, fin_wrenches

__all__ = ["EFFECTIVE_RANK", "FIN_COLUMN_FLOOR", "Actuation", "ActuatorCommand", "Response"]

#: (N/rad) The smallest column norm a fin's angle is scaled by in the allocation: a fin nearly at rest
#: in the water (its column below 1 N per rad: under 0.05 m/s for ECA A9's, 800 N/rad at 1.5 m/s) keeps its angle in
#: radians, so that its range in the allocator's units, and the bounded least squares' scale, stay finite.
FIN_COLUMN_FLOOR = 1.0
#: The allocation over thrusters and fins leaves out the directions of ``B`` (its columns normalised)
#: whose singular value is below this fraction of the largest: wrenches the actuators give only at a
#: hundred times the effort, which fins get from angle changes far beyond where the linearisation about
#: the current angles holds. They are where the fins' columns are nearly dependent: the fourth of an
#: X tail's four fins at small angles (its twist against the others), whose singular value grows from 0
#: with the angles.
EFFECTIVE_RANK = 1e-2


@dataclass(frozen=True)
class ActuatorCommand:
    """What the actuators are asked for, for one generalized force.

    Attributes:
        allocation: the allocation of the body wrench over the thrusters and
            the fins: its ``thrusts`` are the ``m`` thrusts (N) then the ``k``
            fin angles (rad), its ``saturated`` flags each, and its realised
            wrench is the linearised one (module docstring).
        commands: (m,) the thruster commands that hold the allocated thrusts at steady state.
        fin_commands: (k,) the fin commands (rad) that hold the allocated angles at steady state.
        joint_torques: (n,) the arm's torques, clipped to their effort limits (N m or N).
        tau: (nv,) ``[realised wrench; joint torques]``: the generalized force once the actuators have settled.
        unrealised: (nv,) the requested ``tau`` minus :attr:`tau`.
    """

    allocation: Allocation
    commands: np.ndarray
    fin_commands: np.ndarray
    joint_torques: np.ndarray
    tau: np.ndarray
    unrealised: np.ndarray

    @property
    def thrusts(self) -> np.ndarray:
        """(m,) the allocated thrusts (N)."""
        return self.allocation.thrusts[: self.commands.size]

    @property
    def fin_angles(self) -> np.ndarray:
        """(k,) the allocated fin angles (rad)."""
        return self.allocation.thrusts[self.commands.size :]


@dataclass(frozen=True)
class Response:
    """What the actuators deliver at one state under held commands.

    Attributes:
        thrusts: (m,) the thrusts the rotors deliver (N).
        fin_angles: (k,) the fins' angles (rad).
        fin_wrenches: (6, k) each fin's body wrench ``[F; r x F]`` (N, N m), FRD, about the body origin.
        tau: (nv,) the generalized force that reaches the plant.
        rate: (state_size,) the rotor and fin states' rates.
    """

    thrusts: np.ndarray
    fin_angles: np.ndarray
    fin_wrenches: np.ndarray
    tau: np.ndarray
    rate: np.ndarray


class Actuation:
    """A robot's thrusters and fins, their allocation and its arm's effort limits.

    Args:
        robot: a :class:`~uvms_pin.robot.Robot` with thrusters.
        allocator: an :class:`~uvms_pin.actuation.Allocator` built for
            ``robot``'s thrusters, or the name of one
            (:data:`~uvms_pin.actuation.ALLOCATORS`), built with
            :meth:`Allocator.for_robot`. With fins, each allocation uses the same
            kind and options over the thrusters' and fins' columns of the moment
            (:meth:`Allocator.with_matrix`).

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
        self.thrusters, self.fins = robot.thrusters, robot.fins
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
        sizes = [actuator.state_size for actuator in (*self.thrusters, *self.fins)]
        ends = np.cumsum([0, *sizes]).tolist()
        m = len(self.thrusters)
        #: thruster i's rotor states are ``state[slices[i]]``
        self.slices = tuple(slice(a, b) for a, b in pairwise(ends[: m + 1]))
        #: the rotor states' count; the fin angles follow them
        self.rotor_size = ends[m]
        self.state_size = ends[-1]
        #: each fin's angle state's index in the state, None for a fin without one (``ZeroOrder``)
        self._fin_at = tuple(ends[m + i] if fin.state_size else None for i, fin in enumerate(self.fins))
        self._fin_stateful = np.array([at is not None for at in self._fin_at], dtype=bool)
        self._fin_states = np.array([at for at in self._fin_at if at is not None], dtype=int)
        #: (a thruster, the indices of the thrusters with its chain, and of their rotor states)
        self.groups = tuple(
            (
                self.thrusters[members[0]],
                np.array(members),
                np.array([self.slices[i].start for i in members if self.thrusters[i].state_size], dtype=int),
            )
            for members in _same_chains(self.thrusters)
        )
        ranges = np.array([thruster.thrust_range for thruster in self.thrusters])
        self._thrust_lower, self._thrust_upper = ranges[:, 0], ranges[:, 1]
        self._angle_limits = np.array([fin.angle_limits for fin in self.fins]).reshape(len(self.fins), 2).T
        #: the projector on the wrenches the columns of the thrusters that can push (a failed one's range is
        #: [0, 0]) do not span: the fins are allocated only there (module docstring)
        pushing = self.matrix[:, self._thrust_upper > self._thrust_lower]
        self._off_thrusters = np.eye(6) - pushing @ np.linalg.pinv(pushing)

    def describe(self) -> dict:
        """A JSON-able description (kept in results): the allocator, each thruster's range, each fin's limits."""
        name = next(
            (key for key, kind in ALLOCATORS.items() if type(self.allocator) is kind), type(self.allocator).__name__
        )
        described = {
            "allocator": name,
            "thrusters": [thruster.name for thruster in self.thrusters],
            "thrust_range": [list(map(float, thruster.thrust_range)) for thruster in self.thrusters],
        }
        if self.fins:
            described["fins"] = [fin.name for fin in self.fins]
            described["fin_limits"] = [list(map(float, fin.angle_limits)) for fin in self.fins]
        return described

    # -- the fins' flow and the effectiveness matrix ----------------------------------------
    def fin_flow(self, terms) -> tuple[np.ndarray, np.ndarray | None]:
        """``(nu, currents)``: the body twist (6,) and the current at each fin (k, 3), body frame (m/s), or None.

        The current is evaluated at each fin's origin in the earth frame (once,
        at the vehicle's origin, for a uniform one) and turned into the body
        frame: ``R^T v_c`` (``FinPlugin.cc`` line 172 takes the flow's velocity
        at the fin). None in still water.
        """
        nu, current = np.asarray(terms.zeta[:6], dtype=float), terms.current
        if current is None or not self.fins:
            return nu, None
        placement = pin.XYZQUATToSE3(terms.q[:7])
        rotation, origin = placement.rotation, placement.translation
        if current.uniform:
            velocities = np.tile(np.asarray(current.velocity(terms.t, origin), dtype=float), (len(self.fins), 1))
        else:
            velocities = np.array(
                [current.velocity(terms.t, origin + rotation @ fin.position) for fin in self.fins], dtype=float
            )
        return nu, velocities @ rotation

    def fin_angles(self, state, fin_commands) -> np.ndarray:
        """(k,) the fins' angles (rad) at ``state`` under ``fin_commands`` (a ``ZeroOrder`` fin's is its command)."""
        return self._fin_response(self._state(state, "Actuation.fin_angles"), fin_commands)[0]

    def effectiveness(self, angles, flow) -> np.ndarray:
        """``B(q, zeta)`` (6, m + k): the thruster matrix, then each fin's ``d wrench / d angle`` at ``angles``.

        Columns in N per N of thrust and N (N m) per rad of angle, about the
        body origin (FRD); ``flow`` is :meth:`fin_flow`'s.
        """
        return np.column_stack([self.matrix, fin_effectiveness(self.fins, angles, *flow)])

    # -- allocation ---------------------------------------------------------------------------
    def command(self, tau, state=None, flow=None) -> ActuatorCommand:
        """Allocate a generalized force ``tau`` (nv,) (module docstring).

        Args:
            tau: (nv,) the generalized force asked for.
            state: (state_size,) the rotor and fin states: the fins' angles the
                allocation is linearised about (0 for a ``ZeroOrder`` fin, which
                has no angle state). Needed with fins only.
            flow: :meth:`fin_flow`'s ``(nu, currents)``. Needed with fins only.

        Raises:
            StateError: a ``tau`` or ``state`` of the wrong size, or not finite;
                a robot with fins and no ``state`` or ``flow``.
        """
        where = "Actuation.command"
        tau = vector(tau, self.robot.nv, field="tau", source=where, error=StateError)
        if self.fins:
            allocation = self._allocate_with_fins(tau[:6], state, flow, where)
        else:
            allocation = self.allocator.allocate(tau[:6])
        m = len(self.thrusters)
        commands = np.empty(m)
        for thruster, members, _ in self.groups:
            commands[members] = thruster.command_for(allocation.thrusts[members])
        fin_commands = np.array([fin.command_for(a) for fin, a in zip(self.fins, allocation.thrusts[m:])], dtype=float)
        joints = np.clip(tau[6:], -self.effort_limits, self.effort_limits)
        applied = np.r_[allocation.realised_wrench, joints]
        return ActuatorCommand(allocation, commands, fin_commands, joints, applied, tau - applied)

    def _allocate_with_fins(self, wrench, state, flow, where: str) -> Allocation:
        """The allocation over ``B(q, zeta)``, linearised about the fins' angles at ``state`` (module docstring)."""
        if state is None or flow is None:
            raise StateError(
                "is needed: a fin's effectiveness depends on the flow past it and on its angle "
                "(give state= and flow=actuation.fin_flow(terms))",
                source=where,
                field="state" if state is None else "flow",
                value=None,
            )
        state = self._state(state, where)
        angles = np.zeros(len(self.fins))
        angles[self._fin_stateful] = state[self._fin_states]
        angles = np.clip(angles, *self._angle_limits)  # within them but for round-off of the integration
        fins = fin_effectiveness(self.fins, angles, *flow)
        now = fin_wrenches(self.fins, angles, *flow).sum(axis=1)
        lower, upper = fin_allocation_ranges(self.fins, angles, *flow)
        # each fin's change of angle in units of the force it makes per radian (module docstring)
        per_unit = 1.0 / np.maximum(np.linalg.norm(fins, axis=0), FIN_COLUMN_FLOOR)
        matrix = np.column_stack([self.matrix, fins * per_unit])
        allocator = self.allocator.with_matrix(
            _effective(np.column_stack([self.matrix, self._off_thrusters @ (fins * per_unit)])),
            np.r_[self._thrust_lower, (lower - angles) / per_unit],
            np.r_[self._thrust_upper, (upper - angles) / per_unit],
        )
        scaled = allocator.allocate(wrench - now)
        # what the allocated actuators give on the whole linearisation (the left-out directions included)
        realised = matrix @ scaled.thrusts + now
        m = len(self.thrusters)
        values = np.r_[scaled.thrusts[:m], angles + scaled.thrusts[m:] * per_unit]
        return Allocation(values, realised, wrench - realised, scaled.saturated)

    # -- the actuators' response ------------------------------------------------------------
    def saturates(self, commands, fin_commands=None) -> bool:
        """True when held ``commands`` (m,) would put a thruster's steady thrust at a limit of its range,
        or a fin command (k,) (rad) is at or beyond its angle limits."""
        commands = self._commands(commands, "Actuation.saturates")
        for thruster, members, _ in self.groups:
            low, high = thruster.thrust_range
            thrust = thruster.steady_thrust(commands[members])
            if np.any((thrust <= low) | (thrust >= high)):
                return True
        fin_commands = self._fin_commands(fin_commands, "Actuation.saturates")
        return any(not fin.angle_limits[0] < c < fin.angle_limits[1] for fin, c in zip(self.fins, fin_commands))

    def steady_state(self, commands, fin_commands=None) -> np.ndarray:
        """(state_size,) the rotor and fin states at rest under held ``commands`` (m,) and ``fin_commands`` (k,)
        (0 by default): a start that needs no spin-up."""
        where = "Actuation.steady_state"
        commands, fin_commands = self._commands(commands, where), self._fin_commands(fin_commands, where)
        state = np.empty(self.state_size)
        for thruster, members, states in self.groups:
            if states.size:
                state[states] = thruster.steady_state(commands[members])
        state[self._fin_states] = [
            fin.dynamics.steady_state(fin.dynamics_input(c))
            for fin, c, kept in zip(self.fins, fin_commands, self._fin_stateful)
            if kept
        ]
        return state

    def state_rate(self, state, commands, fin_commands=None) -> np.ndarray:
        """(state_size,) the rotor and fin states' rates (rad/s^2, rad/s) under ``commands`` (m,) and
        ``fin_commands`` (k,) (0 by default)."""
        return self._response(state, commands, fin_commands, "Actuation.state_rate")[2]

    def thrusts(self, state, commands) -> np.ndarray:
        """(m,) the thrusts (N) the rotors deliver at ``state`` under ``commands``."""
        return self._response(state, commands, None, "Actuation.thrusts")[0]

    def respond(self, state, commands, joint_torques, fin_commands=None, flow=None) -> Response:
        """The actuators' :class:`Response` at ``state`` under held commands: one response of each chain.

        Args:
            state: (state_size,) the rotor and fin states.
            commands: (m,) the thruster commands; ``fin_commands`` (k,) the fins' (rad), 0 by default.
            joint_torques: (n,) the arm's torques.
            flow: :meth:`fin_flow`'s ``(nu, currents)``; needed with fins only.
        """
        where = "Actuation.respond"
        thrusts, angles, rate = self._response(state, commands, fin_commands, where)
        if self.fins and flow is None:
            raise StateError(
                "is needed: a fin's lift and drag depend on the flow past it (give flow=actuation.fin_flow(terms))",
                source=where,
                field="flow",
                value=None,
            )
        wrenches = fin_wrenches(self.fins, angles, *flow) if self.fins else np.zeros((6, 0))
        tau = self.generalized_force(thrusts, joint_torques, wrenches.sum(axis=1))
        return Response(thrusts, angles, wrenches, tau, rate)

    def _response(self, state, commands, fin_commands, where: str):
        """``(thrusts (m,), fin angles (k,), state rates (state_size,))``: each chain's one response."""
        state, commands = self._state(state, where), self._commands(commands, where)
        thrusts, rate = np.empty(len(self.thrusters)), np.empty(self.state_size)
        for thruster, members, states in self.groups:
            if states.size:
                thrusts[members], rate[states] = thruster.response(state[states], commands[members])
            else:
                thrusts[members] = thruster.thrust(np.zeros(members.size), commands[members])
        angles, rate[self.rotor_size :] = self._fin_response(state, self._fin_commands(fin_commands, where))
        return thrusts, angles, rate

    def _fin_response(self, state, fin_commands) -> tuple[np.ndarray, np.ndarray]:
        """``(angles (k,), angle rates (fin states,))`` of the fins at ``state`` under ``fin_commands``."""
        angles, rates = np.empty(len(self.fins)), []
        for i, (fin, at, command) in enumerate(zip(self.fins, self._fin_at, fin_commands)):
            if at is None:
                angles[i] = fin.angle(0.0, command)
            else:
                angles[i], rate = fin.response(state[at], command)
                rates.append(rate)
        return angles, np.array(rates, dtype=float)

    def generalized_force(self, thrusts, joint_torques, fin_wrench=None) -> np.ndarray:
        """(nv,) ``[B f + W_fins; joint torques]``: the thrusts' and fins' body wrench and the arm's torques.

        ``fin_wrench``: (6,) the fins' summed body wrench (:attr:`Response.fin_wrenches`), none by default.
        """
        where = "Actuation.generalized_force"
        thrusts = vector(thrusts, len(self.thrusters), field="thrusts", source=where)
        joints = vector(joint_torques, self.robot.n_joints, field="joint_torques", source=where)
        wrench = self.matrix @ thrusts
        if fin_wrench is not None:
            wrench = wrench + vector(fin_wrench, 6, field="fin_wrench", source=where)
        return np.r_[wrench, joints]

    def split_commands(self, commands) -> tuple[np.ndarray, np.ndarray]:
        """A directly driving controller's commands (m + k,) as ``(thruster commands (m,), fin commands (k,))``."""
        m = len(self.thrusters)
        commands = vector(commands, m + len(self.fins), field="commands", source="Actuation.split_commands")
        return commands[:m], commands[m:]

    def _commands(self, commands, where: str) -> np.ndarray:
        return vector(commands, len(self.thrusters), field="commands", source=where)

    def _fin_commands(self, fin_commands, where: str) -> np.ndarray:
        if fin_commands is None:
            return np.zeros(len(self.fins))
        return vector(fin_commands, len(self.fins), field="fin_commands", source=where)

    def _state(self, state, where: str) -> np.ndarray:
        return vector(state, self.state_size, field="state", source=where)


def _effective(matrix: np.ndarray) -> np.ndarray:
    """``matrix`` without its directions of singular value below :data:`EFFECTIVE_RANK` of the largest."""
    left, singular, right = np.linalg.svd(matrix, full_matrices=False)
    return (left * np.where(singular < EFFECTIVE_RANK * singular[0], 0.0, singular)) @ right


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
