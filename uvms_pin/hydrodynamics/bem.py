"""Added mass of a submerged rigid body from its surface mesh, by the boundary element method.

The body is fully submerged in an unbounded ideal fluid (no free surface, no
sea bottom): capytaine (Ancellin & Dias 2019, a BEM solver of linear
potential flow) solves the six radiation problems of the rigid body with
``free_surface = water_depth = inf``, where the added mass does not depend on
the frequency. The settings are the ones measured to be accurate here
(docs/hydrodynamics.md, "Added mass from a mesh"):

* the direct boundary integral equation (``method="direct"``): the default
  indirect (source) method came out 2.5-5 % high on a sphere;
* the Rankine kernel alone, ``Delhommeau(tabulation_nr=0, tabulation_nz=0)``:
  an unbounded fluid never reads the wave part's tabulation (16 s to build).

Resolution. A mesh is solved at two resolutions, about ``panels / 4`` and
``panels`` triangles (a coarser mesh is refined by splitting its long edges,
a finer one decimated by quadric error, trimesh and fast-simplification),
and the two are extrapolated to zero panel size (Richardson, with the
``O(h^2) = O(1/N)`` convergence of flat constant panels, which the two
sphere resolutions show). The difference of the two is the error estimate.
At the default 600 panels the diagonal terms of a sphere and of prolate
spheroids come within 0.6 % of the closed forms (tests/test_bem.py).

Every result is cached on disk by the mesh's content and the settings
(:func:`cache_directory`), so a second estimate of the same mesh is a file read.

capytaine and trimesh are the ``bem`` extra: ``pip install 'uvms-pin[bem]'``.
capytaine 3.0.0's wheel and source files are Apache-2.0 (its LICENSE file and
every file header); the ``__license__ = "GPL-3.0"`` string left in its
``__about__.py`` predates the relicensing.

References:
    M. Ancellin and F. Dias, Capytaine: a Python-based linear potential flow
    solver, Journal of Open Source Software 4(36), 1341, 2019.
    J. N. Newman, *Marine Hydrodynamics*, MIT Press, 1977, sec. 4.13-4.15.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..validation import integer, warn

__all__ = ["BEM_EXTRA", "DEFAULT_PANELS", "AddedMass", "added_mass", "cache_directory", "panel_mesh"]

#: How to install what this module needs.
BEM_EXTRA = "pip install 'uvms-pin[bem]'"
#: Triangles of the finer of the two meshes solved. 600 brings a sphere and prolate spheroids
#: (2:1, 5:1) within 0.6 % on every diagonal term after extrapolation (1000 within 0.5 %); the
#: solve's LU grows as N^3, and 800 already took the Bravo 7's nine links from 4 s to 11 s.
DEFAULT_PANELS = 600
#: The fewest panels taken: below about 40 triangles no closed body's flow is resolved.
FEWEST_PANELS = 40
#: The environment variable that moves the cache.
CACHE_VARIABLE = "UVMS_PIN_CACHE"
#: Bumped whenever what a cached file holds, or how it is computed, changes.
_CACHE_FORMAT = 2
_DOFS = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")


def _libraries():
    """capytaine and trimesh, imported on first use."""
    try:
        import capytaine
        import threadpoolctl  # noqa: F401  (capytaine's n_threads needs it)
        import trimesh
    except ImportError as exc:
        raise ImportError(f"added mass from a mesh needs capytaine, threadpoolctl and trimesh: {BEM_EXTRA}") from exc
    return capytaine, trimesh


@dataclass(frozen=True)
class AddedMass:
    """The added mass of one body, about a point, in the axes of its mesh.

    Attributes:
        matrix: (6, 6) ``M_A`` about ``centre`` (kg, kg m, kg m^2), linear
            before angular, symmetric (the mean of the solver's matrix and
            its transpose).
        error: (6, 6) estimated error of each entry (same units): a third
            of the difference between the two resolutions.
        centre: (3,) the point the rotations are about (m, mesh frame).
        panels: triangles of the finer mesh solved.
        coarse_panels: triangles of the coarser one.
        seconds: time the two solves took (0 when read from the cache).
        cached: whether the result came from the cache.
    """

    matrix: np.ndarray
    error: np.ndarray
    centre: np.ndarray
    panels: int
    coarse_panels: int
    seconds: float
    cached: bool = False

    def relative_error(self) -> np.ndarray:
        """(6,) estimated error of each diagonal term as a fraction of it (0 where the term is 0)."""
        diagonal = np.abs(np.diag(self.matrix))
        return np.divide(np.diag(self.error), diagonal, out=np.zeros(6), where=diagonal > 0)


def cache_directory() -> Path:
    """Where results are kept: ``$UVMS_PIN_CACHE``, else ``$XDG_CACHE_HOME/uvms-pin/bem``,
    else ``~/.cache/uvms-pin/bem``."""
    if os.environ.get(CACHE_VARIABLE):
        return Path(os.environ[CACHE_VARIABLE]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base).expanduser() / "uvms-pin" / "bem"


#: The largest volume change a decimation may make and still stand for the body: a sphere or
#: spheroid decimated to 150 triangles is 3-4 % short of its volume (the sag of flat panels, a
#: discretisation error the extrapolation removes); a decimation that folds the flat facets of a
#: CAD convex hull loses 20-45 % (measured on the Bravo 7's hulls).
FAITHFUL_VOLUME_CHANGE = 0.1
#: Panel counts tried, as multiples of the one asked, before a decimation is given up.
_DECIMATION_STEPS = (1.0, 1.5, 2.0)


def panel_mesh(mesh, panels: int, name: str = "mesh"):
    """``mesh`` (a closed ``trimesh.Trimesh``) as about ``panels`` triangles for the BEM.

    A mesh with fewer triangles is refined on its own surface: split
    uniformly, then by bisecting its longest edges (trimesh's
    ``subdivide_to_size``, a shared midpoint per edge, so the surface and its
    closure are kept exactly), to as many triangles as fit in ``panels``. A
    finer one is decimated by quadric error (fast-simplification), at unit
    size so the result does not depend on units or position; a decimation
    that is not closed or changes the volume by more than
    :data:`FAITHFUL_VOLUME_CHANGE` has folded, and more triangles are kept
    (up to twice ``panels``), else the mesh itself if it has no more than
    four times ``panels``, else the least wrong decimation, with a warning
    that names the mesh (``name``).
    """
    if len(mesh.faces) <= panels:
        return _refined(mesh, panels)
    counts = [int(step * panels) for step in _DECIMATION_STEPS if step * panels < len(mesh.faces)]
    tried = [_decimated(mesh, count) for count in counts]
    faithful = [d for d in tried if d.is_watertight and _volume_change(d, mesh) <= FAITHFUL_VOLUME_CHANGE]
    if faithful:
        return faithful[0]
    if len(mesh.faces) <= 4 * panels:
        return mesh
    best = min(tried, key=lambda d: _volume_change(d, mesh))  # len(mesh.faces) > 4 panels: all three tried
    warn(
        f"{name}: no decimation of its {len(mesh.faces)} triangles to {len(tried[0].faces)}-"
        f"{len(tried[-1].faces)} panels is closed with its volume kept within {FAITHFUL_VOLUME_CHANGE:.0%}; "
        f"the one taken ({len(best.faces)} panels{'' if best.is_watertight else ', not closed'}) changes "
        f"its volume by {_volume_change(best, mesh):.1%}: a larger panels= decimates less"
    )
    return best


def _volume_change(panelled, mesh) -> float:
    return abs(float(panelled.volume) / float(mesh.volume) - 1.0)


def _refined(mesh, panels: int):
    """``mesh`` split to the most triangles not above ``panels``: uniformly (each triangle into four at
    its edges' midpoints) while four times as many fit, then by bisecting its longest edges."""
    _, trimesh = _libraries()
    vertices, faces = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
    while 4 * len(faces) <= panels:
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
    best = trimesh.Trimesh(vertices, faces, process=True)
    # edges below sqrt(A / N) leave triangles below sqrt(3)/4 A / N: more than N of them
    low, high = np.sqrt(best.area / panels), float(best.edges_unique_length.max())
    # the edge bound is bisected in log: 12 halvings pin it to a factor 1.001 of the count's step
    for _ in range(12 if len(faces) < panels else 0):
        bound = np.sqrt(low * high)
        split_vertices, split_faces = trimesh.remesh.subdivide_to_size(vertices, faces, max_edge=bound, max_iter=64)
        if len(split_faces) <= panels:
            high, best = bound, trimesh.Trimesh(split_vertices, split_faces, process=True)
        else:
            low = bound
    return best


def _decimated(mesh, panels: int):
    """``mesh`` decimated by quadric error to ``panels`` triangles, at unit size about its centre."""
    _, trimesh = _libraries()
    vertices = np.asarray(mesh.vertices, float)
    offset, size = vertices.mean(axis=0), np.ptp(vertices, axis=0).max()
    unit = trimesh.Trimesh((vertices - offset) / size, np.asarray(mesh.faces), process=True)
    try:
        decimated = unit.simplify_quadric_decimation(face_count=panels)
    except ImportError as exc:
        raise ImportError(f"decimating a fine mesh needs fast-simplification: {BEM_EXTRA}") from exc
    return trimesh.Trimesh(decimated.vertices * size + offset, decimated.faces, process=True)


def _solve(mesh, centre: np.ndarray) -> np.ndarray:
    """The (6, 6) added mass per unit fluid density (m^3, m^4, m^5) of ``mesh`` about ``centre``.

    The six problems share one matrix, built and LU-factored once (capytaine's
    engine keeps the last one). They are solved one by one rather than through
    ``solve_all``, whose memory monitor joins a thread polling every 0.2 s
    (1.9 s of the Bravo 7's 18 solves), and on one BLAS thread
    (threadpoolctl, through capytaine's ``n_threads``): a 600-panel LU takes
    13 ms on one thread and 190-210 ms on OpenBLAS's default threads on a
    loaded machine; on an idle one, more threads save a few ms.
    """
    cpt, _ = _libraries()
    body = cpt.FloatingBody(
        mesh=cpt.Mesh(vertices=np.asarray(mesh.vertices), faces=np.asarray(mesh.faces)),
        dofs=cpt.rigid_body_dofs(rotation_center=centre),
    )
    solver = cpt.BEMSolver(
        engine=cpt.DefaultMatrixEngine(green_function=cpt.Delhommeau(tabulation_nr=0, tabulation_nz=0)),
        method="direct",
    )
    results = [
        solver.solve(
            cpt.RadiationProblem(
                body=body, radiating_dof=dof, free_surface=np.inf, water_depth=np.inf, rho=1.0, omega=np.inf
            ),
            keep_details=False,
            n_threads=1,
        )
        for dof in _DOFS
    ]
    # row = the force's dof, column = the radiating (moving) dof
    matrix = np.array([[result.added_mass[force] for result in results] for force in _DOFS], dtype=float)
    return 0.5 * (matrix + matrix.T)


def _key(mesh, centre: np.ndarray, panels: int) -> str:
    cpt, _ = _libraries()
    digest = hashlib.sha256()
    for array in (np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64), np.asarray(centre, float)):
        digest.update(np.ascontiguousarray(array).tobytes())
    settings = {"format": _CACHE_FORMAT, "panels": panels, "capytaine": cpt.__version__, "method": "direct"}
    digest.update(json.dumps(settings, sort_keys=True).encode())
    return digest.hexdigest()


