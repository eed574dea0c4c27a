"""The closed loop as one object: :class:`ClosedLoop`, whose :meth:`~ClosedLoop.rhs` is the one per-step path.

The state is integrated on the configuration manifold. The configuration is
not a vector space (it holds a unit quaternion), so the integrator never
adds to it: it integrates ``delta``, the tangent vector from a reference
configuration ``q_ref``, with

    q = integrate(q_ref, delta),    delta_dot = dDifference(q_ref, q) zeta,

both from Pinocchio; :meth:`ClosedLoop.rebase` moves ``q_ref`` to ``q`` and
``delta`` back to zero (:mod:`uvms_pin.simulation.integrate` does it when the
rotation part of ``delta`` grows past one radian).

The state is ``y = [delta (nv), zeta (nv), controller state (k), actuator states (r)]``:
the controller's own state if it has one, the thrusters' rotors and the fins'
angles with an actuation (:class:`~uvms_pin.actuation.Actuation`). One right-hand side evaluates the model once
(:meth:`Robot.evaluation <uvms_pin.robot.Robot.evaluation>`, in the loop's
own working memory), asks the controller for its force (or its thruster
commands), passes it through the actuation, and solves for the
acceleration: evaluate, torque, actuate, accelerate.

The right-hand side checks no bound: ``solve_ivp`` also evaluates it at
trial stages and in its first-step probe, where a state far from the
solution is no sign of divergence. The speed bound is an event, checked on
accepted steps only (:mod:`uvms_pin.simulation.integrate`). A trial state
that is not a state at all (not finite, or beyond
:data:`~uvms_pin.kernels.POSITION_LIMIT`) gets a NaN rate, so that the
integrator rejects the step and shrinks it; a step it had to accept with
such a state ends the run with a :class:`~uvms_pin.errors.SimulationError`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..controller import Controller
from ..errors import AllocationError, SimulationError, StateError
from .plant import Actuated, Plant

__all__ = ["ClosedLoop"]

_integrate, _d_difference, _ARG1 = pin.integrate, pin.dDifference, pin.ARG1


class ClosedLoop:
    """A plant under a controller, from a reference configuration ``q_ref`` (module docstring).

    Args:
        plant: the :class:`~uvms_pin.simulation.Plant`.
        controller: a :class:`~uvms_pin.controller.Controller` (a duck-typed
            one goes through :func:`~uvms_pin.controller.as_controller` first).
        q_ref: the configuration (nq,) the tangent coordinates start from.

    Attributes:
        data: the loop's working memory (``robot.create_data()``), for the right-hand side.
        n_rhs: the right-hand sides evaluated so far.
        on_rhs: None, or a function of ``t`` called at each right-hand side (progress).
    """

    def __init__(self, plant: Plant, controller: Controller, q_ref: np.ndarray):
        self.plant, self.controller, self.q_ref = plant, controller, q_ref
        self.robot, self.current, self.actuation = plant.robot, plant.current, plant.actuation
        robot = self.robot
        self.data, self._event_data = robot.create_data(), robot.create_data()
        nv, k = robot.nv, controller.state_size
        self.velocity = slice(nv, 2 * nv)
        self.control = slice(2 * nv, 2 * nv + k)
        self.rotors = slice(2 * nv + k, 2 * nv + k + plant.rotor_size)
        #: whether the controller has a state of its own
        self.stateful = k > 0
        #: the controller gives thruster commands itself instead of a force to allocate
        self.direct = self.actuation is not None and controller.drives_actuators
        self.n_rhs = 0
        self.on_rhs = None
        self._last = (None, None, None)  # (t, y, terms) of the last event evaluation
        self._empty = np.zeros(0)

    def initial(self, zeta0: np.ndarray, state0: np.ndarray) -> np.ndarray:
        """``y`` at the start: ``delta = 0``, the velocity, the controller's state, rotors at rest, fins at 0."""
        return np.r_[np.zeros(self.robot.nv), zeta0, state0, np.zeros(self.plant.rotor_size)]

    def configuration(self, y) -> np.ndarray:
        """The configuration (nq,) of the state ``y``."""
        return _integrate(self.robot.model, self.q_ref, y[: self.robot.nv])

    def rebase(self, y) -> np.ndarray:
        """Move ``q_ref`` to the configuration of ``y``; the same state with ``delta = 0``."""
        nv = self.robot.nv
        self.q_ref = self.configuration(y)
        return np.r_[np.zeros(nv), y[nv:]]

    def state(self, y) -> np.ndarray:
        """The controller's state in ``y`` (k,)."""
        return y[self.control] if self.stateful else self._empty

    def evaluate(self, t: float, y):
        """The model at ``(t, y)`` in the events' own working memory; the events of one step share it."""
        last_t, last_y, terms = self._last
        if t != last_t or y is not last_y:
            terms = self.robot.evaluation(
                self.configuration(y), y[self.velocity].copy(), float(t), self.current, self._event_data, "simulate"
            )
            self._last = (t, y, terms)
        return terms

    def actuate(self, terms, y) -> Actuated:
        """What the actuators do at an evaluation: the request, the commands, thrusts and fins, the force applied."""
        actuation, controller, state = self.actuation, self.controller, self.state(y)
        actuators, flow = y[self.rotors], actuation.fin_flow(terms)
        if self.direct:
            commands, joints = controller.actuator_commands(terms, state)
            commands, fin_commands = actuation.split_commands(commands)
            requested, saturated = None, actuation.saturates(commands, fin_commands)
        else:
            requested = controller.torque(terms, state)
            command = actuation.command(requested, actuators, flow)
            commands, fin_commands, joints = command.commands, command.fin_commands, command.joint_torques
            saturated = bool(command.allocation.saturated.any())
        response = actuation.respond(actuators, commands, joints, fin_commands, flow)
        requested = response.tau if requested is None else requested
        return Actuated(
            requested,
            np.asarray(commands, float),
            response.thrusts,
            response.tau,
            response.rate,
            saturated,
            np.asarray(fin_commands, float),
            response.fin_angles,
            response.fin_wrenches[:3].T,
        )

    def applied(self, terms, y) -> np.ndarray:
        """The generalized force (nv,) that reaches the plant at an evaluation (without actuation, the controller's)."""
        if self.actuation is None:
            return np.array(self.controller.torque(terms, self.state(y)), dtype=float)
        return self.actuate(terms, y).applied

    def rhs(self, t, y) -> np.ndarray:
        """``dy/dt`` at ``(t, y)``: evaluate, torque, actuate, accelerate (module docstring)."""
        self.n_rhs += 1
        y = np.ascontiguousarray(y)  # the implicit methods' Jacobian passes strided columns; the kernels read C order
        robot, controller = self.robot, self.controller
        model, nv = robot.model, robot.nv
        zeta = y[nv : 2 * nv]
        q = _integrate(model, self.q_ref, y[:nv])
        try:
            terms = robot.evaluation(q, zeta, float(t), self.current, self.data, "simulate", frozen=True)
        except StateError:  # a trial stage's state that is no state (too far, not finite): the step is rejected
            return np.full(y.size, np.nan)
        try:
            if self.actuation is None:
                zeta_dot, rotor_rate = terms.acceleration(controller.torque(terms, self.state(y))), None
            else:
                actuated = self.actuate(terms, y)
                zeta_dot, rotor_rate = terms.acceleration(actuated.applied), actuated.rotor_rate
        except (StateError, AllocationError) as exc:  # a controller's bad force, an allocation that failed
            raise SimulationError(
                f"failed at t = {t:.6g} s: {exc}", source="simulate", field="state", value=y
            ) from None
        if self.on_rhs is not None:
            self.on_rhs(t)
        parts = [_d_difference(model, self.q_ref, q, _ARG1).dot(zeta), zeta_dot]
        if self.stateful:
            parts.append(controller.state_rate(terms, y[self.control]))
        if rotor_rate is not None:
            parts.append(rotor_rate)
        return np.concatenate(parts)
