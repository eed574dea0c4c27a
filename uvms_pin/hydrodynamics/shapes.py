"""Added mass and drag of simple shapes, from their geometry.

Each function returns the coefficients about the shape's own centre, with
the axes of the frame the shape is described in (linear before angular).
They are what the ``sphere``, ``cylinder`` and ``spheroid`` hydrodynamic
types of a URDF block compute. Every formula is dimensionally consistent; UUV Simulator's own
cylinder model is not (its axial added mass ``rho pi r^2`` lacks a length),
which is one reason these are written out here.

References:
    J. N. Newman, *Marine Hydrodynamics*, MIT Press, 1977, sec. 4.13 (sphere)
    and sec. 4.15 / 7.8 (slender bodies, strip theory).
    H. Lamb, *Hydrodynamics*, 6th ed., Cambridge, 1932, art. 373 (the
    prolate spheroid's k-factors); F. H. Imlay, *The complete expressions for
    added mass of a rigid body moving in an ideal fluid*, DTMB report 1528, 1961.
    T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion
    Control*, Wiley, 2011, sec. 6.3 and 6.4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "CYLINDER_CROSSFLOW_DRAG_COEFFICIENT",
    "LARGEST_SIZE",
    "SPHERE_DRAG_COEFFICIENT",
    "ShapeCoefficients",
    "cylinder",
    "sphere",
    "spheroid",
    "spheroid_k_factors",
]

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


#: The largest size (m) a shape may have: ten kilometres, beyond any vehicle or arm link.
#: Far larger finite sizes (1e200 m) overflow its added inertia (``rho r^2 L^3``) and drag.
LARGEST_SIZE = 1e4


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


#: Below this eccentricity the spheroid's integrals are summed as power series in e^2:
#: their closed forms lose digits to cancellation as e -> 0 (the sphere).
_SERIES_ECCENTRICITY = 0.3
_SERIES_TERMS = 30


def _spheroid_integrals(e: float) -> tuple[float, float, float]:
    """Lamb's ``alpha_0``, ``beta_0`` and ``(beta_0 - alpha_0) / e^2`` for eccentricity ``e`` in [0, 1)."""
    if e < _SERIES_ECCENTRICITY:
        # atanh(e) - e = sum e^(2k+1)/(2k+1); e - (1 - e^2) atanh(e) = sum 2 e^(2k+1)/((2k+1)(2k-1)), k >= 1
        k = np.arange(1, _SERIES_TERMS + 1, dtype=float)
        powers = e ** (2 * k - 2)
        alpha = 2.0 * (1.0 - e**2) * np.sum(powers / (2 * k + 1))
        beta = np.sum(2.0 * powers / ((2 * k + 1) * (2 * k - 1)))
        # the difference term by term (its e^0 coefficients cancel exactly), divided by e^2
        c = 2.0 / ((2 * k + 1) * (2 * k - 1)) - 2.0 / (2 * k + 1) + np.where(k >= 2, 2.0 / (2 * k - 1), 0.0)
        return float(alpha), float(beta), float(np.sum(c[1:] * powers[:-1]))
    atanh = np.arctanh(e)
    alpha = 2.0 * (1.0 - e**2) / e**3 * (atanh - e)
    beta = 1.0 / e**2 - (1.0 - e**2) / e**3 * atanh
    return float(alpha), float(beta), float((beta - alpha) / e**2)


def spheroid_k_factors(aspect_ratio: float) -> tuple[float, float, float]:
    """Lamb's added-mass coefficients of a prolate spheroid of ``aspect_ratio = a / b >= 1``.

    With eccentricity ``e = sqrt(1 - (b/a)^2)`` and Lamb's integrals
    ``alpha_0 = 2 (1 - e^2) / e^3 (atanh e - e)`` and
    ``beta_0 = 1 / e^2 - (1 - e^2) / e^3 atanh e`` (Lamb 1932, art. 373):

    * ``k1 = alpha_0 / (2 - alpha_0)``: along the axis, a fraction of ``rho V``;
    * ``k2 = beta_0 / (2 - beta_0)``: across it;
    * ``k' = e^4 (beta_0 - alpha_0) / ((2 - e^2) (2 e^2 - (2 - e^2)(beta_0 - alpha_0)))``:
      turning about a transverse axis, a fraction of the displaced fluid's
      moment of inertia ``rho V (a^2 + b^2) / 5``.

    A sphere (``a = b``) has ``k1 = k2 = 1/2`` and ``k' = 0``; a needle
    (``a / b -> inf``) ``k1 -> 0``, ``k2 -> 1``, ``k' -> 1``.
    """
    e = np.sqrt(1.0 - 1.0 / aspect_ratio**2)
    alpha, beta, difference = _spheroid_integrals(e)
    rotation = e**4 * difference / ((2.0 - e**2) * (2.0 - (2.0 - e**2) * difference))
    return alpha / (2.0 - alpha), beta / (2.0 - beta), float(rotation)


def spheroid(radius: float, length: float, axis: str, density: float) -> ShapeCoefficients:
    """A prolate spheroid in unbounded fluid (potential flow).

    Semi-axes ``a = length / 2`` along ``axis`` and ``b = radius`` across it,
    volume ``V = 4/3 pi a b^2``; with Lamb's k-factors (:func:`spheroid_k_factors`):

    * added mass ``k1 rho V`` along the axis, ``k2 rho V`` across it;
    * added inertia ``k' rho V (a^2 + b^2) / 5`` about each transverse axis,
      0 about its own axis (a body of revolution turning about its axis moves
      no ideal fluid);
    * no drag: no one coefficient fits every aspect ratio, so a block gives its own.

    Args:
        radius: b (m), > 0.
        length: 2a (m), >= 2 b (a prolate spheroid; equal gives a sphere).
        axis: ``"i"``, ``"j"`` or ``"k"``: the frame axis of its long axis.
        density: fluid density rho (kg/m^3).
    """
    a, b = 0.5 * length, radius
    volume = 4.0 / 3.0 * np.pi * a * b**2
    k1, k2, k_rotation = spheroid_k_factors(a / b)
    index = _AXES[axis]
    translation = np.full(3, k2 * density * volume)
    translation[index] = k1 * density * volume
    rotation = np.full(3, k_rotation * density * volume * (a**2 + b**2) / 5.0)
    rotation[index] = 0.0
    return ShapeCoefficients(np.diag(np.r_[translation, rotation]), np.zeros(6), volume)