def _read_cache(path: Path):
    try:
        with np.load(path) as data:
            return data["fine"], data["coarse"], int(data["panels"]), int(data["coarse_panels"])
    except (OSError, KeyError, ValueError):  # absent, or a partly written file: solve again
        return None


def _write_cache(path: Path, fine, coarse, panels: int, coarse_panels: int):
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez(partial, fine=fine, coarse=coarse, panels=panels, coarse_panels=coarse_panels)
    partial.replace(path)  # atomic: a reader sees the whole file or none


def added_mass(
    mesh, density: float, centre=None, panels: int = DEFAULT_PANELS, cache: bool = True, name: str = "mesh"
) -> AddedMass:
    """The added mass of a fully submerged rigid body in unbounded fluid.

    Args:
        mesh: a closed, outward-oriented ``trimesh.Trimesh`` (m); see
            :func:`uvms_pin.hydrodynamics.geometry.closed_mesh` for repairing one.
        density: fluid density rho (kg/m^3), > 0.
        centre: (3,) the point the rotations are about, in the mesh's frame
            (m); the mesh's centroid (its centre of buoyancy) by default.
        panels: triangles of the finer of the two meshes solved (>= 40).
        cache: read and write :func:`cache_directory`.
        name: what to call the mesh in a warning.

    Returns:
        The :class:`AddedMass`: the matrix extrapolated to zero panel size
        (``(4 M_fine - M_coarse) / 3`` for a fourfold finer mesh) and its error
        estimate (``|M_fine - M_coarse| / 3``), times rho; an eigenvalue below
        zero by less than the error estimate (the roll of a body of
        revolution) is set to zero.

    Raises:
        ParameterError: ``density`` not > 0, ``panels`` < 40, or a mesh that
            is not closed (the potential flow of an open surface has no body).
        ImportError: without the ``bem`` extra.
    """
    _, trimesh = _libraries()
    if not isinstance(mesh, trimesh.Trimesh):
        raise ParameterError("must be a trimesh.Trimesh", source="added_mass", field="mesh", value=type(mesh).__name__)
    if not mesh.is_watertight:
        raise ParameterError(
            "is not closed (watertight): repair or hull it first (geometry.closed_mesh)",
            source="added_mass",
            field="mesh",
            value=f"{len(mesh.faces)} faces",
        )
    if not (isinstance(density, (int, float, np.number)) and np.isfinite(density) and density > 0):
        raise ParameterError("must be a fluid density > 0 kg/m^3", source="added_mass", field="density", value=density)
    panels = integer(panels, field="panels", source="added_mass", error=ParameterError, minimum=FEWEST_PANELS)
    centre = np.asarray(mesh.center_mass if centre is None else centre, float)
    path = cache_directory() / f"{_key(mesh, centre, panels)}.npz"
    found = _read_cache(path) if cache else None
    cached, start = found is not None, time.perf_counter()
    if found is None:
        coarse_mesh = panel_mesh(mesh, max(panels // 4, FEWEST_PANELS // 4), name)
        fine_mesh = panel_mesh(mesh, panels, name)
        fine, coarse = _solve(fine_mesh, centre), _solve(coarse_mesh, centre)
        found = fine, coarse, len(fine_mesh.faces), len(coarse_mesh.faces)
        if cache:
            _write_cache(path, *found)
    fine, coarse, fine_panels, coarse_panels = found
    error = np.abs(fine - coarse) / _richardson_ratio(fine_panels, coarse_panels)
    return AddedMass(
        matrix=density * _semi_definite(_extrapolated(fine, coarse, fine_panels, coarse_panels), error),
        error=density * error,
        centre=centre,
        panels=fine_panels,
        coarse_panels=coarse_panels,
        seconds=0.0 if cached else time.perf_counter() - start,
        cached=cached,
    )


def _semi_definite(matrix: np.ndarray, error: np.ndarray) -> np.ndarray:
    """``matrix`` with its eigenvalues below zero, by no more than the error estimate, set to zero.

    A body of revolution has no added inertia about its own axis: the solver's
    value there is noise of either sign, and a negative one would make the
    matrix indefinite. A larger negative eigenvalue is no such noise (an
    inside-out or self-intersecting mesh) and is left for the caller's check.
    """
    values, vectors = np.linalg.eigh(matrix)
    tolerance = max(np.linalg.norm(error, 2), 1e-12 * np.abs(matrix).max())
    if values.min() >= 0 or values.min() < -tolerance:
        return matrix
    clipped = vectors @ np.diag(np.maximum(values, 0.0)) @ vectors.T
    return 0.5 * (clipped + clipped.T)


def _richardson_ratio(fine_panels: int, coarse_panels: int) -> float:
    """``N_fine / N_coarse - 1``, the divisor of Richardson's step for an error ``c / N`` (flat
    constant panels converge as ``h^2``); at least 1, which under-corrects (and over-states the
    error) when the two meshes differ by less than a factor 2."""
    return max(fine_panels / coarse_panels - 1.0, 1.0)


def _extrapolated(fine, coarse, fine_panels: int, coarse_panels: int) -> np.ndarray:
    """Richardson's extrapolation to ``1/N -> 0`` of two solutions with error ``c / N``."""
    return fine + (fine - coarse) / _richardson_ratio(fine_panels, coarse_panels)
