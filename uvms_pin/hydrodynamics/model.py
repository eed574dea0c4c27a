"""Hydrodynamic bodies attached to a Pinocchio model, ready for fast evaluation.

Every :class:`~uvms_pin.hydrodynamics.body.HydrodynamicBody` sits on one URDF
link, and Pinocchio merges links joined by fixed joints into the body of
their parent joint. The fluid's force is evaluated body by body, in each
body's own frame ``h`` (:mod:`uvms_pin.kernels.fluid`): each body sees the
current at its own centre, and its wrench can be reported on its own. Added
mass is linear in the acceleration, so for the mass matrix the bodies of one
joint merge exactly into one 6x6 matrix, moved to the joint frame with the
spatial transform (``X^T M X``).

Buoyancy is gravity on the displaced fluid, reversed: a second Pinocchio
model with a point mass ``rho V`` at each centre of buoyancy and gravity
pointing up gives the buoyancy's generalized force and potential energy with
Pinocchio's own algorithms.

The added mass of the whole system is the sum of each body's own (strip
theory): the fluid interaction between bodies is neglected, as in UUV
Simulator and in Fossen's UVMS models.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..conventions import STANDARD_GRAVITY, gravity_in_earth
from ..kernels.fluid import FluidModel
from .body import HydrodynamicBody

__all__ = ["HydrodynamicModel", "cross_star_tensor"]


def cross_star_tensor() -> np.ndarray:
    """The constant (6, 6, 6) tensor ``E`` of the dual cross product.

    ``(nu x* h)_k = sum_ij E[i, j, k] nu_i h_j`` for a twist ``nu`` and a
    momentum (force-like) ``h``, both linear before angular. Built from
    Pinocchio's own ``Motion.cross(Force)``, not typed in.
    """
    basis = np.eye(6)
    return np.array([[pin.Motion(basis[i]).cross(pin.Force(basis[j])).vector for j in range(6)] for i in range(6)])


class HydrodynamicModel:
    """The fixed hydrodynamic description of a UVMS, body by body and joint by joint.

    Attributes:
        fluid_density: rho (kg/m^3).
        bodies: the bodies, as given; body ``b`` of the arrays below is ``bodies[b]``.
        joints: Pinocchio joint ids that carry hydrodynamic bodies, in order,
            starting with the free-flyer root (1); block ``k`` belongs to ``joints[k]``.
        frames: (m,) Pinocchio frame id of each body's link.
        h_to_joint: (m,) pose of each body's hydrodynamic frame ``h`` in its
            joint's frame (``pin.SE3``: maps ``h`` coordinates to joint coordinates).
        kernel: the :class:`~uvms_pin.kernels.FluidModel` arrays the compiled
            kernels take (per joint block ``M_A,k``; per body ``X_b``,
            ``M_A``, ``D_L``, ``d_Q``, ``rho V`` and the centre of buoyancy in ``h``).
        fluid_model: Pinocchio model of the displaced fluid (point masses
            ``rho V`` at the centres of buoyancy, gravity reversed).
    """

    def __init__(self, model: pin.Model, bodies: Sequence[HydrodynamicBody], fluid_density: float):
        self.fluid_density = float(fluid_density)
        self.bodies = tuple(bodies)
        self.frames = tuple(model.getFrameId(body.link, pin.BODY) for body in self.bodies)
        parents = [model.frames[frame].parentJoint for frame in self.frames]
        # The free-flyer root (joint 1) always has a block, empty if need be, so
        # that the compiled kernels never see an empty tuple.
        self.joints = tuple(sorted(set(parents) | {1}))
        #: the joints after the root, whose Jacobians an evaluation computes (the root's is constant)
        self.moving_joints = self.joints[1:]
        self.h_to_joint = tuple(
            model.frames[frame].placement * body.placement for frame, body in zip(self.frames, self.bodies)
        )
        block_added_mass = np.zeros((len(self.joints), 6, 6))
        blocks = np.array([self.joints.index(joint) for joint in parents], dtype=np.int64)
        for k, body, h_to_joint in zip(blocks, self.bodies, self.h_to_joint):
            block_added_mass[k] += body.transported(h_to_joint)[0]
        m = len(self.bodies)
        self.kernel = FluidModel(
            block_added_mass=block_added_mass,
            body_block=blocks,
            body_transform=np.array([h_to_joint.inverse().action for h_to_joint in self.h_to_joint]).reshape(m, 6, 6),
            body_added_mass=np.array([body.added_mass for body in self.bodies]).reshape(m, 6, 6),
            body_linear_damping=np.array([body.linear_damping for body in self.bodies]).reshape(m, 6, 6),
            body_quadratic_damping=np.array([body.quadratic_damping for body in self.bodies]).reshape(m, 6),
            body_displaced_mass=np.array([self.fluid_density * body.volume for body in self.bodies], dtype=float),
            body_buoyancy_centre=np.array(
                [body.placement.actInv(body.center_of_buoyancy) for body in self.bodies]
            ).reshape(m, 3),
            body_forward_damping=np.array([body.forward_speed_damping for body in self.bodies]).reshape(m, 6, 6),
        )
        self.fluid_model = self._fluid_model(model)

    def _fluid_model(self, model: pin.Model) -> pin.Model:
        fluid = pin.Model(model)
        for joint in range(model.njoints):
            fluid.inertias[joint] = pin.Inertia.Zero()
        for body, frame_id in zip(self.bodies, self.frames):
            frame = model.frames[frame_id]
            centre = frame.placement.act(body.center_of_buoyancy)
            point_mass = pin.Inertia(self.fluid_density * body.volume, centre, np.zeros((3, 3)))
            fluid.inertias[frame.parentJoint] = fluid.inertias[frame.parentJoint] + point_mass
        fluid.gravity = gravity_in_earth(-STANDARD_GRAVITY)
        return fluid

    def displaced_mass(self) -> float:
        """Total mass of displaced fluid ``rho sum V`` (kg)."""
        return self.fluid_density * sum(body.volume for body in self.bodies)
