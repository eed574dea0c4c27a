"""Added mass and drag of simple shapes, from their geometry.

Each function returns the coefficients about the shape's own centre, with
the axes of the frame the shape is described in (linear before angular).
They are what the ``sphere`` and ``cylinder`` hydrodynamic types of a URDF
block compute. Every formula is dimensionally consistent; UUV Simulator's own
cylinder model is not (its axial added mass ``rho pi r^2`` lacks a length),
which is one reason these are written out here.

References:
    J. N. Newman, *Marine Hydrodynamics*, MIT Press, 1977, sec. 4.13 (sphere)
    and sec. 4.15 / 7.8 (slender bodies, strip theory).
    T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion
    Control*, Wiley, 2011, sec. 6.3 and 6.4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ShapeCoefficients", "sphere", "cylinder", "SPHERE_DRAG_COEFFICIENT", "CYLINDER_CROSSFLOW_DRAG_COEFFICIENT"]

#: Drag coefficient of a sphere in subcritical flow (Re < 3e5).
SPHERE_DRAG_COEFFICIENT = 0.5
#: Cross-flow drag coefficient of a finite circular cylinder (subcritical;
#: the 2-D value of about 1.2 reduced for end effects).
CYLINDER_CROSSFLOW_DRAG_COEFFICIENT = 1.0

_AXES = {"i": 0, "j": 1, "k": 2}


@dataclass(frozen=True)
class ShapeCoefficients:
    """Coefficients of one shape about its centre.

    Attributes:
        added_mass: (6, 6) ``M_A`` (kg, kg m^2).
        quadratic_damping: (6,) ``d_Q`` (N s^2/m^2, N m s^2), force ``-d_Q |nu| nu``.
        volume: displaced volume (m^3).
    """

    added_mass: np.ndarray
    quadratic_damping: np.ndarray
    volume: float


def sphere(radius: float, density: float) -> ShapeCoefficients:
    """A sphere in unbounded fluid.

    * added mass ``1/2 rho V`` on each translation, 0 in rotation (potential
      flow, Newman 1977 sec. 4.13): a turning sphere moves no fluid;
    * quadratic drag ``1/2 rho C_D pi r^2`` on each translation, with
      ``C_D = SPHERE_DRAG_COEFFICIENT``; no rotational drag.

    Args:
        radius: r (m), > 0.
        density: fluid density rho (kg/m^3).
    """
    volume = 4.0 / 3.0 * np.pi * radius**3
    translation = np.r_[np.ones(3), np.zeros(3)]
    drag = 0.5 * density * SPHERE_DRAG_COEFFICIENT * np.pi * radius**2
    return ShapeCoefficients(np.diag(0.5 * density * volume * translation), drag * translation, volume)


def cylinder(radius: float, length: float, axis: str, density: float) -> ShapeCoefficients:
    """A slender circular cylinder, by strip theory.

    With ``m' = rho pi r^2`` the 2-D added mass of a circle per unit length:

    * transverse added mass ``m' L`` on the two axes normal to the cylinder;
    * transverse added inertia ``m' L^3 / 12`` about its centre;
    * quadratic cross-flow drag ``1/2 rho C_D (2 r L)`` per transverse axis,
      and, integrating the same strip drag along the length, ``1/2 rho C_D
      (2 r) L^4 / 32`` for rotation about a transverse axis,
      ``C_D = CYLINDER_CROSSFLOW_DRAG_COEFFICIENT``;
    * nothing along or about the axis (slender-body limit, good for
      ``L >> 2 r``).

    Args:
        radius: r (m), > 0.
        length: L (m), > 0.
        axis: ``"i"``, ``"j"`` or ``"k"``: the frame axis the cylinder lies along.
        density: fluid density rho (kg/m^3).
    """
    strip = density * np.pi * radius**2
    drag = 0.5 * density * CYLINDER_CROSSFLOW_DRAG_COEFFICIENT * 2.0 * radius
    transverse = np.ones(3)
    transverse[_AXES[axis]] = 0.0
    added_mass = np.diag(np.r_[strip * length * transverse, strip * length**3 / 12.0 * transverse])
    quadratic = np.r_[drag * length * transverse, drag * length**4 / 32.0 * transverse]
    return ShapeCoefficients(added_mass, quadratic, strip * length / density)
