"""Actuation: thrusters read from the description, their rotor dynamics and thrust curves, allocation.

* :class:`Thruster` (:mod:`.thruster`): one thruster, its place on the body
  and the chain from its command to its thrust; :func:`thruster_matrix`.
* Rotor dynamics (:mod:`.rotor`) and thrust curves (:mod:`.conversion`):
  UUV Simulator's ``<dynamics>`` and ``<conversion>`` types.
* :class:`Fin` (:mod:`.fin`): one fin, its place, its angle's dynamics and
  its lift-drag model (:class:`QuadraticLiftDrag`, :class:`TwoLinesLiftDrag`);
  :func:`fin_wrenches` and the effectiveness matrix :func:`fin_effectiveness`.
* The plugin readers (:mod:`.uuv_thruster_plugin`, :mod:`.uuv_fin_plugin`), used by the loader.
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
from .fin import LIFT_DRAG_MODELS, Fin, LiftDrag, QuadraticLiftDrag, TwoLinesLiftDrag, fin_effectiveness, fin_wrenches
from .pipeline import Actuation, ActuatorCommand
from .rotor import ROTOR_DYNAMICS, BessaDynamics, FirstOrderDynamics, RotorDynamics, YoergerDynamics, ZeroOrderDynamics
from .thruster import Thruster, thruster_matrix

__all__ = [
    "ALLOCATORS",
    "LIFT_DRAG_MODELS",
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
    "Fin",
    "FirstOrderDynamics",
    "LiftDrag",
    "LinearInterpConversion",
    "PseudoInverseClipping",
    "QuadraticLiftDrag",
    "RotorDynamics",
    "ThrustConversion",
    "Thruster",
    "TwoLinesLiftDrag",
    "YoergerDynamics",
    "ZeroOrderDynamics",
    "fin_effectiveness",
    "fin_wrenches",
    "thruster_matrix",
]
