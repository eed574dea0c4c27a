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

Resolution. A mesh is solved at three resolutions, about ``N / 4``, ``N / 2``
and ``N`` triangles, with ``N = panels``, or twice the mesh's own triangles
for a CAD mesh of up to ``2 panels`` (:func:`finest_panels`): a coarser mesh
is refined by splitting its long edges, a finer one decimated by quadric
error (trimesh, fast-simplification). The value is Richardson's
extrapolation from the coarsest to the finest at the ``O(1/N)`` order of
flat constant panels; its estimated error comes from all three, by the grid
convergence index (GCI) of Roache (1998) in the procedure of Celik et al.
(2008): the apparent order of convergence and a safety factor of 1.25 where
the three converge monotonically, and Roache's factor 3 at the formal order
where they do not (:func:`convergence`). Each group of diagonal terms,
translational and rotational, reports its largest (:meth:`AddedMass.term_errors`).
Measured against 2400-panel solutions and closed forms (docs/hydrodynamics.md,
"How far to trust them"), it bounds the error on the sphere, spheroids, a
random hull and the Bravo 7's nine hulls, where the former two-resolution
estimate was up to ten times too small; on the hulls it is pessimistic, 5-25 %
for errors of 1-6 %.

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
    P. J. Roache, *Verification and Validation in Computational Science and
    Engineering*, Hermosa, 1998, ch. 5 (the GCI and its safety factors).
    I. B. Celik et al., Procedure for estimation and reporting of
    uncertainty due to discretization in CFD applications, Journal of Fluids
    Engineering 130(7), 078001, 2008.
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

__all__ = ["BEM_EXTRA", "DEFAULT_PANELS", "AddedMass", "added_mass", "cache_directory", "convergence", "panel_mesh"]

