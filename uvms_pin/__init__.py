"""uvms-pin: underwater vehicle-manipulator systems on Pinocchio.

Conventions (NED earth frame, FRD body frame, ZYX Euler angles, linear before
angular, SI units) are stated once in :mod:`uvms_pin.conventions`; the path
of data from a URDF to a view, in ``docs/architecture.md``.
"""

from . import actuation, errors, regions
from .assembly import assemble
from .controller import Controller, RegionController
from .loader import load, load_description, load_string
from .options import SimOptions
from .result import RegionRecord, SimulationResult
from .robot import Robot, RobotData
from .simulation import ClosedLoop, Plant, RunInfo, SimulationInterrupted, simulate
from .terms import FluidWrenches, Terms

__version__ = "0.1.0"

__all__ = [
    "ClosedLoop",
    "Controller",
    "FluidWrenches",
    "Plant",
    "RegionController",
    "RegionRecord",
    "Robot",
    "RobotData",
    "RunInfo",
    "SimOptions",
    "SimulationInterrupted",
    "SimulationResult",
    "Terms",
    "__version__",
    "actuation",
    "assemble",
    "errors",
    "load",
    "load_description",
    "load_string",
    "regions",
    "simulate",
]
