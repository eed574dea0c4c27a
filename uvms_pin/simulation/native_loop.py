"""The native engine's closed loops: :class:`NativeLoop`, :class:`~uvms_pin.simulation.ClosedLoop`'s
right-hand side in one C++ call (``cpp/loop.hpp``), and :class:`CallbackLoop`, the same plant under a
Python controller.

:class:`NativeLoop` covers the paper's :class:`~uvms_pin.controller.RegionController` with
every built-in region type (the quadratic objectives of
:class:`~uvms_pin.kernels.potentials.QuadraticStack`, both potential
shapes), its joint box, gravity compensation (exact, by another robot's
model, or none) and region integral action; in still water or in a current
with a native twin (:func:`~uvms_pin.native.native_current`: the plant reads
its rows at each right-hand side); its force applied as it is or through a
thrusters' actuation with a native twin
(:func:`~uvms_pin.native_actuation.native_actuation`: allocation, commands,
rotor dynamics, the rotor states after the controller's in ``y``).

Any other controller, a user's :class:`~uvms_pin.controller.Controller`, a
duck-typed one, a subclass of :class:`~uvms_pin.controller.RegionController`
or one with a :class:`~uvms_pin.regions.CustomRegion`, runs on the same
native plant as :class:`CallbackLoop`: one Python call per right-hand side
reads a :class:`~uvms_pin.simulation.native_terms.NativeTerms` and gives the
force (``cpp/callback_loop.hpp``). :func:`native_loop` makes the one a
controller needs, and :func:`unsupported` says why a loop is neither; the
Python path then runs it.
"""

from __future__ import annotations

import weakref

import numpy as np

from .. import _native
from ..controller import RegionController
from ..errors import AllocationError, SimulationError, StateError
from ..kernels import all_finite
from ..native import NativePlant, native_current, quadratic_stack
from ..native_actuation import native_actuation
from ..regions.objective import SHAPES, stacked
from ..result import CURRENT_MONITORS
from ..validation import plain_vector
from .loop import ClosedLoop
from .native_terms import Buffers, NativeTerms
from .record import monitor_series

__all__ = ["CallbackLoop", "NativeLoop", "ScipyLoop", "allocation_failure", "native_loop", "unsupported"]

#: The phases of a CallbackLoop's law (cpp/callback_loop.hpp's Phase): a right-hand side's force and state
#: rate, a sample's force, the sample's record, the entry conditions.
_RHS, _SAMPLE, _RECORD, _CONDITIONS = range(4)


def unsupported(plant, controller) -> str | None:
    """Why the native engine cannot run ``controller`` on ``plant`` (a :class:`~uvms_pin.simulation.Plant`);
    None when it can."""
    if plant.current is not None and native_current(plant.current) is None:
        return f"a current without a native twin ({type(plant.current).__name__}: a wave or a user's class)"
    if plant.actuation is not None and controller.drives_actuators:
        return "the controller drives the actuators itself (actuator_commands)"
    if plant.actuation is not None and native_actuation(plant.actuation) is None:
        return (
            "an actuation with a part of a user's class (a thruster, fin, rotor model, thrust curve, lift-drag "
            "model or allocator)"
        )
    return None


def region_law(controller) -> bool:
    """Whether the native region law is ``controller``'s own: a RegionController itself (a subclass may change
    the law) whose regions are all built in (a CustomRegion's function is Python's)."""
    return type(controller) is RegionController and not any(
        region_set.function_objectives for region_set in controller.region_sets
    )


def native_loop(plant, controller, q_ref: np.ndarray, conditions: dict):
    """The native loop of ``controller`` on ``plant`` from ``q_ref``: a :class:`NativeLoop` for the region law
    (:func:`region_law`), a :class:`CallbackLoop` calling ``controller`` otherwise (``conditions``: its entry
    conditions, checked). Check :func:`unsupported` first."""
    if region_law(controller):
        return NativeLoop(plant, controller, q_ref)
    return CallbackLoop(plant, controller, q_ref, conditions)


