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

import numpy as np
import pinocchio as pin

from .currents import checked as checked_current
from .errors import ParameterError, StateError
from .kernels import POSITION_LIMIT
from .robot import QUATERNION_TOLERANCE, checked_finite
from .validation import number

try:
    from . import _native
except ImportError as exc:  # a source checkout on the path that was never built
    raise ImportError(
        "uvms_pin._native is not built: install uvms-pin with pip (`make install`), which compiles cpp/"
    ) from exc

__all__ = ["NativePlant", "quadratic_stack", "region_control"]

#: What each native call computes, named as the robot's getters name it in their errors.
_RESULTS = {"forward_dynamics": "zeta_dot", "mass_matrix": "M(q)", "bias_forces": "n(q, zeta)", "gravity": "g(eta, q)"}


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


class NativePlant:
    """The compiled plant of one :class:`~uvms_pin.robot.Robot`.

    Built once from the robot (it copies the models and the fluid arrays: a
    robot changed afterwards, or a :meth:`~uvms_pin.robot.Robot.perturbed`
    twin, needs its own plant). Not thread-safe, like the robot: it keeps one
    working memory.

    Args:
        robot: the robot whose equation of motion to compile.
    """

    def __init__(self, robot):
        hydrodynamics = robot.hydrodynamics
        self.robot = robot
        self.nq, self.nv = robot.nq, robot.nv
        self._bodies = len(hydrodynamics.bodies)
        self._plant = _native.Plant(
            _binary(robot.model),
            _binary(hydrodynamics.fluid_model),
            [int(joint) for joint in hydrodynamics.joints],
            _fluid_arrays(hydrodynamics.kernel),
            QUATERNION_TOLERANCE,
            POSITION_LIMIT,
        )

    # -- the calls ---------------------------------------------------------------
    def forward_dynamics(self, q, zeta, tau, *, current=None, t: float = 0.0) -> np.ndarray:
        """Acceleration ``zeta_dot`` (nv,) of eq. (6), as :meth:`Robot.forward_dynamics
        <uvms_pin.robot.Robot.forward_dynamics>` (same arguments, units and errors)."""
        return self._call("forward_dynamics", (self.nv,), q, zeta, tau, current, t)

    def mass_matrix(self, q) -> np.ndarray:
        """``M(q)`` (nv, nv): rigid plus added mass (kg, kg m, kg m^2), as :meth:`Robot.mass_matrix
        <uvms_pin.robot.Robot.mass_matrix>`."""
        return self._call("mass_matrix", (self.nv, self.nv), q)

    def bias_forces(self, q, zeta, *, current=None, t: float = 0.0) -> np.ndarray:
        """``n(q, zeta) = C zeta + D zeta + g`` (nv,), as :meth:`Robot.bias_forces
        <uvms_pin.robot.Robot.bias_forces>` (in a current, the fluid acts on the relative velocity)."""
        return self._call("bias_forces", (self.nv,), q, zeta, None, current, t)

    def restoring_forces(self, q) -> np.ndarray:
        """``g(eta, q)`` (nv,): gravity on the dry mass and buoyancy, in eq. (6)'s sign, as
        :meth:`Robot.restoring_forces <uvms_pin.robot.Robot.restoring_forces>`."""
        return self._call("gravity", (self.nv,), q)

    def _call(self, method: str, shape, q, zeta=None, tau=None, current=None, t=0.0, converted=False) -> np.ndarray:
        """One native call into a new array of ``shape``; the arguments as the robot's getters take them."""
        out = np.empty(shape)
        try:
            if current is not None:
                states = (q, zeta) if tau is None else (q, zeta, tau)  # a call in a current always has zeta
                getattr(self._plant, method + "_in_flow")(*states, *self._flow(current, t, q, zeta), out)
            elif tau is not None:
                getattr(self._plant, method)(q, zeta, tau, out)
            elif zeta is not None:
                getattr(self._plant, method)(q, zeta, out)
            else:
                getattr(self._plant, method)(q, out)
        except TypeError as exc:  # not float64 vectors: the Python path's checks and conversions, then once more
            where = f"NativePlant.{method}"
            q, first, second = self.robot.checked_state(where, q, zeta, tau)
            if converted:
                raise StateError(str(exc), source=where) from exc
            zeta, tau = (None if zeta is None else first), (None if tau is None else second)
            return self._call(method, shape, q, zeta, tau, current, t, converted=True)
        except ValueError as exc:
            self._refuse(exc, f"NativePlant.{method}", _RESULTS[method], q, zeta, tau, current)
        return out

    # -- the current -------------------------------------------------------------
    def _flow(self, current, t, q, zeta):
        """``(velocity, time_rate, gradient)``, one row per body, of ``current`` at time ``t``.

        A uniform current is read once for all bodies, as the Python path
        reads it (:meth:`Current.flow <uvms_pin.currents.Current.flow>`); any
        other is read at each body's centre, placed by one Python evaluation at ``(q, zeta)``.
        """
        t = number(t, field="t", source="NativePlant")
        checked_current(current, "NativePlant")  # called in a current only: None never comes here
        if current.uniform:
            return current._uniform_rows(t, self._bodies)
        return current.flow(self.robot.evaluate(q, zeta, t=t, current=current))[1:]

    # -- refusals ----------------------------------------------------------------
    def _refuse(self, exc, where, what, q, zeta, tau, current):
        """Raise the uvms_pin error for the input the C++ side refused (``exc``, an ``InputError``).

        The Python path's own checks run first, so that a bad state gets the
        very error :class:`~uvms_pin.robot.Robot` raises; what they let pass
        is what only the C++ side sees: a singular ``M``, a result that
        overflows, or a current's rows of the wrong size.
        """
        self.robot.checked_state(where, q, zeta, tau)
        field, _, reason = str(exc).partition(": ")
        if field == "M(q)":
            raise StateError(
                f"is not positive definite at q = {np.round(np.asarray(q), 6).tolist()}", source=where, field=field
            ) from None
        if field == "result":
            inputs = {name: value for name, value in (("q", q), ("zeta", zeta), ("tau", tau)) if value is not None}
            checked_finite(np.array([np.nan]), where, what, **{k: np.asarray(v) for k, v in inputs.items()})
        if field == "flow":
            raise ParameterError(
                reason, source=type(current).__name__, field="flow(t, position)", value=current
            ) from None
        raise StateError(reason or str(exc), source=where, field=field or None) from exc
