"""Region objectives ``f(x) <= 0`` (paper eqs. 7-12) and their potentials (eqs. 13-22).

A :class:`Region` is an intersection of objectives on chosen components of
``eta`` (the vehicle) or ``p_e`` (the end effector); a :class:`RegionSet`
gathers the regions of one point.
"""

from .base import Drawable, Region
from .box import Box
from .custom import CustomRegion
from .ellipsoid import Ellipsoid
from .halfspace import HalfSpace
from .intersection import Intersection
from .objective import AXES, FunctionObjective, Objective, QuadraticObjective
from .region_set import POINTS, RegionReport, RegionSet
from .repulsive import RepulsiveSphere
from .sphere import Sphere

__all__ = [
    "AXES",
    "POINTS",
    "Box",
    "CustomRegion",
    "Drawable",
    "Ellipsoid",
    "FunctionObjective",
    "HalfSpace",
    "Intersection",
    "Objective",
    "QuadraticObjective",
    "Region",
    "RegionReport",
    "RegionSet",
    "RepulsiveSphere",
    "Sphere",
]
