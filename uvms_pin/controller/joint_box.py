"""A region in joint space: the box of the joints' limits, as a potential of the regions' family.

For each joint ``i`` with limits ``[l_i, u_i]`` (:func:`uvms_pin.limits.joint_limits`,
the description's ``<limit>``), a band objective on its position ``q_i``
(rad or m), the box shrunk by a margin ``m``::

    s_i = q_i - c_i,   c_i = (l_i + u_i) / 2,   h_i = (u_i - l_i) / 2 - m
    f_i(q) = s_i^2 - h_i^2 <= 0

which is the per-axis box of the paper's eq. (11) on a joint instead of a
component of ``eta``. Its potential has one of the regions' two shapes
(:mod:`uvms_pin.kernels.potentials`): ``"paper"``, ``P_i = k/2 max(0, f_i)^2``
(eqs. 15-16), or ``"distance"``, ``P_i = k/2 e_i^2`` with
``e_i = max(0, |s_i| - h_i)``. ``P_J = sum_i P_i`` is zero inside the box and
C^1 with a Lipschitz gradient. A one-sided limit (the other bound infinite)
is a half-line: ``e_i`` outside its one bound, in both shapes.

Its gradient acts on the joints directly: the controller adds
``-dP_J/dq_i`` to row ``idx_v(i)`` of ``tau``. With ``q_i_dot = zeta_i`` for a
revolute or prismatic joint, ``dP_J/dt = (dP_J/dq) . zeta_joints``, which that
term cancels in ``zeta^T tau``: ``V = T + P_V + P_M + P_J`` keeps
``dV/dt = -zeta^T (K_v + D) zeta <= 0`` (docs/paper_runs.md, "Joint limits").

Joint angles are not wrapped: a revolute joint with limits has no other
branch (a continuous joint has none and no band). Nothing here knows a
region set; the quadratic kernel of the regions acts on 6-vectors with
wrapped Euler angles, so these few bands are evaluated in numpy.
"""

from __future__ import annotations

import numpy as np

from ..errors import GainError
from ..limits import joint_limits
from ..regions.objective import SHAPES, check_gain
from ..validation import choice, number

__all__ = ["DEFAULT_GAIN", "DEFAULT_MARGIN", "JointBox"]

#: The box's margin inside the limits by default (rad or m): 0.1 rad is 6 degrees, a few
#: per cent of a typical joint's range, enough for the potential's overshoot at its stiffness.
DEFAULT_MARGIN = 0.1
#: ``k`` of each band by default, for the ``"paper"`` shape (J/rad^4): near the boundary ``P_i`` is
#: about ``2 k h_i^2 e_i^2``, a spring of ``4 k h_i^2``, 900 N m/rad for the Bravo's joints (h = 1.65 rad),
#: 3700 N m/rad for ODIN's arm (h = 3.04 rad), stiff enough to hold them against the bundled runs' region
#: pulls, and zero at the boundary, so the integrator meets no kink there.
DEFAULT_GAIN = 100.0


class JointBox:
    """The joints' limits, shrunk by a margin, as a potential ``P_J(q)`` (module docstring).

    Args:
        robot: the :class:`~uvms_pin.robot.Robot` whose limited joints it bounds.
        margin: how far inside each limit the box's boundary lies (rad or m), ``>= 0``
            and below half of every limited joint's range.
        gain: ``k`` of every band (> 0).
        potential: ``"paper"`` or ``"distance"`` (:data:`~uvms_pin.regions.objective.SHAPES`).

    Attributes:
        limits: the :class:`~uvms_pin.limits.JointLimit` s it bounds, in ``q``'s order.
        q_index, v_index: each joint's index in ``q`` and in ``zeta`` / ``tau``.
        center, half_width: ``c_i`` and ``h_i`` (``inf`` half-width: a one-sided limit).

    Raises:
        GainError: a margin that is negative, not a number, or leaves no room in a joint's
            range; a gain that is not positive; an unknown potential shape.
    """

    def __init__(self, robot, *, margin: float = DEFAULT_MARGIN, gain: float = DEFAULT_GAIN, potential="paper"):
        source = "RegionController(joint_limits=True)"
        self.margin = number(margin, field="joint_margin", source=source, error=GainError, minimum=0.0)
        self.gain = check_gain(gain, source, "joint_gain")
        self.shape = choice(potential, SHAPES, field="joint_potential", source=source, error=GainError)
        self.limits = joint_limits(robot)
        model = robot.model
        self.q_index = np.array([limit.index for limit in self.limits], dtype=int)
        self.v_index = np.array([model.joints[model.getJointId(limit.joint)].idx_v for limit in self.limits], dtype=int)
        lower = np.array([limit.lower for limit in self.limits], dtype=float) + self.margin
        upper = np.array([limit.upper for limit in self.limits], dtype=float) - self.margin
        for limit, low, high in zip(self.limits, lower, upper):
            if not low < high:
                raise GainError(
                    f"leaves no room in joint '{limit.joint}''s limits {limit.describe()}",
                    source=source,
                    field="joint_margin",
                    value=self.margin,
                )
        self.lower, self.upper = lower, upper
        two_sided = np.isfinite(lower) & np.isfinite(upper)
        self.center = np.where(two_sided, 0.5 * (lower + upper), np.where(np.isfinite(lower), lower, upper))
        self.half_width = np.where(two_sided, 0.5 * (upper - lower), np.inf)
        self._two_sided = two_sided

    def __len__(self) -> int:
        return len(self.limits)

    @property
    def names(self) -> list[str]:
        """The bounded joints' names."""
        return [limit.joint for limit in self.limits]

    def excess(self, q) -> np.ndarray:
        """``e_i`` (n,): how far each bounded joint of ``q`` (nq,) is outside the box (rad or m); 0 inside."""
        positions = np.asarray(q, dtype=float)[self.q_index]
        return np.maximum(0.0, np.maximum(self.lower - positions, positions - self.upper))

    def evaluate(self, q) -> tuple[float, np.ndarray, np.ndarray]:
        """``(P_J, dP_J/dq_i, P_i)`` at ``q`` (nq,): J, N m (or N) per bounded joint, J per joint."""
        s = np.asarray(q, dtype=float)[self.q_index] - self.center
        e = self.excess(q)
        if self.shape == "paper":  # f_i = s^2 - h^2; a one-sided limit (h = inf) takes the distance shape
            f = np.maximum(0.0, s * s - self.half_width**2)
            parts = np.where(self._two_sided, 0.5 * self.gain * f * f, 0.5 * self.gain * e * e)
            gradient = np.where(self._two_sided, 2.0 * self.gain * f * s, self.gain * e * np.sign(s))
        else:
            parts, gradient = 0.5 * self.gain * e * e, self.gain * e * np.sign(s)
        return float(parts.sum()), gradient, parts

    def force(self, q, nv: int) -> np.ndarray:
        """``dP_J/dq`` placed on the joint rows of an (nv,) force."""
        out = np.zeros(nv)
        out[self.v_index] = self.evaluate(q)[1]
        return out
