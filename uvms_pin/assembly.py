"""Mount any arm on any vehicle: ``uvms_pin.assemble``.

The vehicle is a URDF (or xacro) with its hydrodynamic block; the arm a
URDF, or a name from ``example-robot-data`` (``bravo7_no_ee``, ``z1``,
``ur5``, ``panda``, ``kinova``...), loaded through its loaders. The arm's
links and joints get a prefix, its root is fixed to the mount link at the
mount pose, and the result is an ordinary :class:`~uvms_pin.robot.Robot`.

Arm links that the descriptions give no hydrodynamics get a default from
their collision geometry, about the shape's centre (its centre of
buoyancy), in the fluid of the vehicle's block:

* a sphere: the ``sphere`` formulas (:func:`uvms_pin.hydrodynamics.shapes.sphere`);
* a cylinder: the slender ``cylinder`` formulas along its own axis;
* a box ``a >= b >= c``: a cylinder along its longest edge with the same
  length and cross-section area (radius ``sqrt(b c / pi)``, so the same volume);
* a mesh: its axis-aligned bounding box in its own frame, then as a box;
  a closed mesh (a convex hull, say) gives its own volume and centroid for
  the buoyancy instead of the box's.

Every default is reported in ``robot.notes`` and in one warning; with
``hydrodynamics="none"`` the arm gets none. With ``hydrodynamics="bem"``
the same links get their parameters from their collision geometry by the
boundary element method instead (:mod:`uvms_pin.hydrodynamics.geometry`:
added mass, volume, centre of buoyancy, drag; the ``bem`` extra), cached on
disk, so a second ``assemble`` reads them back.
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import DescriptionError, ParameterError, UnknownLinkError, UnknownModelError
from .hydrodynamics import shapes
from .hydrodynamics.body import HydrodynamicBody
from .hydrodynamics.uuv_plugin import UUV_DEFAULT_FLUID_DENSITY, fluid_density, uuv_plugins
from .loader import frame_convention_of, load_string, model_path, parse_urdf, read_description, root_link
from .validation import choice, string, suggestion, warn

__all__ = ["ARM_HYDRODYNAMICS", "arm_description", "assemble"]

#: What ``hydrodynamics=`` accepts.
ARM_HYDRODYNAMICS = ("collision", "bem", "none")


def _example_robot_data():
    try:
        from example_robot_data import robots_loader
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("arms by name need example-robot-data: pip install 'uvms-pin[arms]'") from exc
    return robots_loader


def arm_description(arm) -> tuple[str, str, tuple[str, ...]]:
    """``(URDF text, source, package directories)`` of an arm file or name.

    Raises:
        UnknownModelError: neither a file nor an example-robot-data name
            (the message lists the names).
    """
    if Path(str(arm)).suffix in (".urdf", ".xacro") or Path(str(arm)).is_file():
        path = Path(arm)
        return read_description(path), str(path), (str(path.parent),)
    loaders = _example_robot_data()
    if not isinstance(arm, str) or arm not in loaders.ROBOTS:
        raise UnknownModelError(
            "is neither a URDF file nor an example-robot-data robot"
            f"{suggestion(arm, sorted(loaders.ROBOTS))} (names: {', '.join(sorted(loaders.ROBOTS))})",
            source="assemble",
            field="arm",
            value=arm,
        )
    loader = loaders.ROBOTS[arm]
    robots = Path(loaders.getModelPath(str(Path(loader.path) / loader.urdf_subpath / loader.urdf_filename)))
    urdf = robots / loader.path / loader.urdf_subpath / loader.urdf_filename
    # meshes are package://example-robot-data/robots/...: the directory above the package
    return urdf.read_text(), f"example-robot-data:{arm}", (str(robots.parent.parent),)


def assemble(
    vehicle,
    arm,
    mount: pin.SE3 | None = None,
    mount_link: str | None = None,
    hydrodynamics: str = "collision",
    prefix: str = "arm_",
    end_effector: str | None = None,
    frame_convention: str = "auto",
    packages: Mapping[str, str] | None = None,
    xacro_args: Mapping[str, str] | None = None,
):
    """A UVMS made of a vehicle description and an arm.

    Args:
        vehicle: the vehicle's URDF or xacro file (with its hydrodynamic block).
        arm: an arm URDF, or an example-robot-data name.
        mount: pose of the arm's root in the mount link's frame; identity by default.
        mount_link: the vehicle link the arm is fixed to; its root link by default.
        hydrodynamics: ``"collision"`` (defaults from collision geometry for
            arm links without an entry), ``"bem"`` (estimates from the same
            geometry by the boundary element method) or ``"none"``.
        prefix: put before every arm link and joint name.
        end_effector: a link or frame (with or without the prefix); the arm's tip by default.
        frame_convention: of the vehicle file, as for :func:`uvms_pin.load`.
        packages, xacro_args: for a xacro vehicle.

    Raises:
        UnknownModelError: an unknown arm name.
        UnknownLinkError: a mount link the vehicle does not have, or a
            hydrodynamic entry for a link absent from the assembled model.
        DescriptionError: clashing names, or an unknown ``hydrodynamics``.
    """
    choice(hydrodynamics, ARM_HYDRODYNAMICS, field="hydrodynamics", source="assemble", error=DescriptionError)
    _check_mount(mount)
    string(prefix, field="prefix", source="assemble", error=DescriptionError, empty=True)
    for name, value in (("mount_link", mount_link), ("end_effector", end_effector)):
        if value is not None:
            string(value, field=name, source="assemble", error=DescriptionError)
    vehicle = model_path(vehicle)
    vehicle_root = parse_urdf(read_description(vehicle, packages, xacro_args), str(vehicle))
    arm_text, arm_source, package_dirs = arm_description(arm)
    arm_root = parse_urdf(arm_text, arm_source)
    source = f"{vehicle}+{arm_source}"
    convention = frame_convention_of(vehicle_root, frame_convention, str(vehicle))
    mount_link = mount_link or root_link(vehicle_root)
    vehicle_links = {link.get("name") for link in vehicle_root.findall("link")}
    if mount_link not in vehicle_links:
        raise UnknownLinkError(
            f"is not a link of the vehicle (links: {', '.join(sorted(vehicle_links))})",
            source=str(vehicle),
            field="mount_link",
            value=mount_link,
        )
    arm_links = [link.get("name") for link in arm_root.findall("link")]
    arm_base, arm_tip = root_link(arm_root), _tip(arm_root) if end_effector is None else None
    _check_prefix(vehicle_root, arm_root, prefix, source)
    _rename(arm_root, prefix)
    _merge(vehicle_root, arm_root, mount_link, prefix + arm_base, mount or pin.SE3.Identity())
    bodies, notes = [], [f"arm {arm_source} mounted on '{mount_link}' with prefix '{prefix}'"]
    if hydrodynamics != "none":
        covered = _uuv_links(vehicle_root)
        density = _fluid_density(vehicle_root, str(vehicle))
        defaults = _collision_defaults if hydrodynamics == "collision" else _bem_estimates
        bodies, defaults = defaults(arm_text, prefix, package_dirs, density, covered, source)
        notes += defaults
        how = "default hydrodynamics" if hydrodynamics == "collision" else "BEM estimates"
        warn(f"{source}: {how} from collision geometry for {len(bodies)} arm bodies (robot.notes lists them)")
    urdf = ET.tostring(vehicle_root, encoding="unicode")
    if end_effector is None or end_effector in arm_links:
        end_effector = prefix + (end_effector or arm_tip)
    return load_string(
        urdf,
        source=source,
        end_effector=end_effector,
        frame_convention=convention,
        extra_bodies=bodies,
        package_dirs=package_dirs,
        notes=notes,
    )


#: How far ``R^T R`` of a mount's rotation may be from the identity: a rotation typed to about
#: seven digits passes; a scaled or sheared matrix (which would become some unrelated rpy) does not.
_ORTHONORMAL_TOLERANCE = 1e-6


def _check_mount(mount):
    """A mount that is None or a rigid pose: a finite translation and a proper rotation (orthonormal, det +1).

    Raises:
        DescriptionError: on ``mount``.
    """
    if mount is None:
        return
    if not isinstance(mount, pin.SE3):
        raise DescriptionError(
            "must be a pinocchio.SE3 (the arm's root in the mount link's frame), or None",
            source="assemble",
            field="mount",
            value=type(mount).__name__,
        )
    rotation, translation = np.asarray(mount.rotation), np.asarray(mount.translation)
    if not (np.all(np.isfinite(rotation)) and np.all(np.isfinite(translation))):
        raise DescriptionError(
            "has a NaN or infinite entry", source="assemble", field="mount", value=mount.homogeneous.tolist()
        )
    if np.abs(rotation.T @ rotation - np.eye(3)).max() > _ORTHONORMAL_TOLERANCE or np.linalg.det(rotation) < 0:
        raise DescriptionError(
            "has a rotation that is not a rotation matrix (R^T R = I, det R = +1)",
            source="assemble",
            field="mount.rotation",
            value=rotation.tolist(),
        )


def _check_prefix(vehicle: ET.Element, arm: ET.Element, prefix: str, source: str):
    """Refuse a ``prefix`` that makes an arm link, joint or material name one of the vehicle's.

    Raises:
        DescriptionError: naming the clashing names.
    """
    for tag in ("link", "joint", "material"):
        clash = sorted(
            {e.get("name") for e in vehicle.findall(tag)}
            & {prefix + e.get("name") for e in arm.findall(tag) if e.get("name")}
        )
        if clash:
            raise DescriptionError(
                f"makes arm {tag} names the vehicle's own ({', '.join(clash)}); choose another prefix",
                source=source,
                field="prefix",
                value=prefix,
            )


def _tip(arm: ET.Element) -> str:
    """The arm's one leaf link."""
    parents = {joint.find("parent").get("link") for joint in arm.findall("joint")}
    tips = sorted(link.get("name") for link in arm.findall("link") if link.get("name") not in parents)
    if len(tips) != 1:
        raise DescriptionError(
            "the arm has several tips; pass end_effector= one of them",
            source="assemble",
            field="end_effector",
            value=tips,
        )
    return tips[0]