#: How to install what this module needs.
BEM_EXTRA = "pip install 'uvms-pin[bem]'"
#: Triangles of the finest of the three meshes solved (see docs/hydrodynamics.md for the choice).
DEFAULT_PANELS = 600
#: A rotational term below this fraction of the body's scale ``m l^2`` is a zero (:meth:`AddedMass.term_errors`).
NEGLIGIBLE = 1e-3
#: A mesh with more triangles than this many times ``panels`` is decimated to ``panels``; one with
#: fewer is the body as drawn, and its finest mesh is split from every one of its triangles
#: (:func:`finest_panels`).
DRAWN = 2
#: The three meshes' panels, as divisors of the finest's: a refinement ratio of 2 in panels
#: (sqrt 2 in panel size) between neighbours, the least Celik et al. (2008) advise (1.3 in size).
LEVELS = (4, 2, 1)
#: The formal order of flat constant panels in panel size h (error ~ h^2 ~ 1/N), the largest
#: apparent order believed: a larger one is a coincidence of the three meshes.
FORMAL_ORDER = 2.0
#: The smallest apparent order taken as convergence (error ~ h, half the formal order); a slower
#: one is not yet the asymptotic range (Roache 1998), and is treated as not converging.
SLOWEST_ORDER = 1.0
#: Roache's (1998) safety factors of the GCI: 1.25 when three meshes give an apparent order, 3 when
#: the order is not observed (two meshes, or three that do not converge monotonically).
SAFETY_OBSERVED, SAFETY_ASSUMED = 1.25, 3.0
#: The fewest panels taken: below about 40 triangles no closed body's flow is resolved.
FEWEST_PANELS = 40
#: The environment variable that moves the cache.
CACHE_VARIABLE = "UVMS_PIN_CACHE"
#: Bumped whenever what a cached file holds, or how it is computed, changes.
_CACHE_FORMAT = 3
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
        error: (6, 6) estimated error of each entry (same units), the GCI
            of :func:`convergence`.
        centre: (3,) the point the rotations are about (m, mesh frame).
        density: the fluid density the matrix is for (kg/m^3).
        panels: triangles of the finest mesh solved.
        levels: triangles of the three meshes, coarsest first.
        seconds: time the three solves took (0 when read from the cache).
        cached: whether the result came from the cache.
    """

    matrix: np.ndarray
    error: np.ndarray
    centre: np.ndarray
    density: float
    panels: int
    levels: tuple[int, int, int]
    seconds: float
    cached: bool = False

    def relative_error(self) -> np.ndarray:
        """(6,) estimated error of each diagonal term as a fraction of it: the largest of its group's
        (translational, rotational) terms, NaN for a negligible one (:meth:`term_errors`)."""
        terms = self.term_errors()
        return np.array([terms["translational"]] * 3 + [terms["rotational"]] * 3)

    def significant(self) -> np.ndarray:
        """(6,) whether each diagonal term counts: the translations, and the rotations above
        :data:`NEGLIGIBLE` of ``m l^2`` (:meth:`term_errors`)."""
        diagonal = np.abs(np.diag(self.matrix))
        largest = diagonal[:3].max()
        return np.r_[np.ones(3, bool), diagonal[3:] > NEGLIGIBLE * largest * (largest / self.density) ** (2.0 / 3.0)]

    def term_errors(self) -> dict:
        """``{"translational": e, "rotational": e}``: the largest estimated error of a group's diagonal
        terms, each as a fraction of the term; NaN for the rotations if all are negligible.

        Every term of a group is solved on the same panels, so each shows the same discretisation
        error: one whose three values happen to agree (a sphere's sway: within 0.1 % at 150, 300
        and 600 panels, 0.4 % off ``1/2 rho V``) is given its group's largest. A rotational term
        below :data:`NEGLIGIBLE` of ``m l^2`` (``m`` the largest translational term, ``l`` the
        body's size ``(m / rho)^(1/3)``, from the matrix per unit density) is the zero of a body of
        revolution about its axis, solver noise, and is left out.
        """
        diagonal, error = np.abs(np.diag(self.matrix)), np.diag(self.error)
        relative = np.divide(error, diagonal, out=np.full(6, np.nan), where=diagonal > 0)
        rotations = relative[3:][self.significant()[3:]]
        return {
            "translational": float(np.nanmax(relative[:3])),
            "rotational": float(rotations.max()) if rotations.size else float("nan"),
        }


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


def finest_panels(mesh, panels: int) -> int:
    """Triangles of the finest of the three meshes solved: ``panels``, or twice the mesh's own if it
    has between ``panels / 2`` and ``DRAWN panels``.

    A CAD mesh's panels are its facets: long slivers fanned over flat faces,
    whose error neither the mesh nor its decimations show, as they keep the
    slivers (a random hull of a sphere: itself and its decimations agree to
    0.3 %, its refinements move 1 %; docs/hydrodynamics.md). So such a mesh is
    solved split (each triangle at least once) as well as at and below its
    own resolution, and the three show the slivers' error. A finer mesh (a
    smooth body's tessellation) is decimated, which converges as its
    resolution grows.
    """
    faces = len(mesh.faces)
    return 2 * faces if panels < 2 * faces <= 2 * DRAWN * panels else panels


def _solve(mesh, centre: np.ndarray) -> np.ndarray:
    """The (6, 6) added mass per unit fluid density (m^3, m^4, m^5) of ``mesh`` about ``centre``.

    capytaine's direct method (``BEMSolver._solve``, ``method="direct"``) for
    the six radiation problems at once: its engine builds the single-layer
    ``S`` and double-layer ``D`` matrices of the Rankine kernel, and
    ``D phi = S n`` is solved for the six generalised normals ``n`` (the
    columns) with one LU factorisation. At infinite frequency capytaine's
    added mass is ``-sum_f phi_j n_i A_f`` (its ``integrate_pressure``, over
    ``omega^2``). The same numbers as six ``BEMSolver.solve`` calls, to
    round-off (tests/test_bem.py), without their per-problem overhead: a
    1200-panel body in 0.5 s instead of 1.2 s. On one BLAS thread
    (threadpoolctl): a 600-panel LU took 13 ms on one thread and 190-210 ms
    on OpenBLAS's default threads on the loaded machine.
    """
    cpt, _ = _libraries()
    from scipy.linalg import lu_factor, lu_solve
    from threadpoolctl import threadpool_limits

    # capytaine's cleaning (merging vertices, dropping faces of no area: 1 s of the Bravo 7's 4 s of
    # CPU) only where a face has no area; trimesh has merged the vertices
    degenerate = bool(np.any(mesh.area_faces <= 1e-12 * mesh.area))
    body = cpt.FloatingBody(
        mesh=cpt.Mesh(vertices=np.asarray(mesh.vertices), faces=np.asarray(mesh.faces), auto_clean=degenerate),
        dofs=cpt.rigid_body_dofs(rotation_center=centre),
    )
    panels = body.mesh
    normals = np.stack(
        [np.sum(body.dofs[dof].evaluate_motion(panels) * panels.faces_normals, axis=1) for dof in _DOFS], axis=1
    )
    engine = cpt.DefaultMatrixEngine(green_function=cpt.Delhommeau(tabulation_nr=0, tabulation_nz=0))
    with threadpool_limits(limits=1):
        single, double = engine.build_matrices(
            panels,
            panels,
            free_surface=np.inf,
            water_depth=np.inf,
            wavenumber=np.inf,
            adjoint_double_layer=False,
            diagonal_term_in_double_layer=True,
        )
        potential = lu_solve(lu_factor(double, overwrite_a=True), single @ normals)
    # row = the force's dof, column = the radiating (moving) dof
    matrix = -(normals * panels.faces_areas[:, None]).T @ np.real(potential)
    return 0.5 * (matrix + matrix.T)


def convergence(solutions, panels) -> tuple[np.ndarray, np.ndarray]:
    """Richardson's extrapolation of three solutions and its estimated error, entry by entry.

    The value is Richardson's extrapolation at the formal order from the
    coarsest to the finest, ``M3 + (M3 - M1) / ((r21 r32)^2 - 1)``: over the
    whole span it is the least sensitive to one mesh's chance agreement (a
    2:1 spheroid's yaw term, within 0.5 % of Lamb's; extrapolating from the
    two finer ones at the apparent order left it 1.1 % off). The error is the
    grid convergence index (GCI) of the finest mesh, by the procedure of
    Celik et al. (2008) on the panel size ``h ~ N^-1/2``:
    with ``e21 = M2 - M1`` and ``e32 = M3 - M2`` (coarsest first) and the
    refinement ratios ``r21 = h1 / h2``, ``r32 = h2 / h3``, an entry that
    converges monotonically (``e21 e32 > 0``) has the apparent order ``p`` of
    ``p ln r32 = ln abs(e21 / e32) + ln((r32^p - 1) / (r21^p - 1))``, solved
    by fixed-point iteration (an entry whose changes grow has no positive
    solution and is not converging). When ``p`` is at least
    :data:`SLOWEST_ORDER`, it is capped at
    :data:`FORMAL_ORDER` and the error is ``1.25 abs(e32) / (r32^p - 1)``
    (Roache 1998). Otherwise (oscillating, diverging or slower than first
    order: not yet in the asymptotic range) it is Roache's GCI with the
    formal order and safety factor 3 on the largest change,
    ``3 max(abs(e21), abs(e32)) / (r32^2 - 1)``. The GCI bounds the finest
    mesh's error; the value reported is not claimed closer than its own step
    from the finest, ``abs(value - M3)``, the larger of the two is the error
    (a series faster than the formal order is over-corrected by that step),
    and the table of docs/hydrodynamics.md checks it on bodies.

    Args:
        solutions: (3, ...) the solutions, coarsest first.
        panels: (3,) their panel counts, increasing.

    Returns:
        The extrapolated values and their estimated errors (>= 0), each shaped as one solution.
    """
    coarse, middle, fine = (np.asarray(m, float) for m in solutions)
    if not panels[0] < panels[1] < panels[2]:  # a decimation that folded kept as many panels as the next
        return _two_meshes(coarse, fine, panels[2] / panels[0])
    r21, r32 = np.sqrt(panels[1] / panels[0]), np.sqrt(panels[2] / panels[1])
    e21, e32 = middle - coarse, fine - middle
    monotone = e21 * e32 > 0
    ratio = np.divide(np.abs(e21), np.abs(e32), out=np.ones_like(e21), where=monotone)
    order = np.log(ratio) / np.log(r32)  # exact for equal ratios
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # a diverging entry's order is left < 0
        for _ in range(50):  # a contraction for refinement ratios near each other: converges in a few steps
            bounded = np.clip(order, 1e-6, 50.0)  # r^50 > 1e7: any larger order is as fast
            order = np.nan_to_num((np.log(ratio) + np.log((r32**bounded - 1.0) / (r21**bounded - 1.0))) / np.log(r32))
        bounded = np.clip(order, 1e-6, 50.0)
        model = r32**bounded * (r21**bounded - 1.0) / (r32**bounded - 1.0)  # e21 / e32 for an error c h^p
    consistent = np.abs(np.log(ratio) - np.log(model)) < 1e-9
    converging = monotone & consistent & (order >= SLOWEST_ORDER)
    gain = r32 ** np.minimum(np.where(converging, order, FORMAL_ORDER), FORMAL_ORDER) - 1.0
    value = fine + (fine - coarse) / ((r21 * r32) ** FORMAL_ORDER - 1.0)
    assumed = SAFETY_ASSUMED * np.maximum(np.abs(e21), np.abs(e32)) / (r32**FORMAL_ORDER - 1.0)
    error = np.where(converging, SAFETY_OBSERVED * np.abs(e32) / gain, assumed)
    return value, np.maximum(error, np.abs(value - fine))


def _two_meshes(coarse: np.ndarray, fine: np.ndarray, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Richardson at the formal order and Roache's two-mesh GCI (safety factor 3) of meshes
    ``ratio`` times apart in panels; with a single distinct mesh, nothing is known of the error,
    and it is set to the whole value."""
    if ratio <= 1.0:
        return fine, np.abs(fine)
    gain = ratio ** (FORMAL_ORDER / 2.0) - 1.0
    return fine + (fine - coarse) / gain, SAFETY_ASSUMED * np.abs(fine - coarse) / gain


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
            return data["solutions"], tuple(int(n) for n in data["levels"])
    except (OSError, KeyError, ValueError):  # absent, or a partly written file: solve again
        return None


def _write_cache(path: Path, solutions, levels):
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez(partial, solutions=solutions, levels=levels)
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
        panels: triangles of the finest of the three meshes solved (>= 40), or
            more for a mesh of between ``panels / 2`` and ``2 panels`` triangles
            (:func:`finest_panels`).
        cache: read and write :func:`cache_directory`.
        name: what to call the mesh in a warning.

    Returns:
        The :class:`AddedMass`: the matrix and its estimated error from the
        three resolutions (:func:`convergence`), times rho; an eigenvalue
        below zero by less than the error estimate (the roll of a body of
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
        finest = finest_panels(mesh, panels)
        meshes = [panel_mesh(mesh, max(finest // divisor, FEWEST_PANELS // divisor), name) for divisor in LEVELS]
        found = np.array([_solve(m, centre) for m in meshes]), tuple(len(m.faces) for m in meshes)
        if cache:
            _write_cache(path, *found)
    solutions, levels = found
    matrix, error = convergence(solutions, levels)
    return AddedMass(
        matrix=density * _semi_definite(0.5 * (matrix + matrix.T), error),
        error=density * error,
        centre=centre,
        density=float(density),
        panels=levels[-1],
        levels=levels,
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
