"""Ellipsoids: ``(x - c)^T (S S^T)^-1 (x - c) <= 1``, with ``S`` the semi-axes (a diagonal of lengths, or a matrix)."""

from __future__ import annotations

import numpy as np

from ..errors import RegionError
from .base import Drawable, Region, as_point, check_margin, check_size
from .objective import QuadraticObjective, axis_indices

__all__ = ["Ellipsoid"]


class Ellipsoid(Region):
    """``s^T W s - 1 <= 0`` with ``s = x - c`` and ``W = (S S^T)^-1``.

    Args:
        center: the centre, one value per axis.
        semi_axes: either the semi-axis lengths (one per axis, > 0, aligned
            with the axes) or a square matrix ``S`` whose columns are the
            semi-axes.
        axes: e.g. ``("x", "y", "z")``.
        gain: ``k_p``.
        name: label.
        margin: the potential acts on the ellipsoid scaled down about its
            centre until its shortest semi-axis is this much (m) shorter,
            which keeps it at least ``margin`` inside along that axis; less
            than the shortest semi-axis.
        potential: ``"paper"`` or ``"distance"`` (:data:`~uvms_pin.regions.objective.SHAPES`).
    """

    def __init__(
        self,
        center,
        semi_axes,
        axes=("x", "y", "z"),
        gain: float = 1.0,
        name: str = "ellipsoid",
        *,
        margin: float = 0.0,
        potential: str = "paper",
    ):
        indices = axis_indices(axes, name)
        n = len(indices)
        self.center, self.indices = as_point(center, n, name, "center"), indices
        try:
            S = np.asarray(semi_axes) if not isinstance(semi_axes, (str, bytes, dict)) else np.zeros(0, dtype=object)
        except ValueError:  # ragged rows
            S = np.zeros(0, dtype=object)
        if S.dtype.kind not in "iuf" or S.ndim > 2:
            raise RegionError(
                f"must be {n} semi-axis lengths or an invertible {n}x{n} matrix",
                source=name,
                field="semi_axes",
                value=semi_axes,
            )
        S = S.astype(float)
        if S.ndim <= 1:
            lengths = as_point(S, n, name, "semi_axes")
            if np.any(lengths <= 0):
                raise RegionError("lengths must be > 0", source=name, field="semi_axes", value=lengths.tolist())
            S = np.diag(lengths)
        elif S.shape != (n, n) or not np.all(np.isfinite(S)) or np.linalg.matrix_rank(S) < n:
            raise RegionError(f"must be an invertible {n}x{n} matrix", source=name, field="semi_axes", value=S.tolist())
        self.semi_axes = S
        check_size(float(np.abs(S).max()), name, "semi_axes")  # W = (S S^T)^-1 holds its square
        shortest = float(np.linalg.svd(S, compute_uv=False).min())
        self.margin = check_margin(margin, name, shortest, "shortest semi-axis")
        if self.margin == shortest:
            raise RegionError(
                f"must be less than the shortest semi-axis ({shortest:g})", source=name, field="margin", value=margin
            )
        c = np.zeros(6)
        c[list(indices)] = self.center

        def ellipsoid(scale):
            W = np.linalg.inv(S @ S.T) / scale**2
            A = np.zeros((6, 6))
            A[np.ix_(indices, indices)] = W

            def excess(offset):
                s = offset[..., list(indices)]
                radial = np.sqrt(np.einsum("...i,ij,...j->...", s, W, s))
                # distance to the surface along the ray from the centre: >= the true distance
                with np.errstate(divide="ignore", invalid="ignore"):
                    along = np.linalg.norm(s, axis=-1) * (1.0 - 1.0 / radial)
                return np.where(radial > 1.0, along, 0.0)

            return (QuadraticObjective(name, indices, gain, A, np.zeros(6), c, -1.0, excess, potential),)

        super().__init__(name, ellipsoid(1.0 - self.margin / shortest), ellipsoid(1.0) if self.margin else None)

    def drawables(self):
        return [Drawable("ellipsoid", self.indices, self.center, self.semi_axes)]
