"""The position rows of the task-space map of eq. (4).

    [eta_dot; p_e_dot] = J zeta,   J = [[R(Theta), 0, 0], [0, T(Theta), 0], [J_e,lin], [J_e,ang]]

with ``R(Theta)`` the vehicle's rotation, body to earth (Fossen eq. 2.18),
and ``J_e,lin`` the end effector's linear velocity in the earth frame (the
linear rows of Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobian). This
kernel places those blocks and the two positions into one buffer; the
attitude rows (``T(Theta)`` and the end effector's Euler rates) come from
Pinocchio's ``rpy`` module and are added in Python when they are needed.

Layout of ``out`` (12 nv + 12,): ``J`` row-major, then ``eta``, then ``p_e``.
"""

from __future__ import annotations

from numba import njit

__all__ = ["task_space_positions"]


@njit(cache=True)
def task_space_positions(q, rotation, translation, frame_jacobian, out):
    """Fill ``out`` with the position blocks of ``J``, ``eta[:3] = q[:3]`` and ``p_e[:3] = translation``.

    Args:
        q: (nq,) configuration.
        rotation: (3, 3) the vehicle's rotation, body to earth.
        translation: (3,) the end effector's position, earth frame (m).
        frame_jacobian: (6, nv) the end effector's ``LOCAL_WORLD_ALIGNED`` Jacobian.
        out: (12 nv + 12,) zeros; filled in place.
    """
    nv = frame_jacobian.shape[1]
    for i in range(3):
        for j in range(3):
            out[i * nv + j] = rotation[i, j]
        for col in range(nv):
            out[(6 + i) * nv + col] = frame_jacobian[i, col]
        out[12 * nv + i] = q[i]
        out[12 * nv + 6 + i] = translation[i]
