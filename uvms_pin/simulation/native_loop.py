"""The native engine's closed loop: :class:`NativeLoop`, :class:`~uvms_pin.simulation.ClosedLoop`'s right-hand
side in one C++ call (``cpp/loop.hpp``).

It covers the paper's :class:`~uvms_pin.controller.RegionController` with
every built-in region type (the quadratic objectives of
:class:`~uvms_pin.kernels.potentials.QuadraticStack`, both potential
shapes), its joint box, gravity compensation (exact, by another robot's
model, or none) and region integral action; in still water or in a current
with a native twin (:func:`~uvms_pin.native.native_current`: the plant reads
its rows at each right-hand side); its force applied as it is or through a
thrusters' actuation with a native twin
(:func:`~uvms_pin.native_actuation.native_actuation`: allocation, commands,
rotor dynamics, the rotor states after the controller's in ``y``).
:func:`unsupported` says why a loop is not one of those; the Python path
then runs it.
"""

from __future__ import annotations

import numpy as np

from .. import _native
from ..controller import RegionController
from ..errors import SimulationError
from ..native import NativePlant, native_current, quadratic_stack
from ..native_actuation import native_actuation
from ..regions.objective import SHAPES
from .loop import ClosedLoop

__all__ = ["NativeLoop", "ScipyLoop", "allocation_failure", "unsupported"]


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
    if type(controller) is not RegionController:  # a subclass may change the law
        return f"the controller is a {type(controller).__name__}, not a RegionController"
    if any(region_set.function_objectives for region_set in controller.region_sets):
        return "a region with a user function (CustomRegion)"
    return None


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


class NativeLoop:
    """A :class:`~uvms_pin.simulation.Plant` under a :class:`RegionController`, from ``q_ref``, in C++.

    The state ``y = [delta, zeta, z, rotor states]`` is :class:`~uvms_pin.simulation.ClosedLoop`'s
    (``z`` with integral action only, the rotors with an actuation). Check :func:`unsupported` first.

    Args:
        plant: the :class:`~uvms_pin.simulation.Plant` (its current and actuation with native twins).
        controller: the :class:`RegionController`.
        q_ref: the configuration (nq,) the tangent coordinates start from.
    """

    def __init__(self, plant, controller: RegionController, q_ref: np.ndarray):
        robot = plant.robot
        self.robot, self.controller = robot, controller
        self.native_plant = NativePlant(robot)
        other = controller.gravity_compensation
        #: the plant of the model whose g the law compensates, if not the robot's own (a perturbed twin's nominal)
        self.compensator = None if isinstance(other, bool) else NativePlant(other)
        self.current = None if plant.current is None else native_current(plant.current)
        #: the actuation's twin, made for this loop (its bounded allocator keeps ProxQP's problems)
        self.actuation = None if plant.actuation is None else native_actuation(plant.actuation)
        self._loop = _native.ClosedLoop(
            self.native_plant._plant,
            _law(controller),
            robot.end_effector_frame,
            np.ascontiguousarray(q_ref, float),
            None if self.compensator is None else self.compensator._plant,
            self.current,
            None if self.actuation is None else self.actuation.native,
        )
        self.size = self._loop.size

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


class ScipyLoop(ClosedLoop):
    """A :class:`~uvms_pin.simulation.ClosedLoop` whose right-hand side is the native one: for the methods
    the native integrator does not implement (the implicit ones, their finite-difference Jacobians
    included), scipy integrates it; the events and the recording stay the Python loop's."""

    def __init__(self, plant, controller: RegionController, q_ref: np.ndarray):
        super().__init__(plant, controller, q_ref)
        self.native = NativeLoop(plant, controller, q_ref)

    def rhs(self, t, y) -> np.ndarray:
        self.n_rhs += 1
        if self.on_rhs is not None:
            self.on_rhs(t)
        return self.native.rhs(t, y)

    def rebase(self, y) -> np.ndarray:
        y = super().rebase(y)
        self.native._loop.q_ref = self.q_ref
        return y