def allocation_failure(exc) -> str:
    """What a native allocation ProxQP left unsolved says (``exc``: ``_native.AllocationFailed``), as the
    Python path's :class:`~uvms_pin.errors.AllocationError` does."""
    status, stage, iterations = str(exc).split("|")
    return f"BoundedLeastSquares: ProxQP stopped without a solution ({status}, {stage} stage, {iterations} iterations)"


def _law(controller: RegionController) -> _native.RegionLaw:
    """The C++ copy of a controller's parameters (its stacks, gains, joint box and integral)."""
    vehicle, end_effector = (quadratic_stack(region_set.quadratic_stack) for region_set in controller.region_sets)
    box = controller.joint_box
    integral = np.zeros(0) if controller.integral_gain is None else controller.integral_gain
    if box is None:
        bands, indices, shape, gain = [np.zeros(0)] * 4, [np.zeros(0, np.int64)] * 2, 0, 0.0
    else:
        bands = [box.center, box.half_width, box.lower, box.upper]
        indices, shape, gain = [box.q_index, box.v_index], SHAPES[box.shape], box.gain
    return _native.RegionLaw(
        vehicle,
        end_effector,
        np.ascontiguousarray(controller.damping, dtype=float),
        controller.gravity_compensation is not False,
        controller._attitude,
        np.ascontiguousarray(integral, dtype=float),
        float(controller.integral_limit or 0.0),
        *(np.ascontiguousarray(index, dtype=np.int64) for index in indices),
        *(np.ascontiguousarray(band, dtype=float) for band in bands),
        float(gain),
        int(shape),
    )


class _Loop:
    """What :class:`NativeLoop` and :class:`CallbackLoop` share: the plant's native twin and those of its
    current and actuation, and the C++ loop ``_loop`` (made by the subclass)."""

    def __init__(self, plant, controller):
        self.robot, self.controller = plant.robot, controller
        self.native_plant = NativePlant(plant.robot)
        self.current = None if plant.current is None else native_current(plant.current)
        #: the actuation's twin, made for this loop (its bounded allocator keeps ProxQP's problems)
        self.actuation = None if plant.actuation is None else native_actuation(plant.actuation)

    @property
    def n_rhs(self) -> int:
        """The right-hand sides evaluated so far."""
        return self._loop.n_rhs

    @property
    def q_ref(self) -> np.ndarray:
        """The configuration (nq,) the tangent coordinates start from."""
        return self._loop.q_ref

    def configuration(self, y) -> np.ndarray:
        """The configuration (nq,) of the state ``y``."""
        return self._loop.configuration(np.ascontiguousarray(y, dtype=float))

    def rhs(self, t, y) -> np.ndarray:
        """``dy/dt`` at ``(t, y)``, as :meth:`ClosedLoop.rhs <uvms_pin.simulation.ClosedLoop.rhs>` (a state
        that is no state gets a NaN rate; a singular ``M`` or a rate that is not finite ends the run)."""
        out = np.empty(self.size)
        try:
            self._loop.rhs(float(t), np.ascontiguousarray(y, dtype=float), out)
        except _native.AllocationFailed as exc:
            raise SimulationError(
                f"failed at t = {t:.6g} s: {allocation_failure(exc)}",
                source="simulate",
                field="state",
                value=y,
            ) from None
        except _native.InputError as exc:
            raise SimulationError(
                f"failed at t = {t:.6g} s: {exc}", source="simulate", field="state", value=y
            ) from None
        return out


