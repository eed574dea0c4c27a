"""One evaluation of the model at one state: what controllers and the simulation read.

:meth:`uvms_pin.robot.Robot.evaluate` checks the state once, runs one
kinematic pass, and returns a :class:`Terms`: a read-only value, as
Pinocchio's ``computeAllTerms`` fills a ``Data`` and Pink's ``Configuration``
is handed to tasks. Everything else is computed when first read, from that
state only, and kept:

* the task space of eq. (4): ``eta``, ``p_e`` and ``J`` (12 x nv);
* the terms of eq. (6): ``M``, the bias ``n = C zeta + D zeta + g``, ``g``;
* :meth:`Terms.acceleration` (forward dynamics) for a generalized force;
* each hydrodynamic body's twist, and the fluid's wrench on it part by part
  (:meth:`Terms.fluid_wrenches`), and the wrench the arm exerts on the
  vehicle (:meth:`Terms.base_wrench`).

Each evaluation owns the working memory it was made in
(:class:`~uvms_pin.robot.RobotData`): several may be alive at once, each
with its own data. One whose data a later evaluation has reused is stale,
and refuses to compute what it has not computed yet (:meth:`Terms._pass`),
rather than silently running its kinematic pass again. Units and frames
follow :mod:`uvms_pin.conventions`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .conventions import STANDARD_GRAVITY, euler_from_rotation, euler_rate_matrix
from .errors import StateError
from .kernels import STATE_OK, all_finite, bind, cholesky_solve, forward, task_space_positions
from .kernels.fluid import BODY_PARTS, body_damping_matrix, body_wrenches, cross_star
from .validation import boolean, plain_vector, vector

__all__ = ["FluidWrenches", "Terms"]

_joint_jacobians_and_rates = pin.computeJointJacobiansTimeVariation
_generalized_gravity = pin.computeGeneralizedGravity
_crba, _rnea = pin.crba, pin.rnea
_pose = pin.XYZQUATToSE3
_frame_placement, _frame_jacobian, _LOCAL_WORLD_ALIGNED = (
    pin.updateFramePlacement,
    pin.getFrameJacobian,
    pin.LOCAL_WORLD_ALIGNED,
)


def _split(values: np.ndarray, nv: int):
    """``eta`` (6,), ``p_e`` (6,) and ``J`` (12, nv): views of the task-space buffer."""
    return values[12 * nv : 12 * nv + 6], values[12 * nv + 6 :], values[: 12 * nv].reshape(12, nv)


def _fresh_data(robot) -> pin.Data:
    """A fresh ``pinocchio.Data`` for an analysis whose passes would overwrite an evaluation's own."""
    return robot.model.createData()


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class FluidWrenches:
    """The fluid's wrench on each hydrodynamic body, part by part.

    Every wrench is what the fluid exerts *on* the body, ``[F; M]`` (N, N m),
    in the body's hydrodynamic frame ``h`` about its origin (the link frame,
    or its FRD twin, for a Fossen block; the shape's centre for a sphere or
    a cylinder). Row ``b`` belongs to ``links[b]``.

    Attributes:
        links: the links, in the order of ``robot.hydrodynamics.bodies``.
        twist: (m, 6) each body's twist in ``h`` (m/s, rad/s).
        relative_twist: (m, 6) its twist relative to the current (equal to
            ``twist`` in still water).
        inertia: (m, 6) added-mass inertia ``-M_A a_r``.
        coriolis: (m, 6) added-mass Coriolis and centripetal ``-u_r x* (M_A u_r)``.
        damping: (m, 6) ``-(D_L u_r + d_Q o |u_r| o u_r)``.
        froude_krylov: (m, 6) the push of a fluid that itself accelerates.
        buoyancy: (m, 6) ``rho V g`` upwards at the centre of buoyancy.
    """

    links: tuple[str, ...]
    twist: np.ndarray
    relative_twist: np.ndarray
    inertia: np.ndarray
    coriolis: np.ndarray
    damping: np.ndarray
    froude_krylov: np.ndarray
    buoyancy: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """(m, 6) the sum of the parts."""
        return self.inertia + self.coriolis + self.damping + self.froude_krylov + self.buoyancy


