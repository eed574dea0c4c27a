"""The native plant: a :class:`~uvms_pin.robot.Robot`'s equation of motion evaluated in one C++ call.

:class:`NativePlant` holds the compiled model of ``uvms_pin._native`` (the
C++ sources are ``cpp/``; ``docs/architecture.md``, "The native core", says
how it is built and why so). It computes what the robot's getters compute
(paper eq. 6, :mod:`uvms_pin.robot`)::

    M(q) zeta_dot + n(q, zeta) = tau,    n = C zeta + D zeta + g

with Pinocchio's CRBA and RNEA (C++ API), the fluid's terms body by body
(:mod:`uvms_pin.kernels.fluid`), the buoyancy, and a Cholesky solve, in still
water or in a current. The arrays it is built from are the robot's own: the
Pinocchio models (passed in Pinocchio's binary archive, so the C++ model is
the Python one to the last bit) and ``robot.hydrodynamics.kernel``.

This module is the Python boundary: the C++ side checks sizes and values
(cheaply, in the same call) and refuses with ``_native.InputError``; this
module then raises the error the Python path raises for the same input, by
running the Python path's own checks.
"""

from __future__ import annotations

import weakref

import numpy as np
import pinocchio as pin

from .currents import GaussMarkov, Profile, Sum, Uniform
from .currents import checked as checked_current
from .errors import ParameterError, StateError
from .kernels import POSITION_LIMIT, QUATERNION_TOLERANCE
from .validation import checked_finite, number

try:
    from . import _native
except ImportError as exc:  # a source checkout on the path that was never built
    raise ImportError(
        "uvms_pin._native is not built: install uvms-pin with pip (`make install`), which compiles cpp/"
    ) from exc

__all__ = ["NativePlant", "native_current", "quadratic_stack", "region_control"]

#: What each native call computes, named as the robot's getters name it in their errors.
_RESULTS = {
    "forward_dynamics": "zeta_dot",
    "mass_matrix": "M(q)",
    "bias_forces": "n(q, zeta)",
    "gravity": "g(eta, q)",
    "task_jacobian": "J",
}
#: The native twin of each Python current already converted (None: it has none), kept while the current lives.
_NATIVE_CURRENTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _binary(model: pin.Model) -> bytes:
    """``model`` in Pinocchio's binary archive (what the C++ side's ``loadFromBinary`` reads)."""
    buffer = pin.serialization.StreamBuffer()
    model.saveToBinary(buffer)
    return buffer.tobytes()


def _fluid_arrays(kernel) -> _native.FluidModel:
    """The C++ copy of a :class:`~uvms_pin.kernels.FluidModel` (C-contiguous float64, int64 blocks)."""
    arrays = [np.ascontiguousarray(value, dtype=float) for value in kernel]
    arrays[1] = np.ascontiguousarray(kernel.body_block, dtype=np.int64)
    return _native.FluidModel(*arrays)


def quadratic_stack(stack) -> _native.QuadraticStack:
    """The C++ copy of a :class:`~uvms_pin.kernels.potentials.QuadraticStack` (made once per controller)."""
    arrays = [np.ascontiguousarray(value, dtype=float) for value in stack]
    arrays[-1] = np.ascontiguousarray(stack.shape, dtype=np.int64)
    return _native.QuadraticStack(*arrays)


def region_control(zeta, J, eta, p_e, damping, compensation, vehicle, end_effector, extra_gradient) -> np.ndarray:
    """``tau`` (nv,) of eq. (23), as :func:`uvms_pin.kernels.potentials.region_control` computes it.

    A kernel, like the numba one: the arguments are float64 arrays of the
    kernel's shapes (``J`` (12, nv) C-contiguous), ``vehicle`` and
    ``end_effector`` stacks made by :func:`quadratic_stack`; a wrong size
    raises ``_native.InputError`` (a ValueError).
    """
    tau = np.empty(np.shape(zeta)[0])
    _native.region_control(zeta, J, eta, p_e, damping, compensation, vehicle, end_effector, extra_gradient, tau)
    return tau


def _points(rows) -> np.ndarray:
    return np.ascontiguousarray(rows, dtype=float).reshape(-1, 3)


