"""Joint position limits: which joints have them, a start outside them, a run that leaves them.

A ``revolute`` or ``prismatic`` joint's ``<limit lower upper>`` bounds its
position (rad or m). Only the bounds a file writes out count, as for locked
joints (:mod:`uvms_pin.loader`): URDF's default of 0 for an unwritten one
would hold every joint without both at zero. ``continuous``, ``planar`` and
``floating`` joints have no position limits.

uvms-pin's choice, the same for every run:

* **a start outside them is refused**: :func:`uvms_pin.simulate` raises a
  :class:`~uvms_pin.errors.StateError` naming ``q0``, the joint and its
  limits, and a scenario a :class:`~uvms_pin.errors.ScenarioError` naming
  ``initial.joints``;
* **a run that leaves them is reported**: the result's
  ``metadata["joint_limits"]`` gives, for each joint with limits, its
  bounds, the first time it was outside them (None: never) and the largest
  excess, and the summary says so in words. The plant has no end stops (a
  real arm's would add forces the model does not have, and a clipped
  position would break the equations of motion); a controller keeps the
  joints in: :class:`~uvms_pin.controller.joint_box.JointBox`, a region on
  the joint angles, with ``RegionController(..., joint_limits=True)``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from .errors import StateError
from .robot import Robot
from .validation import samples, vector

__all__ = ["JointLimit", "check_within", "excursions", "joint_limits"]

_UNITS = {"revolute": "rad", "prismatic": "m"}


@dataclass(frozen=True)
class JointLimit:
    """The position limits of one joint.

    Attributes:
        joint: its name.
        index: its position's index in ``q``.
        lower, upper: its bounds (rad or m); ``-inf`` or ``inf`` where the file writes none.
        unit: ``"rad"`` or ``"m"``.
    """

    joint: str
    index: int
    lower: float
    upper: float
    unit: str

    def excess(self, positions):
        """How far ``positions`` (a number or an array) lie outside ``[lower, upper]``; 0 inside."""
        return np.maximum(0.0, np.maximum(self.lower - positions, positions - self.upper))

    def describe(self) -> str:
        return f"[{self.lower:g}, {self.upper:g}] {self.unit}"


def joint_limits(robot) -> tuple[JointLimit, ...]:
    """The limits of the robot's joints that have them, read from the description Pinocchio read
    (:attr:`Robot.urdf <uvms_pin.robot.Robot.urdf>`), in the order of the joints in ``q``.

    Raises:
        StateError: ``robot`` is not a :class:`~uvms_pin.robot.Robot`.
    """
    if not isinstance(robot, Robot):
        raise StateError("must be a uvms_pin Robot", source="joint_limits", field="robot", value=type(robot).__name__)
    if not robot.urdf:
        return ()
    limits = []
    for joint in ET.fromstring(robot.urdf).findall("joint"):
        limit, kind = joint.find("limit"), joint.get("type")
        if kind not in _UNITS or limit is None or (limit.get("lower") is None and limit.get("upper") is None):
            continue
        lower, upper = (float(limit.get(key, default)) for key, default in (("lower", "-inf"), ("upper", "inf")))
        index = robot.model.joints[robot.model.getJointId(joint.get("name"))].idx_q
        limits.append(JointLimit(joint.get("name"), index, lower, upper, _UNITS[kind]))
    return tuple(sorted(limits, key=lambda limit: limit.index))


def check_within(robot, q, *, source: str, field: str, error=StateError):
    """Refuse a configuration ``q`` (nq,) with a joint outside its limits.

    Raises:
        error: ``q`` that is not nq finite numbers, or a joint outside its
            limits (naming ``field``, the joint, its position and its limits).
    """
    found = joint_limits(robot)
    q = vector(q, robot.nq, field=field, source=source, error=error)
    for limit in found:
        position = float(q[limit.index])
        if limit.excess(position) > 0:
            raise error(
                f"puts joint '{limit.joint}' at {position:g} {limit.unit}, outside its limits {limit.describe()} "
                "(the description's <limit>): "
                "a run may not start outside them",
                source=source,
                field=field,
                value=position,
            )


def excursions(robot, t, q) -> dict:
    """For each joint with limits, where a run's samples (``t`` (N,), ``q`` (N, nq)) stand with respect to them.

    Returns:
        ``{joint: {"lower", "upper", "first_outside", "largest_excess"}}``
        (rad or m; ``first_outside`` in s, None if the joint stayed within
        its limits), JSON-able, for ``metadata["joint_limits"]``.

    Raises:
        StateError: ``t`` not a vector of numbers, or ``q`` not (N, nq) numbers.
    """
    found = joint_limits(robot)
    t = samples(t, (np.size(t),), field="t", source="excursions")
    q = samples(q, (t.size, robot.nq), field="q", source="excursions")
    report = {}
    for limit in found:
        excess = limit.excess(q[:, limit.index])
        outside = np.flatnonzero(excess > 0)
        report[limit.joint] = {
            "lower": limit.lower,
            "upper": limit.upper,
            "unit": limit.unit,
            "first_outside": float(t[outside[0]]) if outside.size else None,
            "largest_excess": float(excess.max()) if excess.size else 0.0,
        }
    return report