class Terms:
    """The model evaluated at ``(q, zeta)`` and time ``t``; see the module docstring.

    Built by :meth:`uvms_pin.robot.Robot.evaluate`, never by hand. Every array
    it returns is read-only and belongs to this evaluation alone.
    """

    __slots__ = (
        "_M",
        "_buoyancy",
        "_current",
        "_data",
        "_flow",
        "_g",
        "_jacobians",
        "_n",
        "_q",
        "_rates",
        "_robot",
        "_source",
        "_stamp",
        "_t",
        "_task",
        "_zeta",
    )

    def __init__(self, robot, data, q, zeta, t, current, source, jacobians, rates):
        self._robot, self._q, self._zeta, self._t, self._current, self._source = robot, q, zeta, t, current, source
        self._data, self._stamp = data, data.generation
        self._jacobians, self._rates = jacobians, rates
        self._task = [None, None]
        self._g = self._buoyancy = self._M = self._n = self._flow = None

    # -- the state -----------------------------------------------------------
    @property
    def robot(self):
        """The :class:`~uvms_pin.robot.Robot` evaluated."""
        return self._robot

    @property
    def q(self) -> np.ndarray:
        """Configuration (nq,): position, unit quaternion (x y z w), joints."""
        return self._q

    @property
    def zeta(self) -> np.ndarray:
        """Velocity (nv,): ``[u v w p q r, joint rates]``, body frame (m/s, rad/s)."""
        return self._zeta

    @property
    def t(self) -> float:
        """Time (s) of the evaluation (it matters only for a time-varying current)."""
        return self._t

    @property
    def current(self):
        """The current the model is evaluated in, or None for still water."""
        return self._current

    def _pass(self):
        """This evaluation's working memory, holding its kinematic pass.

        Raises:
            StateError: a later evaluation made with the same data has replaced the pass.
        """
        data = self._data
        if data.generation != self._stamp:
            raise StateError(
                "is stale: a later evaluation reused its working memory (RobotData); evaluate again, "
                "or give each evaluation its own data (robot.create_data())",
                source=self._source,
                field="terms",
                value=None,
            )
        return data

    # -- task space (eq. 4) ----------------------------------------------------
    def task_space(self, attitude: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(eta, p_e, J)`` of eq. (4): ``[eta_dot; p_e_dot] = J zeta``.

        ``eta = [x y z phi theta psi]`` is the vehicle's pose and ``p_e`` the
        end effector's, earth frame (NED, ZYX angles; m, rad). Rows 0-5 of
        ``J`` (12, nv) are Fossen's ``J_v(eta)`` (eq. 1: ``R(Theta)`` and
        ``T(Theta)``); rows 6-8 the end-effector velocity in the earth frame;
        rows 9-11 the rates of its ZYX Euler angles. Built from Pinocchio's
        frame Jacobian, not the paper's printed blocks (docs/paper_errata.md,
        errata 2-3).

        Args:
            attitude: False when only the positions are needed: the Euler
                angles and their rows are then not computed (they are zero,
                unless an earlier call computed them).
        """
        return self.positions_and_jacobian(boolean(attitude, field="attitude", source="Terms.task_space"))

    def positions_and_jacobian(self, attitude: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`task_space` for a caller that passes a ``bool`` (a controller's fixed choice): unchecked."""
        task = self._task
        cached = task[1] or task[attitude]
        if cached is not None:
            return cached
        robot = self._robot
        model, data, frame, nv, q = robot.model, self._pass().rigid, robot.end_effector_frame, robot.nv, self._q
        values = np.zeros(12 * nv + 12)  # one buffer: J, then eta and p_e
        rotation = _pose(q[:7]).rotation
        placement = _frame_placement(model, data, frame)
        frame_jacobian = _frame_jacobian(model, data, frame, _LOCAL_WORLD_ALIGNED)
        place = robot.kernels.task_space
        if place is None:
            place = robot.kernels.task_space = bind(
                task_space_positions, q, rotation, placement.translation, frame_jacobian, values
            )
        place(q, rotation, placement.translation, frame_jacobian, values)
        if attitude:
            eta, p_e, J = _split(values, nv)
            end_effector_rotation = placement.rotation
            eta[3:], p_e[3:] = euler_from_rotation(rotation), euler_from_rotation(end_effector_rotation)
            J[3:6, 3:6] = euler_rate_matrix(eta[3:])
            # Euler rates from the angular velocity in the end-effector frame
            J[9:12] = euler_rate_matrix(p_e[3:]) @ end_effector_rotation.T @ frame_jacobian[3:]
        values.setflags(write=False)  # views made from here on are read-only too
        task[attitude] = cached = _split(values, nv)
        return cached

    @property
    def eta(self) -> np.ndarray:
        """Vehicle pose ``[x y z phi theta psi]`` (m, rad), NED, ZYX."""
        return self.positions_and_jacobian(True)[0]

    @property
    def p_e(self) -> np.ndarray:
        """End-effector pose ``[x y z phi theta psi]`` (m, rad), earth frame."""
        return self.positions_and_jacobian(True)[1]

    @property
    def J(self) -> np.ndarray:
        """The (12, nv) Jacobian of eq. (4) (see :meth:`task_space`)."""
        return self.positions_and_jacobian(True)[2]

    # -- the terms of eq. (6) --------------------------------------------------
    def _joint_blocks(self):
        """LOCAL Jacobians and their rates (6, nv) of the hydrodynamic joints, root first (the kinematic pass's)."""
        return self._jacobians, self._rates

    def _buoyancy_force(self) -> np.ndarray:
        """Generalized buoyancy (nv,), eq. (6)'s sign: Pinocchio's gravity of the displaced fluid, reversed."""
        if self._buoyancy is None:
            robot = self._robot
            data = self._data if self._data.generation == self._stamp else self._pass()  # inline: the hot path
            self._buoyancy = _generalized_gravity(robot.hydrodynamics.fluid_model, data.fluid, self._q)
        return self._buoyancy

    def _flow_arrays(self):
        """The :class:`~uvms_pin.kernels.Flow` the bodies see; None in still water."""
        if self._flow is None and self._current is not None:
            self._flow = self._current.flow(self)
        return self._flow

    @property
    def g(self) -> np.ndarray:
        """``g(eta, q)`` (nv,): gravity on the dry mass and buoyancy at each centre of buoyancy.

        In the sign of eq. (6), where it is subtracted from tau (N, N m).
        """
        g = self._g
        if g is None:
            robot = self._robot
            g = _generalized_gravity(robot.model, self._pass().rigid, self._q)
            g += self._buoyancy if self._buoyancy is not None else self._buoyancy_force()
            g.setflags(write=False)
            self._g = g
        return g

    def _dynamics(self):
        """Compute ``M`` and ``n`` by the forward-dynamics kernel (at ``tau = 0``), so that they are the very
        numbers :meth:`acceleration` solves with, whichever is read first."""
        if self._M is None:
            self.acceleration(self._robot.zero_v)

    @property
    def M(self) -> np.ndarray:
        """Generalized inertia ``M(q)`` (nv, nv) of eq. (6), rigid plus added mass (kg, kg m, kg m^2)."""
        self._dynamics()
        return _frozen(self._M)

    @property
    def n(self) -> np.ndarray:
        """The bias ``n = C zeta + D zeta + g`` (nv,) of eq. (6), computed directly (no C matrix)."""
        self._dynamics()
        return _frozen(self._n)

    def acceleration(self, tau) -> np.ndarray:
        """Forward dynamics: ``zeta_dot = M^-1 (tau - n)`` (nv,) of eq. (6), by a Cholesky solve.

        Args:
            tau: generalized force (nv,): body wrench (N, N m) then joint
                torques or forces.

        Raises:
            StateError: ``tau`` of the wrong shape or with a NaN, or ``M``
                not positive definite.
        """
        robot = self._robot
        tau = plain_vector(tau, robot.nv, field="tau", source=self._source)  # the kernels refuse a NaN
        try:
            if self._M is None:
                data = self._data if self._data.generation == self._stamp else self._pass()  # inline: the hot path
                model, rigid, q, zeta = robot.model, data.rigid, self._q, self._zeta
                mass, force = _crba(model, rigid, q), _rnea(model, rigid, q, zeta, robot.zero_v)
                flow = None if self._current is None else self._flow_arrays()
                buoyancy = self._buoyancy if self._buoyancy is not None else self._buoyancy_force()
                kernels = robot.kernels
                solve = kernels.still_water if flow is None else kernels.in_current
                if solve is None:
                    arguments = (
                        tau,
                        self._jacobians,
                        self._rates,
                        zeta,
                        robot.hydrodynamics.kernel,
                        flow,
                        mass,
                        force,
                        buoyancy,
                    )
                    solve = bind(forward, *arguments)
                    if flow is None:
                        kernels.still_water = solve
                    else:
                        kernels.in_current = solve
                status, zeta_dot = solve(
                    tau, self._jacobians, self._rates, zeta, robot.hydrodynamics.kernel, flow, mass, force, buoyancy
                )
                if status == STATE_OK:
                    self._M, self._n = mass, force
            else:
                status = STATE_OK if all_finite(tau) else -1
                zeta_dot = cholesky_solve(self._M, tau - self._n) if status == STATE_OK else None
        except np.linalg.LinAlgError as exc:
            raise StateError(
                f"is not positive definite at q = {np.round(self._q, 6).tolist()} ({exc})",
                source=self._source,
                field="M(q)",
            ) from None
        if status != STATE_OK:
            raise StateError("has a NaN or infinite entry", source=self._source, field="tau", value=tau)
        return zeta_dot

    # -- energy ------------------------------------------------------------------
    @property
    def kinetic_energy(self) -> float:
        """``T = 1/2 zeta^T M zeta`` (J): the bodies plus the fluid they entrain."""
        self._dynamics()
        return 0.5 * float(self._zeta @ self._M @ self._zeta)

    @property
    def damping_power(self) -> float:
        """``u_r^T D_b(u_r) u_r`` summed over the bodies (W): what the damping dissipates, with
        ``D_b = D_L + u_r,1 D_F + diag(d_Q |u_r|)`` (:func:`~uvms_pin.kernels.fluid.body_damping_matrix`).

        In still water this is ``zeta^T D(q, zeta) zeta``.
        """
        fluid = self._robot.hydrodynamics.kernel
        return float(sum(u @ body_damping_matrix(fluid, b, u) @ u for b, u in enumerate(self._twists()[1])))

    # -- bodies ----------------------------------------------------------------
    def _twists(self):
        """Each body's twist and relative twist in its ``h``, (m, 6) each."""
        parts = self._body_parts()
        return parts["twist"], parts["relative_twist"]

    def _body_parts(self, zeta_dot=None) -> dict:
        """The parts of :func:`~uvms_pin.kernels.fluid.body_wrenches` by name (m, 6) each, at ``zeta_dot``."""
        jacobians, rates = self._joint_blocks()
        zeta_dot = self._robot.zero_v if zeta_dot is None else zeta_dot
        fluid = self._robot.hydrodynamics.kernel
        parts = np.empty((len(BODY_PARTS), fluid.body_block.shape[0], 6))
        body_wrenches(jacobians, rates, self._zeta, zeta_dot, fluid, self._flow_arrays(), parts)
        return dict(zip(BODY_PARTS, parts))

    @property
    def body_positions(self) -> np.ndarray:
        """(m, 3) the origin of each hydrodynamic body's frame ``h`` in the earth frame (m, NED)."""
        robot = self._robot
        hydro, model, data = robot.hydrodynamics, robot.model, self._pass().rigid
        positions = [
            (pin.updateFramePlacement(model, data, frame) * body.placement).translation
            for body, frame in zip(hydro.bodies, hydro.frames)
        ]
        return _frozen(np.array(positions, dtype=float).reshape(-1, 3))

    @property
    def mass_rate_power(self) -> float:
        """``1/2 zeta^T (dM/dt) zeta`` (W): how the change of ``M`` along the motion changes the kinetic energy.

        Computed without ``dM/dt``: it equals ``zeta^T C(q, zeta) zeta`` for the
        still-water ``C`` (Property 2), that is Pinocchio's ``zeta . C_RB zeta``
        plus ``sum_k V_k^T M_A,k Jdot_k zeta`` (the Kirchhoff term does no work).
        With it, ``dV/dt = zeta . (tau - n) + mass_rate_power + dP/dt`` for
        ``V = 1/2 zeta^T M zeta + P`` along any motion, in a current or not.
        """
        robot = self._robot
        model, data, zero = robot.model, self._pass().rigid, robot.zero_v
        rigid = self._zeta @ (
            _rnea(model, data, self._q, self._zeta, zero) - _generalized_gravity(model, data, self._q)
        )
        jacobians, rates = self._jacobians, self._rates
        fluid = sum(
            float((J @ self._zeta) @ M_A @ (dJ @ self._zeta))
            for J, dJ, M_A in zip(jacobians, rates, robot.hydrodynamics.kernel.block_added_mass)
        )
        return float(rigid + fluid)

    @property
    def body_twists(self) -> np.ndarray:
        """(m, 6) each hydrodynamic body's twist in its frame ``h`` (m/s, rad/s), in the order of
        ``robot.hydrodynamics.bodies``."""
        return _frozen(self._twists()[0])

    def fluid_wrenches(self, zeta_dot) -> FluidWrenches:
        """The fluid's wrench on each body, part by part, at acceleration ``zeta_dot`` (nv,).

        ``zeta_dot`` is needed for the added-mass inertia: give
        ``terms.acceleration(tau)``. The generalized force of all of them,
        ``sum_b J_b^T total_b`` with ``J_b`` each body's frame Jacobian in
        ``h``, is the fluid's share of eq. (6) with its sign reversed.
        """
        robot = self._robot
        zeta_dot = vector(zeta_dot, robot.nv, field="zeta_dot", source=self._source)
        parts = self._body_parts(zeta_dot)
        return FluidWrenches(
            links=tuple(body.link for body in robot.hydrodynamics.bodies),
            buoyancy=self._buoyancy_wrenches(),
            **{name: _frozen(values) for name, values in parts.items()},
        )

    def _buoyancy_wrenches(self) -> np.ndarray:
        """(m, 6) ``rho V g`` upwards (earth ``-z``) at each centre of buoyancy, in each body's ``h``."""
        robot = self._robot
        hydro, model, data = robot.hydrodynamics, robot.model, self._pass().rigid
        wrenches = np.zeros((len(hydro.bodies), 6))
        for b, (body, frame) in enumerate(zip(hydro.bodies, hydro.frames)):
            rotation = pin.updateFramePlacement(model, data, frame).rotation @ body.placement.rotation
            force = rotation.T @ [0.0, 0.0, -hydro.fluid_density * body.volume * STANDARD_GRAVITY]
            wrenches[b] = np.r_[force, np.cross(hydro.kernel.body_buoyancy_centre[b], force)]
        return _frozen(wrenches)

    def base_wrench(self, zeta_dot) -> np.ndarray:
        """The wrench ``[F; M]`` (6,) the arm exerts on the vehicle at its base, at acceleration ``zeta_dot``.

        In the vehicle's body frame (FRD) about its origin (N, N m): the sum,
        over the joints that hang from the vehicle, of the force each one
        transmits, with the arm's inertia, weight, buoyancy and fluid loads
        in it. From Pinocchio's RNEA with the fluid's wrenches as external
        forces on each joint's body. Zero for a vehicle alone.
        """
        robot = self._robot
        model, data, hydro = robot.model, _fresh_data(robot), robot.hydrodynamics
        zeta_dot = vector(zeta_dot, robot.nv, field="zeta_dot", source=self._source)
        wrenches = self.fluid_wrenches(zeta_dot).total
        external = pin.StdVec_Force()
        for _ in range(model.njoints):
            external.append(pin.Force.Zero())
        for b, (k, X) in enumerate(zip(hydro.kernel.body_block, hydro.kernel.body_transform)):
            joint = hydro.joints[k]
            external[joint] = external[joint] + pin.Force(X.T @ wrenches[b])
        _rnea(model, data, self._q, self._zeta, zeta_dot, external)
        total = np.zeros(6)
        for joint in range(2, model.njoints):
            if model.parents[joint] == 1:
                total -= data.liMi[joint].act(data.f[joint]).vector
        return _frozen(total)

    # -- matrices (still water) ----------------------------------------------
    def _still_water(self, what: str):
        if self._current is not None:
            raise StateError(
                f"{what} is defined in still water only: in a current the fluid acts on the relative velocity, "
                "so n is not (C + D) zeta + g; read terms.n and terms.fluid_wrenches instead",
                source=self._source,
                field="current",
                value=self._current,
            )

    def coriolis_matrix(self) -> np.ndarray:
        """``C(q, zeta)`` (nv, nv): Pinocchio's rigid-body C plus the added mass's, joint by joint.

        ``C zeta`` is the velocity-dependent inertial force, and
        ``dM/dt - 2C`` is skew-symmetric (Property 2): per joint
        ``J^T (M_A Jdot + B(M_A J zeta) J)`` with ``B(h) w = w x* h``.
        """
        self._still_water("C(q, zeta)")
        robot = self._robot
        C = pin.computeCoriolisMatrix(robot.model, _fresh_data(robot), self._q, self._zeta).copy()
        jacobians, rates = self._joint_blocks()
        for J, dJ, M_A in zip(jacobians, rates, robot.hydrodynamics.kernel.block_added_mass):
            h = M_A @ J @ self._zeta
            B = np.column_stack([cross_star(e, h) for e in np.eye(6)])  # B(h) w = w x* h
            C += J.T @ (M_A @ dJ + B @ J)
        return _frozen(C)

    def damping_matrix(self) -> np.ndarray:
        """``D(q, zeta)`` (nv, nv): ``sum_b J_b^T D_b(u_b) J_b`` (Property 3, ``zeta^T D zeta >= 0`` where the
        body damping dissipates: :func:`~uvms_pin.kernels.fluid.body_damping_matrix`)."""
        self._still_water("D(q, zeta)")
        robot = self._robot
        fluid = robot.hydrodynamics.kernel
        jacobians = self._joint_blocks()[0]
        D = np.zeros((robot.nv, robot.nv))
        for b, k in enumerate(fluid.body_block):
            J_b = fluid.body_transform[b] @ jacobians[k]
            D += J_b.T @ body_damping_matrix(fluid, b, J_b @ self._zeta) @ J_b
        return _frozen(D)

    def __repr__(self) -> str:
        where = "still water" if self._current is None else repr(self._current)
        return f"Terms({self._robot.name}, t = {self._t:g} s, {where})"
