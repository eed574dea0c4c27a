"""The UVMS model: rigid-body dynamics from Pinocchio, hydrodynamics on top.

Equation of motion (paper eq. 6, Fossen 2011 eq. 7.190)::

    M(q) zeta_dot + C(q, zeta) zeta + D(q, zeta) zeta + g(eta, q) = tau

with ``zeta = [nu; qdot]`` (:mod:`uvms_pin.conventions`). For each joint
``k`` that carries hydrodynamic bodies, with LOCAL Jacobian ``J_k`` (6 x nv),
twist ``V_k = J_k zeta`` and bias acceleration ``Jdot_k zeta``:

* ``M = M_RB + sum_k J_k^T M_A,k J_k``: Pinocchio's CRBA plus added mass;
* the fluid's inertial force is Kirchhoff's ``f = M_A a + V x* (M_A V)``
  (Fossen eq. 6.43 in body form), with ``a = J_k zeta_dot + Jdot_k zeta``;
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
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .conventions import STANDARD_GRAVITY, as_vector, euler_from_rotation, euler_rate_matrix
from .errors import StateError
from .kernels import (
    STATE_FIRST,
    STATE_OK,
    STATE_Q_NOT_FINITE,
    STATE_QUATERNION,
    fluid_terms,
    solve_dynamics,
    state_status,
)
from .hydrodynamics.model import HydrodynamicModel, cross_star_tensor

__all__ = ["Robot", "RobotData"]

# Pinocchio functions on the hot path, bound once.
_joint_jacobians_and_rates = pin.computeJointJacobiansTimeVariation
_joint_jacobian = pin.getJointJacobian
_joint_jacobian_rate = pin.getJointJacobianTimeVariation
_generalized_gravity = pin.computeGeneralizedGravity
_crba, _rnea = pin.crba, pin.rnea
_LOCAL = pin.LOCAL

#: Quaternions within this of unit norm are accepted (|q|^2 - 1 within 2e-6).
_QUATERNION_TOLERANCE = 2e-6


class RobotData:
    """Working memory of one :class:`Robot`, as ``pinocchio.Data`` is of a Model.

    Attributes:
        rigid: ``pinocchio.Data`` of the dry rigid-body model.
        fluid: ``pinocchio.Data`` of the displaced-fluid model.
        jacobians: LOCAL Jacobians (6, nv) of the hydrodynamic joints at the
            last kinematic pass.
        rates: their time derivatives at the last pass.
        buoyancy: (nv,) generalized buoyancy force at the last pass.
    """

    def __init__(self, model: pin.Model, hydrodynamics: HydrodynamicModel):
        self.rigid = model.createData()
        self.fluid = hydrodynamics.fluid_model.createData()
        self.jacobians: tuple[np.ndarray, ...] = ()
        self.rates: tuple[np.ndarray, ...] = ()
        self.buoyancy = np.zeros(model.nv)


class Robot:
    """An underwater vehicle-manipulator system.

    Build one with :func:`uvms_pin.load`. The fixed description is ``model``
    (the ``pinocchio.Model``: free-flyer root, gravity +z in NED) and
    ``hydrodynamics``; the per-call working memory is ``data``. A Robot is
    not thread-safe: :meth:`copy` gives one with its own data.

    Attributes:
        model: the rigid-body ``pinocchio.Model``.
        hydrodynamics: the :class:`HydrodynamicModel`.
        data: the :class:`RobotData`.
        name: robot name from the URDF.
        source: where the description came from (a path).
        urdf: the URDF text the model was built from.
        frame_convention: ``"frd"`` or ``"flu"``, as the description was read.
        package_dirs: directories that hold ``package://`` meshes.
        notes: remarks made while building it (defaults used, for example).
        end_effector_frame: Pinocchio frame id of the end effector.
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
        self.nq, self.nv = model.nq, model.nv
        self.data = RobotData(model, hydrodynamics)
        self._q_neutral = pin.neutral(model)
        self._q_shape, self._v_shape = (model.nq,), (model.nv,)
        self._zero_v = np.zeros(model.nv)
        # Block 0 is the free-flyer root, whose LOCAL Jacobian is [I 0]: constant, zero rate.
        self._root_jacobian = np.eye(6, model.nv)
        self._root_rate = np.zeros((6, model.nv))
        self._moving_joints = hydrodynamics.joints[1:]
        self._fluid_model, self._fluid_arrays = hydrodynamics.fluid_model, hydrodynamics.kernel_arrays
        # (J, eta, p_e) buffers, with and without the attitude rows
        self._task_buffers = {flag: (np.zeros((12, model.nv)), np.zeros(6), np.zeros(6)) for flag in (True, False)}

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
        )

    @property
    def n_joints(self) -> int:
        """Number of arm degrees of freedom ``n = nv - 6``."""
        return self.nv - 6

    # -- checked inputs ----------------------------------------------------
    def _state(self, where: str, q, first=None, second=None, names=("zeta", "tau")):
        """Check ``q`` (nq,) and up to two (nv,) vectors in one compiled pass.

        Raises:
            StateError: wrong shape, a NaN or infinite entry, or a quaternion
                ``q[3:7]`` that is not of unit norm.
        """
        q = self._shaped(q, self.nq, "q", where)
        vectors = (
            self._zero_v if first is None else self._shaped(first, self.nv, names[0], where),
            self._zero_v if second is None else self._shaped(second, self.nv, names[1], where),
        )
        status = state_status(q, vectors[0], vectors[1], _QUATERNION_TOLERANCE)
        if status == STATE_Q_NOT_FINITE:
            raise StateError("has a NaN or infinite entry", source=where, field="q", value=q)
        if status == STATE_QUATERNION:
            norm = np.linalg.norm(q[3:7])
            raise StateError(
                f"quaternion q[3:7] has norm {norm:.9g}; it must be a unit quaternion", source=where, field="q", value=q
            )
        if status != STATE_OK:
            name, value = (names[0], vectors[0]) if status == STATE_FIRST else (names[1], vectors[1])
            raise StateError("has a NaN or infinite entry", source=where, field=name, value=value)
        return q, vectors[0], vectors[1]

    @staticmethod
    def _shaped(value, length: int, field: str, where: str) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        if array.ndim == 1 and array.shape[0] == length:
            return array
        return as_vector(value, length, field, where)  # raises the shape error

    def _q(self, q, where: str) -> np.ndarray:
        return self._state(where, q)[0]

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
        eta = as_vector(eta, 6, "eta", where)
        joints = np.zeros(self.n_joints) if joints is None else as_vector(joints, self.n_joints, "joints", where)
        arm = pin.integrate(self.model, self._q_neutral, np.r_[np.zeros(6), joints])
        pose = pin.SE3(pin.rpy.rpyToMatrix(eta[3:]), eta[:3])
        return np.r_[pin.SE3ToXYZQUAT(pose), arm[7:]]

    def eta(self, q) -> np.ndarray:
        """Vehicle pose ``eta = [x y z phi theta psi]`` (m, rad) of ``q``."""
        q = self._q(q, "Robot.eta")
        return np.r_[q[:3], euler_from_rotation(pin.Quaternion(q[3:7]).toRotationMatrix())]

    def joints(self, q) -> np.ndarray:
        """Joint positions (n,) of ``q`` (rad or m)."""
        return pin.difference(self.model, self._q_neutral, self._q(q, "Robot.joints"))[6:]

    def integrate(self, q, zeta, dt: float) -> np.ndarray:
        """Configuration reached from ``q`` moving at constant ``zeta`` for ``dt`` s.

        Integrates on the configuration manifold (SE(3) x joints) with
        ``pinocchio.integrate``: the quaternion stays unit.
        """
        q, zeta, _ = self._state("Robot.integrate", q, zeta)
        return pin.integrate(self.model, q, zeta * dt)

    # -- kinematics ----------------------------------------------------------
    def _kinematics(self, q, zeta):
        """One pass at (q, zeta): joint placements, Jacobians and their rates, and buoyancy."""
        model, data = self.model, self.data
        rigid = data.rigid
        _joint_jacobians_and_rates(model, rigid, q, zeta)
        jacobians, rates = [self._root_jacobian], [self._root_rate]
        for joint in self._moving_joints:  # a plain loop: cheaper than a comprehension here
            jacobians.append(_joint_jacobian(model, rigid, joint, _LOCAL))
            rates.append(_joint_jacobian_rate(model, rigid, joint, _LOCAL))
        data.jacobians, data.rates = tuple(jacobians), tuple(rates)
        data.buoyancy = _generalized_gravity(self._fluid_model, data.fluid, q)

    def end_effector(self, q) -> np.ndarray:
        """End-effector pose ``p_e = [x_e y_e z_e phi_e theta_e psi_e]`` (m, rad), earth frame."""
        q = self._q(q, "Robot.end_effector")
        pin.forwardKinematics(self.model, self.data.rigid, q)
        placement = pin.updateFramePlacement(self.model, self.data.rigid, self.end_effector_frame)
        return np.r_[placement.translation, euler_from_rotation(placement.rotation)]

    def jacobian(self, q) -> np.ndarray:
        """The (12, nv) Jacobian ``J`` of paper eq. (4): ``[eta_dot; p_e_dot] = J zeta``.

        Rows 0-5 are Fossen's ``J_v(eta)`` (eq. 1): ``R(Theta)`` and
        ``T(Theta)``; rows 6-8 the end-effector velocity in the earth frame;
        rows 9-11 the rates of its ZYX Euler angles. Built from Pinocchio's
        frame Jacobian: the paper's printed blocks of eqs. (2) and (5) are not
        used (docs/paper_errata.md).
        """
        q = self._q(q, "Robot.jacobian")
        pin.computeJointJacobians(self.model, self.data.rigid, q)
        return self._task_space_from_data(q)[2].copy()

    def _task_space_from_data(self, q, attitude: bool = True):
        """``eta``, ``p_e`` and the ``J`` of eq. (4) from the current kinematic data.

        Needs joint Jacobians computed at ``q``. With ``attitude=False`` the
        Euler angles and their rows are left at zero, for callers whose
        objectives ignore attitude. The returned arrays are reused by the
        next call.
        """
        data = self.data.rigid
        J, eta, p_e = self._task_buffers[attitude]
        rotation = pin.XYZQUATToSE3(q[:7]).rotation
        placement = pin.updateFramePlacement(self.model, data, self.end_effector_frame)
        frame_jacobian = pin.getFrameJacobian(self.model, data, self.end_effector_frame, pin.LOCAL_WORLD_ALIGNED)
        eta[:3], p_e[:3] = q[:3], placement.translation
        J[0:3, 0:3] = rotation
        J[6:9] = frame_jacobian[:3]
        if attitude:
            tip_rotation = placement.rotation
            eta[3:], p_e[3:] = euler_from_rotation(rotation), euler_from_rotation(tip_rotation)
            J[3:6, 3:6] = euler_rate_matrix(eta[3:])
            # Euler rates from the angular velocity in the end-effector frame
            J[9:12] = euler_rate_matrix(p_e[3:]).dot(tip_rotation.T.dot(frame_jacobian[3:]))
        return eta, p_e, J

    # -- dynamics ------------------------------------------------------------
    def _fluid(self, zeta, zeta_dot, mass, force, buoyancy):
        """Add buoyancy and the fluid's mass and generalized force (after :meth:`_kinematics`)."""
        data = self.data
        fluid_terms(data.jacobians, data.rates, zeta, zeta_dot, *self._fluid_arrays, mass, force, buoyancy)

    def _terms(self, q, zeta, zeta_dot):
        """``M(q)`` and ``M zeta_dot + C zeta + D zeta + g``: with ``zeta_dot = 0``, the bias ``n(q, zeta)``."""
        self._kinematics(q, zeta)
        model, data = self.model, self.data
        mass = pin.crba(model, data.rigid, q)
        force = pin.rnea(model, data.rigid, q, zeta, zeta_dot)
        self._fluid(zeta, zeta_dot, mass, force, data.buoyancy)
        return mass, force

    def mass_matrix(self, q) -> np.ndarray:
        """Generalized inertia ``M(q)`` (nv, nv) of eq. (6), rigid plus added mass (kg, kg m, kg m^2)."""
        q = self._q(q, "Robot.mass_matrix")
        self._kinematics(q, self._zero_v)
        return self._mass_matrix_after_kinematics(q)

    def _mass_matrix_after_kinematics(self, q) -> np.ndarray:
        """:meth:`mass_matrix` once :meth:`_kinematics` has run at ``q`` (at any velocity)."""
        mass = pin.crba(self.model, self.data.rigid, q)
        self._fluid(self._zero_v, self._zero_v, mass, np.zeros(self.nv), self._zero_v)
        return mass

    def bias_forces(self, q, zeta) -> np.ndarray:
        """``n(q, zeta) = C zeta + D zeta + g`` (nv,), computed directly (no C matrix)."""
        q, zeta, _ = self._state("Robot.bias_forces", q, zeta)
        return self._terms(q, zeta, self._zero_v)[1]

    def forward_dynamics(self, q, zeta, tau) -> np.ndarray:
        """Acceleration ``zeta_dot`` (nv,) from eq. (6): a Cholesky solve with the total M.

        The bias ``n = C zeta + D zeta + g`` is computed directly; no C
        matrix is built.

        Args:
            q: configuration (nq,).
            zeta: velocity (nv,): body twist (m/s, rad/s) then joint rates.
            tau: generalized force (nv,): body wrench (N, N m) then joint
                torques or forces.
        """
        where = "Robot.forward_dynamics"
        q, zeta, tau = np.asarray(q, dtype=float), np.asarray(zeta, dtype=float), np.asarray(tau, dtype=float)
        if q.shape != self._q_shape or zeta.shape != self._v_shape or tau.shape != self._v_shape:
            self._state(where, q, zeta, tau)  # raises the shape error
        self._kinematics(q, zeta)
        return self._solve(solve_dynamics, where, q, zeta, tau)[1]

    def _forward_dynamics_after_kinematics(self, q, zeta, tau, where="Robot.forward_dynamics") -> np.ndarray:
        """:meth:`forward_dynamics` once :meth:`_kinematics` has run at (q, zeta)."""
        return self._solve(solve_dynamics, where, q, zeta, tau)[1]

    def _solve(self, kernel, where, q, zeta, third):
        """``(tau, zeta_dot)`` from a compiled dynamics kernel, after :meth:`_kinematics`.

        ``kernel(q, zeta, third, tolerance, J, dJ, fluid, M_RB, b_RB, buoyancy)``
        returns ``(status, tau, zeta_dot)`` (:func:`uvms_pin.kernels.solve_dynamics`,
        where ``third`` is tau, or :func:`~uvms_pin.kernels.closed_loop`). It
        checks the state itself; on a bad one the full check runs again to
        raise the precise error.

        Raises:
            StateError: a bad state, or ``M`` not positive definite.
        """
        model, data = self.model, self.data
        try:
            status, tau, zeta_dot = kernel(
                q,
                zeta,
                third,
                _QUATERNION_TOLERANCE,
                data.jacobians,
                data.rates,
                self._fluid_arrays,
                _crba(model, data.rigid, q),
                _rnea(model, data.rigid, q, zeta, self._zero_v),
                data.buoyancy,
            )
        except np.linalg.LinAlgError as exc:
            raise StateError(f"is not positive definite ({exc})", source=self.name, field="M(q)", value=q) from None
        if status != STATE_OK:
            self._state(where, q, zeta, tau)
        return tau, zeta_dot

    def inverse_dynamics(self, q, zeta, zeta_dot) -> np.ndarray:
        """Generalized force ``tau`` (nv,) that produces ``zeta_dot`` at ``(q, zeta)`` (eq. 6)."""
        q, zeta, zeta_dot = self._state("Robot.inverse_dynamics", q, zeta, zeta_dot, ("zeta", "zeta_dot"))
        return self._terms(q, zeta, zeta_dot)[1]

    def coriolis_matrix(self, q, zeta) -> np.ndarray:
        """``C(q, zeta)`` (nv, nv): Pinocchio's rigid-body C plus the added mass's, per joint.

        ``C zeta`` is the velocity-dependent inertial force, and
        ``dM/dt - 2C`` is skew-symmetric.
        """
        q, zeta, _ = self._state("Robot.coriolis_matrix", q, zeta)
        C = pin.computeCoriolisMatrix(self.model, self.data.rigid, q, zeta).copy()
        self._kinematics(q, zeta)
        tensor = cross_star_tensor()
        for J, dJ, M_A in zip(self.data.jacobians, self.data.rates, self.hydrodynamics.added_mass):
            B = np.einsum("ijk,j->ki", tensor, M_A @ (J @ zeta))  # B(h) w = w x* h
            C += J.T @ (M_A @ dJ + B @ J)
        return C

    def damping_matrix(self, q, zeta) -> np.ndarray:
        """``D(q, zeta)`` (nv, nv): linear plus quadratic hydrodynamic damping, ``zeta^T D zeta >= 0``."""
        q, zeta, _ = self._state("Robot.damping_matrix", q, zeta)
        self._kinematics(q, zeta)
        return self._damping_matrix_after_kinematics(zeta)

    def _damping_matrix_after_kinematics(self, zeta) -> np.ndarray:
        """:meth:`damping_matrix` once :meth:`_kinematics` has run at the current ``q``."""
        hydro, jacobians = self.hydrodynamics, self.data.jacobians
        D = sum((J.T @ D_L @ J for J, D_L in zip(jacobians, hydro.linear_damping)), np.zeros((self.nv, self.nv)))
        for k, X, d_Q in zip(hydro.body_block, hydro.body_transform, hydro.body_damping):
            body_jacobian = X @ jacobians[k]
            D += body_jacobian.T @ np.diag(d_Q * np.abs(body_jacobian @ zeta)) @ body_jacobian
        return D

    def _damping_power_after_kinematics(self, zeta) -> float:
        """``zeta^T D(q, zeta) zeta`` (W) without building D: sum over joints of
        ``V^T D_L V``, plus ``d_Q . |u|^3`` over the quadratically damped bodies."""
        hydro = self.hydrodynamics
        twists = [J.dot(zeta) for J in self.data.jacobians]
        power = sum(V @ D_L @ V for V, D_L in zip(twists, hydro.linear_damping))
        for k, X, d_Q in zip(hydro.body_block, hydro.body_transform, hydro.body_damping):
            power += d_Q @ np.abs(X.dot(twists[k])) ** 3
        return float(power)

    def restoring_forces(self, q) -> np.ndarray:
        """``g(eta, q)`` (nv,): gravity on the dry mass and buoyancy at each centre of buoyancy.

        In the sign of eq. (6), where it is *subtracted* from tau: minus the
        gravity and buoyancy forces mapped through each body's Jacobian
        (N, N m).
        """
        return self._restoring_forces(self._q(q, "Robot.restoring_forces"))

    def _restoring_forces_after_kinematics(self, q) -> np.ndarray:
        """:meth:`restoring_forces` reusing the buoyancy of the last kinematic pass (at ``q``)."""
        return _generalized_gravity(self.model, self.data.rigid, q) + self.data.buoyancy

    def _restoring_forces(self, q) -> np.ndarray:
        """:meth:`restoring_forces` on a checked ``q`` (leaves the kinematic pass's buoyancy alone)."""
        data = self.data
        return _generalized_gravity(self.model, data.rigid, q) + _generalized_gravity(self._fluid_model, data.fluid, q)

    # -- energy and momentum -------------------------------------------------
    def kinetic_energy(self, q, zeta) -> float:
        """``T = 1/2 zeta^T M(q) zeta`` (J): bodies plus the fluid they entrain."""
        q, zeta, _ = self._state("Robot.kinetic_energy", q, zeta)
        return 0.5 * zeta @ self.mass_matrix(q) @ zeta

    def potential_energy(self, q) -> float:
        """``U(q)`` (J) of gravity on the dry mass and of buoyancy, zero at depth 0."""
        q = self._q(q, "Robot.potential_energy")
        data, fluid = self.data, self.hydrodynamics.fluid_model
        return pin.computePotentialEnergy(self.model, data.rigid, q) + pin.computePotentialEnergy(fluid, data.fluid, q)

    def momentum_in_earth(self, q, zeta) -> np.ndarray:
        """Total momentum of the bodies and the entrained fluid, in the earth frame.

        The first six rows of ``M zeta`` are that momentum in the vehicle's
        body frame, about its origin; the vehicle's pose moves it to the
        earth frame, about the earth origin.

        Returns:
            ``[linear (kg m/s); angular (kg m^2/s)]``.
        """
        q, zeta, _ = self._state("Robot.momentum_in_earth", q, zeta)
        body = pin.Force(self.mass_matrix(q)[:6] @ zeta)
        return pin.XYZQUATToSE3(q[:7]).act(body).vector

    def summary(self) -> str:
        """A short human-readable description of the model."""
        dry = sum(inertia.mass for inertia in self.model.inertias)
        displaced = self.hydrodynamics.displaced_mass()
        lines = [
            f"{self.name}  ({self.source})",
            f"  nq = {self.nq}, nv = {self.nv} (6 vehicle + {self.n_joints} joints)",
            f"  dry mass {dry:.3f} kg, displaced fluid {displaced:.3f} kg "
            f"(rho = {self.hydrodynamics.fluid_density:g} kg/m^3): net weight {(dry - displaced) * STANDARD_GRAVITY:+.3f} N",
            f"  end effector: frame '{self.model.frames[self.end_effector_frame].name}'",
            "  hydrodynamic bodies:",
        ]
        for body in self.hydrodynamics.bodies:
            lines.append(
                f"    {body.link:<16} V = {body.volume:.6g} m^3, "
                f"translational added mass {np.round(np.diag(body.added_mass)[:3], 4).tolist()} kg"
            )
        return "\n".join(lines)
