"""The region reaching controller of the paper, eq. (23) in its two-block form.

    tau = -J(eta, q)^T [ (dP_V/d eta)^T ; (dP_M/d p_e)^T ] - K_v zeta + g(eta, q)

(the printed eq. 23 drops the end-effector block: docs/paper_errata.md.)
``P_V`` is the potential of the vehicle's (secondary) regions, ``P_M`` that of
the end effector's (primary) regions, ``J`` the (12, nv) Jacobian of eq. (4),
``K_v`` a positive diagonal gain over the vehicle's body velocity and the
joint rates, and ``g`` the gravity and buoyancy compensation.

With exact compensation, ``V = 1/2 zeta^T M zeta + P_V + P_M`` (eq. 25) has
``dV/dt = -zeta^T (K_v + D) zeta <= 0`` (eq. 30). The loop comes to rest
where ``J^T [dP_V; dP_M] = 0``; that means both regions are reached only if
``J^T`` has full column rank there (erratum 4): :meth:`RegionController.rest_report`
says when it does not.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from .errors import GainError, RegionError, UnreachableRegionError
from .kernels import closed_loop, region_control
from .regions import Box, RegionSet
from .regions.objective import axis_indices, check_gain

__all__ = ["RegionController", "RestReport"]

#: Largest violation ``max(0, f)`` accepted when searching for a configuration
#: that reaches every region (objectives are O(1) m^2: 1e-8 is far below any
#: region size of interest).
_REACHABLE_TOLERANCE = 1e-8


class RestReport(dict):
    """Why the loop rests where it does (see :meth:`RegionController.rest_report`)."""


class RegionController:
    """Region reaching control of a UVMS (paper sec. III).

    Args:
        robot: the plant whose kinematics the controller measures.
        primary: the end effector's regions (a :class:`RegionSet` on
            ``"end_effector"``, or a list of regions).
        secondary: the vehicle's regions, including repulsive ones.
        damping: ``K_v``: ``(K_vV, K_vM)`` scalars for the vehicle's six body
            velocities and the joint rates (erratum 5), or an (nv,) diagonal.
        gravity_compensation: ``True`` for the plant's exact ``g(eta, q)``,
            ``False`` for none, or another :class:`~uvms_pin.robot.Robot` whose
            model is used instead (robustness studies).
        check_reachability: search for a configuration that satisfies every
            objective at once, and refuse regions that cannot be reached.

    Raises:
        GainError: a damping gain that is not positive, or of the wrong size.
        UnreachableRegionError: no configuration reaches every region.
    """

    def __init__(
        self,
        robot,
        primary,
        secondary,
        damping,
        *,
        gravity_compensation=True,
        check_reachability: bool = True,
    ):
        self.robot = robot
        self.primary = self._region_set(primary, "end_effector", "primary")
        self.secondary = self._region_set(secondary, "vehicle", "secondary")
        self.damping = self._damping(damping, robot.nv)
        if not (isinstance(gravity_compensation, bool) or hasattr(gravity_compensation, "_restoring_forces")):
            raise GainError("must be True, False or a Robot", source="RegionController", field="gravity_compensation", value=gravity_compensation)
        self.gravity_compensation = gravity_compensation
        self._attitude = self.primary.uses_attitude or self.secondary.uses_attitude
        self._zero_gradient = np.zeros(12)
        if check_reachability:
            self.check_reachability()

    @staticmethod
    def _region_set(regions, point: str, role: str) -> RegionSet:
        if not isinstance(regions, RegionSet):
            return RegionSet(regions, point)
        if regions.point != point:
            raise RegionError(f"must act on the {point.replace('_', ' ')}", source="RegionController", field=role, value=regions.point)
        return regions

    @staticmethod
    def _damping(damping, nv: int) -> np.ndarray:
        values = np.asarray(damping, dtype=float).reshape(-1)
        if values.size == 2:
            values = np.r_[np.full(6, values[0]), np.full(nv - 6, values[1])]
        if values.size != nv:
            raise GainError(f"must be (K_vV, K_vM) or {nv} values", source="RegionController", field="damping", value=np.asarray(damping).tolist())
        for i, value in enumerate(values.tolist()):
            check_gain(value, "RegionController", f"damping[{i}]")
        return values

    # -- the control law -----------------------------------------------------
    def _points(self, robot, q):
        """``eta``, ``p_e`` and ``J`` from the robot's current kinematic data."""
        return robot._task_space_from_data(q, self._attitude)

    def _compensation(self, robot, q) -> np.ndarray:
        """``g_c(q)``: the plant's restoring forces (from its kinematic pass), another model's, or zero."""
        if self.gravity_compensation is True:
            return robot._restoring_forces_after_kinematics(q)
        if self.gravity_compensation is False:
            return robot._zero_v
        return self.gravity_compensation._restoring_forces(q)

    def _control(self, robot, q) -> tuple:
        """What the compiled law needs after ``zeta``: J, eta, p_e, gains, compensation, regions."""
        eta, p_e, J = self._points(robot, q)
        return (
            J,
            eta,
            p_e,
            self.damping,
            self._compensation(robot, q),
            self.secondary.quadratic_arrays,
            self.primary.quadratic_arrays,
            self._function_gradient(eta, p_e),
        )

    def torque(self, robot, q, zeta) -> np.ndarray:
        """``tau`` of eq. (23) (nv,), after ``robot``'s kinematic pass at ``(q, zeta)``."""
        return region_control(zeta, *self._control(robot, q))

    def acceleration(self, robot, q, zeta) -> tuple[np.ndarray, np.ndarray]:
        """``(tau, zeta_dot)`` of the closed loop (eqs. 23 and 6) in one compiled call.

        The same as ``torque`` followed by the plant's forward dynamics; the
        simulation uses it after ``robot``'s kinematic pass at ``(q, zeta)``.
        """
        return robot._solve(closed_loop, "RegionController", q, zeta, self._control(robot, q))

    def _function_gradient(self, eta, p_e) -> np.ndarray:
        """Potential gradient (12,) of user-function objectives (zero without any)."""
        vehicle, tip = self.secondary.function_gradient(eta), self.primary.function_gradient(p_e)
        if vehicle is None and tip is None:
            return self._zero_gradient
        return np.r_[np.zeros(6) if vehicle is None else vehicle, np.zeros(6) if tip is None else tip]

    def __call__(self, q, zeta) -> np.ndarray:
        """``tau`` at a state, running the kinematic pass first."""
        q, zeta, _ = self.robot._state("RegionController", q, zeta)
        self.robot._kinematics(q, zeta)
        return self.torque(self.robot, q, zeta)

    # -- analysis ------------------------------------------------------------
    def lyapunov(self, robot, q, zeta) -> float:
        """``V = 1/2 zeta^T M zeta + P_V + P_M`` (eq. 25), J."""
        return robot.kinetic_energy(q, zeta) + self.secondary.potential(robot.eta(q)) + self.primary.potential(robot.end_effector(q))

    def lyapunov_rate(self, robot, q, zeta) -> float:
        """The predicted ``dV/dt = -zeta^T (K_v + D) zeta`` (eq. 30), W."""
        q, zeta, _ = robot._state("RegionController.lyapunov_rate", q, zeta)
        robot._kinematics(q, zeta)
        return float(-(zeta @ (self.damping * zeta)) - robot._damping_power_after_kinematics(zeta))

    def record(self, robot, q, zeta, eta, p_e) -> dict[str, float]:
        """What a run keeps at each sample: ``V`` (eq. 25), the predicted
        ``dV/dt`` (eq. 30), and each objective's ``f`` and potential.

        Called after ``robot``'s kinematic pass at ``(q, zeta)``.
        """
        P_V, _, f_V = self.secondary.evaluate(eta)
        P_M, _, f_M = self.primary.evaluate(p_e)
        kinetic = 0.5 * zeta @ robot._mass_matrix_after_kinematics(q) @ zeta
        dissipation = zeta @ (self.damping * zeta) + robot._damping_power_after_kinematics(zeta)
        values = {"V": kinetic + P_V + P_M, "dV/dt predicted": -dissipation}
        for objectives, f in ((self.secondary.objectives, f_V), (self.primary.objectives, f_M)):
            for objective, value in zip(objectives, f):
                values[f"f:{objective.name}"] = value
                values[f"P:{objective.name}"] = objective.potential_of(value)
        return values

    def entry_conditions(self) -> dict:
        """``"<point>:<region>"`` -> a function of ``(robot, q)`` that is <= 0 once the region is entered.

        For a goal region that is ``max_j f_j`` (all objectives met); for a
        repulsive one, ``-max_j f_j``: entering means entering the keep-out shape.
        """
        conditions = {}
        for region_set, point in ((self.secondary, "eta"), (self.primary, "p_e")):
            x_of = _point_function(point)
            for region in region_set.regions:
                sign = -1.0 if region.repulsive else 1.0
                conditions[f"{region_set.point}:{region.name}"] = (
                    lambda robot, q, region=region, x_of=x_of, sign=sign: sign * float(region.values(x_of(robot, q)).max())
                )
        return conditions

    def rest_report(self, q) -> RestReport:
        """At a rest configuration ``q``: are the regions reached, and if not, why.

        Returns:
            ``{"vehicle_inside", "end_effector_inside", "gradient_norm",
            "residual_norm", "stalled"}``: ``stalled`` is True when the pulls of
            the potentials cancel through ``J^T`` while a potential is still
            nonzero (erratum 4).
        """
        robot = self.robot
        eta, p_e, J = robot.eta(q), robot.end_effector(q), robot.jacobian(q)
        gradient = np.r_[self.secondary.gradient(eta), self.primary.gradient(p_e)]
        residual = J.T @ gradient
        return RestReport(
            vehicle_inside=self.secondary.contains(eta),
            end_effector_inside=self.primary.contains(p_e),
            gradient_norm=float(np.linalg.norm(gradient)),
            residual_norm=float(np.linalg.norm(residual)),
            stalled=bool(np.linalg.norm(gradient) > 1e-9 and np.linalg.norm(residual) < 1e-6 * np.linalg.norm(gradient)),
        )

    # -- reachability --------------------------------------------------------
    def check_reachability(self, starts: int = 4, seed: int = 0) -> np.ndarray:
        """A configuration (nq,) inside every region, or UnreachableRegionError.

        Minimizes the violations ``max(0, f_j)`` of all objectives over the
        configuration manifold (scipy ``least_squares``, analytic Jacobian
        through eq. 4), from the region centres with a few seeded random arms.
        """
        robot = self.robot
        rng = np.random.default_rng(seed)
        q_centre = robot.configuration(self._centre_pose())
        best = None
        for k in range(starts):
            joints = np.zeros(robot.n_joints) if k == 0 else rng.uniform(-np.pi, np.pi, robot.n_joints)
            q0 = robot.configuration(robot.eta(q_centre), joints)
            result = least_squares(self._violations, np.zeros(robot.nv), jac=self._violation_jacobian, args=(q0,), xtol=1e-12, ftol=1e-14, gtol=1e-14)
            if best is None or result.cost < best[0].cost:
                best = (result, q0)
            if np.abs(result.fun).max() <= _REACHABLE_TOLERANCE:
                return pin.integrate(robot.model, q0, result.x)
        result, q0 = best
        q = pin.integrate(robot.model, q0, result.x)
        raise UnreachableRegionError(
            f"no configuration puts the vehicle in {[r.name for r in self.secondary.regions]} and the end effector in "
            f"{[r.name for r in self.primary.regions]} (smallest violation {np.abs(result.fun).max():.3g} with eta = "
            f"{np.round(robot.eta(q), 3).tolist()}, p_e = {np.round(robot.end_effector(q), 3).tolist()})",
            source="RegionController",
            field="regions",
            value=[r.name for r in self.secondary.regions + self.primary.regions],
        )

    def _centre_pose(self) -> np.ndarray:
        eta = np.zeros(6)
        for region in reversed(self.secondary.regions):
            centre = getattr(region, "center", None)
            if centre is not None and not region.repulsive:
                eta[list(region.indices)] = centre
        return eta

    def _violations(self, delta, q0):
        q = pin.integrate(self.robot.model, q0, delta)
        return np.maximum(0.0, np.r_[self.secondary.values(self.robot.eta(q)), self.primary.values(self.robot.end_effector(q))])

    def _violation_jacobian(self, delta, q0):
        robot = self.robot
        q = pin.integrate(robot.model, q0, delta)
        eta, p_e = robot.eta(q), robot.end_effector(q)
        # d f / d delta = (df/dx) J(q) dq/ddelta, on eta's rows or p_e's rows of J
        J = robot.jacobian(q) @ pin.dIntegrate(robot.model, q0, delta, pin.ARG1)
        rows = [o.gradient(eta) @ J[:6] for o in self.secondary.objectives]
        rows += [o.gradient(p_e) @ J[6:] for o in self.primary.objectives]
        values = np.r_[self.secondary.values(eta), self.primary.values(p_e)]
        return np.array(rows).reshape(-1, robot.nv) * (values > 0)[:, None]

    # -- setpoint control as the limit of small regions ----------------------
    @classmethod
    def setpoint(cls, robot, eta_desired, p_e_desired, axes: Sequence[str], gains, damping, **options) -> RegionController:
        """The same law with its regions shrunk to points (paper, Remark).

        Zero-width boxes on ``axes`` around the desired vehicle and
        end-effector positions; ``gains = (K_pV, K_pM)``.
        """
        indices = list(axis_indices(axes, "setpoint"))
        vehicle = Box(np.asarray(eta_desired, float)[indices], np.zeros(len(indices)), axes, gains[0], "vehicle setpoint")
        tip = Box(np.asarray(p_e_desired, float)[indices], np.zeros(len(indices)), axes, gains[1], "end-effector setpoint")
        return cls(robot, [tip], [vehicle], damping, **options)


def _point_function(point: str):
    return (lambda robot, q: robot.eta(q)) if point == "eta" else (lambda robot, q: robot.end_effector(q))

