"""Hydrodynamic parameters of one rigid link."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from ..errors import ParameterError
from ..validation import matrix, vector

__all__ = ["HydrodynamicBody"]

#: Relative size (to the largest entry) of eigenvalues treated as zero when
#: checking semi-definiteness: a sphere's rotational added mass is exactly 0,
#: and a matrix typed with 5 significant digits is only that accurate.
_DEFINITENESS_RTOL = 1e-9
#: The fastest relative surge speed (m/s) :meth:`HydrodynamicBody.dissipative_surge_speeds` searches to.
_FASTEST = 1e3


@dataclass(frozen=True, eq=False)
class HydrodynamicBody:
    """Added mass, damping and buoyancy of one link, in a frame ``h`` fixed to it.

    Every matrix acts on the link's twist ``nu_h = [v; omega]`` expressed in
    ``h`` (linear before angular, m/s and rad/s). Signs follow the *physical*
    convention used inside uvms-pin: the fluid pushes back with
    ``-(M_A nu_dot + C_A(nu) nu + (D_L + u D_F) nu + d_Q * |nu| * nu)``, ``u``
    the surge speed ``nu[0]``. (UUV Simulator
    files store damping with Fossen's negative hydrodynamic-derivative signs;
    the parser flips them.)

    Attributes:
        link: URDF link name.
        added_mass: (6, 6) added-mass matrix ``M_A`` about ``h`` (kg, kg m,
            kg m^2); symmetric positive semi-definite (Fossen 2011, sec. 6.3).
        linear_damping: (6, 6) ``D_L`` (N s/m, N m s) whose symmetric part is
            positive semi-definite, so it never adds energy.
        quadratic_damping: (6,) diagonal ``d_Q >= 0`` (N s^2/m^2, N m s^2);
            force ``-d_Q[i] |nu_i| nu_i`` on axis ``i`` (Fossen eq. 6.70,
            diagonal form, as UUV Simulator applies it).
        volume: displaced volume (m^3), ``>= 0``.
        center_of_buoyancy: (3,) centre of buoyancy in the *link* frame (m).
        placement: pose of ``h`` in the link frame. Identity for Fossen
            blocks (matrices about the link origin); the shape centre for
            ``sphere`` and ``cylinder`` blocks.
        source: file the parameters came from, for error messages.
        forward_speed_damping: (6, 6) ``D_F`` (N s/m per m/s of surge), UUV
            Simulator's ``linear_damping_forward_speed`` with the physical
            sign: linear damping that grows with the surge speed
            (``HydrodynamicModel.cc`` lines 474-477). Not checked for sign:
            ``D_L + u D_F`` dissipates only for the surge speeds
            :meth:`dissipative_surge_speeds` gives. Zero by default.
    """

    link: str
    added_mass: np.ndarray
    linear_damping: np.ndarray
    quadratic_damping: np.ndarray
    volume: float
    center_of_buoyancy: np.ndarray
    placement: pin.SE3 = field(default_factory=pin.SE3.Identity)
    source: str = "<memory>"
    forward_speed_damping: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))

    def __post_init__(self):
        set_ = object.__setattr__
        if not isinstance(self.link, str) or not self.link:
            raise ParameterError("must be a link's name (a string)", source=self.source, field="link", value=self.link)
        if not isinstance(self.placement, pin.SE3):
            raise self._error("placement", type(self.placement).__name__, "must be a pinocchio.SE3")
        set_(self, "added_mass", self._matrix("added_mass", self.added_mass))
        set_(self, "linear_damping", self._matrix("linear_damping", self.linear_damping))
        set_(self, "forward_speed_damping", self._matrix("linear_damping_forward_speed", self.forward_speed_damping))
        set_(self, "quadratic_damping", self._array("quadratic_damping", self.quadratic_damping, (6,)))
        set_(self, "center_of_buoyancy", self._array("center_of_buoyancy", self.center_of_buoyancy, (3,)))
        self._check_added_mass()
        self._check_damping()
        if (
            isinstance(self.volume, bool)
            or not isinstance(self.volume, (int, float, np.number))
            or not np.isfinite(self.volume)
            or self.volume < 0
        ):
            raise self._error("volume", self.volume, "must be a finite volume >= 0 m^3")

    # -- validation -------------------------------------------------------
    def _error(self, name: str, value, reason: str) -> ParameterError:
        return ParameterError(reason, source=self.source, field=f"link '{self.link}' <{name}>", value=value)

    def _array(self, name: str, value, shape) -> np.ndarray:
        check = vector if len(shape) == 1 else matrix
        array = check(
            value,
            shape[0] if len(shape) == 1 else shape,
            field=f"link '{self.link}' <{name}>",
            source=self.source,
            error=ParameterError,
        )
        array.setflags(write=False)
        return array

    def _matrix(self, name: str, value) -> np.ndarray:
        return self._array(name, value, (6, 6))

    def _check_added_mass(self):
        M = self.added_mass
        scale = max(np.abs(M).max(), 1.0)
        if np.abs(M - M.T).max() > _DEFINITENESS_RTOL * scale:
            raise self._error(
                "added_mass", M.tolist(), "is not symmetric (the fluid's kinetic energy 1/2 nu^T M_A nu defines it)"
            )
        smallest = np.linalg.eigvalsh(M).min()
        if smallest < -_DEFINITENESS_RTOL * scale:
            raise self._error(
                "added_mass", M.tolist(), f"is not positive semi-definite (smallest eigenvalue {smallest:.6g})"
            )

    def _check_damping(self):
        D = self.linear_damping
        scale = max(np.abs(D).max(), 1.0)
        smallest = np.linalg.eigvalsh(0.5 * (D + D.T)).min()
        if smallest < -_DEFINITENESS_RTOL * scale:
            raise self._error(
                "linear_damping",
                D.tolist(),
                f"would add energy: its symmetric part has eigenvalue {smallest:.6g} < 0",
            )
        if np.any(self.quadratic_damping < 0):
            raise self._error(
                "quadratic_damping", self.quadratic_damping.tolist(), "would add energy: a coefficient is < 0"
            )

    # -- as data ------------------------------------------------------------
    def to_dict(self) -> dict:
        """The body as JSON-able data (lists of numbers); :meth:`from_dict` reads it back exactly."""
        return {
            "link": self.link,
            "added_mass": self.added_mass.tolist(),
            "linear_damping": self.linear_damping.tolist(),
            "quadratic_damping": self.quadratic_damping.tolist(),
            "volume": float(self.volume),
            "center_of_buoyancy": self.center_of_buoyancy.tolist(),
            "placement": self.placement.homogeneous.tolist(),
            "source": self.source,
            "forward_speed_damping": self.forward_speed_damping.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> HydrodynamicBody:
        """A body from :meth:`to_dict`'s data (checked like any other).

        Raises:
            ParameterError: data that is not what :meth:`to_dict` writes.
        """
        keys = {
            "link",
            "added_mass",
            "linear_damping",
            "quadratic_damping",
            "volume",
            "center_of_buoyancy",
            "placement",
            "source",
        }
        # a body written before forward-speed damping was read has no such key: zero, as it was
        if not isinstance(data, dict) or set(data) - {"forward_speed_damping"} != keys:
            found = sorted(data) if isinstance(data, dict) else type(data).__name__
            raise ParameterError(
                f"must hold exactly the keys {', '.join(sorted(keys))}",
                source="HydrodynamicBody.from_dict",
                field="data",
                value=found,
            )
        values = dict(data)
        pose = matrix(
            values["placement"], (4, 4), field="placement", source="HydrodynamicBody.from_dict", error=ParameterError
        )
        rotation = pose[:3, :3]
        if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9) or not np.allclose(pose[3], [0, 0, 0, 1]):
            raise ParameterError(
                "must be a rigid transform (4x4 homogeneous, orthonormal rotation)",
                source="HydrodynamicBody.from_dict",
                field="placement",
                value=pose.tolist(),
            )
        values["placement"] = pin.SE3(pose)
        return cls(**values)

    # -- derived ----------------------------------------------------------
    def scaled(self, added_mass: float = 1.0, damping: float = 1.0, volume: float = 1.0) -> HydrodynamicBody:
        """The same body with its coefficients multiplied, for model-error studies.

        ``M_A`` is multiplied by ``added_mass``, ``D_L``, ``D_F`` and ``d_Q`` by
        ``damping``, and the volume (so the buoyancy, ``rho V g``) by
        ``volume``; the centre of buoyancy and the frame ``h`` stay. The
        scales are plain positive numbers, checked by the caller
        (:meth:`uvms_pin.robot.Robot.perturbed`); the result is checked like
        any body.
        """
        return replace(
            self,
            added_mass=added_mass * self.added_mass,
            linear_damping=damping * self.linear_damping,
            quadratic_damping=damping * self.quadratic_damping,
            forward_speed_damping=damping * self.forward_speed_damping,
            volume=volume * self.volume,
        )

    def dissipative_surge_speeds(self) -> tuple[float, float]:
        """The relative surge speeds ``u`` (m/s) at which the linear damping ``D_L + u D_F`` dissipates.

        That is the interval (it holds 0, since ``D_L`` is checked) where the
        symmetric part of ``D_L + u D_F`` is positive semi-definite; the
        quadratic damping dissipates at every speed. ``(-inf, inf)`` without
        ``D_F``. Found by bisection on the smallest eigenvalue, which is
        concave in ``u``, out to ``_FASTEST`` m/s (beyond it: infinite).
        """
        A, B = (0.5 * (D + D.T) for D in (self.linear_damping, self.forward_speed_damping))
        if not np.any(B):
            return (-np.inf, np.inf)
        return (-_dissipative_reach(A, -B) or 0.0, _dissipative_reach(A, B))

    def transported(self, h_to_frame: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
        """``M_A`` and ``D_L`` moved from ``h`` to another frame ``f``.

        Args:
            h_to_frame: pose of ``h`` in ``f`` (``fMh``: maps ``h``
                coordinates to ``f`` coordinates).

        Returns:
            ``(X^T M_A X, X^T D_L X)`` with ``X`` the 6x6 motion transform
            taking a twist in ``f`` to the same twist in ``h``.
        """
        X = h_to_frame.inverse().action
        return X.T @ self.added_mass @ X, X.T @ self.linear_damping @ X


def _dissipative_reach(A: np.ndarray, B: np.ndarray) -> float:
    """The largest ``t >= 0`` (up to ``_FASTEST``, else inf) with ``A + t B`` positive semi-definite (A is)."""

    def dissipates(t: float) -> bool:
        scale = max(1.0, np.abs(A).max() + t * np.abs(B).max())
        return np.linalg.eigvalsh(A + t * B).min() >= -_DEFINITENESS_RTOL * scale

    if dissipates(_FASTEST):
        return np.inf
    low, high = 0.0, _FASTEST
    for _ in range(80):  # the interval halves each time: 1e3 / 2^80 m/s
        middle = 0.5 * (low + high)
        low, high = (middle, high) if dissipates(middle) else (low, middle)
    return 0.0 if low < 1e-9 else low
