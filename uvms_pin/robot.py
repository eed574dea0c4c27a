"""The UVMS model: rigid-body dynamics from Pinocchio, hydrodynamics on top.

Equation of motion (paper eq. 6, Fossen 2011 eq. 7.190)::

    M(q) zeta_dot + C(q, zeta) zeta + D(q, zeta) zeta + g(eta, q) = tau

with ``zeta = [nu; qdot]`` (:mod:`uvms_pin.conventions`). For each joint
``k`` that carries hydrodynamic bodies, with LOCAL Jacobian ``J_k`` (6 x nv),
twist ``V_k = J_k zeta`` and bias acceleration ``Jdot_k zeta``:

* ``M = M_RB + sum_k J_k^T M_A,k J_k``: Pinocchio's CRBA plus added mass;
* the fluid's inertial force is Kirchhoff's ``f = M_A a + V x* (M_A V)``
  (Fossen eq. 6.43 in body form), with ``a = J_k zeta_dot + Jdot_k zeta``,
  body by body (:mod:`uvms_pin.kernels.fluid`);
* as a matrix, ``C = C_RB + sum_k J_k^T (M_A,k Jdot_k + B(M_A,k V_k) J_k)``
  where ``B(h) w = w x* h`` is Fossen's skew-symmetric ``C_A``; with
  Pinocchio's ``C_RB`` this makes ``dM/dt - 2C`` skew-symmetric (Property 2);
* ``D = sum J^T (D_L + diag(d_Q |nu|)) J`` over the bodies (Property 3);
* ``g = G_dry(q) + G_fluid(q)``: Pinocchio's generalized gravity of the dry
  model and of the displaced-fluid model (buoyancy at each centre of
  buoyancy). Gravity never acts on the added mass.

The added mass sits in ``M`` itself and the acceleration is solved for
implicitly, so nothing depends on a lagged acceleration and light links
whose added mass exceeds their dry mass stay stable.

The fixed model (``Robot``) is kept apart from the per-call working memory
(:class:`RobotData`), as in Pinocchio. Evaluation is one public step,
:meth:`Robot.evaluate`, which returns a :class:`~uvms_pin.terms.Terms`: the
Python reference. The getters of eq. (4) and (6) (``forward_dynamics``,
``mass_matrix``, ``bias_forces``, ``restoring_forces``, ``jacobian``) are one
call each into the robot's compiled plant (:attr:`Robot.native_plant`,
:mod:`uvms_pin.native`), held to that evaluation in ``tests/test_native.py``;
the others are thin calls over the evaluation.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .conventions import STANDARD_GRAVITY, euler_from_rotation
from .currents import checked as checked_current
from .errors import ParameterError, StateError
from .hydrodynamics.model import HydrodynamicModel
from .kernels import (
    POSITION_LIMIT,
    QUATERNION_TOLERANCE,
    STATE_FAR,
    STATE_FIRST,
    STATE_OK,
    STATE_Q_NOT_FINITE,
    STATE_QUATERNION,
    bind,
    state_status,
)
from .native import NativePlant, native_current
from .terms import Terms
from .validation import boolean, checked_finite, number, plain_vector, vector

__all__ = ["QUATERNION_TOLERANCE", "BoundKernels", "Robot", "RobotData", "checked_finite"]

_joint_jacobians_and_rates = pin.computeJointJacobiansTimeVariation
_joint_jacobian, _joint_jacobian_rate = pin.getJointJacobian, pin.getJointJacobianTimeVariation
_LOCAL = pin.LOCAL

#: How the note of a perturbed robot (Robot.perturbed) begins.
_PERTURBED = "hydrodynamics scaled from the description:"
#: What an evaluation does with the arrays it is given (see Robot._evaluate).
_COPY, _FREEZE, _BORROW = range(3)


def _taken(value, length: int, field: str, where: str, keep) -> np.ndarray:
    """A (length,) float vector, copied when ``keep`` is ``_COPY`` (the check is :func:`plain_vector`'s)."""
    taken = plain_vector(value, length, field=field, source=where)
    return taken.copy() if keep == _COPY and taken is value else taken


def _overflow_checked():
    """numpy quiet about overflow and NaN in the block: :func:`_finite` then names the input at fault."""
    return np.errstate(over="ignore", invalid="ignore")


class RobotData:
    """Working memory of one :class:`Robot`, as ``pinocchio.Data`` is of a Model (:meth:`Robot.create_data`).

    An evaluation (:class:`~uvms_pin.terms.Terms`) computes in the data it
    was given and keeps it; the next evaluation with the same data makes the
    earlier one stale, and a stale evaluation refuses to compute more
    (``generation`` tells them apart).

    Attributes:
        model: the ``pinocchio.Model`` it was made for.
        rigid: ``pinocchio.Data`` of the dry rigid-body model.
        fluid: ``pinocchio.Data`` of the displaced-fluid model.
        generation: how many evaluations this data has held.
        root_jacobian, root_rate: the free-flyer root's LOCAL Jacobian ``[I 0]``
            and its zero rate (6, nv): constant, and writable like Pinocchio's
            own Jacobians, so that the kernels see one array type.
    """

    def __init__(self, model: pin.Model, hydrodynamics: HydrodynamicModel):
        self.model = model
        self.rigid = model.createData()
        self.fluid = hydrodynamics.fluid_model.createData()
        self.generation = 0
        self.root_jacobian = np.eye(6, model.nv)
        self.root_rate = np.zeros((6, model.nv))


class BoundKernels:
    """The hot kernels of one model, each compiled for its argument types on first use
    (:func:`uvms_pin.kernels.bind`): they live with the model, not with its working memory.

    Attributes:
        state_check: :func:`~uvms_pin.kernels.state_status`.
        task_space: :func:`~uvms_pin.kernels.task_space_positions`.
        still_water, in_current: :func:`~uvms_pin.kernels.forward` without and with a flow.
    """

    __slots__ = ("in_current", "state_check", "still_water", "task_space")

    def __init__(self):
        self.state_check = self.task_space = self.still_water = self.in_current = None


class Robot:
    """An underwater vehicle-manipulator system.

    Build one with :func:`uvms_pin.load`. The fixed description is ``model``
    (the ``pinocchio.Model``: free-flyer root, gravity +z in NED) and
    ``hydrodynamics``; working memory comes from :meth:`create_data`, and
    every :meth:`evaluate` without one makes its own. The getters share one
    private data: a Robot's getters are not thread-safe, :meth:`copy` gives
    one with its own.

    Attributes:
        model: the rigid-body ``pinocchio.Model``.
        hydrodynamics: the :class:`HydrodynamicModel`.
        kernels: the model's :class:`BoundKernels`.
        name: robot name from the URDF.
        source: where the description came from (a path).
        urdf: the URDF text Pinocchio read (with the FRD twin of a FLU root,
            and locked and thruster joints made fixed: ``notes`` lists them).
        frame_convention: ``"frd"`` or ``"flu"``, as the description was read.
        package_dirs: directories that hold ``package://`` meshes.
        notes: remarks made while building it (defaults used, for example).
        description: what :func:`uvms_pin.loader.load_description` rebuilds
            this robot from (a JSON-able dict: the original URDF text, the
            end effector, the convention, any extra bodies).
        end_effector_frame: Pinocchio frame id of the end effector.
        thrusters: the vehicle's :class:`~uvms_pin.actuation.Thruster` s,
            ordered by thruster id; empty when the description has none.
        thruster_matrix: their (6, m) map from thrusts to the body wrench
            (:func:`uvms_pin.actuation.thruster_matrix`, made by the loader: the
            model layer does not depend on the actuation layer).
        fins: the vehicle's :class:`~uvms_pin.actuation.Fin` s, ordered by
            fin id; empty when the description has none.
        nq: configuration size, 7 + n (position, unit quaternion, joints).
        nv: velocity size, 6 + n.
    """

    def __init__(
        self,
        model,
        hydrodynamics,
        end_effector_frame,
        name="uvms",
        source="<memory>",
        urdf="",
        frame_convention="frd",
        package_dirs=(),
        notes=(),
        description=None,
        thrusters=(),
        thruster_matrix=None,
        fins=(),
    ):
        self.model = model
        self.hydrodynamics = hydrodynamics
        self.end_effector_frame = int(end_effector_frame)
        self.name = name
        self.source = str(source)
        self.urdf = urdf
        self.frame_convention = frame_convention
        self.package_dirs = tuple(package_dirs)
        self.notes = tuple(notes)
        self.description = description
        self.thrusters = tuple(thrusters)
        self.fins = tuple(fins)
        self._thruster_matrix = np.zeros((6, 0)) if thruster_matrix is None else np.array(thruster_matrix, float)
        self._thruster_matrix.setflags(write=False)
        self.nq, self.nv = model.nq, model.nv
        self.kernels = BoundKernels()
        #: (nv,) zeros, read-only: the default velocity and force
        self.zero_v = np.zeros(model.nv)
        self.zero_v.setflags(write=False)
        self._scratch = self.create_data()  # the getters' working memory: their evaluations never leave this module
        self._native = None  # the native plant (native_plant), made on first use
        self._q_neutral = pin.neutral(model)

    def create_data(self) -> RobotData:
        """New working memory for this robot (as Pinocchio's ``model.createData()``)."""
        return RobotData(self.model, self.hydrodynamics)

    def copy(self) -> Robot:
        """The same robot with its own working data."""
        return Robot(
            self.model,
            self.hydrodynamics,
            self.end_effector_frame,
            self.name,
            self.source,
            self.urdf,
            self.frame_convention,
            self.package_dirs,
            self.notes,
            self.description,
            self.thrusters,
            self._thruster_matrix,
            self.fins,
        )

    def perturbed(self, added_mass: float = 1.0, damping: float = 1.0, volume: float = 1.0) -> Robot:
        """The same robot with its hydrodynamic coefficients scaled: a plant with model errors.

        Every body's added mass ``M_A`` is multiplied by ``added_mass``, its
        linear and quadratic damping by ``damping``, and its volume (so its
        buoyancy ``rho V g``) by ``volume``
        (:meth:`~uvms_pin.hydrodynamics.HydrodynamicBody.scaled`). The
        kinematics and the dry rigid-body model are shared. Scales compound:
        perturbing a perturbed robot multiplies them. The description records
        the total scales under ``"perturbation"``, so that
        :func:`uvms_pin.loader.load_description` rebuilds this robot (and a
        run's result, its plant).

        Args:
            added_mass, damping, volume: scales, each > 0 (1.0: unchanged).

        Raises:
            ParameterError: a scale that is not a positive number.
        """
        scales = {
            name: number(value, field=name, source="Robot.perturbed", error=ParameterError, positive=True)
            for name, value in (("added_mass", added_mass), ("damping", damping), ("volume", volume))
        }
        robot = self.copy()
        robot.hydrodynamics = HydrodynamicModel(
            self.model, [body.scaled(**scales) for body in self.hydrodynamics.bodies], self.hydrodynamics.fluid_density
        )
        robot.kernels, robot._scratch = BoundKernels(), robot.create_data()
        previous = (self.description or {}).get("perturbation", dict.fromkeys(scales, 1.0))
        total = {name: previous[name] * scale for name, scale in scales.items()}
        scaled = (
            f"added mass x{total['added_mass']:.6g}, damping x{total['damping']:.6g}, volume x{total['volume']:.6g}"
        )
        note = f"{_PERTURBED} {scaled}"
        robot.notes = tuple(n for n in self.notes if not n.startswith(_PERTURBED)) + (note,)
        if self.description is not None:
            robot.description = {**self.description, "perturbation": total}
        return robot

    @property
    def n_joints(self) -> int:
        """Number of arm degrees of freedom ``n = nv - 6``."""
        return self.nv - 6

    @property
    def effort_limits(self) -> np.ndarray:
        """The arm's joint effort limits (n,), the URDF's ``<limit effort>`` (N m or N), in the
        order of the joint rates in ``zeta``; ``inf`` where the file gives none."""
        limits = np.array(self.model.effortLimit[6:], dtype=float)
        limits[limits >= np.finfo(float).max] = np.inf
        limits.setflags(write=False)
        return limits

    def thruster_matrix(self, q=None) -> np.ndarray:
        """The (6, m) map from the thrusts (N) to the body wrench ``[F; M]`` (N, N m) about the
        body origin, in the body frame (FRD): column ``i`` is ``[d_i; p_i x d_i]`` of
        ``thrusters[i]`` (:func:`uvms_pin.actuation.thruster_matrix`).

        Every thruster sits on the vehicle's body (the loader refuses one on
        an arm link), so the map is the same at every configuration: ``q``,
        if given, is only checked. The array is read-only; (6, 0) without thrusters.
        """
        if q is not None:
            self.checked_state("Robot.thruster_matrix", q)
        return self._thruster_matrix

    @property
    def neutral_configuration(self) -> np.ndarray:
        """The neutral configuration (nq,): at the earth origin, level, joints at zero."""
        return self._q_neutral.copy()

    # -- checked inputs ----------------------------------------------------
    def checked_state(self, where: str, q, zeta=None, tau=None, names=("zeta", "tau")):
        """Copies of ``q`` (nq,) and up to two (nv,) vectors, checked in one compiled pass: the state check
        of every getter, for the boundaries of other evaluators of this robot (the native plant).

        Raises:
            StateError: wrong shape or type, a NaN or infinite entry, a
                position beyond :data:`~uvms_pin.kernels.POSITION_LIMIT`, or a
                quaternion ``q[3:7]`` that is not of unit norm.
        """
        zero = self.zero_v
        q = _taken(q, self.nq, "q", where, _COPY)
        first = zero if zeta is None else _taken(zeta, self.nv, names[0], where, _COPY)
        second = zero if tau is None else _taken(tau, self.nv, names[1], where, _COPY)
        status = state_status(q, first, second, QUATERNION_TOLERANCE)
        if status != STATE_OK:
            self._raise_state(status, where, q, (names[0], first), (names[1], second))
        return q, first, second

    @staticmethod
    def _raise_state(status, where, q, first, second):
        if status == STATE_Q_NOT_FINITE:
            raise StateError("has a NaN or infinite entry", source=where, field="q", value=q)
        if status == STATE_FAR:
            raise StateError(
                f"puts the vehicle {np.abs(q[:3]).max():.3g} m from the origin, beyond the {POSITION_LIMIT:g} m "
                "within which the "
                "dynamics keep their precision (uvms_pin/kernels/checks.py)",
                source=where,
                field="q",
                value=q,
            )
        if status == STATE_QUATERNION:
            norm = np.linalg.norm(q[3:7])
            raise StateError(
                f"quaternion q[3:7] has norm {norm:.9g}; it must be a unit quaternion", source=where, field="q", value=q
            )
        name, value = first if status == STATE_FIRST else second
        raise StateError("has a NaN or infinite entry", source=where, field=name, value=value)

    # -- the evaluation --------------------------------------------------------
    def evaluate(self, q, zeta=None, *, t: float = 0.0, current=None, data=None, copy: bool = True) -> Terms:
        """The model at ``(q, zeta)``: checks the state once, runs one kinematic pass.

        Args:
            q: configuration (nq,).
            zeta: velocity (nv,); zero if omitted.
            t: time (s), for a time-varying current.
            current: an ocean current (:mod:`uvms_pin.currents`), or None for still water.
            data: the working memory to compute in (:meth:`create_data`); a
                new one if omitted. An evaluation made with it makes the ones
                made with it before stale.
            copy: True (the default) to keep copies of ``q`` and ``zeta``;
                False to keep the arrays given, made read-only (for arrays
                nobody else writes, such as an integrator's fresh state).

        Returns:
            A read-only :class:`~uvms_pin.terms.Terms`, which owns ``data``.

        Raises:
            StateError: a bad state, time, current or data.
        """
        where = "Robot.evaluate"
        keep = _COPY if boolean(copy, field="copy", source=where) else _FREEZE
        if data is None:
            data = self.create_data()
        elif not isinstance(data, RobotData) or data.model is not self.model:
            raise StateError(
                "must be this robot's RobotData (robot.create_data())",
                source=where,
                field="data",
                value=type(data).__name__,
            )
        return self._evaluate(q, zeta, t, current, where, keep, data)

    def evaluation(self, q, zeta, t: float, current, data: RobotData, where: str, frozen: bool = False) -> Terms:
        """The evaluation step itself, for callers that checked their arguments at their boundary.

        ``q`` (nq,) and ``zeta`` (nv,) must be float64 C-contiguous arrays
        nobody writes while the evaluation lives, ``t`` a float, ``current`` a
        :class:`~uvms_pin.currents.Current` or None and ``data`` this robot's
        (the closed loop's right-hand side, the getters); only the state's
        entries are checked (NaN, a unit quaternion), by one compiled call.

        Args:
            frozen: make ``q`` and ``zeta`` read-only.

        Raises:
            StateError: a NaN or infinite entry, a position too far, or a quaternion off unit norm.
        """
        kernels, zero = self.kernels, self.zero_v
        check = kernels.state_check
        if check is None:
            check = kernels.state_check = bind(state_status, q, zeta, zero, QUATERNION_TOLERANCE)
        status = check(q, zeta, zero, QUATERNION_TOLERANCE)
        if status != STATE_OK:
            self._raise_state(status, where, q, ("zeta", zeta), ("", None))
        if frozen:
            q.setflags(write=False)
            zeta.setflags(write=False)
        # one kinematic pass: placements, joint Jacobians and their rates
        model, rigid = self.model, data.rigid
        _joint_jacobians_and_rates(model, rigid, q, zeta)
        jacobians, rates = [data.root_jacobian], [data.root_rate]
        for joint in self.hydrodynamics.moving_joints:  # a plain loop: cheaper than a comprehension here
            jacobians.append(_joint_jacobian(model, rigid, joint, _LOCAL))
            rates.append(_joint_jacobian_rate(model, rigid, joint, _LOCAL))
        data.generation += 1
        return Terms(self, data, q, zeta, t, current, where, tuple(jacobians), tuple(rates))

    def _evaluate(self, q, zeta, t, current, where, keep=_BORROW, data=None) -> Terms:
        """:meth:`evaluate` once its options are checked; ``keep`` says what becomes of the arrays given
        (copied and frozen, ``_COPY``; frozen, ``_FREEZE``; used as they are, ``_BORROW``, for the getters
        below, whose evaluations never leave this module and use their own data, ``data=None``)."""
        q = _taken(q, self.nq, "q", where, keep)
        zeta = self.zero_v if zeta is None else _taken(zeta, self.nv, "zeta", where, keep)
        t = number(t, field="t", source=where)
        current = checked_current(current, where)
        data = self._scratch if data is None else data
        return self.evaluation(q, zeta, t, current, data, where, frozen=keep != _BORROW)

    # -- configuration -------------------------------------------------------
    def configuration(self, eta, joints=None) -> np.ndarray:
        """Configuration ``q`` (nq,) from the pose and the joint positions.

        Args:
            eta: ``[x y z phi theta psi]`` (m, rad), NED earth frame, ZYX.
            joints: (n,) joint positions (rad or m); zeros if omitted.

        Returns:
            ``q = [x y z, quaternion (x y z w), joint configuration]``.
        """
        where = "Robot.configuration"
        eta = vector(eta, 6, field="eta", source=where)
        joints = (
            np.zeros(self.n_joints) if joints is None else vector(joints, self.n_joints, field="joints", source=where)
        )
        arm = pin.integrate(self.model, self._q_neutral, np.r_[np.zeros(6), joints])
        pose = pin.SE3(pin.rpy.rpyToMatrix(eta[3:]), eta[:3])
        return np.r_[pin.SE3ToXYZQUAT(pose), arm[7:]]

    def eta(self, q) -> np.ndarray:
        """Vehicle pose ``eta = [x y z phi theta psi]`` (m, rad) of ``q``."""
        q = self.checked_state("Robot.eta", q)[0]
        return np.r_[q[:3], euler_from_rotation(pin.Quaternion(q[3:7]).toRotationMatrix())]

    def joints(self, q) -> np.ndarray:
        """Joint positions (n,) of ``q`` (rad or m)."""
        return pin.difference(self.model, self._q_neutral, self.checked_state("Robot.joints", q)[0])[6:]

    def integrate(self, q, zeta, dt: float) -> np.ndarray:
        """Configuration reached from ``q`` moving at constant ``zeta`` for ``dt`` s.

        Integrates on the configuration manifold (SE(3) x joints) with
        ``pinocchio.integrate``: the quaternion stays unit.
        """
        where = "Robot.integrate"
        q, zeta, _ = self.checked_state(where, q, zeta)
        return pin.integrate(self.model, q, zeta * number(dt, field="dt", source=where))

    # -- getters over the evaluation -------------------------------------------
    def end_effector(self, q) -> np.ndarray:
        """End-effector pose ``p_e = [x_e y_e z_e phi_e theta_e psi_e]`` (m, rad), earth frame."""
        terms = self._evaluate(q, None, 0.0, None, "Robot.end_effector")
        return checked_finite(terms.p_e.copy(), "Robot.end_effector", "p_e", q=terms.q)

    def jacobian(self, q) -> np.ndarray:
        """The (12, nv) Jacobian ``J`` of paper eq. (4) (:meth:`~uvms_pin.terms.Terms.task_space`); one native call."""
        return self.native_plant.jacobian(q, source="Robot.jacobian")

    def mass_matrix(self, q) -> np.ndarray:
        """Generalized inertia ``M(q)`` (nv, nv) of eq. (6), rigid plus added mass (kg, kg m, kg m^2); one native
        call."""
        return self.native_plant.mass_matrix(q, source="Robot.mass_matrix")

    def bias_forces(self, q, zeta, *, current=None, t: float = 0.0) -> np.ndarray:
        """``n(q, zeta) = C zeta + D zeta + g`` (nv,), computed directly (no C matrix); one native call, but in
        a current without a native twin (:func:`~uvms_pin.native.native_current`), the Python evaluation's."""
        where = "Robot.bias_forces"
        if current is None or native_current(current) is not None:
            return self.native_plant.bias_forces(q, zeta, current=current, t=t, source=where)
        terms = self._evaluate(q, zeta, t, current, where)
        return checked_finite(terms.n.copy(), where, "n(q, zeta)", q=terms.q, zeta=terms.zeta)

    def forward_dynamics(self, q, zeta, tau, *, current=None, t: float = 0.0) -> np.ndarray:
        """Acceleration ``zeta_dot`` (nv,) from eq. (6): a Cholesky solve with the total M.

        One native call (:class:`~uvms_pin.native.NativePlant`) in still water
        or a built-in current; in a current without a native twin
        (:func:`~uvms_pin.native.native_current`), the Python evaluation's
        :meth:`~uvms_pin.terms.Terms.acceleration`, which stays the reference
        the native plant is tested against.

        Args:
            q: configuration (nq,).
            zeta: velocity (nv,): body twist (m/s, rad/s) then joint rates.
            tau: generalized force (nv,): body wrench (N, N m) then joint
                torques or forces.
            current: an ocean current, or None for still water.
            t: time (s), for a time-varying current.
        """
        where = "Robot.forward_dynamics"
        if current is None or native_current(current) is not None:
            return self.native_plant.forward_dynamics(q, zeta, tau, current=current, t=t, source=where)
        terms = self._evaluate(q, zeta, t, current, where)
        zeta_dot = terms.acceleration(tau)
        return checked_finite(zeta_dot, where, "zeta_dot", q=terms.q, zeta=terms.zeta, tau=tau)

    def inverse_dynamics(self, q, zeta, zeta_dot, *, current=None, t: float = 0.0) -> np.ndarray:
        """Generalized force ``tau`` (nv,) that produces ``zeta_dot`` at ``(q, zeta)`` (eq. 6)."""
        where = "Robot.inverse_dynamics"
        terms = self._evaluate(q, zeta, t, current, where)
        zeta_dot = vector(zeta_dot, self.nv, field="zeta_dot", source=where)
        with _overflow_checked():
            tau = terms.M @ zeta_dot + terms.n
        return checked_finite(tau, where, "tau", q=terms.q, zeta=terms.zeta, zeta_dot=zeta_dot)

    def coriolis_matrix(self, q, zeta) -> np.ndarray:
        """``C(q, zeta)`` (nv, nv) (:meth:`~uvms_pin.terms.Terms.coriolis_matrix`); ``dM/dt - 2C`` is skew-symmetric."""
        terms = self._evaluate(q, zeta, 0.0, None, "Robot.coriolis_matrix")
        with _overflow_checked():
            C = terms.coriolis_matrix().copy()
        return checked_finite(C, "Robot.coriolis_matrix", "C(q, zeta)", q=terms.q, zeta=terms.zeta)

    def damping_matrix(self, q, zeta) -> np.ndarray:
        """``D(q, zeta)`` (nv, nv): linear plus quadratic hydrodynamic damping, ``zeta^T D zeta >= 0``."""
        terms = self._evaluate(q, zeta, 0.0, None, "Robot.damping_matrix")
        with _overflow_checked():
            D = terms.damping_matrix().copy()
        return checked_finite(D, "Robot.damping_matrix", "D(q, zeta)", q=terms.q, zeta=terms.zeta)

    def restoring_forces(self, q) -> np.ndarray:
        """``g(eta, q)`` (nv,): gravity on the dry mass and buoyancy at each centre of buoyancy; one native call.

        In the sign of eq. (6), where it is *subtracted* from tau: minus the
        gravity and buoyancy forces mapped through each body's Jacobian
        (N, N m).
        """
        return self.native_plant.restoring_forces(q, source="Robot.restoring_forces")

    @property
    def native_plant(self):
        """This robot's :class:`~uvms_pin.native.NativePlant`, which the getters call: made on first use, and
        made again once the robot's model or hydrodynamics are replaced (so that it describes this robot)."""
        plant = self._native
        if plant is None or not plant.describes(self):
            plant = self._native = NativePlant(self)
        return plant

    # -- energy and momentum -------------------------------------------------
    def kinetic_energy(self, q, zeta) -> float:
        """``T = 1/2 zeta^T M(q) zeta`` (J): bodies plus the fluid they entrain."""
        terms = self._evaluate(q, zeta, 0.0, None, "Robot.kinetic_energy")
        with _overflow_checked():
            energy = terms.kinetic_energy
        return checked_finite(energy, "Robot.kinetic_energy", "T", q=terms.q, zeta=terms.zeta)

    def potential_energy(self, q) -> float:
        """``U(q)`` (J) of gravity on the dry mass and of buoyancy, zero at depth 0."""
        q = self.checked_state("Robot.potential_energy", q)[0]
        data, fluid = self._scratch, self.hydrodynamics.fluid_model
        data.generation += 1  # the getters' evaluations are done; nothing reads this data's pass again
        energy = pin.computePotentialEnergy(self.model, data.rigid, q) + pin.computePotentialEnergy(
            fluid, data.fluid, q
        )
        return checked_finite(energy, "Robot.potential_energy", "U(q)", q=q)

    def momentum_in_earth(self, q, zeta) -> np.ndarray:
        """Total momentum of the bodies and the entrained fluid, in the earth frame.

        The first six rows of ``M zeta`` are that momentum in the vehicle's
        body frame, about its origin; the vehicle's pose moves it to the
        earth frame, about the earth origin.

        Returns:
            ``[linear (kg m/s); angular (kg m^2/s)]``.
        """
        terms = self._evaluate(q, zeta, 0.0, None, "Robot.momentum_in_earth")
        with _overflow_checked():
            body = pin.Force(terms.M[:6] @ terms.zeta)
        return checked_finite(
            pin.XYZQUATToSE3(terms.q[:7]).act(body).vector,
            "Robot.momentum_in_earth",
            "the momentum",
            q=terms.q,
            zeta=terms.zeta,
        )

    def _thruster_summary(self) -> str:
        if not self.thrusters:
            return "none"
        ranges = sorted({thruster.thrust_range for thruster in self.thrusters})
        limits = "; ".join(f"[{low:g}, {high:g}] N" for low, high in ranges)
        rank = np.linalg.matrix_rank(self._thruster_matrix)
        return f"{len(self.thrusters)}, thrust {limits}, thruster matrix of rank {rank}"

    def _fin_summary(self) -> str:
        if not self.fins:
            return "none"
        listed = ", ".join(
            f"{fin.fin_id} '{fin.link}' ({fin.lift_drag.uuv_type}, "
            f"[{np.degrees(fin.angle_limits[0]):g}, {np.degrees(fin.angle_limits[1]):g}] deg)"
            for fin in self.fins
        )
        return f"{len(self.fins)}: {listed}"

    def summary(self) -> str:
        """A short human-readable description of the model."""
        dry = sum(inertia.mass for inertia in self.model.inertias)
        displaced = self.hydrodynamics.displaced_mass()
        lines = [
            f"{self.name}  ({self.source})",
            f"  nq = {self.nq}, nv = {self.nv} (6 vehicle + {self.n_joints} joints)",
            (
                f"  dry mass {dry:.3f} kg, displaced fluid {displaced:.3f} kg "
                f"(rho = {self.hydrodynamics.fluid_density:g} kg/m^3): net weight "
                f"{(dry - displaced) * STANDARD_GRAVITY:+.3f} N"
            ),
            f"  end effector: frame '{self.model.frames[self.end_effector_frame].name}'",
            f"  thrusters: {self._thruster_summary()}",
            f"  fins: {self._fin_summary()}",
            "  hydrodynamic bodies:",
        ]
        for body in self.hydrodynamics.bodies:
            lines.append(
                f"    {body.link:<16} V = {body.volume:.6g} m^3, "
                f"translational added mass {np.round(np.diag(body.added_mass)[:3], 4).tolist()} kg"
            )
        return "\n".join(lines)
