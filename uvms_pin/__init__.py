"""uvms-pin: underwater vehicle-manipulator systems on Pinocchio.

Conventions (NED earth frame, FRD body frame, ZYX Euler angles, linear before
angular, SI units) are stated once in :mod:`uvms_pin.conventions`.
"""

from . import errors
from .loader import load, load_string
from . import regions
from .assembly import assemble
from .controller import RegionController
from .robot import Robot, RobotData
from .simulation import SimulationResult, simulate

__version__ = "0.1.0"

__all__ = ["load", "load_string", "Robot", "RobotData", "simulate", "SimulationResult", "RegionController", "regions", "assemble", "errors", "__version__"]
