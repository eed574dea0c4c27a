"""State checks: finite entries, and a unit quaternion.

A configuration ``q = [x y z, qx qy qz qw, joints]`` is valid when every
entry is finite, the position is within :data:`POSITION_LIMIT` of the
origin on each axis, and ``| |quat|^2 - 1 | <= tolerance``; a velocity or
force vector when every entry is finite.

The position limit is one of precision, not of physics. Pinocchio works in
the earth frame, so each joint's Jacobian carries lever arms as long as the
vehicle's distance from the origin, and turning it into the joint's own
frame cancels them again: the accelerations lose about ``|p| * 1e-16`` of
their relative precision (measured on ODIN: 1.5e-11 at 1e6 m, 1.3e-7 at
1e9 m, 3e-5 at 1e12 m, 13 % at 1e15 m). Within 1e9 m (80 times the Earth's
diameter, far beyond any local NED frame) the loss stays below 1e-6;
beyond, a state is refused rather than answered wrongly. One compiled call checks a configuration
and two vectors, and returns a code saying which one failed (the caller then
builds the precise error).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "POSITION_LIMIT",
    "QUATERNION_TOLERANCE",
    "STATE_FAR",
    "STATE_FIRST",
    "STATE_OK",
    "STATE_QUATERNION",
    "STATE_Q_NOT_FINITE",
    "STATE_SECOND",
    "all_finite",
    "state_status",
]

#: Codes returned by :func:`state_status`.
STATE_OK, STATE_Q_NOT_FINITE, STATE_QUATERNION, STATE_FIRST, STATE_SECOND, STATE_FAR = range(6)
#: The largest |x|, |y| or |z| (m) of a configuration (module docstring: a limit of precision).
POSITION_LIMIT = 1e9
#: Quaternions within this of unit norm are accepted (|q|^2 - 1 within 2e-6).
QUATERNION_TOLERANCE = 2e-6


@njit(cache=True)
def all_finite(values) -> bool:
    """True when no entry of the 1-D array ``values`` is NaN or infinite."""
    for value in values:
        if not np.isfinite(value):
            return False
    return True


@njit(cache=True)
def state_status(q, first, second, quaternion_tolerance):
    """Check a configuration and two vectors in one call.

    Returns:
        ``STATE_OK``; ``STATE_Q_NOT_FINITE``, ``STATE_FAR`` (a position beyond
        :data:`POSITION_LIMIT`) or ``STATE_QUATERNION`` (``q[3:7]`` off unit
        norm); else ``STATE_FIRST`` or ``STATE_SECOND`` for a non-finite vector.
    """
    if not all_finite(q):
        return STATE_Q_NOT_FINITE
    if abs(q[0]) > POSITION_LIMIT or abs(q[1]) > POSITION_LIMIT or abs(q[2]) > POSITION_LIMIT:
        return STATE_FAR
    norm2 = q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]
    if abs(norm2 - 1.0) > quaternion_tolerance:
        return STATE_QUATERNION
    if not all_finite(first):
        return STATE_FIRST
    if not all_finite(second):
        return STATE_SECOND
    return STATE_OK