class NativeLoop(_Loop):
    """A :class:`~uvms_pin.simulation.Plant` under a :class:`RegionController`, from ``q_ref``, in C++.

    The state ``y = [delta, zeta, z, rotor states]`` is :class:`~uvms_pin.simulation.ClosedLoop`'s
    (``z`` with integral action only, the rotors with an actuation). Check :func:`unsupported` first.

    Args:
        plant: the :class:`~uvms_pin.simulation.Plant` (its current and actuation with native twins).
        controller: the :class:`RegionController`.
        q_ref: the configuration (nq,) the tangent coordinates start from.
    """

    def __init__(self, plant, controller: RegionController, q_ref: np.ndarray):
        super().__init__(plant, controller)
        other = controller.gravity_compensation
        #: the plant of the model whose g the law compensates, if not the robot's own (a perturbed twin's nominal)
        self.compensator = None if isinstance(other, bool) else NativePlant(other)
        self._loop = _native.ClosedLoop(
            self.native_plant._plant,
            _law(controller),
            self.robot.end_effector_frame,
            np.ascontiguousarray(q_ref, float),
            None if self.compensator is None else self.compensator._plant,
            self.current,
            None if self.actuation is None else self.actuation.native,
        )
        self.size = self._loop.size

    def regions(self, names: list) -> tuple:
        """Each entry condition's point (0 vehicle, 1 end effector), sign and objectives, in the order of
        ``names`` (``"<point>:<region>"``, the controller's entry conditions), and the two boundary stacks they
        index: the regions' own objectives, without the potential's margin (``Region.boundary``)."""
        found, stacks = {}, []
        for point, region_set in enumerate(self.controller.region_sets):
            boundary = [objective for region in region_set.regions for objective in region.boundary]
            offset = 0
            for region in region_set.regions:
                indices = list(range(offset, offset + len(region.boundary)))
                found[f"{region_set.point}:{region.name}"] = (point, -1.0 if region.repulsive else 1.0, indices)
                offset += len(region.boundary)
            stacks.append(quadratic_stack(stacked(boundary)))  # their values f_j are what the entry conditions read
        points, signs, objectives = zip(*(found[name] for name in names)) if names else ((), (), ())
        return list(points), list(signs), list(objectives), *stacks

    def monitor_series(self, out: dict, start, state0) -> tuple[np.ndarray, dict]:
        """``V`` and the monitors of a run's samples, from the C++ record's columns (named as
        ``RegionController.record`` names them at the ``start``, then the current's)."""
        names = [name for name in self.controller.record(start, state0, self.robot.zero_v) if name != "V"]
        if self.current is not None:
            names += CURRENT_MONITORS
        monitors = out["monitors"]
        if monitors.shape[1] != len(names):  # the C++ record and RegionController.record out of step
            raise SimulationError(
                f"recorded {monitors.shape[1]} monitors, the controller names {len(names)}",
                source="simulate",
                field="engine",
                value="native",
            )
        return out["V"], dict(zip(names, monitors.T.copy()))


