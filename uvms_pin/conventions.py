"""Frames, units and vector layouts: stated here once for the whole package.

uvms-pin follows Fossen's (SNAME) notation, *Handbook of Marine Craft
Hydrodynamics and Motion Control* (Wiley, 2011), ch. 2:

* **Earth frame** ``n``: north-east-down (NED), ``z`` grows with depth.
  Gravity is ``+9.81 m/s^2`` along ``z``.
* **Body frames** ``b``: forward-starboard-down (FRD) for the vehicle. Link
  frames are whatever the URDF defines.
* **Pose** ``eta = [x y z phi theta psi]``: position of the vehicle's body
  origin in the earth frame (m), then ZYX Euler angles (rad) with
  ``R = Rz(psi) Ry(theta) Rx(phi)`` mapping body to earth (Fossen eq. 2.18).
* **Velocity** ``zeta = [u v w p q r, qdot_1..qdot_n]``: the vehicle's twist
  in its own body frame, linear before angular (m/s, rad/s), then the joint
  rates. This is exactly Pinocchio's free-flyer tangent vector.
* **End effector** ``p_e = [x_e y_e z_e phi_e theta_e psi_e]``: the
  end-effector frame's position in the earth frame and its ZYX Euler angles.
* **Spatial vectors** (twists, wrenches, 6x6 matrices) are linear before
  angular everywhere, as in Pinocchio and in Fossen's ``[nu_1; nu_2]``.
* **Units** are SI: m, kg, s, rad, N, N m.

The rotation and Euler-rate maps are taken from Pinocchio (``pinocchio.rpy``),
whose roll-pitch-yaw is this same ZYX convention; nothing is typed in by hand.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .errors import StateError
from .validation import matrix, number, vector

__all__ = [
    "FLU_TO_FRD",
    "STANDARD_GRAVITY",
    "euler_from_rotation",
    "euler_rate_matrix",
    "gravity_in_earth",
    "rotation_body_to_earth",
]

#: Gravitational acceleration (m/s^2), the value Fossen's examples use. Fixed when
#: a model is loaded: gravity and buoyancy are both built from it.
STANDARD_GRAVITY = 9.81

#: From a ROS forward-left-up frame to its forward-right-down twin: a half turn about x.
FLU_TO_FRD = pin.SE3(np.diag([1.0, -1.0, -1.0]), np.zeros(3))


def gravity_in_earth(g: float = STANDARD_GRAVITY) -> pin.Motion:
    """Gravity as a Pinocchio spatial acceleration in the NED earth frame.

    Args:
        g: Magnitude (m/s^2). A negative value gives the reversed field used
            to compute buoyancy as "gravity on the displaced fluid".

    Returns:
        ``pin.Motion`` with linear part ``[0, 0, g]`` (down) and no angular part.

    Raises:
        StateError: ``g`` is not a finite number.
    """
    g = number(g, field="g", source="gravity_in_earth", error=StateError)
    return pin.Motion(np.array([0.0, 0.0, g]), np.zeros(3))


def rotation_body_to_earth(euler: np.ndarray) -> np.ndarray:
    """Rotation matrix ``R(Theta)`` from body to earth (Fossen eq. 2.18).

    Args:
        euler: ``[phi, theta, psi]`` ZYX Euler angles (rad).

    Returns:
        (3, 3) matrix with ``v_earth = R @ v_body``.

    Raises:
        StateError: ``euler`` is not three numbers (checked only once Pinocchio refuses it).
    """
    try:
        return pin.rpy.rpyToMatrix(np.asarray(euler, dtype=float))
    except (TypeError, ValueError):
        pass
    return pin.rpy.rpyToMatrix(vector(euler, 3, field="euler", source="rotation_body_to_earth"))


def euler_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """ZYX Euler angles ``[phi, theta, psi]`` (rad) of a body-to-earth rotation.

    ``theta`` is returned in ``[-pi/2, pi/2]``; ``phi`` and ``psi`` in
    ``[-pi, pi]``.

    Raises:
        StateError: ``rotation`` is not a 3x3 matrix of numbers (checked only once Pinocchio
            refuses it, so the map costs nothing more on the hot path, ``Terms.task_space``).
    """
    try:
        return pin.rpy.matrixToRpy(rotation)
    except (TypeError, ValueError):
        pass
    return pin.rpy.matrixToRpy(matrix(rotation, (3, 3), field="rotation", source="euler_from_rotation"))


def euler_rate_matrix(euler: np.ndarray) -> np.ndarray:
    """Fossen's ``T(Theta)`` (eq. 2.28): Euler-angle rates from body rates.

    Args:
        euler: ``[phi, theta, psi]`` (rad); singular at ``theta = +-pi/2``.

    Returns:
        (3, 3) matrix with ``d/dt [phi theta psi] = T @ [p q r]``, where
        ``[p q r]`` is the angular velocity in the body frame.

    Raises:
        StateError: ``euler`` is not three numbers (checked only once Pinocchio refuses it).
    """
    try:
        return pin.rpy.computeRpyJacobianInverse(np.asarray(euler, dtype=float), pin.LOCAL)
    except (TypeError, ValueError):
        pass
    return pin.rpy.computeRpyJacobianInverse(vector(euler, 3, field="euler", source="euler_rate_matrix"), pin.LOCAL)