def _rename(arm: ET.Element, prefix: str):
    """Prefix the arm's links, joints and materials in place; drop its Gazebo-only parts."""
    links = {link.get("name") for link in arm.findall("link")}
    joints = {joint.get("name") for joint in arm.findall("joint")}
    materials = {material.get("name") for material in arm.findall("material")}
    for element in arm.iter():
        if element.tag in ("link", "joint") and element.get("name"):
            element.set("name", prefix + element.get("name"))
        if element.tag in ("parent", "child") and element.get("link") in links:
            element.set("link", prefix + element.get("link"))
        if element.tag == "mimic" and element.get("joint") in joints:
            element.set("joint", prefix + element.get("joint"))
        if element.tag == "material" and element.get("name") in materials:
            element.set("name", prefix + element.get("name"))
    for element in list(arm):
        if element.tag in ("transmission", "ros2_control") or (
            element.tag == "gazebo" and not element.findall("plugin")
        ):
            arm.remove(element)


def _merge(vehicle: ET.Element, arm: ET.Element, mount_link: str, arm_root: str, mount: pin.SE3):
    """Move the arm's elements into the vehicle, fixed to ``mount_link``; merge UUV entries."""
    vehicle_plugin = next(iter(uuv_plugins(vehicle)), None)
    arm_plugins = uuv_plugins(arm)
    for element in list(arm):
        plugins = [p for p in element if p in arm_plugins]
        if plugins and vehicle_plugin is not None:
            vehicle_plugin.extend(plugins[0].findall("link"))
            continue
        if element.tag == "gazebo" and not plugins:
            continue
        vehicle.append(element)
    joint = ET.SubElement(vehicle, "joint", name=f"{arm_root}_mount", type="fixed")
    ET.SubElement(joint, "parent", link=mount_link)
    ET.SubElement(joint, "child", link=arm_root)
    rpy = pin.rpy.matrixToRpy(mount.rotation)
    ET.SubElement(
        joint, "origin", xyz=" ".join(f"{v:.17g}" for v in mount.translation), rpy=" ".join(f"{v:.17g}" for v in rpy)
    )


