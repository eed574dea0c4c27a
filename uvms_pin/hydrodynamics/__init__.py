"""Hydrodynamic parameters: per-link bodies, shape formulas, the URDF block, the stacked model."""

from .body import HydrodynamicBody
from .model import HydrodynamicModel
from .shapes import cylinder, sphere, spheroid
from .uuv_plugin import HydrodynamicBlock, read_uuv_plugin

__all__ = [
    "HydrodynamicBlock",
    "HydrodynamicBody",
    "HydrodynamicModel",
    "cylinder",
    "read_uuv_plugin",
    "sphere",
    "spheroid",
]
