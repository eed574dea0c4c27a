"""Hydrodynamic parameters: per-link bodies, shape formulas, the URDF block, the stacked model,
and estimates from geometry (BEM; the ``bem`` extra, imported when used)."""

from .body import HydrodynamicBody
from .from_geometry import estimate, write_description
from .model import HydrodynamicModel
from .shapes import cylinder, sphere, spheroid
from .uuv_plugin import HydrodynamicBlock, read_uuv_plugin

__all__ = [
    "HydrodynamicBlock",
    "HydrodynamicBody",
    "HydrodynamicModel",
    "cylinder",
    "estimate",
    "read_uuv_plugin",
    "sphere",
    "spheroid",
    "write_description",
]