def _converted(current):
    """The native twin of a built-in current (exact types only: a subclass may override any method), or None."""
    kind = type(current)
    if kind is Uniform:
        times = np.zeros(0) if current.times is None else current.times
        return _native.UniformCurrent(np.ascontiguousarray(times, dtype=float), _points(current.velocities))
    if kind is Profile:
        return _native.ProfileCurrent(np.ascontiguousarray(current.depths, dtype=float), _points(current.velocities))
    if kind is GaussMarkov:
        # the draws are the Python side's (numpy's seeded generator), taken as scipy's interpolant holds them
        spline = current.interpolant
        cubics = np.ascontiguousarray(np.moveaxis(spline.c, 0, 1), dtype=float)  # (n - 1, 4, 3)
        return _native.GaussMarkovCurrent(np.ascontiguousarray(spline.x, dtype=float), cubics, current.states[-1])
    if kind is Sum:
        parts = [native_current(part) for part in current.parts]
        return None if any(part is None for part in parts) else _native.SumCurrent(parts)
    return None


def native_current(current):
    """The ``uvms_pin._native.Current`` that computes what ``current`` computes, or None when it has none.

    The built-in currents have one (:class:`~uvms_pin.currents.Uniform`,
    :class:`~uvms_pin.currents.Profile`, :class:`~uvms_pin.currents.GaussMarkov`,
    and a :class:`~uvms_pin.currents.Sum` of them); a user's
    :class:`~uvms_pin.currents.Current` subclass, a wave, or a subclass of a
    built-in has none, and keeps the Python path. Made once per current and
    kept while it lives (a current's parameters are fixed once it is made).
    """
    try:
        return _NATIVE_CURRENTS[current]
    except KeyError:
        pass
    except TypeError:  # not weakly referenceable: not a current of uvms_pin's
        return None
    native = _NATIVE_CURRENTS[current] = _converted(current)
    return native


