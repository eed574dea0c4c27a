"""Actuation: thrusters read from the description, their rotor dynamics and thrust curves, allocation.

* :class:`Thruster` (:mod:`.thruster`): one thruster, its place on the body
  and the chain from its command to its thrust; :func:`thruster_matrix`.
* Rotor dynamics (:mod:`.rotor`) and thrust curves (:mod:`.conversion`):
  UUV Simulator's ``<dynamics>`` and ``<conversion>`` types.
* The plugin reader (:mod:`.uuv_thruster_plugin`), used by the loader.
* Allocators (:mod:`.allocation`): from a body wrench to thrusts within limits.
* :class:`Actuation` (:mod:`.pipeline`): a controller's generalized force
  through the allocation, the thrusters and the arm's effort limits.

docs/thrusters.md describes the model, the tags and the differences from
UUV Simulator.
"""

from .allocation import (
    ALLOCATORS,
    Allocation,
    Allocator,
    BoundedLeastSquares,
    DirectionPreservingScaling,
    PseudoInverseClipping,
)
from .conversion import (
    THRUST_CONVERSIONS,
    BasicConversion,
    DeadZoneConversion,
    LinearInterpConversion,
    ThrustConversion,
)
from .pipeline import Actuation, ActuatorCommand
from .rotor import ROTOR_DYNAMICS, BessaDynamics, FirstOrderDynamics, RotorDynamics, YoergerDynamics, ZeroOrderDynamics
from .thruster import Thruster, thruster_matrix

__all__ = [
    "ALLOCATORS",
    "ROTOR_DYNAMICS",
    "THRUST_CONVERSIONS",
    "Actuation",
    "ActuatorCommand",
    "Allocation",
    "Allocator",
    "BasicConversion",
    "BessaDynamics",
    "BoundedLeastSquares",
    "DeadZoneConversion",
    "DirectionPreservingScaling",
    "FirstOrderDynamics",
    "LinearInterpConversion",
    "PseudoInverseClipping",
    "RotorDynamics",
    "ThrustConversion",
    "Thruster",
    "YoergerDynamics",
    "ZeroOrderDynamics",
    "thruster_matrix",
]
