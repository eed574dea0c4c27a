"""The native actuation: an :class:`~uvms_pin.actuation.Actuation` of thrusters and fins computed in C++.

:func:`native_actuation` builds, from a Python :class:`~uvms_pin.actuation.Actuation`,
its twin in ``uvms_pin._native`` (``cpp/actuation.hpp``): each thruster's chain
(rotor dynamics, thrust curve, clamps, gain, efficiencies, thrust limits), each
fin (its frame, axis, angle limits, angle dynamics and lift-drag model,
:func:`native_fin`), its allocator (the pseudo-inverse ones on the allocator's
own pseudo-inverse; the bounded least squares on ProxQP's C++ API, with the
two problems the Python allocator sets up: the same matrices, settings and
order of calls) and the arm's effort limits. It copies the arrays the Python
objects hold, private ones included (an allocator's near-limit bounds, its
ProxQP settings, a table's mirror sign, the allocation's constants, the
actuation's projector off the thrusters' columns), so that
the twin is the object as it is, not a second reading of its description.

With fins, the C++ allocator is set up again at every command over that
state's ``B(q, zeta)``, as :meth:`Allocator.with_matrix
<uvms_pin.actuation.Allocator.with_matrix>` builds a new Python one
(``Allocator::set_matrix``: the same arrays, computed in C++).

:class:`NativeActuation` computes what the Python path computes, call by call
(``command``, ``respond``, ``effectiveness``, ``thrusts``, ``state_rate``,
``saturates``, ``steady_state``), held to it at 1e-12 relative and the bounded
allocation to ProxQP's tolerance (``tests/test_native_actuation.py``). A native
closed loop calls the C++ ``Actuation`` itself (:attr:`NativeActuation.native`)
with its own ``Command``, ``Response`` and fins' flow, and no Python.

Its boundary, as :mod:`uvms_pin.native`'s: the C++ side checks sizes and values
and refuses with ``_native.InputError``; this module then raises the error the
Python path raises for the same input, by running the Python path's own checks.
"""

from __future__ import annotations

import numpy as np

from .actuation import (
    Actuation,
    ActuatorCommand,
    Allocation,
    BasicConversion,
    BessaDynamics,
    BoundedLeastSquares,
    DeadZoneConversion,
    DirectionPreservingScaling,
    Fin,
    FirstOrderDynamics,
    LinearInterpConversion,
    PseudoInverseClipping,
    QuadraticLiftDrag,
    Thruster,
    TwoLinesLiftDrag,
    YoergerDynamics,
    ZeroOrderDynamics,
)
from .actuation import allocation as _allocation
from .actuation import pipeline as _pipeline
from .actuation.pipeline import Response
from .errors import AllocationError, ParameterError, StateError
from .native import _native
from .validation import vector

__all__ = [
    "NativeActuation",
    "native_actuation",
    "native_allocator",
    "native_curve",
    "native_fin",
    "native_lift_drag",
    "native_rotor",
    "native_thruster",
]

#: The C++ RotorModel::Kind and ThrustCurve::Kind of each built-in model (exact types: a subclass may override).
_ROTORS = {ZeroOrderDynamics: 0, FirstOrderDynamics: 1, YoergerDynamics: 2, BessaDynamics: 3}
_CURVES = {BasicConversion: 0, DeadZoneConversion: 1, LinearInterpConversion: 2}
#: The C++ LiftDragModel::Kind of each built-in lift-drag model
_LIFT_DRAGS = {QuadraticLiftDrag: 0, TwoLinesLiftDrag: 1}
#: where the Python path checks the joint torques of a response
_FORCE = "Actuation.generalized_force"


def native_rotor(dynamics) -> _native.RotorModel | None:
    """The C++ twin of a built-in rotor model (:mod:`uvms_pin.actuation.rotor`), or None."""
    kind = _ROTORS.get(type(dynamics))
    return None if kind is None else _native.RotorModel(kind, list(dynamics.parameters().values()))


