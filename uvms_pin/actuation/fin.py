"""One fin: where it sits, how its angle follows its command, and the lift and drag on it.

The model is UUV Simulator's (``uuv_gazebo_plugins/src/FinPlugin.cc``,
``FinPlugin::OnUpdate``, lines 137-186), for a command ``c``, fin angle
``delta`` (rad) and the fin's velocity through the water ``w``:

1. limit: ``c`` to the fin joint's ``[lower, upper]`` (lines 150-152);
   :meth:`Fin.dynamics_input`;
2. dynamics: ``delta`` follows the limited command through the
   ``<dynamics>`` model (``Dynamics.cc``, the thrusters' family,
   :mod:`uvms_pin.actuation.rotor`: here its state is the angle, not a
   rotor speed; UUV Simulator's fins use ``FirstOrder``). :meth:`Fin.state_rate`,
   :meth:`Fin.angle` and :meth:`Fin.response` mirror the thrusters' methods
   (:class:`~uvms_pin.actuation.Thruster`), so that a plant can stack the
   fins' ``state_size`` angle states beside the rotor states;
3. flow: ``w`` is the velocity of the fin link's origin minus the current
   there (line 172), projected on the fin's lift-drag plane, the plane
   normal to the fin frame's z axis (``n x (w x n)``, line 173), and
   expressed in the fin frame (line 174);
4. lift and drag: the ``<liftdrag>`` model (:class:`QuadraticLiftDrag`,
   :class:`TwoLinesLiftDrag`, ``LiftDragModel.cc``) turns that velocity into a
   force in the fin frame, applied at the fin (line 179).

The fin frame at angle ``delta`` is the fin link's frame at angle 0 turned by
``delta`` about the joint axis. A fin joint is not a degree of freedom: the
loader makes it a fixed frame at angle 0 (so the link keeps its place on the
body), and the angle is the fin's own state, beside the rotor states.

:func:`fin_wrenches` stacks the fins' body wrenches, and
:func:`fin_effectiveness` their derivatives in the angles,
``B(q, zeta) = d wrench / d delta``: the fins' effectiveness matrix,
linearised about the current angles (it depends on the state through
``w``). Everything here is in the vehicle's body frame (FRD, about the body
origin) unless it says the fin frame.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from typing import ClassVar

import numpy as np
import pinocchio as pin

from ..errors import ParameterError
from ..validation import integer, number, string, vector
from .rotor import RotorDynamics, checked_parameter

__all__ = [
    "LIFT_DRAG_MODELS",
    "Fin",
    "LiftDrag",
    "QuadraticLiftDrag",
    "TwoLinesLiftDrag",
    "fin_allocation_ranges",
    "fin_effectiveness",
    "fin_wrenches",
]

_UNIT_Z = np.array([0.0, 0.0, 1.0])


def _unit(vector3: np.ndarray) -> np.ndarray:
    """``vector3`` over its length, or zero for a zero vector (ignition's ``Vector3::Normalize``)."""
    length = np.linalg.norm(vector3)
    return vector3 / length if length > 0 else np.zeros(3)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two 3-vectors (``numpy.cross`` costs some 30 us a call in its axis handling; this, 2 us)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _folded(angle: float) -> float:
    """``angle`` moved by a half turn into ``[-pi/2, pi/2]`` (LiftDragModel.cc lines 116-125 and 209-226)."""
    while abs(angle) > 0.5 * np.pi:
        angle = angle - np.pi if angle > 0 else angle + np.pi
    return angle


@dataclass(frozen=True)
class LiftDrag(ABC):
    """A lift-and-drag model: the force on a fin from its velocity in its lift-drag plane.

    Each model gives the lift and drag magnitudes ``L(alpha, u)``,
    ``D(alpha, u)`` at angle of attack ``alpha`` and speed ``u`` (and their
    partial derivatives); the force is then UUV Simulator's
    ``L e_lift + D e_drag`` with ``e_lift = -(z x w)/|z x w|`` and
    ``e_drag = -w/|w|`` (``LiftDragModel.cc`` lines 134-138 and 263-266), ``w``
    the velocity in the fin frame, in its x-y plane.

    Class attributes:
        uuv_type: the ``<liftdrag><type>`` that names it.
        tags: its parameter tags, in the constructor's order.
    """

    uuv_type: ClassVar[str]
    tags: ClassVar[tuple[str, ...]]
    table_tags: ClassVar[frozenset[str]] = frozenset()

    source: str = field(default="<memory>", kw_only=True, compare=False, repr=False)
    where: str = field(default="", kw_only=True, compare=False, repr=False)

    def __post_init__(self):
        for name, tag in zip(self._names(), self.tags):
            object.__setattr__(self, name, checked_parameter(getattr(self, name), tag, self.source, self.where))

    def _names(self) -> tuple[str, ...]:
        return tuple(f.name for f in fields(self) if f.name not in ("source", "where"))

    def parameters(self) -> dict[str, float]:
        """``{tag: value}``, as a URDF block writes them."""
        return {tag: getattr(self, name) for tag, name in zip(self.tags, self._names())}

    @abstractmethod
    def magnitudes(self, alpha: float, speed: float) -> tuple[float, float, float, float, float, float]:
        """``(L, D, dL/dalpha, dL/du, dD/dalpha, dD/du)`` at angle of attack ``alpha`` (rad) and speed ``u`` (m/s)."""

    def lift_range(self) -> tuple[float, float]:
        """``(lowest, highest)`` angle of attack (rad) between which the lift rises with ``alpha``.

        The whole folded range ``[-pi/2, pi/2]`` by default (``Quadratic``: ``K_L alpha u^2``); at its
        ends the fold turns the lift over.
        """
        return -0.5 * np.pi, 0.5 * np.pi

    def angle_of_attack(self, velocity: np.ndarray) -> float:
        """The angle of attack (rad) of a velocity in the fin frame's x-y plane."""
        return _folded(float(np.arctan2(velocity[1], velocity[0])))

    def force(self, velocity) -> np.ndarray:
        """The lift and drag (3,) (N) in the fin frame, for the velocity (3,) (m/s) in its x-y plane."""
        velocity = np.asarray(velocity, dtype=float)
        lift, drag = self.magnitudes(self.angle_of_attack(velocity), float(np.linalg.norm(velocity)))[:2]
        return lift * _unit(-_cross(_UNIT_Z, velocity)) + drag * _unit(-velocity)

    def force_jacobian(self, velocity) -> np.ndarray:
        """``d force / d velocity`` (3, 3) (N s/m) at an in-plane velocity, away from the folds of ``alpha``.

        With ``w = u (cos t, sin t, 0)``, ``e_lift = (sin t, -cos t, 0)`` and
        ``e_drag = -(cos t, sin t, 0)``, so ``d e_lift/dt = -e_drag`` and
        ``d e_drag/dt = e_lift``; ``dt = -e_lift . dw / u`` and ``du = -e_drag . dw``.
        Zero at ``u = 0``, where both models' force vanishes as ``u^2``.
        """
        velocity = np.asarray(velocity, dtype=float)
        speed = float(np.linalg.norm(velocity))
        if speed == 0:
            return np.zeros((3, 3))
        lift, drag, lift_alpha, lift_speed, drag_alpha, drag_speed = self.magnitudes(
            self.angle_of_attack(velocity), speed
        )
        e_lift, e_drag = _unit(-_cross(_UNIT_Z, velocity)), -velocity / speed
        along_angle = (lift_alpha + drag) * e_lift + (drag_alpha - lift) * e_drag
        along_speed = lift_speed * e_lift + drag_speed * e_drag
        return -np.outer(along_angle, e_lift) / speed - np.outer(along_speed, e_drag)


@dataclass(frozen=True)
class QuadraticLiftDrag(LiftDrag):
    """``L = K_L alpha u^2``, ``D = K_D alpha^2 u^2`` (``LiftDragQuadratic::compute``, lines 110-139).

    Attributes:
        lift_constant: ``K_L`` (N s^2/m^2 per rad).
        drag_constant: ``K_D`` (N s^2/m^2 per rad^2).
    """

    uuv_type: ClassVar[str] = "Quadratic"
    tags: ClassVar[tuple[str, ...]] = ("lift_constant", "drag_constant")

    lift_constant: float
    drag_constant: float

    def magnitudes(self, alpha, speed):
        lift_per_alpha, drag_per_alpha2 = self.lift_constant * speed * speed, self.drag_constant * speed * speed
        return (
            lift_per_alpha * alpha,
            drag_per_alpha2 * alpha * alpha,
            lift_per_alpha,
            2.0 * self.lift_constant * alpha * speed,
            2.0 * drag_per_alpha2 * alpha,
            2.0 * self.drag_constant * alpha * alpha * speed,
        )


@dataclass(frozen=True)
class TwoLinesLiftDrag(LiftDrag):
    """Lift and drag coefficients on two lines, before and after stall (``LiftDragTwoLines::compute``, 197-267).

    With ``alpha = angle + a0`` folded into ``[-pi/2, pi/2]`` and the dynamic
    pressure ``q = rho u^2 / 2``: ``L = c_L(alpha) q A``, ``D = c_D(alpha) q A``,
    where below stall ``c_L = cla alpha``, ``c_D = cda alpha``; above
    ``alpha_stall`` they go on with slopes ``cla_stall`` and ``cda_stall``; below
    ``-alpha_stall`` both go on with slope ``cda_stall`` (UUV Simulator writes
    ``cdaStall`` in the lift's line there, line 249; followed as written). As
    upstream, ``c_D = cda alpha`` is odd in ``alpha``: with ``cda != 0`` the drag
    pushes along the flow for ``alpha < 0`` (the reader warns).

    Attributes:
        area: ``A`` (m^2); fluid_density: ``rho`` (kg/m^3); a0: zero-lift
        angle (rad); alpha_stall (rad); cla, cla_stall, cda, cda_stall: the
        slopes (per rad).
    """

    uuv_type: ClassVar[str] = "TwoLines"
    tags: ClassVar[tuple[str, ...]] = (
        "area",
        "fluid_density",
        "a0",
        "alpha_stall",
        "cla",
        "cla_stall",
        "cda",
        "cda_stall",
    )

    area: float
    fluid_density: float
    a0: float
    alpha_stall: float
    cla: float
    cla_stall: float
    cda: float
    cda_stall: float

    def angle_of_attack(self, velocity):
        return _folded(super().angle_of_attack(velocity) + self.a0)

    def lift_range(self):
        """``+-alpha_stall``, or the fold where the slope beyond stall still rises (``cla_stall`` above stall,
        ``cda_stall`` below it, as :meth:`coefficients` follows upstream's line 249)."""
        rising = (self.cla_stall * self.cla > 0, self.cda_stall * self.cla > 0)
        return (
            -0.5 * np.pi if rising[1] else -self.alpha_stall,
            0.5 * np.pi if rising[0] else self.alpha_stall,
        )

    def coefficients(self, alpha: float) -> tuple[float, float, float, float]:
        """``(c_L, c_D, dc_L/dalpha, dc_D/dalpha)`` at ``alpha`` (rad)."""
        stall = self.alpha_stall
        if alpha > stall:
            beyond = alpha - stall
            return (
                self.cla * stall + self.cla_stall * beyond,
                self.cda * stall + self.cda_stall * beyond,
                self.cla_stall,
                self.cda_stall,
            )
        if alpha < -stall:
            beyond = alpha + stall
            return (
                -self.cla * stall + self.cda_stall * beyond,
                -self.cda * stall + self.cda_stall * beyond,
                (self.cda_stall),
                self.cda_stall,
            )
        return self.cla * alpha, self.cda * alpha, self.cla, self.cda

    def magnitudes(self, alpha, speed):
        pressure_area = 0.5 * self.fluid_density * speed * speed * self.area
        c_lift, c_drag, slope_lift, slope_drag = self.coefficients(alpha)
        per_speed = self.fluid_density * speed * self.area
        return (
            c_lift * pressure_area,
            c_drag * pressure_area,
            slope_lift * pressure_area,
            c_lift * per_speed,
            slope_drag * pressure_area,
            c_drag * per_speed,
        )


#: ``<liftdrag><type>`` to its class.
LIFT_DRAG_MODELS = {cls.uuv_type: cls for cls in (QuadraticLiftDrag, TwoLinesLiftDrag)}


@dataclass(frozen=True, eq=False)
class Fin:
    """A fin on the vehicle's body.

    Attributes:
        name: the plugin's name (``eca_a9_fin0_model``).
        fin_id: ``<fin_id>`` (>= 0).
        link: the fin link, whose frame is the fin frame.
        joint: the fin joint (a fixed frame in the model: not a degree of freedom).
        position: (3,) the fin link's origin in the body frame (FRD), from the body origin (m).
        rotation: (3, 3) the fin frame at angle 0, to the body frame.
        axis: (3,) the unit joint axis in the fin frame (the angle turns about it).
        angle_limits: ``(lower, upper)`` (rad), the joint's ``<limit>``: the
            command is limited to them (``FinPlugin.cc`` lines 150-152).
        dynamics: how the angle follows the command (:mod:`uvms_pin.actuation.rotor`'s models).
        lift_drag: the :class:`LiftDrag` model.
        source: the file it was read from, for messages.
    """

    name: str
    fin_id: int
    link: str
    joint: str
    position: np.ndarray
    rotation: np.ndarray
    axis: np.ndarray
    angle_limits: tuple[float, float]
    dynamics: RotorDynamics
    lift_drag: LiftDrag
    source: str = "<memory>"

    def __post_init__(self):
        where = f"fin '{self.name}'"
        set_ = object.__setattr__
        set_(self, "name", string(self.name, field="name", source=self.source, error=ParameterError))
        set_(self, "fin_id", integer(self.fin_id, field=f"{where} fin_id", source=self.source, error=ParameterError))
        if self.fin_id < 0:
            raise ParameterError(
                "must be >= 0 (FinPlugin.cc asserts it)", source=self.source, field=f"{where} fin_id", value=self.fin_id
            )
        set_(
            self,
            "position",
            vector(self.position, 3, field=f"{where} position", source=self.source, error=ParameterError),
        )
        rotation = np.array(self.rotation, dtype=float)
        if rotation.shape != (3, 3) or not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9):
            raise ParameterError(
                "must be a 3x3 rotation", source=self.source, field=f"{where} rotation", value=rotation
            )
        set_(self, "rotation", rotation)
        axis = vector(self.axis, 3, field=f"{where} axis", source=self.source, error=ParameterError)
        if not abs(np.linalg.norm(axis) - 1.0) < 1e-9:
            raise ParameterError("must be a unit vector", source=self.source, field=f"{where} axis", value=axis)
        set_(self, "axis", axis)
        lower, upper = (
            number(value, field=f"{where} angle_limits", source=self.source, error=ParameterError, finite=False)
            for value in self.angle_limits
        )
        if not lower <= upper:
            raise ParameterError(
                "must be (lower, upper) with lower <= upper (rad)",
                source=self.source,
                field=f"{where} angle_limits",
                value=self.angle_limits,
            )
        set_(self, "angle_limits", (lower, upper))
        for name, kind in (("dynamics", RotorDynamics), ("lift_drag", LiftDrag)):
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(
                    f"must be a {kind.__name__}",
                    source=self.source,
                    field=f"{where} {name}",
                    value=type(getattr(self, name)).__name__,
                )
        for array in (self.position, self.rotation, self.axis):
            array.setflags(write=False)

    # -- the angle's chain, as a thruster's rotor (elementwise on arrays) ------------------
    @property
    def state_size(self) -> int:
        """Angle states this fin adds to a simulation's state (0 for ``ZeroOrder``, else 1)."""
        return self.dynamics.state_size

    def dynamics_input(self, command):
        """The command (rad) limited to :attr:`angle_limits`: what the dynamics see (``FinPlugin.cc`` 150-152)."""
        return np.clip(np.asarray(command, dtype=float), *self.angle_limits)

    def state_rate(self, state, command):
        """``d delta/dt`` (rad/s) of the angle state under ``command``."""
        return self.dynamics.rate(state, self.dynamics_input(command))

    def angle(self, state, command):
        """The fin angle (rad): the state (the limited command itself for ``ZeroOrder``)."""
        return self.dynamics.rotor_speed(state, self.dynamics_input(command))

    def response(self, state, command):
        """``(angle(state, command), state_rate(state, command))``, the limited command worked out once."""
        u = self.dynamics_input(command)
        return self.dynamics.rotor_speed(state, u), self.dynamics.rate(state, u)

    def command_for(self, angle):
        """The held command whose steady angle is ``angle`` (rad), within :attr:`angle_limits`."""
        return self.dynamics_input(
            self.dynamics.steady_input(np.clip(np.asarray(angle, dtype=float), *self.angle_limits))
        )

    def allocation_range(self, angle: float, velocity) -> tuple[float, float]:
        """``(lower, upper)`` fin angles (rad) an allocation may ask for, from ``angle``, in ``velocity``.

        Within :attr:`angle_limits`, the angles whose angle of attack stays in the lift's rising range
        (:meth:`LiftDrag.lift_range`: ECA A9's TwoLines fins stall at 10 deg, ``LiftDragModel.cc`` lines
        197-267): beyond it a column linearised about the angle has a lift slope of the wrong sign or
        none, and a larger angle gives no more lift. Widened to hold ``angle`` itself (a fin past stall
        may stay, or come back). The angle of attack turns by ``-a_z`` per radian of fin angle (exactly
        -1 for an axis along the fin frame's z, as in every upstream snippet).
        """
        turn = -float(self.axis[2])
        lower, upper = self.angle_limits
        if turn == 0.0:
            return lower, upper
        alpha = self.angle_of_attack(angle, velocity)
        ends = sorted(angle + (end - alpha) / turn for end in self.lift_drag.lift_range())
        return max(lower, min(ends[0], angle)), min(upper, max(ends[1], angle))

    # -- where it sits, and the lift and drag -----------------------------------------------

    def frame_rotation(self, angle: float) -> np.ndarray:
        """(3, 3) the fin frame at ``angle`` (rad), to the body frame."""
        return self.rotation @ pin.exp3(float(angle) * self.axis)

    def velocity_through_water(self, nu, current=None) -> np.ndarray:
        """(3,) the velocity (m/s) of the fin's origin through the water, in the body frame.

        Args:
            nu: (6,) the vehicle's body twist ``[v; omega]`` (FRD, m/s and rad/s).
            current: (3,) the current's velocity at the fin, in the body frame
                (``R^T v_c``, m/s); None in still water.
        """
        nu = np.asarray(nu, dtype=float)
        velocity = nu[:3] + _cross(nu[3:], self.position)
        return velocity if current is None else velocity - np.asarray(current, dtype=float)

    def _in_plane(self, angle: float, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The fin frame's rotation at ``angle``, and the body-frame ``velocity`` in its lift-drag plane (fin frame)."""
        rotation = self.frame_rotation(angle)
        local = rotation.T @ velocity
        return rotation, local - local[2] * _UNIT_Z

    def angle_of_attack(self, angle: float, velocity) -> float:
        """The lift-drag model's angle of attack (rad) at fin ``angle``, for the fin's body-frame ``velocity``."""
        return self.lift_drag.angle_of_attack(self._in_plane(angle, np.asarray(velocity, dtype=float))[1])

    def force(self, angle: float, velocity) -> np.ndarray:
        """(3,) the lift and drag (N) in the fin frame at ``angle``, for the fin's body-frame ``velocity`` (m/s)."""
        return self.lift_drag.force(self._in_plane(angle, np.asarray(velocity, dtype=float))[1])

    def wrench(self, angle: float, velocity) -> np.ndarray:
        """(6,) the fin's force and moment ``[F; r x F]`` in the body frame, about the body origin (N, N m)."""
        rotation, in_plane = self._in_plane(angle, np.asarray(velocity, dtype=float))
        force = rotation @ self.lift_drag.force(in_plane)
        return np.r_[force, _cross(self.position, force)]

    def wrench_rate(self, angle: float, velocity) -> np.ndarray:
        """(6,) ``d wrench / d angle`` (N/rad, N m/rad) at ``angle``, for a fixed body-frame ``velocity``.

        With ``R(delta) = R_0 exp(delta [a]x)``, the fin-frame velocity turns as
        ``dw_L/d delta = w_L x a``, the in-plane part of it feeds the lift-drag
        Jacobian, and the frame itself turns the force: ``dF/d delta =
        R (a x F_L + J P (w_L x a))``, with ``P`` the projection on the plane.
        """
        velocity = np.asarray(velocity, dtype=float)
        rotation = self.frame_rotation(angle)
        local = rotation.T @ velocity
        in_plane = local - local[2] * _UNIT_Z
        turn = _cross(local, self.axis)
        turn[2] = 0.0
        local_force = self.lift_drag.force(in_plane)
        rate = rotation @ (_cross(self.axis, local_force) + self.lift_drag.force_jacobian(in_plane) @ turn)
        return np.r_[rate, _cross(self.position, rate)]


def _velocities(fins: Sequence[Fin], nu, current) -> list[np.ndarray]:
    """Each fin's velocity through the water; ``current`` None, (3,) for all, or (n, 3) one row per fin."""
    if current is None or np.ndim(current) == 1:
        return [fin.velocity_through_water(nu, current) for fin in fins]
    return [fin.velocity_through_water(nu, row) for fin, row in zip(fins, current)]


def fin_wrenches(fins: Sequence[Fin], angles, nu, current=None) -> np.ndarray:
    """(6, n) each fin's body wrench (:meth:`Fin.wrench`) at its angle (rad), for the body twist ``nu``.

    ``current``: the current in the body frame (``R^T v_c``, m/s): (3,) the
    same at every fin, or (n, 3) one row per fin; None in still water.
    """
    angles = np.asarray(angles, dtype=float).reshape(len(fins))
    return (
        np.array([fin.wrench(angle, w) for fin, angle, w in zip(fins, angles, _velocities(fins, nu, current))])
        .reshape(len(fins), 6)
        .T
    )


def fin_effectiveness(fins: Sequence[Fin], angles, nu, current=None) -> np.ndarray:
    """``B(q, zeta)`` (6, n): each fin's ``d wrench / d angle`` (:meth:`Fin.wrench_rate`) at its angle.

    The fins' body wrench is ``fin_wrenches(angles) + B (angles' - angles)`` to
    first order. It scales with the speed through the water squared: at rest
    it is zero, and a fin cannot push. ``current`` as :func:`fin_wrenches` takes it.
    """
    angles = np.asarray(angles, dtype=float).reshape(len(fins))
    return (
        np.array([fin.wrench_rate(angle, w) for fin, angle, w in zip(fins, angles, _velocities(fins, nu, current))])
        .reshape(len(fins), 6)
        .T
    )


def fin_allocation_ranges(fins: Sequence[Fin], angles, nu, current=None) -> np.ndarray:
    """(2, n) each fin's :meth:`Fin.allocation_range` (lower, upper) at its angle; ``current`` as
    :func:`fin_wrenches` takes it."""
    angles = np.asarray(angles, dtype=float).reshape(len(fins))
    return (
        np.array([fin.allocation_range(a, w) for fin, a, w in zip(fins, angles, _velocities(fins, nu, current))])
        .reshape(len(fins), 2)
        .T
    )