def _uuv_links(root: ET.Element) -> set[str]:
    return {entry.get("name") for plugin in uuv_plugins(root) for entry in plugin.findall("link")}


def _fluid_density(root: ET.Element, source: str) -> float:
    plugins = uuv_plugins(root)
    return fluid_density(plugins[0], source) if plugins else UUV_DEFAULT_FLUID_DENSITY


def _collision_defaults(arm_text, prefix, package_dirs, density, covered, source):
    """Hydrodynamic bodies from the collision geometry of arm links without an entry."""
    import io

    import yourdfpy

    description = yourdfpy.URDF.load(io.BytesIO(arm_text.encode()), build_scene_graph=False, load_meshes=False)
    bodies, notes = [], []
    for link in description.robot.links:
        name = prefix + link.name
        if name in covered:
            continue
        shapes_found = [c for c in link.collisions if c.geometry is not None]
        if not shapes_found:
            notes.append(f"{name}: no collision geometry, so no hydrodynamics")
            continue
        for collision in shapes_found:
            origin = pin.SE3(np.eye(4) if collision.origin is None else collision.origin)
            body, text = _shape_body(name, collision.geometry, origin, package_dirs, density, source)
            bodies.append(body)
            notes.append(f"{name}: {text}")
    return bodies, notes


def _bem_estimates(arm_text, prefix, package_dirs, density, covered, source):
    """Hydrodynamic bodies of arm links without an entry, from their collision geometry by BEM."""
    from .hydrodynamics.geometry import estimate_link

    bodies, notes = [], []
    for link in ET.fromstring(arm_text.encode()).findall("link"):
        name = prefix + link.get("name")
        if name in covered:
            continue
        estimate = estimate_link(link, density, source, package_dirs)
        if estimate is None:
            notes.append(f"{name}: no collision geometry, so no hydrodynamics")
            continue
        bodies.append(dataclasses.replace(estimate.body, link=name))
        notes.append(f"{name}: {estimate.sources['added_mass']}")
    return bodies, notes


