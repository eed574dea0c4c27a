"""The region reaching controller of the paper, eq. (23) in its two-block form::

    tau = -J(eta, q)^T [ (dP_V/d eta)^T ; (dP_M/d p_e)^T ] - K_v zeta + g(eta, q)

(the printed eq. 23 drops the end-effector block: docs/paper_errata.md.)
``P_V`` is the potential of the vehicle's regions, ``P_M`` that of the end
effector's regions, ``J`` the (12, nv) Jacobian of eq. (4), ``K_v`` a
positive diagonal gain over the vehicle's body velocity and the joint rates,
and ``g`` the gravity and buoyancy compensation.

With exact compensation, ``V = 1/2 zeta^T M zeta + P_V + P_M`` (eq. 25) has
``dV/dt = -zeta^T (K_v + D) zeta <= 0`` (eq. 30). The loop comes to rest
where ``J^T [dP_V; dP_M] = 0``; that means both regions are reached only if
``J^T`` has full column rank there (erratum 4): :meth:`RegionController.rest_report`
says when it does not.

**Region integral action** (beyond the paper; docs/currents.md says what it
guarantees): a state ``z`` (12,) in task coordinates, with

    z_dot = Gamma [dP_V/d eta; dP_M/d p_e],   |z_i| <= z_max (projection)

and ``J^T z`` added to the pull of the potentials. It grows only outside the
regions, where the gradient is nonzero, and cancels a steady disturbance
(a current's drag, a buoyancy error) that would hold the point outside.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from ..errors import GainError, RegionError, StateError, UnreachableRegionError
from ..kernels import all_finite, bind, region_control
from ..regions import Box, RegionSet
from ..regions.objective import axis_indices, check_gain
from ..result import RegionRecord
from ..robot import Robot
from ..terms import Terms
from ..validation import boolean, integer, plain_vector, vector
from .base import Controller
from .joint_box import DEFAULT_GAIN, DEFAULT_MARGIN, JointBox

__all__ = ["RegionController", "RestReport", "is_stall"]

#: Largest violation ``max(0, f)`` accepted when searching for a configuration
#: that reaches every region (objectives are O(1) m^2: 1e-8 is far below any
#: region size of interest).
_REACHABLE_TOLERANCE = 1e-8
#: A rest point is a stall (erratum 4) when the potentials still pull (a gradient
#: above this, in N) but their pull through J^T cancels to below this fraction of it.
_STALL_GRADIENT, _STALL_RATIO = 1e-9, 1e-6


class RestReport(dict):
    """Why the loop rests where it does (see :meth:`RegionController.rest_report`)."""


class RegionController(Controller):
    """Region reaching control of a UVMS (paper sec. III).

    Args:
        robot: the plant whose kinematics the controller measures.
        vehicle: the vehicle's regions (the paper's secondary ones, on
            ``eta``), including repulsive ones: a :class:`RegionSet` on
            ``"vehicle"`` or a list of regions.
        end_effector: the end effector's regions (the paper's primary ones,
            on ``p_e``): a :class:`RegionSet` on ``"end_effector"`` or a list.
        damping: ``K_v``: ``(K_vV, K_vM)`` scalars for the vehicle's six body
            velocities and the joint rates (erratum 5), or an (nv,) diagonal.
        gravity_compensation: ``True`` for the plant's exact ``g(eta, q)``,
            ``False`` for none, or another :class:`~uvms_pin.robot.Robot` whose
            model is used instead (robustness studies).
        check_reachability: search for a configuration that satisfies every
            objective at once, and refuse regions that cannot be reached.
        integral_gain: ``Gamma`` (1/s) of region integral action: a scalar
            or 12 values (``eta``'s components, then ``p_e``'s); None for none.
        integral_limit: the anti-windup bound ``z_max`` on each component of
            ``z`` (N, or N m on attitude components); required with a gain.
        joint_limits: True to keep the joints inside their limits (the URDF's
            ``<limit>``) by a joint-space box region, ``P_J``
            (:class:`~uvms_pin.controller.joint_box.JointBox`): its gradient
            acts on the joint rows of ``tau``, and ``V`` gains ``P_J``.
        joint_margin: how far inside each limit the box lies (rad or m).
        joint_gain: ``k`` of each of the box's bands.
        joint_potential: the bands' shape: ``"paper"`` (the default, zero
            stiffness at the boundary, so no kink for the integrator) or
            ``"distance"`` (stiffness ``k`` at the boundary, N m/rad).

    Raises:
        GainError: a damping or integral gain that is not positive (booleans are not gains), or of the wrong size.
        UnreachableRegionError: no configuration reaches every region (no regions at all are reached anywhere).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        vehicle,
        end_effector,
        damping,
        gravity_compensation=True,
        check_reachability: bool = True,
        integral_gain=None,
        integral_limit=None,
        joint_limits: bool = False,
        joint_margin: float = DEFAULT_MARGIN,
        joint_gain: float = DEFAULT_GAIN,
        joint_potential: str = "paper",
    ):
        if not isinstance(robot, Robot):
            raise GainError(
                "must be a uvms_pin Robot", source="RegionController", field="robot", value=type(robot).__name__
            )
        self.robot = robot
        self.vehicle_regions = self._region_set(vehicle, "vehicle")
        self.end_effector_regions = self._region_set(end_effector, "end_effector")
        self.damping = self._damping(damping, robot.nv)
        if not isinstance(gravity_compensation, (bool, Robot)):
            raise GainError(
                "must be True, False or a Robot",
                source="RegionController",
                field="gravity_compensation",
                value=gravity_compensation,
            )
        if isinstance(gravity_compensation, Robot) and gravity_compensation.nv != robot.nv:
            raise GainError(
                f"has nv = {gravity_compensation.nv}, the plant {robot.nv}",
                source="RegionController",
                field="gravity_compensation",
                value=gravity_compensation.name,
            )
        self.gravity_compensation = gravity_compensation
        self._attitude = self.vehicle_regions.uses_attitude or self.end_effector_regions.uses_attitude
        self._zero_gradient = np.zeros(12)
        self._no_force = np.zeros(robot.nv)
        self._has_functions = bool(
            self.vehicle_regions.function_objectives or self.end_effector_regions.function_objectives
        )
        self._stacks = (self.vehicle_regions.quadratic_stack, self.end_effector_regions.quadratic_stack)
        self._law = None
        self.integral_gain, self.integral_limit = self._integral(integral_gain, integral_limit)
        #: the joint-space box of the joints' limits (None: joint_limits off)
        self.joint_box = (
            JointBox(robot, margin=joint_margin, gain=joint_gain, potential=joint_potential)
            if boolean(joint_limits, field="joint_limits", source="RegionController", error=GainError)
            else None
        )
        if boolean(check_reachability, field="check_reachability", source="RegionController", error=GainError):
            self.check_reachability()

    @property
    def region_sets(self) -> tuple[RegionSet, RegionSet]:
        """The vehicle's and the end effector's region sets."""
        return self.vehicle_regions, self.end_effector_regions

    @staticmethod
    def _region_set(regions, point: str) -> RegionSet:
        if not isinstance(regions, RegionSet):
            if regions is None or isinstance(regions, (str, bytes, dict)) or not isinstance(regions, Sequence):
                raise RegionError(
                    "must be a list of regions or a RegionSet", source="RegionController", field=point, value=regions
                )
            return RegionSet(regions, point)
        if regions.point != point:
            raise RegionError(
                f"must act on the {point.replace('_', ' ')}",
                source="RegionController",
                field=point,
                value=regions.point,
            )
        return regions

    @staticmethod
    def _damping(damping, nv: int) -> np.ndarray:
        _refuse_booleans(damping, "damping")
        try:
            values = np.asarray(damping, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise GainError(
                f"must be (K_vV, K_vM) or {nv} numbers", source="RegionController", field="damping", value=damping
            ) from None
        if values.size == 2:
            values = np.r_[np.full(6, values[0]), np.full(nv - 6, values[1])]
        if values.size != nv:
            raise GainError(
                f"must be (K_vV, K_vM) or {nv} values",
                source="RegionController",
                field="damping",
                value=np.asarray(damping).tolist(),
            )
        for i, value in enumerate(values.tolist()):
            check_gain(value, "RegionController", f"damping[{i}]")
        return values

    @staticmethod
    def _integral(gain, limit):
        if gain is None:
            if limit is not None:
                raise GainError(
                    "needs integral_gain too", source="RegionController", field="integral_limit", value=limit
                )
            return None, None
        _refuse_booleans(gain, "integral_gain")
        try:
            values = np.asarray(gain, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            values = np.zeros(0)
        if values.size == 1:
            values = np.full(12, values[0])
        if values.size != 12:
            raise GainError(
                "must be a positive scalar or 12 positive values (eta's, then p_e's)",
                source="RegionController",
                field="integral_gain",
                value=gain,
            )
        for i, value in enumerate(values.tolist()):
            check_gain(value, "RegionController", f"integral_gain[{i}]")
        if limit is None:
            raise GainError(
                "is required with integral action: the anti-windup bound on z (N, N m)",
                source="RegionController",
                field="integral_limit",
                value=None,
            )
        return values, check_gain(limit, "RegionController", "integral_limit")

    # -- the region integral's state -----------------------------------------
    @property
    def state_size(self) -> int:
        """12 with integral action (``z``, in task coordinates), 0 without."""
        return 0 if self.integral_gain is None else 12

    def initial_state(self) -> np.ndarray:
        """``z`` at the start (12,): zeros; empty without integral action."""
        return np.zeros(0 if self.integral_gain is None else 12)

    def state_rate(self, terms: Terms, state) -> np.ndarray:
        """``z_dot = Gamma grad P``, zero for a component at its bound that would grow past it (projection).

        Raises:
            StateError: a controller without integral action (it has no state).
        """
        if self.integral_gain is None:
            raise StateError(
                "has no state to integrate: this controller has no integral action (integral_gain is None)",
                source="RegionController",
                field="state_rate",
                value=None,
            )
        gradient = np.r_[self.vehicle_regions.gradient(terms.eta), self.end_effector_regions.gradient(terms.p_e)]
        rate = self.integral_gain * gradient
        winding_up = (np.abs(state) >= self.integral_limit) & (rate * state > 0)
        rate[winding_up] = 0.0
        return rate

    # -- the control law -----------------------------------------------------
    def _compensation(self, terms: Terms) -> np.ndarray:
        """``g_c``: the plant's restoring forces, another model's, or zero."""
        if self.gravity_compensation is True:
            return terms.g
        if self.gravity_compensation is False:
            return self._no_force
        return self.gravity_compensation.restoring_forces(terms.q)

    def torque(self, terms: Terms, state=None) -> np.ndarray:
        """``tau`` of eq. (23) (nv,) at one evaluation of the model.

        Args:
            terms: the evaluation.
            state: the integral ``z`` (12,) with integral action (zeros if omitted).

        Raises:
            StateError: ``terms`` is not an evaluation, or ``state`` is not 12 finite numbers.
        """
        _evaluation(terms, "RegionController.torque")
        eta, p_e, J = terms.positions_and_jacobian(self._attitude)
        extra = self._function_gradient(eta, p_e) if self._has_functions else self._zero_gradient
        if self.integral_gain is not None:
            if state is not None:
                state = plain_vector(state, 12, field="state", source="RegionController.torque")
                if not all_finite(state):  # a NaN would pass into the law and be blamed on tau
                    raise StateError("has a NaN or infinite entry", source="RegionController.torque", field="state")
                extra = extra + np.clip(state, -self.integral_limit, self.integral_limit)
        elif state is not None and np.size(state):
            _no_state(state, "RegionController.torque")
        compensation = terms.g if self.gravity_compensation is True else self._compensation(terms)
        law, (vehicle, end_effector) = self._law, self._stacks
        if law is None:  # the argument types are fixed by the robot and these options
            law = self._law = bind(
                region_control, terms.zeta, J, eta, p_e, self.damping, compensation, vehicle, end_effector, extra
            )
        tau = law(terms.zeta, J, eta, p_e, self.damping, compensation, vehicle, end_effector, extra)
        if self.joint_box is not None:
            tau -= self.joint_box.force(terms.q, terms.robot.nv)
        return tau

    def _joint_potential(self, terms: Terms) -> tuple[float, np.ndarray]:
        """``P_J`` (J) and its gradient on the joint rows of an (nv,) force; zeros without joint limits."""
        if self.joint_box is None:
            return 0.0, self._no_force
        return self.joint_box.evaluate(terms.q)[0], self.joint_box.force(terms.q, terms.robot.nv)

    def _function_gradient(self, eta, p_e) -> np.ndarray:
        """Potential gradient (12,) of the user-function objectives."""
        vehicle, end_effector = (
            self.vehicle_regions.function_gradient(eta),
            self.end_effector_regions.function_gradient(p_e),
        )
        return np.r_[np.zeros(6) if vehicle is None else vehicle, np.zeros(6) if end_effector is None else end_effector]

    def __call__(self, q, zeta) -> np.ndarray:
        """``tau`` at a state (evaluates the model first)."""
        return self.torque(self.robot.evaluate(q, zeta))

    # -- analysis ------------------------------------------------------------
    def potential(self, terms: Terms) -> float:
        """``P_V + P_M`` (J) at an evaluation, ``+ P_J`` with joint limits."""
        _evaluation(terms, "RegionController.potential")
        return (
            self.vehicle_regions.potential(terms.eta)
            + self.end_effector_regions.potential(terms.p_e)
            + self._joint_potential(terms)[0]
        )

    def lyapunov(self, terms: Terms) -> float:
        """``V = 1/2 zeta^T M zeta + P_V + P_M`` (eq. 25), ``+ P_J`` with joint limits, J."""
        _evaluation(terms, "RegionController.lyapunov")
        return terms.kinetic_energy + self.potential(terms)

    def lyapunov_rate(self, terms: Terms) -> float:
        """The predicted ``dV/dt = -zeta^T (K_v + D) zeta`` (eq. 30), W."""
        _evaluation(terms, "RegionController.lyapunov_rate")
        return float(-(terms.zeta @ (self.damping * terms.zeta)) - terms.damping_power)

    def record(self, terms: Terms, state=None, tau=None) -> dict[str, float]:
        """What a run keeps at each sample.

        * ``V`` (eq. 25, with the regions' own potential shapes) and
          ``dV/dt predicted``: the power balance
          ``zeta . (tau - n) + 1/2 zeta^T (dM/dt) zeta + dP/dt`` with the
          force ``tau`` the plant received, which is eq. (30) in still water
          without integral action and stays exact in a current, under
          saturation or with integral action, where V may rise;
        * ``|grad P|`` and ``|J^T grad P|`` (erratum 4), the joint box's
          gradient among them (it acts on the joints directly);
        * each objective's ``f`` and potential, with joint limits
          ``P:joint limits`` (``P_J``, also in ``V``), and with integral
          action each component ``z:<i>`` of the integral.

        Args:
            terms: the evaluation at the sample.
            state: the integral ``z`` (12,) with integral action.
            tau: the generalized force (nv,) (N, N m) the plant received
                (:func:`~uvms_pin.simulate` gives it); this law's own
                :meth:`torque` if omitted.
        """
        _evaluation(terms, "RegionController.record")
        P_V, gradient_V, f_V, parts_V = self.vehicle_regions.evaluate(terms.eta)
        P_M, gradient_M, f_M, parts_M = self.end_effector_regions.evaluate(terms.p_e)
        gradient = np.concatenate((gradient_V, gradient_M))
        tau = (
            self.torque(terms, state)
            if tau is None
            else plain_vector(tau, terms.robot.nv, field="tau", source="RegionController.record")
        )
        P_J, joint_force = self._joint_potential(terms)
        values = {
            "V": terms.kinetic_energy + P_V + P_M + P_J,
            "dV/dt predicted": float(
                terms.zeta @ (tau - terms.n)
                + terms.mass_rate_power
                + gradient @ (terms.J @ terms.zeta)
                + joint_force @ terms.zeta
            ),
            "|grad P|": float(np.hypot(np.linalg.norm(gradient), np.linalg.norm(joint_force))),
            "|J^T grad P|": float(np.linalg.norm(terms.J.T @ gradient + joint_force)),
        }
        if self.joint_box is not None:
            values["P:joint limits"] = P_J
        for region_set, f, parts in ((self.vehicle_regions, f_V, parts_V), (self.end_effector_regions, f_M, parts_M)):
            for objective, value, potential in zip(region_set.objectives, f, parts):
                values[f"f:{objective.name}"] = value
                values[f"P:{objective.name}"] = potential
        if state is not None and self.integral_gain is not None:
            values.update({f"z:{i}": float(z) for i, z in enumerate(state)})
        return values

    def region_records(self, eta, p_e) -> list[RegionRecord]:
        """Every region, with its distance along the sampled poses ``eta`` and ``p_e`` (N, 6)."""
        return [
            RegionRecord.of(region_set, region, eta if region_set.point == "vehicle" else p_e)
            for region_set in self.region_sets
            for region in region_set.regions
        ]

    def check_start(self, terms: Terms, state) -> None:
        """Refuse a plant this controller was not built for, and name the region gain whose potential
        gradient overflows at the start, if one does.

        Raises:
            StateError: the plant's joints are not this controller's robot's (a perturbed copy's are).
            GainError: an objective's ``k max(0, f) df/dx`` is not finite at the start.
        """
        plant, own = terms.robot, self.robot
        if plant is not own and list(plant.model.names) != list(own.model.names):
            raise StateError(
                f"was built for {own.name!r} (nv = {own.nv}, joints {list(own.model.names)[1:]}), not for the plant "
                f"{plant.name!r} (nv = {plant.nv}, joints {list(plant.model.names)[1:]})",
                source="simulate",
                field="controller",
                value=type(self).__name__,
            )
        for region_set in self.region_sets:
            x = terms.eta if region_set.point == "vehicle" else terms.p_e
            for objective in region_set.objectives:
                with np.errstate(all="ignore"):
                    finite = np.all(np.isfinite(objective.potential_gradient(x)))
                if not finite:
                    raise GainError(
                        f"makes the potential gradient of {objective.name!r} overflow at the start "
                        f"(f = {objective.value(x):.3g}): the force would not be finite",
                        source="simulate",
                        field=f"{region_set.point}:{objective.name} gain",
                        value=objective.gain,
                    ) from None

    def entry_conditions(self) -> dict[str, Callable[[Terms], float]]:
        """``"<point>:<region>"`` -> a function of the evaluation, <= 0 once the region is entered.

        For a goal region that is ``max_j f_j`` (all objectives met); for a
        repulsive one, ``-max_j f_j``: entering means entering the keep-out shape.
        """
        conditions = {}
        for region_set in self.region_sets:
            for region in region_set.regions:
                conditions[f"{region_set.point}:{region.name}"] = _entry_condition(region, region_set.point)
        return conditions

    def rest_report(self, terms: Terms) -> RestReport:
        """At a rest configuration: are the regions reached, and if not, why.

        Returns:
            ``{"vehicle_inside", "end_effector_inside", "gradient_norm",
            "residual_norm", "stalled"}``: ``stalled`` is True when the pulls of
            the potentials cancel through ``J^T`` while a potential is still
            nonzero (erratum 4).

        Raises:
            StateError: ``terms`` is not an evaluation of the model.
        """
        _evaluation(terms, "RegionController.rest_report")
        gradient = np.r_[self.vehicle_regions.gradient(terms.eta), self.end_effector_regions.gradient(terms.p_e)]
        joint_force = self._joint_potential(terms)[1]
        norm = float(np.hypot(np.linalg.norm(gradient), np.linalg.norm(joint_force)))
        residual = float(np.linalg.norm(terms.J.T @ gradient + joint_force))
        return RestReport(
            vehicle_inside=self.vehicle_regions.contains(terms.eta),
            end_effector_inside=self.end_effector_regions.contains(terms.p_e),
            gradient_norm=norm,
            residual_norm=residual,
            stalled=is_stall(norm, residual),
        )

    # -- reachability --------------------------------------------------------
    def check_reachability(self, starts: int = 4, seed: int = 0) -> np.ndarray:
        """A configuration (nq,) inside every region, or UnreachableRegionError.

        Minimizes the violations ``max(0, f_j)`` of all objectives over the
        configuration manifold (scipy ``least_squares``, analytic Jacobian
        through eq. 4), from the region centres with a few seeded random arms.
        """
        robot = self.robot
        starts = integer(
            starts, field="starts", source="RegionController.check_reachability", error=GainError, minimum=1
        )
        rng = np.random.default_rng(
            integer(seed, field="seed", source="RegionController.check_reachability", error=GainError, minimum=0)
        )
        if not (self.vehicle_regions.objectives or self.end_effector_regions.objectives or self.joint_box):
            return robot.neutral_configuration  # no region: every configuration reaches them all
        eta_centre = self._centre_pose()
        best = None
        for k in range(starts):
            joints = np.zeros(robot.n_joints) if k == 0 else rng.uniform(-np.pi, np.pi, robot.n_joints)
            q0 = robot.configuration(eta_centre, joints)
            result = least_squares(
                self._violations,
                np.zeros(robot.nv),
                jac=self._violation_jacobian,
                args=(q0,),
                xtol=1e-12,
                ftol=1e-14,
                gtol=1e-14,
            )
            if best is None or result.cost < best[0].cost:
                best = (result, q0)
            if np.abs(result.fun).max() <= _REACHABLE_TOLERANCE:
                return pin.integrate(robot.model, q0, result.x)
        result, q0 = best
        terms = robot.evaluate(pin.integrate(robot.model, q0, result.x))
        raise UnreachableRegionError(
            f"no configuration puts the vehicle in {[r.name for r in self.vehicle_regions.regions]} and the end "
            "effector in "
            f"{[r.name for r in self.end_effector_regions.regions]} (smallest violation "
            f"{np.abs(result.fun).max():.3g} with eta = "
            f"{np.round(terms.eta, 3).tolist()}, p_e = {np.round(terms.p_e, 3).tolist()})",
            source="RegionController",
            field="regions",
            value=[r.name for r in self.vehicle_regions.regions + self.end_effector_regions.regions],
        )

    def _centre_pose(self) -> np.ndarray:
        eta = np.zeros(6)
        for region in reversed(self.vehicle_regions.regions):
            centre = getattr(region, "center", None)
            if centre is not None and not region.repulsive:
                eta[list(region.indices)] = centre
        return eta

    def _violations(self, delta, q0):
        """``max(0, f_j)`` of every objective, then (with joint limits) each joint's excess outside its box."""
        q = pin.integrate(self.robot.model, q0, delta)
        terms = self.robot.evaluate(q)
        regions = np.maximum(
            0.0, np.r_[self.vehicle_regions.values(terms.eta), self.end_effector_regions.values(terms.p_e)]
        )
        return regions if self.joint_box is None else np.r_[regions, self.joint_box.excess(q)]

    def _violation_jacobian(self, delta, q0):
        robot = self.robot
        terms = robot.evaluate(pin.integrate(robot.model, q0, delta))
        eta, p_e = terms.eta, terms.p_e
        # d f / d delta = (df/dx) J(q) dq/ddelta, on eta's rows or p_e's rows of J
        J = terms.J @ pin.dIntegrate(robot.model, q0, delta, pin.ARG1)
        rows = [o.gradient(eta) @ J[:6] for o in self.vehicle_regions.objectives]
        rows += [o.gradient(p_e) @ J[6:] for o in self.end_effector_regions.objectives]
        values = np.r_[self.vehicle_regions.values(eta), self.end_effector_regions.values(p_e)]
        jacobian = np.array(rows).reshape(-1, robot.nv) * (values > 0)[:, None]
        if self.joint_box is None:
            return jacobian
        # a revolute or prismatic joint's q_i moves one for one with its tangent coordinate
        box, q = self.joint_box, terms.q
        joints = np.zeros((len(box), robot.nv))
        joints[np.arange(len(box)), box.v_index] = np.sign(q[box.q_index] - box.center) * (box.excess(q) > 0)
        return np.vstack((jacobian, joints))

    # -- setpoint control as the limit of small regions ----------------------
    @classmethod
    def setpoint(
        cls, robot, *, vehicle, end_effector, axes: Sequence[str], gains, damping, **options
    ) -> RegionController:
        """The same law with its regions shrunk to points (paper, Remark).

        Args:
            vehicle, end_effector: the desired ``eta`` and ``p_e`` (6,).
            axes: the components to hold, e.g. ``("x", "z")``.
            gains: ``(K_pV, K_pM)``.
            damping: as for the constructor.
        """
        where = "RegionController.setpoint"
        indices = list(axis_indices(axes, where))
        eta_goal = vector(vehicle, 6, field="vehicle", source=where, error=RegionError)[indices]
        p_e_goal = vector(end_effector, 6, field="end_effector", source=where, error=RegionError)[indices]
        gains = vector(gains, 2, field="gains", source=where, error=GainError)
        vehicle_box = Box(eta_goal, np.zeros(len(indices)), axes, gains[0], "vehicle setpoint")
        end_effector_box = Box(p_e_goal, np.zeros(len(indices)), axes, gains[1], "end-effector setpoint")
        return cls(robot, vehicle=[vehicle_box], end_effector=[end_effector_box], damping=damping, **options)


def is_stall(gradient_norm: float, residual_norm: float) -> bool:
    """True when the potentials pull but their pulls cancel through ``J^T`` (erratum 4)."""
    return gradient_norm > _STALL_GRADIENT and residual_norm < _STALL_RATIO * gradient_norm


def _entry_condition(region, point: str) -> Callable[[Terms], float]:
    """``max_j f_j`` of a goal region at the evaluation's ``eta`` or ``p_e`` (``point``); minus that for a
    repulsive one."""
    sign, source = (-1.0 if region.repulsive else 1.0), f"entry condition {point}:{region.name}"

    def condition(terms) -> float:
        _evaluation(terms, source)
        return sign * float(region.values(terms.eta if point == "vehicle" else terms.p_e).max())

    return condition


def _evaluation(terms, source: str) -> None:
    """Refuse an argument that is not an evaluation of the model (:class:`~uvms_pin.terms.Terms`)."""
    if not isinstance(terms, Terms):
        raise StateError(
            "must be an evaluation of the model (robot.evaluate(q, zeta))",
            source=source,
            field="terms",
            value=type(terms).__name__,
        )


def _no_state(state, source: str) -> None:
    """A controller without integral action takes no state but its empty :meth:`~RegionController.initial_state`."""
    if isinstance(state, (str, bytes, dict)) or np.size(state):
        raise StateError(
            "is given, but this controller has no integral action (integral_gain is None): it has no state",
            source=source,
            field="state",
            value=state,
        )


def _refuse_booleans(values, field: str) -> None:
    """A gain given as booleans (``True`` is not 1.0 here: validation's rule)."""
    try:
        entries = np.asarray(values, dtype=object).reshape(-1)
    except ValueError:  # ragged: the conversion to numbers refuses it by its own message
        return
    if any(isinstance(value, (bool, np.bool_)) for value in entries):
        raise GainError("must be numbers, not booleans", source="RegionController", field=field, value=values)