class NativePlant:
    """The compiled plant of one :class:`~uvms_pin.robot.Robot`.

    Built once from the robot (it copies the models and the fluid arrays: a
    robot changed afterwards, or a :meth:`~uvms_pin.robot.Robot.perturbed`
    twin, needs its own plant; :meth:`describes` tells). Not thread-safe, like
    the robot: it keeps one working memory. In a built-in current
    (:func:`native_current`) a call runs no Python beyond its boundary; in any
    other, the current's rows come from one Python evaluation at ``(q, zeta)``.

    Each call takes ``source``, the name its errors give (the robot's getters,
    which call this plant, pass theirs).

    Args:
        robot: the robot whose equation of motion to compile.
    """

    def __init__(self, robot):
        hydrodynamics = robot.hydrodynamics
        self.robot = robot
        self.nq, self.nv = robot.nq, robot.nv
        self._bodies = len(hydrodynamics.bodies)
        self._described = (robot.model, hydrodynamics, hydrodynamics.kernel)
        self._plant = _native.Plant(
            _binary(robot.model),
            _binary(hydrodynamics.fluid_model),
            [int(joint) for joint in hydrodynamics.joints],
            _fluid_arrays(hydrodynamics.kernel),
            QUATERNION_TOLERANCE,
            POSITION_LIMIT,
        )

    def describes(self, robot) -> bool:
        """True while ``robot`` has the very model and hydrodynamics this plant was built from."""
        model, hydrodynamics, kernel = self._described
        return robot.model is model and robot.hydrodynamics is hydrodynamics and hydrodynamics.kernel is kernel

    # -- the calls ---------------------------------------------------------------
    def forward_dynamics(
        self, q, zeta, tau, *, current=None, t: float = 0.0, source: str = "NativePlant.forward_dynamics"
    ) -> np.ndarray:
        """Acceleration ``zeta_dot`` (nv,) of eq. (6), as :meth:`Robot.forward_dynamics
        <uvms_pin.robot.Robot.forward_dynamics>` (same arguments, units and errors)."""
        if current is None:  # the hot path: float64 vectors, in still water
            out = np.empty(self.nv)
            try:
                self._plant.forward_dynamics(q, zeta, tau, out)
                return out
            except (TypeError, ValueError):
                pass  # the full call below converts, or raises the Python path's error
        return self._call("forward_dynamics", (self.nv,), source, (q, zeta, tau), current, t)

    def mass_matrix(self, q, *, source: str = "NativePlant.mass_matrix") -> np.ndarray:
        """``M(q)`` (nv, nv): rigid plus added mass (kg, kg m, kg m^2), as :meth:`Robot.mass_matrix
        <uvms_pin.robot.Robot.mass_matrix>`."""
        return self._call("mass_matrix", (self.nv, self.nv), source, (q,))

    def bias_forces(
        self, q, zeta, *, current=None, t: float = 0.0, source: str = "NativePlant.bias_forces"
    ) -> np.ndarray:
        """``n(q, zeta) = C zeta + D zeta + g`` (nv,), as :meth:`Robot.bias_forces
        <uvms_pin.robot.Robot.bias_forces>` (in a current, the fluid acts on the relative velocity)."""
        return self._call("bias_forces", (self.nv,), source, (q, zeta), current, t)

    def restoring_forces(self, q, *, source: str = "NativePlant.restoring_forces") -> np.ndarray:
        """``g(eta, q)`` (nv,): gravity on the dry mass and buoyancy, in eq. (6)'s sign, as
        :meth:`Robot.restoring_forces <uvms_pin.robot.Robot.restoring_forces>`."""
        return self._call("gravity", (self.nv,), source, (q,))

    def jacobian(self, q, *, source: str = "NativePlant.jacobian") -> np.ndarray:
        """The (12, nv) Jacobian ``J`` of eq. (4) at the robot's end effector, as :meth:`Robot.jacobian
        <uvms_pin.robot.Robot.jacobian>` (:meth:`Terms.task_space <uvms_pin.terms.Terms.task_space>`)."""
        return self._call("task_jacobian", (12, self.nv), source, (q,), frame=self.robot.end_effector_frame)

    def body_centres(self, q, *, source: str = "NativePlant.body_centres") -> np.ndarray:
        """(m, 3) each hydrodynamic body's centre (the origin of its frame ``h``), earth frame (m, NED): where
        the plant reads a current, as :attr:`Terms.body_positions <uvms_pin.terms.Terms.body_positions>`."""
        return self._call("body_centres", (self._bodies, 3), source, (q,))

    def _call(self, method, shape, where, states, current=None, t=0.0, frame=None, converted=False) -> np.ndarray:
        """One native call into a new array of ``shape``, on ``states`` (``(q,)``, ``(q, zeta)`` or
        ``(q, zeta, tau)``, as the robot's getters take them) in ``current`` at ``t``, or at ``frame``."""
        out = np.empty(shape)
        try:
            if current is not None:
                call, extra = self._in_current(method, where, current, t, states)
            else:
                call, extra = method, (() if frame is None else (frame,))
            getattr(self._plant, call)(*states, *extra, out)
        except TypeError as exc:  # not float64 vectors: the Python path's checks and conversions, then once more
            checked = self.robot.checked_state(where, *states)
            if converted:
                raise StateError(str(exc), source=where) from exc
            return self._call(method, shape, where, checked[: len(states)], current, t, frame, converted=True)
        except ValueError as exc:
            self._refuse(exc, where, _RESULTS.get(method, method), states, current)
        return out

    # -- the current -------------------------------------------------------------
    def _in_current(self, method, where, current, t, states):
        """The native call in ``current`` at time ``t``, and its arguments after the state.

        A built-in current has a native twin (:func:`native_current`), which
        the C++ side reads at each body's centre; any other is read in Python
        (:meth:`Current.flow <uvms_pin.currents.Current.flow>`), at each body's
        centre placed by one Python evaluation at ``(q, zeta)``.
        """
        t = number(t, field="t", source=where)
        checked_current(current, where)  # called in a current only: None never comes here
        native = native_current(current)
        if native is not None:
            return method + "_in_current", (native, t)
        q, zeta = states[:2]
        return method + "_in_flow", current.flow(self.robot.evaluate(q, zeta, t=t, current=current))[1:]

    # -- refusals ----------------------------------------------------------------
    def _refuse(self, exc, where, what, states, current):
        """Raise the uvms_pin error for the input the C++ side refused (``exc``, an ``InputError``).

        The Python path's own checks run first, so that a bad state gets the
        very error :class:`~uvms_pin.robot.Robot` raises; what they let pass
        is what only the C++ side sees: a singular ``M``, a result that
        overflows, or a current's rows of the wrong size.
        """
        self.robot.checked_state(where, *states)
        field, _, reason = str(exc).partition(": ")
        if field == "M(q)":
            raise StateError(
                f"is not positive definite at q = {np.round(np.asarray(states[0]), 6).tolist()}",
                source=where,
                field=field,
            ) from None
        if field == "result":
            inputs = {name: np.asarray(value) for name, value in zip(("q", "zeta", "tau"), states)}
            checked_finite(np.array([np.nan]), where, what, **inputs)
        if field == "flow":
            raise ParameterError(
                reason, source=type(current).__name__, field="flow(t, position)", value=current
            ) from None
        raise StateError(reason or str(exc), source=where, field=field or None) from exc