def native_curve(conversion) -> _native.ThrustCurve | None:
    """The C++ twin of a built-in thrust curve (:mod:`uvms_pin.actuation.conversion`), or None."""
    kind = _CURVES.get(type(conversion))
    if kind is None:
        return None
    if type(conversion) is LinearInterpConversion:
        inputs, outputs = conversion.input_values.tolist(), conversion.output_values.tolist()
        return _native.ThrustCurve(kind, [], inputs, outputs, conversion._sign)
    if type(conversion) is BasicConversion:
        parameters = [conversion.rotor_constant]
    else:
        parameters = [conversion.rotor_constant_l, conversion.rotor_constant_r, conversion.delta_l, conversion.delta_r]
    return _native.ThrustCurve(kind, parameters, [], [], 1.0)


def native_thruster(thruster) -> _native.ThrusterChain | None:
    """The C++ chain of a :class:`~uvms_pin.actuation.Thruster` (its built-in dynamics and conversion), or None."""
    if type(thruster) is not Thruster:
        return None
    rotor, curve = native_rotor(thruster.dynamics), native_curve(thruster.conversion)
    if rotor is None or curve is None:
        return None
    return _native.ThrusterChain(
        rotor,
        curve,
        thruster.command_clamp,
        thruster.gain,
        thruster.thrust_limits,
        thruster.thrust_efficiency,
        thruster.propeller_efficiency,
        thruster.thrust_range,
    )


def native_lift_drag(model) -> _native.LiftDragModel | None:
    """The C++ twin of a built-in lift-drag model (:mod:`uvms_pin.actuation.fin`), or None."""
    kind = _LIFT_DRAGS.get(type(model))
    return None if kind is None else _native.LiftDragModel(kind, [float(v) for v in model.parameters().values()])


def native_fin(fin) -> _native.FinModel | None:
    """The C++ twin of a :class:`~uvms_pin.actuation.Fin` (its built-in dynamics and lift-drag model), or None."""
    if type(fin) is not Fin:
        return None
    dynamics, lift_drag = native_rotor(fin.dynamics), native_lift_drag(fin.lift_drag)
    if dynamics is None or lift_drag is None:
        return None
    return _native.FinModel(dynamics, lift_drag, fin.position, fin.rotation, fin.axis, fin.angle_limits)


def native_allocator(allocator) -> _native.Allocator | None:
    """The C++ twin of one of the three built-in allocators (exact types), or None."""
    kind = type(allocator)
    if kind not in (PseudoInverseClipping, DirectionPreservingScaling, BoundedLeastSquares):
        return None
    limits = (
        np.asarray(allocator.matrix, dtype=float),
        allocator.lower,
        allocator.upper,
        allocator._at_lower,
        allocator._at_upper,
        allocator.active.tolist(),
    )
    if kind is not BoundedLeastSquares:
        return _native.PseudoInverseAllocator(*limits, allocator.pseudo_inverse, kind is DirectionPreservingScaling)
    weighted = allocator.weighted
    if allocator.unlimited:  # no ProxQP problem: the pseudo-inverse is the answer (but over fins' limits)
        basis = np.zeros((0, 6))
        settings = (_allocation._QP_TOLERANCE, 0.0, _allocation._QP_MAX_ITERATIONS)  # what _problems sets
    else:
        nearest, _ = allocator._problems  # set up on first use: both stages have the same settings
        basis, own = allocator.range_basis, nearest.settings
        settings = (own.eps_abs, own.eps_rel, own.max_iter)
    return _native.BoundedLeastSquaresAllocator(
        *limits,
        allocator.minimum_norm,
        allocator.weights,
        weighted,
        weighted.T @ weighted,  # the nearest stage's H, as BoundedLeastSquares._problems computes it
        basis,
        basis @ weighted,  # the smallest stage's A
        allocator.scale,
        allocator.unlimited,
        *settings,
    )