def _shape_body(link, geometry, origin: pin.SE3, package_dirs, density, source):
    if geometry.sphere is not None:
        r = _collision_size(link, "sphere radius", geometry.sphere.radius, source)
        return _body(link, shapes.sphere(r, density), origin, source), f"sphere r = {r:.4g} m"
    if geometry.cylinder is not None:
        r = _collision_size(link, "cylinder radius", geometry.cylinder.radius, source)
        length = _collision_size(link, "cylinder length", geometry.cylinder.length, source)
        return _body(
            link, shapes.cylinder(r, length, "k", density), origin, source
        ), f"cylinder r = {r:.4g} m, L = {length:.4g} m"
    if geometry.box is not None:
        size, centre, what = np.asarray(geometry.box.size, float), np.zeros(3), "box"
    else:
        size, centre, closed = _mesh_box(geometry.mesh, package_dirs, source)
        what = f"bounding box of mesh {Path(geometry.mesh.filename).name}"
    for extent in size:
        _collision_size(link, f"{what} size", extent, source)
    axis = int(np.argmax(size))
    others = np.delete(size, axis)
    r = float(np.sqrt(others.prod() / np.pi))
    frame = origin * pin.SE3(np.eye(3), centre)
    body = _body(link, shapes.cylinder(r, float(size[axis]), "ijk"[axis], density), frame, source)
    dims = " x ".join(f"{v:.3g}" for v in size)
    text = f"{what} {dims} m -> cylinder along {'xyz'[axis]}: r = {r:.3g} m, L = {size[axis]:.3g} m"
    if geometry.box is None and closed is not None:
        volume, centroid = closed
        body = dataclasses.replace(body, volume=volume, center_of_buoyancy=origin.act(centroid))
        return body, f"{text}; closed mesh: V = {volume:.3g} m^3 at its centroid"
    return body, f"{text}, V = {body.volume:.3g} m^3"


def _collision_size(link: str, what: str, size, source: str) -> float:
    """A collision size (m) the defaults are built from: finite, >= 0 and at most
    :data:`~uvms_pin.hydrodynamics.shapes.LARGEST_SIZE` (larger ones overflow the added mass).

    Raises:
        ParameterError: naming the link and the size.
    """
    size = float(size)
    if not 0 <= size <= shapes.LARGEST_SIZE:
        raise ParameterError(
            f"must be in [0, {shapes.LARGEST_SIZE:g}] m to give default hydrodynamics",
            source=source,
            field=f"link '{link}' <collision> {what}",
            value=size,
        )
    return size


def _body(link, coefficients, frame: pin.SE3, source) -> HydrodynamicBody:
    return HydrodynamicBody(
        link=link,
        added_mass=coefficients.added_mass,
        linear_damping=np.zeros((6, 6)),
        quadratic_damping=coefficients.quadratic_damping,
        volume=coefficients.volume,
        center_of_buoyancy=frame.translation,
        placement=frame,
        source=source,
    )


def _mesh_box(mesh, package_dirs, source):
    import trimesh

    path = _resolve(mesh.filename, package_dirs)
    if path is None:
        raise DescriptionError(
            "mesh not found in the package directories", source=source, field="collision mesh", value=mesh.filename
        )
    loaded = trimesh.load(str(path), force="mesh")
    scale = np.ones(3) if mesh.scale is None else np.broadcast_to(np.asarray(mesh.scale, float), (3,))
    if not np.allclose(scale, 1.0):
        loaded.apply_scale(scale)
    low, high = loaded.bounds
    closed = (float(loaded.volume), np.asarray(loaded.center_mass, float)) if loaded.is_watertight else None
    return np.abs(high - low), 0.5 * (low + high), closed


def _resolve(filename: str, package_dirs) -> Path | None:
    if filename.startswith("package://"):
        relative = filename[len("package://") :]
        candidates = [Path(d).expanduser() / relative for d in package_dirs]
    else:
        candidates = [Path(filename).expanduser()] + [Path(d).expanduser() / filename for d in package_dirs]
    return next((c for c in candidates if c.is_file()), None)
