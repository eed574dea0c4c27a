"""Hydrodynamic bodies attached to a Pinocchio model, ready for fast evaluation.

Every :class:`~uvms_pin.hydrodynamics.body.HydrodynamicBody` sits on one URDF
link, and Pinocchio merges links joined by fixed joints into the body of
their parent joint. Added mass and linear damping are linear in the twist, so
the bodies of one joint merge exactly into one 6x6 matrix each, moved to the
joint frame with the spatial transform (``X^T M X``). The Kirchhoff Coriolis
term ``nu x* (M nu)`` is invariant under that change of frame, so it merges
too. Quadratic damping does not: it is evaluated in each body's own frame.

Buoyancy is gravity on the displaced fluid, reversed: a second Pinocchio
model with a point mass ``rho V`` at each centre of buoyancy and gravity
pointing up gives the buoyancy's generalized force and potential energy with
Pinocchio's own algorithms.

The added mass of the whole system is the sum of each body's own (strip
theory): the fluid interaction between bodies is neglected, as in UUV
Simulator and in Fossen's UVMS models.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..conventions import STANDARD_GRAVITY, gravity_in_earth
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
    """The fixed hydrodynamic description of a UVMS, joint by joint.

    Attributes:
        fluid_density: rho (kg/m^3).
        bodies: the bodies, as given.
        joints: Pinocchio joint ids that carry hydrodynamic bodies, in order,
            starting with the free-flyer root (1); block ``k`` of every array
            below belongs to ``joints[k]``.
        added_mass: (k, 6, 6) ``M_A`` per joint, about the joint frame.
        linear_damping: (k, 6, 6) ``D_L`` per joint, about the joint frame.
        body_block: (m,) joint block of each of the ``m`` bodies with
            quadratic damping.
        body_transform: (m, 6, 6) motion transforms from the joint frame to
            each such body's hydrodynamic frame.
        body_damping: (m, 6) their ``d_Q``.
        fluid_model: Pinocchio model of the displaced fluid (point masses
            ``rho V`` at the centres of buoyancy, gravity reversed).
    """

    def __init__(self, model: pin.Model, bodies: Sequence[HydrodynamicBody], fluid_density: float):
        self.fluid_density = float(fluid_density)
        self.bodies = tuple(bodies)
        by_joint = defaultdict(list)
        for body in self.bodies:
            frame = model.frames[model.getFrameId(body.link, pin.BODY)]
            by_joint[frame.parentJoint].append((frame.placement, body))
        # The free-flyer root (joint 1) always has a block, empty if need be, so
        # that the compiled kernels never see an empty tuple.
        self.joints = tuple(sorted(set(by_joint) | {1}))
        self.added_mass = np.zeros((len(self.joints), 6, 6))
        self.linear_damping = np.zeros((len(self.joints), 6, 6))
        blocks, transforms, damping = [], [], []
        for k, joint in enumerate(self.joints):
            for joint_to_link, body in by_joint[joint]:
                joint_to_h = joint_to_link * body.placement
                added_mass, linear_damping = body.transported(joint_to_h)
                self.added_mass[k] += added_mass
                self.linear_damping[k] += linear_damping
                if np.any(body.quadratic_damping):
                    blocks.append(k)
                    transforms.append(joint_to_h.inverse().action)
                    damping.append(body.quadratic_damping)
        self.body_block = np.array(blocks, dtype=np.int64)
        self.body_transform = np.array(transforms).reshape(-1, 6, 6)
        self.body_damping = np.array(damping).reshape(-1, 6)
        self.fluid_model = self._fluid_model(model)
        #: The arrays the compiled kernels take, in their order.
        self.kernel_arrays = (self.added_mass, self.linear_damping, self.body_block, self.body_transform, self.body_damping)

    def _fluid_model(self, model: pin.Model) -> pin.Model:
        fluid = pin.Model(model)
        for joint in range(model.njoints):
            fluid.inertias[joint] = pin.Inertia.Zero()
        for body in self.bodies:
            frame = model.frames[model.getFrameId(body.link, pin.BODY)]
            centre = frame.placement.act(body.center_of_buoyancy)
            point_mass = pin.Inertia(self.fluid_density * body.volume, centre, np.zeros((3, 3)))
            fluid.inertias[frame.parentJoint] = fluid.inertias[frame.parentJoint] + point_mass
        fluid.gravity = gravity_in_earth(-STANDARD_GRAVITY)
        return fluid

    def displaced_mass(self) -> float:
        """Total mass of displaced fluid ``rho sum V`` (kg)."""
        return self.fluid_density * sum(body.volume for body in self.bodies)