def native_actuation(actuation) -> NativeActuation | None:
    """The :class:`NativeActuation` of ``actuation``, or None when a part of it has no native twin (a
    thruster, fin, rotor model, thrust curve, lift-drag model or allocator of a user's class keeps the
    Python path)."""
    try:
        return NativeActuation(actuation)
    except _Unconvertible:
        return None


#: the allocation's constants over thrusters and fins (pipeline.py, allocation.py), as the Python path has them
_CONSTANTS = _native.FinAllocationConstants(
    _pipeline.FIN_COLUMN_FLOOR, _pipeline.EFFECTIVE_RANK, _allocation._AT_LIMIT, _allocation._RANK_TOLERANCE
)
#: the flow of an actuation without fins (read with fins only)
_STILL = (np.zeros(6), None)


class _Unconvertible(Exception):
    """A part of the actuation has no native twin."""


class NativeActuation:
    """The compiled twin of one :class:`~uvms_pin.actuation.Actuation` (module docstring).

    Built once from the actuation (it copies the thrusters and the allocator:
    one changed afterwards needs a new twin). Not thread-safe: the bounded
    allocator keeps its ProxQP problems, as the Python one does.

    Args:
        actuation: an :class:`~uvms_pin.actuation.Actuation` of the toolkit's own thrusters and allocators.

    Raises:
        ParameterError: not an Actuation, or one with a part of a user's class.
    """

    def __init__(self, actuation):
        if not isinstance(actuation, Actuation):
            raise ParameterError(
                "must be an Actuation", source="NativeActuation", field="actuation", value=type(actuation).__name__
            )
        thrusters = [native_thruster(thruster) for thruster in actuation.thrusters]
        fins = [native_fin(fin) for fin in actuation.fins]
        allocator = native_allocator(actuation.allocator)
        if allocator is None or any(part is None for part in (*thrusters, *fins)):
            raise _Unconvertible
        self.actuation = actuation
        #: the C++ ``Actuation``, for native callers (a closed loop)
        self.native = _native.Actuation(
            thrusters, allocator, actuation.matrix, actuation.effort_limits, fins, _CONSTANTS, actuation._off_thrusters
        )
        self.state_size = self.native.state_size

    def command(self, tau, state=None, flow=None) -> ActuatorCommand:
        """:meth:`Actuation.command <uvms_pin.actuation.Actuation.command>`: the same result and errors."""
        where = "Actuation.command"
        if self.actuation.fins:
            # the Python path's checks of the fins' state and flow, in its order (a checked tau first)
            tau = vector(tau, self.actuation.robot.nv, field="tau", source=where, error=StateError)
            if state is None or flow is None:
                self.actuation.command(tau, state, flow)  # raises its StateError
            state = self.actuation._state(state, where)
        else:
            state, flow = np.zeros(self.state_size), _STILL
        out = _native.Command()
        try:
            self._command(tau, state, flow, out)
        except (TypeError, ValueError):
            tau = vector(tau, self.actuation.robot.nv, field="tau", source=where, error=StateError)
            self._command(tau, state, flow, out)  # a converted tau the Python path accepts: the native side does too
        allocation = Allocation(
            out.thrusts, out.realised_wrench, out.unrealised_wrench, np.asarray(out.saturated, dtype=bool)
        )
        return ActuatorCommand(allocation, out.commands, out.fin_commands, out.joint_torques, out.tau, out.unrealised)

    def _command(self, tau, state, flow, out) -> None:
        try:
            self.native.command(tau, state, *_flow(flow), out)
        except _native.AllocationFailed as exc:
            raise _allocation_error(exc, tau) from None

    def effectiveness(self, angles, flow) -> np.ndarray:
        """(6, m + k) :meth:`Actuation.effectiveness <uvms_pin.actuation.Actuation.effectiveness>`."""
        angles = vector(angles, len(self.actuation.fins), field="angles", source="Actuation.effectiveness")
        return np.column_stack([self.actuation.matrix, self.native.fin_effectiveness(angles, *_flow(flow))])

    def respond(self, state, commands, joint_torques, fin_commands=None, flow=None) -> Response:
        """:meth:`Actuation.respond <uvms_pin.actuation.Actuation.respond>`: the same result and errors."""
        where = "Actuation.respond"
        fins = self.actuation.fins
        if fins and flow is None:
            return self.actuation.respond(state, commands, joint_torques, fin_commands, flow)  # raises its StateError
        fin_commands = self.actuation._fin_commands(fin_commands, where)
        out = _native.Response()
        arguments = (fin_commands, *_flow(flow if fins else _STILL), out)
        try:
            self.native.respond(state, commands, joint_torques, *arguments)
        except (TypeError, ValueError):
            self.native.respond(*self._checked(state, commands, joint_torques, where), *arguments)
        return Response(out.thrusts, out.fin_angles, out.fin_wrenches, out.tau, out.rate)

    def thrusts(self, state, commands) -> np.ndarray:
        """(m,) :meth:`Actuation.thrusts <uvms_pin.actuation.Actuation.thrusts>`."""
        return self._response(state, commands, "Actuation.thrusts")[0]

    def state_rate(self, state, commands, fin_commands=None) -> np.ndarray:
        """(state_size,) :meth:`Actuation.state_rate <uvms_pin.actuation.Actuation.state_rate>`."""
        return self._response(state, commands, "Actuation.state_rate", fin_commands)[2]

    def saturates(self, commands) -> bool:
        """:meth:`Actuation.saturates <uvms_pin.actuation.Actuation.saturates>` of an actuation without fins."""
        return self.native.saturates(self._commands(commands, "Actuation.saturates"))

    def steady_state(self, commands) -> np.ndarray:
        """(state_size,) :meth:`Actuation.steady_state <uvms_pin.actuation.Actuation.steady_state>` (the fins
        held at command 0)."""
        return self.native.steady_state(self._commands(commands, "Actuation.steady_state"))

    def _response(self, state, commands, where, fin_commands=None):
        joints = np.zeros(self.actuation.robot.n_joints)
        fin_commands = self.actuation._fin_commands(fin_commands, where)
        out = _native.Response()
        # the rates and thrusts read no flow: a still one stands in for the fins' (their wrenches are not kept)
        self.native.respond(*self._checked(state, commands, joints, where), fin_commands, *_STILL, out)
        return out.thrusts, out.tau, out.rate

    def _checked(self, state, commands, joint_torques, where):
        """The Python path's checks (:class:`~uvms_pin.actuation.Actuation`'s), in its order."""
        return (
            vector(state, self.state_size, field="state", source=where),
            self._commands(commands, where),
            vector(
                joint_torques,
                self.actuation.robot.n_joints,
                field="joint_torques",
                source="Actuation.generalized_force",
            ),
        )

    def _commands(self, commands, where):
        return vector(commands, self.native.n_thrusters, field="commands", source=where)


def _flow(flow) -> tuple[np.ndarray, np.ndarray | None]:
    """:meth:`Actuation.fin_flow <uvms_pin.actuation.Actuation.fin_flow>`'s ``(nu, currents)`` as the C++ side
    takes them: nu (6,), the current at each fin (k, 3) or None (the Python path's checks first)."""
    nu, currents = flow
    nu = vector(np.asarray(nu, dtype=float)[:6], 6, field="flow", source="Actuation.fin_flow")
    return nu, None if currents is None else np.ascontiguousarray(currents, dtype=float)


def _allocation_error(exc, tau) -> AllocationError:
    """BoundedLeastSquares' error for a ProxQP stage left unsolved (``exc``: ``status|stage|iterations``)."""
    status, stage, iterations = str(exc).split("|")
    wrench = np.asarray(tau, dtype=float)[:6]
    return AllocationError(
        f"ProxQP stopped without a solution ({status}, {stage} stage, {iterations} iterations) "
        "for the wrench [F; M] (N, N m) asked for",
        source="BoundedLeastSquares",
        field="wrench",
        value=np.round(wrench, 6).tolist(),
    )