class CallbackLoop(_Loop):
    """A :class:`~uvms_pin.simulation.Plant` under any controller, from ``q_ref``: the plant, the manifold, the
    actuation, the events and the samples in C++, the controller in Python (module docstring).

    The C++ loop calls :meth:`law` once per right-hand side: it hands the controller a
    :class:`~uvms_pin.simulation.native_terms.NativeTerms` and its state, as
    :meth:`ClosedLoop.rhs <uvms_pin.simulation.ClosedLoop.rhs>` does, and writes the force and the
    state's rate back; a controller's :class:`~uvms_pin.errors.StateError` or
    :class:`~uvms_pin.errors.AllocationError` becomes the Python path's
    :class:`~uvms_pin.errors.SimulationError` naming the time, and anything else it raises goes through
    the run as it is. At each sample the law keeps the controller's ``record``.

    Args:
        plant: the :class:`~uvms_pin.simulation.Plant` (its current and actuation with native twins).
        controller: the :class:`~uvms_pin.controller.Controller` (a duck-typed one adapted).
        q_ref: the configuration (nq,) the tangent coordinates start from.
        conditions: the controller's entry conditions, ``"<point>:<region>"`` -> ``condition(terms)``.
    """

    def __init__(self, plant, controller, q_ref: np.ndarray, conditions: dict):
        super().__init__(plant, controller)
        self.conditions = list(conditions.values())
        self.records: list = []  # the controller's record() at each sample, in order
        # the C++ loop holds the law, and this loop holds the C++ one (and views of its memory, which numpy
        # does not show the garbage collector): the law calls this loop through a weak reference, not a cycle
        law = weakref.WeakMethod(self.law)
        self._loop = _native.CallbackLoop(
            self.native_plant._plant,
            self.robot.end_effector_frame,
            np.ascontiguousarray(q_ref, float),
            controller.state_size,
            len(self.conditions),
            lambda phase, t: law()(phase, t),
            self.current,
            None if self.actuation is None else self.actuation.native,
        )
        self.size = self._loop.size
        self.buffers = Buffers(self._loop, self.robot, plant.current)
        self._stateful, self._empty = controller.state_size > 0, np.zeros(0)
        self._last = (None, self._empty)  # the sample's evaluation and state, for its record

    def law(self, phase: int, t: float) -> None:
        """What the C++ loop asks of the controller at its latest evaluation, at time ``t`` (``phase``:
        cpp/callback_loop.hpp; each but the record's follows an evaluation of its own)."""
        buffers, controller = self.buffers, self.controller
        if phase == _RECORD:
            terms, state = self._last
            self.records.append(controller.record(terms, state, buffers.applied.copy()))
            return
        buffers.generation += 1
        buffers.t = t
        terms = NativeTerms(buffers, "simulate")
        if phase == _CONDITIONS:
            for i, condition in enumerate(self.conditions):
                buffers.values[i] = condition(terms)
            return
        state = buffers.state.copy() if self._stateful else self._empty
        try:
            buffers.tau[:] = _force(controller.torque(terms, state), self.robot.nv)
        except (StateError, AllocationError) as exc:  # as ClosedLoop.rhs: a controller's bad force, named with t
            raise SimulationError(
                f"failed at t = {terms.t:.6g} s: {exc}", source="simulate", field="state", value=buffers.y.copy()
            ) from None
        if phase == _SAMPLE:
            self._last = (terms, state)
        elif self._stateful:
            rate = controller.state_rate(terms, state)
            buffers.state_rate[:] = plain_vector(rate, state.size, field="controller.state_rate()", source="simulate")

    def regions(self, names: list) -> tuple:
        """No region of the run's own: every entry condition is the law's (:meth:`law`)."""
        empty = quadratic_stack(stacked([]))
        return [], [], [], empty, empty

    def monitor_series(self, out: dict, start, state0) -> tuple[np.ndarray, dict]:
        """``V`` and the monitors of a run's samples: the controller's records (as
        :class:`~uvms_pin.simulation.record.Recorder` makes them), then the current at the vehicle (C++'s)."""
        V, monitors = monitor_series(self.records, out["t"].size)
        if self.current is not None:
            monitors.update(zip(CURRENT_MONITORS, out["monitors"].T.copy()))
        return V, monitors


def _force(tau, nv: int) -> np.ndarray:
    """The controller's ``tau`` checked as :meth:`Terms.acceleration <uvms_pin.terms.Terms.acceleration>` checks
    it on the Python path: (nv,) numbers, none NaN or infinite."""
    tau = plain_vector(tau, nv, field="tau", source="simulate")
    if not all_finite(tau):
        raise StateError("has a NaN or infinite entry", source="simulate", field="tau", value=tau)
    return tau


class ScipyLoop(ClosedLoop):
    """A :class:`~uvms_pin.simulation.ClosedLoop` whose right-hand side is the native one: for the methods
    the native integrator does not implement (the implicit ones, their finite-difference Jacobians
    included), scipy integrates it; the events and the recording stay the Python loop's."""

    def __init__(self, plant, controller, q_ref: np.ndarray, conditions: dict):
        super().__init__(plant, controller, q_ref)
        self.native = native_loop(plant, controller, q_ref, conditions)

    def rhs(self, t, y) -> np.ndarray:
        self.n_rhs += 1
        if self.on_rhs is not None:
            self.on_rhs(t)
        return self.native.rhs(t, y)

    def rebase(self, y) -> np.ndarray:
        y = super().rebase(y)
        self.native._loop.q_ref = self.q_ref
        return y
