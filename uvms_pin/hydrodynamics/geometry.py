"""Hydrodynamic parameters of a URDF link from its ``<collision>`` geometry.

Each collision element becomes a closed surface in the link frame: a mesh
file (STL, OBJ, DAE, through trimesh) with its ``scale`` and ``origin``, or a
``box`` or ``cylinder`` primitive meshed by trimesh (a cylinder with
:data:`CYLINDER_SECTIONS` sides). Then, all in the link frame, about the
link origin (the convention of a UUV Simulator ``fossen`` block):

* volume and centre of buoyancy: the closed mesh's (trimesh). A mesh that
  is not watertight is repaired (holes filled), or replaced by its convex
  hull, with a warning naming it and the volume's change;
* added mass: the boundary element method (:mod:`.bem`) about the centre of
  buoyancy, moved to the link origin by the exact rigid transport of a
  spatial inertia, ``X^T M_A X`` (Featherstone 2008, sec. 2.16); a sphere
  primitive takes the closed form ``1/2 rho V`` (Newman 1977, sec. 4.13);
* quadratic drag ``1/2 rho C_D A_i`` along each link axis, with ``A_i``
  the projected area ``1/2 sum_f A_f |n_f . e_i|`` (the silhouette of a
  convex body; a concave one's overlapping parts count twice) and ``C_D``
  from :data:`DRAG_COEFFICIENTS` by shape class;
* rotational drag by strip integration over the mesh: each triangle at
  distance ``r`` from an axis through the link origin, turning at ``w``,
  meets the water at ``w r`` with its area projected on that flow, so
  ``d_Q = 1/2 rho C_D sum_f 1/2 A_f |n_f . t_f| r_f^3`` (``t_f`` the
  direction of the flow). For a cylinder about a transverse axis this is
  the strip formula of :func:`.shapes.cylinder`, ``1/2 rho C_D 2 r L^4 / 32``;
* linear damping: zero. Potential flow has none, and the skin friction of
  a link at an arm's speeds is far below its pressure drag; a file that
  needs some gives it in its block.

Several collision elements on one link are summed: their interaction
through the water is neglected (strip theory, as between links).

References:
    DNV-RP-H103, *Modelling and Analysis of Marine Operations*, Det Norske
    Veritas, 2011, Appendix B (drag coefficients).
    S. F. Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 3.
    R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer, 2008.
    J. N. Newman, *Marine Hydrodynamics*, MIT Press, 1977.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import DescriptionError, ModelFileNotFoundError, ParameterError
from ..validation import warn
from . import bem, shapes
from .body import HydrodynamicBody

__all__ = [
    "CYLINDER_SECTIONS",
    "DRAG_COEFFICIENTS",
    "STRIPS",
    "LinkEstimate",
    "closed_mesh",
    "collision_surfaces",
    "estimate_link",
    "projected_areas",
    "rotational_drag",
    "transported",
]

#: Drag coefficient by shape class, each on its own projected area (subcritical flow).
#: sphere: DNV-RP-H103 App. B and Hoerner ch. 3 (0.47-0.5); cylinder: cross-flow of a finite
#: cylinder (:data:`.shapes.CYLINDER_CROSSFLOW_DRAG_COEFFICIENT`), and axial flow 0.9-1.1 for
#: length/diameter 1-4 (DNV-RP-H103 App. B), so 1.0 on every axis; box and mesh: a cube face on
#: (DNV-RP-H103 App. B, 1.05), the bluff body an arm link's casing is closest to.
DRAG_COEFFICIENTS = {
    "sphere": shapes.SPHERE_DRAG_COEFFICIENT,
    "cylinder": shapes.CYLINDER_CROSSFLOW_DRAG_COEFFICIENT,
    "box": 1.05,
    "mesh": 1.05,
}
#: Sides of a cylinder primitive's mesh: its volume is then 0.16 % short of pi r^2 L
#: (``sin(2 pi / n) n / (2 pi)``), within the BEM's own error.
CYLINDER_SECTIONS = 64
#: Strips per bounding-box diagonal in the rotational drag's integral: its error falls as
#: ``1/STRIPS^2`` (the midpoint rule), 0.1 % at 40 on the slender cylinder of tests/test_bem.py.
STRIPS = 40


@dataclass(frozen=True)
class Surface:
    """One collision element as a closed surface in the link frame.

    Attributes:
        kind: ``"mesh"``, ``"box"``, ``"cylinder"`` or ``"sphere"``.
        name: what to call it in messages (the mesh file, or the primitive and its sizes).
        mesh: the closed ``trimesh.Trimesh`` in the link frame (m).
        radius: a sphere's radius (m), else None.
    """

    kind: str
    name: str
    mesh: object
    radius: float | None = None


@dataclass(frozen=True)
class LinkEstimate:
    """The parameters of one link and where each comes from.

    Attributes:
        body: the :class:`HydrodynamicBody`, in the link frame about the link
            origin (placement identity), physical signs.
        sources: for each block tag (``volume``, ``center_of_buoyancy``,
            ``added_mass``, ``linear_damping``, ``quadratic_damping``), how
            its numbers were obtained: method, panels, estimated error, source.
        seconds: time the BEM solves took (0 when all came from the cache).
    """

    body: HydrodynamicBody
    sources: dict
    seconds: float


def _libraries():
    try:
        import trimesh
    except ImportError as exc:
        raise ImportError(f"hydrodynamics from geometry need trimesh: {bem.BEM_EXTRA}") from exc
    return trimesh


def _floats(element: ET.Element, attribute: str, default: str, count: int, source: str, where: str) -> np.ndarray:
    text = element.get(attribute, default) if element is not None else default
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        values = np.array([])
    if values.size == 1 and count == 3 and attribute == "scale":
        values = np.repeat(values, 3)
    if values.size != count or not np.all(np.isfinite(values)):
        raise DescriptionError(
            f"must be {count} finite numbers", source=source, field=f"{where} {attribute}", value=text
        )
    return values


def _origin(collision: ET.Element, source: str, where: str) -> pin.SE3:
    origin = collision.find("origin")
    xyz = _floats(origin, "xyz", "0 0 0", 3, source, f"{where} <origin>")
    rpy = _floats(origin, "rpy", "0 0 0", 3, source, f"{where} <origin>")
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz)


def _size(element: ET.Element, attribute: str, source: str, where: str, count: int = 1) -> np.ndarray:
    values = _floats(element, attribute, "", count, source, f"{where} <{element.tag}>")
    if np.any(values <= 0) or np.any(values > shapes.LARGEST_SIZE):
        raise ParameterError(
            f"must be in (0, {shapes.LARGEST_SIZE:g}] m",
            source=source,
            field=f"{where} <{element.tag}> {attribute}",
            value=element.get(attribute),
        )
    return values


def resolve(filename: str, package_dirs, source: str, where: str) -> Path:
    """A mesh file: ``package://`` under one of ``package_dirs``, else as given or relative to one of them.

    Raises:
        ModelFileNotFoundError: no such file.
    """
    relative = filename[len("package://") :] if filename.startswith("package://") else None
    candidates = [Path(d).expanduser() / relative for d in package_dirs] if relative else []
    if relative is None:
        candidates = [Path(filename).expanduser()] + [Path(d).expanduser() / filename for d in package_dirs]
    found = next((c for c in candidates if c.is_file()), None)
    if found is None:
        searched = ", ".join(str(d) for d in package_dirs) or "none"
        raise ModelFileNotFoundError(
            f"no such mesh file (package directories searched: {searched})",
            source=source,
            field=f"{where} <mesh filename>",
            value=filename,
        )
    return found


def collision_surfaces(link: ET.Element, source: str, package_dirs=()) -> list[Surface]:
    """The link's ``<collision>`` elements as closed surfaces in its frame (an empty list if it has none).

    Raises:
        ModelFileNotFoundError: a mesh file that is not there.
        DescriptionError, ParameterError: an unreadable mesh, a malformed origin, scale or size.
    """
    trimesh = _libraries()
    surfaces = []
    for index, collision in enumerate(link.findall("collision")):
        where = f"link '{link.get('name')}' <collision> {index}"
        geometry = collision.find("geometry")
        shape = None if geometry is None or len(geometry) == 0 else geometry[0]
        if shape is None:
            continue
        pose = _origin(collision, source, where).homogeneous
        if shape.tag == "mesh":
            path = resolve(shape.get("filename", ""), package_dirs, source, where)
            mesh = _load_mesh(trimesh, path, source, where)
            mesh.apply_scale(_floats(shape, "scale", "1 1 1", 3, source, f"{where} <mesh>"))
            mesh, name = closed_mesh(mesh, f"{source}: {where} mesh {path.name}"), path.name
            surfaces.append(Surface("mesh", name, mesh.apply_transform(pose)))
        elif shape.tag == "box":
            size = _size(shape, "size", source, where, 3)
            box = trimesh.creation.box(extents=size, transform=pose)
            surfaces.append(Surface("box", f"box {' x '.join(f'{v:g}' for v in size)} m", box))
        elif shape.tag == "cylinder":
            radius, length = _size(shape, "radius", source, where)[0], _size(shape, "length", source, where)[0]
            cylinder = trimesh.creation.cylinder(radius, length, sections=CYLINDER_SECTIONS, transform=pose)
            surfaces.append(Surface("cylinder", f"cylinder r = {radius:g} m, L = {length:g} m", cylinder))
        elif shape.tag == "sphere":
            radius = _size(shape, "radius", source, where)[0]
            sphere = trimesh.creation.icosphere(subdivisions=3, radius=radius).apply_transform(pose)
            surfaces.append(Surface("sphere", f"sphere r = {radius:g} m", sphere, radius))
        else:
            raise DescriptionError(
                "must be mesh, box, cylinder or sphere", source=source, field=f"{where} <geometry>", value=shape.tag
            )
    return surfaces


def _load_mesh(trimesh, path: Path, source: str, where: str):
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh raises many kinds; the message names the file
        raise DescriptionError(
            f"could not be read as a mesh ({exc})", source=source, field=f"{where} <mesh filename>", value=str(path)
        ) from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise DescriptionError("holds no triangles", source=source, field=f"{where} <mesh filename>", value=str(path))
    return mesh


def closed_mesh(mesh, name: str):
    """``mesh`` if it is watertight; else repaired (holes filled, normals made consistent), else its convex hull.

    A repaired or hulled mesh is reported in a warning naming it and the volume's change.
    """
    trimesh = _libraries()
    if mesh.is_watertight:
        if mesh.volume < 0:
            mesh.invert()
        return mesh
    before = abs(float(mesh.volume))
    repaired = mesh.copy()
    trimesh.repair.fill_holes(repaired)
    trimesh.repair.fix_normals(repaired)
    how = "repaired (holes filled)"
    if not repaired.is_watertight:
        repaired, how = mesh.convex_hull, "replaced by its convex hull"
    after = float(repaired.volume)
    change = f"{(after - before) / before:+.1%}" if before > 0 else "from an open surface"
    warn(f"{name} is not watertight: {how}; volume {before:.6g} -> {after:.6g} m^3 ({change})")
    return repaired


def transported(matrix: np.ndarray, centre) -> np.ndarray:
    """A 6x6 spatial-inertia-like matrix about ``centre`` moved to the origin of the same axes.

    With ``X`` the motion transform taking a twist at the origin to the same
    twist at ``centre`` (``v_c = v_o + w x (c - o)``, ``w`` unchanged), the
    kinetic energy ``1/2 nu_c^T M nu_c`` is the same in both, so the matrix at
    the origin is ``X^T M X`` (Featherstone 2008, sec. 2.16), symmetric when
    ``M`` is.
    """
    X = pin.SE3(np.eye(3), np.asarray(centre, float)).inverse().action
    moved = X.T @ matrix @ X
    return 0.5 * (moved + moved.T)


def projected_areas(mesh) -> np.ndarray:
    """(3,) projected area (m^2) of a closed mesh on the planes normal to x, y and z: ``1/2 sum A_f |n_f|``."""
    return 0.5 * np.abs(mesh.face_normals * mesh.area_faces[:, None]).sum(axis=0)


def rotational_drag(mesh, density: float, drag_coefficient: float) -> np.ndarray:
    """(3,) quadratic drag (N m s^2) for turning about x, y and z through the origin, by strip integration.

    A triangle at ``r`` (its centroid) turning at ``w`` about axis ``e`` moves at
    ``w (e x r)``; its area projected on that flow is ``1/2 A_f |n_f . t|``
    with ``t`` the unit flow direction, and the moment of its drag about the
    axis is ``1/2 rho C_D (1/2 A_f |n_f . t|) (w r_perp)^2 r_perp``. The mesh is
    first split to edges below 1/:data:`STRIPS` of its bounding box's diagonal, so that
    each triangle's centroid stands for it (a CAD mesh's long thin triangles would not).
    """
    trimesh = _libraries()
    longest = np.linalg.norm(mesh.extents) / STRIPS
    vertices, faces = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=longest, max_iter=30)
    triangles = np.asarray(vertices)[faces]
    centres = triangles.mean(axis=1)
    crossed = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    areas = 0.5 * np.linalg.norm(crossed, axis=1)
    normals = crossed / np.maximum(2.0 * areas, np.finfo(float).tiny)[:, None]
    drag = np.zeros(3)
    for axis, e in enumerate(np.eye(3)):
        flow = np.cross(e, centres)  # the velocity per unit rate; |flow| = r_perp
        r_perp = np.linalg.norm(flow, axis=1)
        facing = np.abs(np.einsum("ij,ij->i", normals, flow))  # |n . t| r_perp
        drag[axis] = 0.5 * density * drag_coefficient * np.sum(0.5 * areas * facing * r_perp**2)
    return drag


def _surface_parameters(surface: Surface, density: float, panels: int, cache: bool, where: str):
    """Added mass about the link origin, drag, volume, centroid, and the added mass's provenance
    (``where``: the description and link, for a warning)."""
    mesh = surface.mesh
    coefficient = DRAG_COEFFICIENTS[surface.kind]
    drag = np.r_[0.5 * density * coefficient * projected_areas(mesh), rotational_drag(mesh, density, coefficient)]
    if surface.kind == "sphere":
        exact = shapes.sphere(surface.radius, density)
        centre = mesh.center_mass
        text = f"{surface.name}: closed form 1/2 rho V (Newman 1977, sec. 4.13), exact"
        # turning about its own centre a sphere meets no pressure drag, but off the link origin it is
        # swept through the water: the strip integral gives both (the first to its facets' tilt)
        drag = np.r_[exact.quadratic_damping[:3], drag[3:]]
        return transported(exact.added_mass, centre), drag, exact.volume, centre, text, 0.0
    result = bem.added_mass(mesh, density, panels=panels, cache=cache, name=f"{where} {surface.name}")
    terms = result.term_errors()
    _warn_if_coarse(terms, where, surface.name, result.panels)
    errors = ", ".join(f"{term} {_percent(error)}" for term, error in terms.items())
    text = (
        f"{surface.name}: capytaine {_capytaine_version()} BEM (direct, unbounded fluid), "
        f"{' / '.join(map(str, result.levels))} panels extrapolated; estimated error of the diagonal terms "
        f"(GCI, Celik et al. 2008): {errors}{' (cached)' if result.cached else ''}; moved from the centre of "
        "buoyancy to the link origin"
    )
    matrix = transported(result.matrix, result.centre)
    return matrix, drag, float(mesh.volume), np.asarray(mesh.center_mass, float), text, result.seconds


#: The estimated error of a group of added-mass terms above which a warning names the link.
COARSE_ESTIMATE = 0.05


def _percent(error: float) -> str:
    return "none: every term moves no fluid (a sphere's)" if np.isnan(error) else f"{error:.1%}"


def _warn_if_coarse(terms: dict, where: str, name: str, panels: int):
    """A warning naming the link, its surface and each group of terms estimated worse than
    :data:`COARSE_ESTIMATE`: the numbers are kept (a finer solve costs ``N^2``-``N^3``), and the
    user is told how to refine them."""
    coarse = {term: error for term, error in terms.items() if error > COARSE_ESTIMATE}
    if coarse:
        listed = ", ".join(f"{term} terms {error:.0%}" for term, error in coarse.items())
        warn(
            f"{where} {name}: the BEM added mass at {panels} panels has an estimated error of {listed} "
            f"(above {COARSE_ESTIMATE:.0%}); panels= (uvms-pin hydro --panels) larger refines it"
        )


def _capytaine_version() -> str:
    import capytaine

    return capytaine.__version__


def estimate_link(
    link: ET.Element,
    density: float,
    source: str,
    package_dirs=(),
    panels: int = bem.DEFAULT_PANELS,
    cache: bool = True,
) -> LinkEstimate | None:
    """The parameters of one URDF ``<link>`` from its collision geometry (None if it has none).

    Args:
        link: the ``<link>`` element.
        density: fluid density rho (kg/m^3).
        source: the description's file, for messages.
        package_dirs: directories ``package://`` and relative mesh paths resolve in.
        panels: the BEM's resolution (:func:`.bem.added_mass`).
        cache: use the BEM cache.

    Raises:
        ModelFileNotFoundError, DescriptionError, ParameterError: bad geometry
            (:func:`collision_surfaces`), or an added mass that is not positive definite.
    """
    surfaces = collision_surfaces(link, source, package_dirs)
    if not surfaces:
        return None
    name = link.get("name")
    parts = [_surface_parameters(s, density, panels, cache, f"{source}: link '{name}'") for s in surfaces]
    added_mass = sum(p[0] for p in parts)
    drag = sum(p[1] for p in parts)
    volume = sum(p[2] for p in parts)
    centre = sum(p[2] * p[3] for p in parts) / volume
    _check_definite(added_mass, surfaces, source, name)
    body = HydrodynamicBody(
        link=name,
        added_mass=added_mass,
        linear_damping=np.zeros((6, 6)),
        quadratic_damping=drag,
        volume=float(volume),
        center_of_buoyancy=centre,
        source=source,
    )
    shapes_text = "; ".join(s.name for s in surfaces)
    classes = ", ".join(f"{s.kind} C_D = {DRAG_COEFFICIENTS[s.kind]:g}" for s in surfaces)
    sources = {
        "volume": f"closed collision surface ({shapes_text}), trimesh",
        "center_of_buoyancy": "centroid of the closed collision surface, link frame (trimesh)",
        "added_mass": "; ".join(p[4] for p in parts),
        "linear_damping": "zero: potential flow has none, and skin friction is small beside the pressure drag",
        "quadratic_damping": (
            f"1/2 rho C_D A on the projected areas, and strip integration for rotation ({classes}; "
            "DNV-RP-H103 App. B, Hoerner 1965); about the link origin"
        ),
    }
    return LinkEstimate(body, sources, float(sum(p[5] for p in parts)))


def _check_definite(matrix: np.ndarray, surfaces, source: str, link: str):
    """An added mass from a closed surface is positive definite, but for a body of revolution's own roll.

    Raises:
        ParameterError: a negative eigenvalue beyond round-off (a mesh turned inside out, or self-intersecting).
    """
    smallest = float(np.linalg.eigvalsh(matrix).min())
    if smallest < -1e-6 * float(np.abs(matrix).max()):
        raise ParameterError(
            f"is not positive semi-definite (smallest eigenvalue {smallest:.3g}): is a collision mesh "
            f"inside out or self-intersecting ({'; '.join(s.name for s in surfaces)})?",
            source=source,
            field=f"link '{link}' added mass from geometry",
            value=np.round(matrix, 6).tolist(),
        )
