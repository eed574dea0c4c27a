"""Load a UVMS from a URDF (or xacro): the vehicle, any serial arm, and its hydrodynamics.

Frame conventions. uvms-pin works in NED/FRD (:mod:`uvms_pin.conventions`);
ROS descriptions use FLU bodies (REP-103). ``frame_convention`` says which a
file uses:

* ``"frd"``: native, as ``urdf/odin_arm/odin_arm.urdf``;
* ``"flu"``: a ROS description. The vehicle's root link is re-expressed in
  its FRD twin (turned by pi about x) before the free-flyer is attached, the
  end-effector frame likewise, and the hydrodynamic block is read as UUV
  Simulator applies it (matrices in each link's FRD twin, centres of
  buoyancy in the link's own axes). ``eta``, ``zeta``, ``p_e``, ``J`` and
  every matrix then come out in NED/FRD exactly as for a native file;
* ``"auto"`` (default): the file's ``<uvms_pin frame_convention="..."/>``
  element if it has one, otherwise ``"flu"``, since every URDF that does not
  say otherwise follows ROS's REP-103. Native files carry the element.

Real descriptions as they are. Before Pinocchio reads the file, the loader
rewrites two kinds of joint as ``fixed`` (``robot.notes`` lists them):

* a ``revolute`` or ``prismatic`` joint whose ``<limit>`` has ``lower`` equal
  to ``upper`` is locked (UUV Simulator's sensor snippets attach every sensor
  this way, so that Gazebo keeps their links apart): it becomes a fixed frame
  at that position, not a degree of freedom;
* a joint named by a thruster plugin's ``<jointName>`` is a thruster
  (:mod:`uvms_pin.actuation.uuv_thruster_plugin`): its link stays a frame,
  and :attr:`Robot.thrusters <uvms_pin.robot.Robot.thrusters>` holds it;
* a joint named by a fin plugin's ``<joint_name>`` is a fin
  (:mod:`uvms_pin.actuation.uuv_fin_plugin`): a fixed frame at angle 0, its
  angle the fin's own state, and :attr:`Robot.fins <uvms_pin.robot.Robot.fins>`
  holds it.

Where Gazebo and UUV Simulator are lenient, the loader follows them with a
warning and a line in ``robot.notes`` (docs/hydrodynamics.md lists every
rule): an inertia that breaks the triangle inequality is taken
(:func:`~uvms_pin.urdf_checks.impossible_inertias`), and the masses the
hydrodynamic block reads are those of the links as Gazebo lumps them
across fixed joints (:mod:`uvms_pin.gazebo_links`).

The whole description is checked first, on its XML (:mod:`uvms_pin.urdf_checks`:
the tree, the joints' axes and limits, the inertias, ``<mimic>`` refused),
and once the hydrodynamic block is read, that every moving part has mass
or added mass. Pinocchio's own parse errors are raised with the file's
name, and what urdfdom (its URDF parser) writes to the terminal is caught
and put into the error, or into a warning that says where it came from;
an ``<inertial>`` urdfdom says it dropped is an error, since the model
would then not be the one checked.
Joint ``<dynamics damping friction>`` is not modelled (the joints are
frictionless): a warning and ``robot.notes`` say which joints have it.
"""

from __future__ import annotations

import os
import re
import stat
import sys
import tempfile
import threading
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pinocchio as pin

from .actuation.thruster import thruster_matrix
from .actuation.uuv_fin_plugin import read_fin_plugins
from .actuation.uuv_thruster_plugin import read_thruster_plugins
from .conventions import FLU_TO_FRD, gravity_in_earth
from .errors import DescriptionError, ModelFileNotFoundError, UnknownLinkError
from .gazebo_links import lumped_masses
from .hydrodynamics.body import HydrodynamicBody
from .hydrodynamics.model import HydrodynamicModel
from .hydrodynamics.uuv_plugin import UUV_DEFAULT_FLUID_DENSITY, read_uuv_plugin, uuv_plugins
from .resources import bundled_model, bundled_models
from .robot import Robot
from .urdf_checks import (
    INERTIA_KEYS,
    check_inertial,
    check_moving_mass,
    check_urdf,
    impossible_inertias,
    joint_axis,
    link_masses,
    number_text,
    vector_text,
)
from .validation import string, suggestion, warn

__all__ = [
    "DEFAULT_MODEL",
    "FRAME_CONVENTIONS",
    "frame_convention_of",
    "load",
    "load_description",
    "load_string",
    "model_path",
    "parse_urdf",
    "read_description",
    "root_link",
]

#: The bundled model that ``load()`` returns.
DEFAULT_MODEL = "odin_arm"
FRAME_CONVENTIONS = ("auto", "frd", "flu")
#: Suffix of the FRD twins added to a FLU description's root and end-effector frames.
FRD_SUFFIX = "_frd"


def model_path(path) -> Path:
    """A model file: ``path`` itself if it exists, else the bundled model of that name (``"odin_arm"``).

    Raises:
        DescriptionError: ``path`` is not a path or a name (a string).
    """
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise DescriptionError(
            "must be a URDF or xacro file, or a bundled model's name", source="load", field="path", value=path
        )
    path = Path(path)
    if path.is_file():
        return path
    candidate = bundled_model(path.name)
    return candidate if path.parent == Path(".") and candidate.is_file() else path


def read_description(
    path, packages: Mapping[str, str] | None = None, xacro_args: Mapping[str, str] | None = None
) -> str:
    """URDF text of a ``.urdf`` file, or of a ``.xacro`` file expanded.

    Raises:
        ModelFileNotFoundError: the file does not exist.
        DescriptionError: the path is a directory, a device, a FIFO or a socket (it says which),
            or xacro failed (with the file or argument at fault).
    """
    path = Path(path)
    kind = _not_a_file(path)
    if kind:
        raise DescriptionError(f"is {kind}, not a URDF or xacro file", source=path, field="path", value=str(path))
    if not path.is_file():
        names = (
            f" (bundled models: {', '.join(bundled_models())}){suggestion(path.stem, bundled_models())}"
            if path.parent == Path(".")
            else ""
        )
        raise ModelFileNotFoundError(f"no such file{names}", source=path, field="path", value=str(path))
    if path.suffix == ".xacro":
        from .xacro_input import expand

        return expand(path, packages or {}, xacro_args or {})
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise DescriptionError(
            f"is not UTF-8 text (byte {exc.start}): a URDF is an XML text file",
            source=path,
            field="path",
            value=str(path),
        ) from None


#: What a path that exists but is not a regular file is, by its stat mode's test.
_FILE_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _not_a_file(path: Path) -> str:
    """What ``path`` is if it exists and is not a regular file (``"a directory"``...); "" otherwise."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return ""
    return next((kind for test, kind in _FILE_KINDS if test(mode)), "")


def load(
    path=None,
    end_effector: str | None = None,
    frame_convention: str = "auto",
    packages: Mapping[str, str] | None = None,
    xacro_args: Mapping[str, str] | None = None,
):
    """Load a UVMS from a URDF or xacro file.

    **A xacro file is a program, to be trusted like one**: expanding it runs the
    Python code of its ``${...}`` expressions (xacro's sandbox for them can be
    escaped), with the rights of this process. Load only the xacro files you
    would run as scripts. A ``.urdf`` is only read as XML. Scenarios and sweeps
    refuse xacro model files unless allowed (``allow_xacro``; docs/architecture.md).

    The free-flyer root joint (the vehicle's 6 DoF) is added here, not in the
    file. Hydrodynamics come from the file's UUV Simulator block
    (:mod:`uvms_pin.hydrodynamics.uuv_plugin`).

    Args:
        path: URDF or ``.xacro`` file, or the name of a bundled model
            (``"odin_arm"``, ``"workclass_rov"``); the bundled ODIN with its
            arm when omitted.
        end_effector: the end-effector link or frame. By default a link
            called ``end_effector`` (with or without a namespace:
            ``oberon7/end_effector``), else the tip of the chain of moving
            joints (followed through fixed joints while they do not branch),
            else, with no moving joint, the vehicle's root link.
        frame_convention: ``"auto"``, ``"frd"`` or ``"flu"`` (module docstring).
        packages: for xacro, ``{package name: directory}`` to resolve
            ``$(find package)``.
        xacro_args: for xacro, ``{argument: value}``.

    Returns:
        A :class:`uvms_pin.robot.Robot`.

    Raises:
        ModelFileNotFoundError: the file does not exist.
        DescriptionError: the URDF, its xacro or its hydrodynamic block is malformed.
    """
    path = model_path(DEFAULT_MODEL if path is None else path)
    text = read_description(path, packages, xacro_args)
    return load_string(text, source=str(path), end_effector=end_effector, frame_convention=frame_convention)


def load_string(
    urdf: str,
    source: str = "<string>",
    end_effector: str | None = None,
    frame_convention: str = "auto",
    extra_bodies: Sequence = (),
    package_dirs: Sequence[str] = (),
    notes: Sequence[str] = (),
):
    """Load a UVMS from URDF text (see :func:`load`).

    Args:
        urdf: the URDF text.
        source: its name in error messages.
        end_effector, frame_convention: as for :func:`load`.
        extra_bodies: more :class:`~uvms_pin.hydrodynamics.HydrodynamicBody`
            objects, for links the file's block leaves out (see
            :func:`uvms_pin.assemble`).
        package_dirs: where ``package://`` meshes live, for the 3-D view.
        notes: remarks kept on the robot (for example, defaults that were used).
    """
    source = str(source)
    if not isinstance(urdf, str):
        raise DescriptionError(
            "must be the URDF's text (a string)", source=source, field="urdf", value=type(urdf).__name__
        )
    if end_effector is not None:
        string(end_effector, field="end_effector", source=source, error=DescriptionError)
    package_dirs, notes = _strings(package_dirs, "package_dirs", source), _strings(notes, "notes", source)
    original = urdf
    root = parse_urdf(urdf, source)
    convention = frame_convention_of(root, frame_convention, source)
    massless = _massless_inertias(root, source)
    masses, model_notes = _as_gazebo_builds_it(root, source)
    plugins, fins, fixed_notes = _fix_joints(root, source)
    model_notes = massless + model_notes
    vehicle = root_link(root)
    model_notes += fixed_notes + _frictionless_joint_notes(root, source)
    if convention == "flu":
        root = _with_frd_root(root)
    urdf = ET.tostring(root, encoding="unicode")
    model = _pinocchio_model(urdf, source)
    model.gravity = gravity_in_earth()
    _warn_zero_efforts(model, source)
    block = read_uuv_plugin(root, source, masses, convention)
    if block is None and not extra_bodies:
        warn(f"{source}: no UUV hydrodynamic block: the model has no added mass, damping or buoyancy")
    block_bodies = block.bodies if block else ()
    extra_bodies = _extra_bodies(extra_bodies, source)
    _check_no_overlap(block_bodies, extra_bodies, source)
    bodies = block_bodies + extra_bodies
    check_moving_mass(root, bodies, source)
    density = block.fluid_density if block else UUV_DEFAULT_FLUID_DENSITY
    chosen, end_effector_notes = (end_effector, ()) if end_effector else _default_end_effector(root, vehicle, source)
    frame = _end_effector_frame(model, chosen, source, convention)
    rebuild = {
        "urdf": original,
        "source": source,
        "end_effector": end_effector,
        "frame_convention": convention,
        "extra_bodies": [body.to_dict() for body in extra_bodies],
        "package_dirs": [str(d) for d in package_dirs],
        "notes": list(notes),
    }
    thrusters = _placed_on_body(model, plugins, source, "thruster plugin", "<linkName>")
    robot = Robot(
        model,
        HydrodynamicModel(model, bodies, density),
        frame,
        name=root.get("name"),
        source=source,
        urdf=urdf,
        frame_convention=convention,
        package_dirs=package_dirs,
        notes=tuple(notes) + model_notes + (block.notes if block else ()) + end_effector_notes,
        description=rebuild,
        thrusters=thrusters,
        thruster_matrix=thruster_matrix(thrusters),
        fins=_placed_on_body(model, fins, source, "fin plugin", "<link_name>"),
    )
    _warn_ill_conditioned(robot, source)
    return robot


def _pinocchio_model(urdf: str, source: str) -> pin.Model:
    """Pinocchio's model of a checked URDF text, with the free-flyer root joint.

    urdfdom, which Pinocchio reads URDF with, writes its complaints to the
    process's standard error (file descriptor 2) rather than raising them:
    they are caught here, and go into the error if Pinocchio fails, or into a
    warning (naming the file and urdfdom) if it does not.

    Raises:
        DescriptionError: Pinocchio could not read the description.
    """
    with _native_stderr() as said:
        try:
            model, failure = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer()), None
        except (ValueError, RuntimeError) as exc:
            model, failure = None, exc
    message = _urdfdom_message(said[0] if said else "")
    if failure is not None:
        raise DescriptionError(
            f"Pinocchio could not read it ({message or failure})", source=source, field="<robot>", value=None
        )
    if _DROPPED.search(message):
        raise DescriptionError(
            f"urdfdom (Pinocchio's URDF parser) dropped part of it, so the model would not be the one checked "
            f"({message})",
            source=source,
            field="<robot>",
            value=None,
        )
    if message:
        warn(f"{source}: urdfdom (Pinocchio's URDF parser) said: {message}")
    return model


#: What urdfdom says when it leaves a link's ``<inertial>`` out and goes on (a bad ``<origin>``,
#: ``<axis>`` or ``<limit>`` fails the whole model instead; a bad ``<visual>`` only loses a drawing).
_DROPPED = re.compile(r"could not parse inertial|inertial:", re.IGNORECASE)


def _urdfdom_message(text: str) -> str:
    """urdfdom's lines in one: ``Error:`` prefixes and the C++ file positions (``at line 176 in joint.cpp``)
    left out."""
    lines = (line.strip().removeprefix("Error:").strip() for line in text.splitlines())
    return "; ".join(line for line in lines if line and not line.startswith("at line "))


#: File descriptor 2 belongs to the whole process: one capture at a time.
_STDERR_LOCK = threading.Lock()


@contextmanager
def _native_stderr():
    """What native code writes to file descriptor 2 inside the block: a list that holds the text once it ends.

    The descriptor is the process's, so captures are serialised, and what
    another thread writes to stderr meanwhile (a few milliseconds) is caught
    too. Where descriptor 2 cannot be redirected (it is closed), nothing is
    caught and the list stays empty.
    """
    said: list[str] = []
    with _STDERR_LOCK:
        try:
            sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError):
            yield said
            return
        with tempfile.TemporaryFile() as capture:
            os.dup2(capture.fileno(), 2)
            try:
                yield said
            finally:
                os.dup2(saved, 2)
                os.close(saved)
                capture.seek(0)
                said.append(capture.read().decode(errors="replace"))


def parse_urdf(text: str, source: str) -> ET.Element:
    """The ``<robot>`` element of URDF text, checked whole (:func:`uvms_pin.urdf_checks.check_urdf`).

    Raises:
        DescriptionError: text that is not XML, or a description that fails a check.
    """
    try:
        root = ET.fromstring(text.encode())
    except ET.ParseError as exc:
        raise DescriptionError(f"is not a valid URDF ({exc})", source=source, field="<robot>", value=None) from None
    _check_depth(root, source)
    check_urdf(root, source)
    return root


#: The deepest nesting of elements taken. A URDF nests about six levels (``<robot><gazebo><plugin>
#: <link><hydrodynamic_model><type>``); Python's XML writer, which the loader rewrites the
#: description with, recurses once per level and stops near a thousand.
_MAX_DEPTH = 100


def _check_depth(root: ET.Element, source: str):
    """Refuse elements nested deeper than ``_MAX_DEPTH`` (walked without recursion).

    Raises:
        DescriptionError: naming the depth.
    """
    level = [root]
    for _ in range(_MAX_DEPTH + 1):
        level = [child for element in level for child in element]
        if not level:
            return
    raise DescriptionError(
        f"nests elements more than {_MAX_DEPTH} deep: a URDF nests about six",
        source=source,
        field="<robot>",
        value=None,
    )


def load_description(description: Mapping):
    """The robot a :attr:`Robot.description <uvms_pin.robot.Robot.description>` describes, rebuilt exactly.

    Results keep their robot's description, so that views and summaries need
    nothing else. The warnings the model gave when it was first loaded are
    not repeated.

    A description with a ``"perturbation"`` entry (the scales of
    :meth:`Robot.perturbed <uvms_pin.robot.Robot.perturbed>`) gives that
    perturbed robot.

    Raises:
        DescriptionError: the description is not one :func:`load_string` wrote.
    """
    keys = {"urdf", "source", "end_effector", "frame_convention", "extra_bodies", "package_dirs", "notes"}
    if not isinstance(description, Mapping) or not keys <= set(description) <= keys | {"perturbation"}:
        found = sorted(description) if isinstance(description, Mapping) else type(description).__name__
        raise DescriptionError(
            f"is not a robot description (expected the keys {', '.join(sorted(keys))})",
            source="load_description",
            field="description",
            value=found,
        )
    values = dict(description)
    scales = values.pop("perturbation", None)
    if scales is not None and (not isinstance(scales, Mapping) or set(scales) != {"added_mass", "damping", "volume"}):
        raise DescriptionError(
            "must map added_mass, damping and volume to their scales",
            source="load_description",
            field="perturbation",
            value=scales,
        )
    if not isinstance(values["extra_bodies"], list):
        raise DescriptionError(
            "must be a list of bodies (HydrodynamicBody.to_dict)",
            source="load_description",
            field="extra_bodies",
            value=values["extra_bodies"],
        )
    values["extra_bodies"] = [HydrodynamicBody.from_dict(body) for body in values["extra_bodies"]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        robot = load_string(**values)
    return robot if scales is None else robot.perturbed(**scales)


def frame_convention_of(root: ET.Element, requested: str, source: str) -> str:
    """``"frd"`` or ``"flu"``: the ``requested`` convention, or for ``"auto"`` the file's own (module docstring)."""
    if requested not in FRAME_CONVENTIONS:
        raise DescriptionError(
            f"must be one of {', '.join(FRAME_CONVENTIONS)}", source=source, field="frame_convention", value=requested
        )
    if requested != "auto":
        return requested
    marker = root.find("uvms_pin")
    declared = "flu" if marker is None else marker.get("frame_convention")
    if declared not in ("frd", "flu"):
        raise DescriptionError("must be frd or flu", source=source, field="<uvms_pin frame_convention>", value=declared)
    return declared


def root_link(root: ET.Element) -> str:
    """The name of the description's root link (the one no joint has as its child)."""
    children = {joint.find("child").get("link") for joint in root.findall("joint")}
    roots = [link.get("name") for link in root.findall("link") if link.get("name") not in children]
    return roots[0]


def _with_frd_root(root: ET.Element) -> ET.Element:
    """The same description with a massless FRD twin of the root link as the new root."""
    base = root_link(root)
    twin = ET.SubElement(root, "link", name=base + FRD_SUFFIX)
    twin.tail = "\n"
    joint = ET.SubElement(root, "joint", name=f"{base}{FRD_SUFFIX}_joint", type="fixed")
    ET.SubElement(joint, "parent", link=twin.get("name"))
    ET.SubElement(joint, "child", link=base)
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy=f"{np.pi!r} 0 0")
    return root


def _strings(values, field: str, source: str) -> tuple[str, ...]:
    """A list of strings (directories, notes), checked: a single string is not a list of them."""
    if (
        isinstance(values, (str, bytes, Mapping))
        or not isinstance(values, Sequence)
        or not all(isinstance(v, (str, os.PathLike)) for v in values)
    ):
        raise DescriptionError("must be a list of strings", source=source, field=field, value=values)
    return tuple(str(value) for value in values)


def _extra_bodies(extra_bodies, source: str) -> tuple:
    if isinstance(extra_bodies, (str, bytes, Mapping)) or not isinstance(extra_bodies, Sequence):
        raise DescriptionError(
            "must be a list of HydrodynamicBody", source=source, field="extra_bodies", value=type(extra_bodies).__name__
        )
    for body in extra_bodies:
        if not isinstance(body, HydrodynamicBody):
            raise DescriptionError(
                "must be a list of HydrodynamicBody", source=source, field="extra_bodies", value=type(body).__name__
            )
    return tuple(extra_bodies)


def _check_no_overlap(block_bodies, extra_bodies, source: str):
    overlap = sorted({b.link for b in block_bodies} & {b.link for b in extra_bodies})
    if overlap:
        raise DescriptionError(
            "have entries in the block and defaults too", source=source, field="links", value=overlap
        )


def _end_effector_frame(model: pin.Model, name: str, source: str, convention: str) -> int:
    if not model.existFrame(name):
        names = sorted({frame.name for frame in model.frames if frame.type == pin.BODY})
        raise UnknownLinkError(
            f"is not a link or frame of this model (links: {', '.join(names)})",
            source=source,
            field="end_effector",
            value=name,
        )
    frame_id = model.getFrameId(name)
    if convention != "flu":
        return frame_id
    if model.existFrame(name + FRD_SUFFIX):
        return model.getFrameId(name + FRD_SUFFIX)  # the root link's own twin: a vehicle alone
    frame = model.frames[frame_id]
    return model.addFrame(
        pin.Frame(name + FRD_SUFFIX, frame.parentJoint, frame_id, frame.placement * FLU_TO_FRD, pin.FrameType.OP_FRAME)
    )


def _default_end_effector(root: ET.Element, vehicle: str, source: str) -> tuple[str, tuple[str, ...]]:
    """The default end effector (see :func:`load`), from the description as Pinocchio reads it, and a note
    when it is the vehicle for want of an arm; ``vehicle`` is the description's own root link (before any FRD twin).

    Several tips with no arm (no moving joint below another: flaps, a pan-tilt
    head's single axes) give the vehicle, as a vehicle alone does.
    """
    links = [link.get("name") for link in root.findall("link")]
    named = [name for name in links if name == "end_effector"] or [
        name for name in links if name.endswith("/end_effector")
    ]
    if len(named) == 1:
        return named[0], ()
    joints = root.findall("joint")
    moving = [joint for joint in joints if joint.get("type") != "fixed"]
    if not moving:
        return vehicle, ()  # a vehicle alone
    moving_parents = {_parent_link(joint) for joint in moving}
    tips = sorted(_child_link(joint) for joint in moving if not _leads_to(_child_link(joint), moving_parents, joints))
    if len(tips) > 1 and len(tips) == len(moving):
        names = ", ".join(sorted(joint.get("name") for joint in moving))
        note = (
            f"the moving joints ({names}) are each a chain of one joint, with no arm: the end effector is the "
            "vehicle, as for a vehicle alone (pass end_effector= to choose a link)"
        )
        return vehicle, (note,)
    if len(tips) != 1:
        raise DescriptionError(
            "the moving joints end in several tips; pass end_effector= one of them",
            source=source,
            field="end_effector",
            value=tips,
        )
    tip = tips[0]
    while len(children := [_child_link(joint) for joint in joints if _parent_link(joint) == tip]) == 1:
        tip = children[0]  # through fixed joints while they do not branch
    return tip, ()


def _parent_link(joint: ET.Element) -> str:
    return joint.find("parent").get("link")


def _child_link(joint: ET.Element) -> str:
    return joint.find("child").get("link")


def _leads_to(link: str, targets: set[str], joints) -> bool:
    """Whether ``link`` or a link below it is in ``targets``."""
    below = [link]
    while below:
        current = below.pop()
        if current in targets:
            return True
        below.extend(_child_link(joint) for joint in joints if _parent_link(joint) == current)
    return False


# -- joints that are not degrees of freedom ----------------------------------------------
def _fix_joints(root: ET.Element, source: str):
    """Rewrite the fin, thruster and locked joints as fixed, in place (module docstring).

    The fin joints are rewritten first, at angle 0, so that one with
    ``lower == upper`` stays a fin rather than a locked joint.

    Returns:
        The thruster plugins (:func:`~uvms_pin.actuation.uuv_thruster_plugin.read_thruster_plugins`),
        the fin plugins (:func:`~uvms_pin.actuation.uuv_fin_plugin.read_fin_plugins`),
        and the notes that list the joints rewritten.
    """
    plugins = read_thruster_plugins(root, source)
    fins = read_fin_plugins(root, source)
    for fin in fins:
        _joint(root, fin.joint).set("type", "fixed")
    locked = _lock_joints(root, source)
    for plugin in plugins:
        _joint(root, plugin.joint).set("type", "fixed")
    return plugins, fins, _fixed_joint_notes(locked, [p.joint for p in plugins], [fin.joint for fin in fins])


def _as_gazebo_builds_it(root: ET.Element, source: str):
    """What Gazebo builds of the description as written (before any joint is rewritten).

    Returns:
        Each link's mass as Gazebo lumps it (:func:`~uvms_pin.gazebo_links.lumped_masses`),
        and the notes, each also a warning, of the inertias no body has
        (:func:`~uvms_pin.urdf_checks.impossible_inertias`).
    """
    notes = impossible_inertias(root, source)
    for note in notes:
        warn(f"{source}: {note}")
    claimed = {entry.get("name") for plugin in uuv_plugins(root) for entry in plugin.findall("link")}
    return lumped_masses(root, link_masses(root, source), claimed), notes


def _joint(root: ET.Element, name: str) -> ET.Element:
    return next(joint for joint in root.findall("joint") if joint.get("name") == name)


def _lock_joints(root: ET.Element, source: str) -> list[str]:
    """Rewrite every locked joint (a revolute or prismatic one with ``lower == upper``) as fixed
    at its one position, in place; their names."""
    locked = []
    for joint in root.findall("joint"):
        position = _locked_position(joint, source)
        if position is None:
            continue
        if position != 0.0:
            _set_origin(joint, _origin(joint, source) * _joint_motion(joint, position, source))
        joint.set("type", "fixed")
        locked.append(joint.get("name"))
    return locked


def _locked_position(joint: ET.Element, source: str) -> float | None:
    """The position of a locked joint, or None. Only limits written out count: a missing
    ``lower`` or ``upper`` (URDF's default 0) does not lock a joint."""
    limit = joint.find("limit")
    if (
        joint.get("type") not in ("revolute", "prismatic")
        or limit is None
        or None in (limit.get("lower"), limit.get("upper"))
    ):
        return None
    lower, upper = (
        number_text(limit.get(key), source, f"joint '{joint.get('name')}' <limit {key}>") for key in ("lower", "upper")
    )
    return lower if lower == upper else None


def _origin(joint: ET.Element, source: str) -> pin.SE3:
    origin = joint.find("origin")
    get = (lambda key: "0 0 0") if origin is None else (lambda key: origin.get(key, "0 0 0"))
    name = joint.get("name")
    rpy = vector_text(get("rpy"), source, f"joint '{name}' <origin rpy>")
    return pin.SE3(pin.rpy.rpyToMatrix(rpy), vector_text(get("xyz"), source, f"joint '{name}' <origin xyz>"))


def _set_origin(joint: ET.Element, pose: pin.SE3):
    origin = joint.find("origin")
    if origin is None:
        origin = ET.SubElement(joint, "origin")
    origin.set("xyz", " ".join(f"{v!r}" for v in pose.translation.tolist()))
    origin.set("rpy", " ".join(f"{v!r}" for v in pin.rpy.matrixToRpy(pose.rotation).tolist()))


def _joint_motion(joint: ET.Element, position: float, source: str) -> pin.SE3:
    """The child's pose in the joint frame at ``position`` (rad or m) along the joint's axis."""
    axis = joint_axis(joint, source)
    if joint.get("type") == "prismatic":
        return pin.SE3(np.eye(3), position * axis)
    return pin.SE3(pin.exp3(position * axis), np.zeros(3))


def _fixed_joint_notes(locked: list[str], thruster_joints: list[str], fin_joints: list[str]) -> tuple[str, ...]:
    notes = []
    if locked:
        notes.append(f"locked joints (lower = upper) are fixed frames, not degrees of freedom: {', '.join(locked)}")
    if thruster_joints:
        notes.append(f"thruster joints are fixed frames, not degrees of freedom: {', '.join(thruster_joints)}")
    if fin_joints:
        notes.append(
            f"fin joints are fixed frames at angle 0, not degrees of freedom (each angle is its fin's state): "
            f"{', '.join(fin_joints)}"
        )
    return tuple(notes)


def _frictionless_joint_notes(root: ET.Element, source: str) -> tuple[str, ...]:
    """A warning, and the note, that the joints with ``<dynamics damping friction>`` are frictionless here."""
    named = [
        joint.get("name")
        for joint in root.findall("joint")
        if joint.get("type") != "fixed" and joint.find("dynamics") is not None
    ]
    if not named:
        return ()
    note = (
        f"joint damping and friction (<dynamics>) are not modelled, the joints are frictionless: {', '.join(named)} "
        "(a controller's K_v can stand in for the damping)"
    )
    warn(f"{source}: {note}")
    return (note,)


def _placed_on_body(model: pin.Model, plugins, source: str, kind: str, link_tag: str) -> tuple:
    """The thrusters or fins, placed in the body frame: each link's pose in the root joint's frame."""
    placed = []
    for plugin in plugins:
        frame = model.frames[model.getFrameId(plugin.link, pin.BODY)]
        if frame.parentJoint != 1:
            joint = model.names[frame.parentJoint]
            raise DescriptionError(
                f"moves with joint '{joint}': a {kind.split()[0]} on an arm link is not supported (its force would "
                "not act on the vehicle's body)",
                source=source,
                field=f"{kind} '{plugin.name}' {link_tag}",
                value=plugin.link,
            )
        placed.append(plugin.placed(frame.placement))
    return tuple(placed)


def _massless_inertias(root: ET.Element, source: str) -> tuple[str, ...]:
    """Drop the ``<inertial>`` of links of mass 0 that give a non-zero inertia, with a warning and a note.

    A body without mass has no rotational inertia, so such a link is no body at all.
    Gazebo reads a zero-mass URDF link as a massless frame: its URDF conversion drops the
    link's inertial (sdformat's "URDF to SDF: zero mass links"), and uvms-pin does the same.
    Refusing the file would refuse descriptions that Gazebo runs. Keeping the inertia, as
    Pinocchio would, would simulate a body that cannot exist. If the part is then left with
    neither mass nor added mass, :func:`~uvms_pin.urdf_checks.check_moving_mass` refuses it.
    """
    dropped = []
    for link in root.findall("link"):
        inertial = link.find("inertial")
        inertia = None if inertial is None else inertial.find("inertia")
        if inertia is None or check_inertial(link, source) != 0.0:
            continue
        if not any(float(inertia.get(key)) for key in INERTIA_KEYS):  # numbers: check_urdf has read them
            continue
        link.remove(inertial)  # a link without <inertial>: what Gazebo makes of it
        dropped.append(link.get("name"))
    if not dropped:
        return ()
    note = (
        f"links of mass 0 with a non-zero <inertia>, which no body has: {', '.join(dropped)}; their inertia is "
        "ignored, as Gazebo ignores it (a zero-mass URDF link is a massless frame there)"
    )
    warn(f"{source}: {note}")
    return (note,)


#: cond(M) above which a model is said to be ill-conditioned. Solving ``M a = f`` loses about
#: ``log10 cond(M)`` of double precision's 16 digits: beyond 1e8, fewer than 8 are left, less than
#: the default relative tolerance of a run (1e-8) asks of each step. The bundled models are at
#: 2.7e4 (ODIN), 6.1 (the work-class ROV) and 6.1e6 (the work-class ROV with the Bravo 7 mounted).
ILL_CONDITIONED = 1e8


def _warn_ill_conditioned(robot, source: str):
    """Warn of a mass matrix ``M`` (rigid plus added, at the neutral configuration) of condition number above
    :data:`ILL_CONDITIONED`, naming the link that moves most in the motion ``M`` resists least."""
    moments, modes = np.linalg.eigh(robot.mass_matrix(robot.neutral_configuration))
    condition = moments[-1] / moments[0] if moments[0] > 0 else np.inf
    if condition <= ILL_CONDITIONED:
        return
    velocity = int(np.argmax(np.abs(modes[:, 0])))
    model = robot.model
    joint = next(j for j in range(1, model.njoints) if model.idx_vs[j] <= velocity < model.idx_vs[j] + model.nvs[j])
    link = next(f.name for f in model.frames if f.parentJoint == joint and f.type == pin.FrameType.BODY)
    warn(
        f"{source}: M(q) is ill-conditioned: condition number {condition:.3g} at the neutral configuration, above "
        f"{ILL_CONDITIONED:g}; the motion it resists least (inertia {moments[0]:.3g}) moves link '{link}' most "
        f"(velocity {velocity}, joint '{model.names[joint]}'). Accelerations lose about {np.log10(condition):.0f} "
        "of 16 digits, and a run may stop as diverged: give that link more mass, or added mass"
    )


def _warn_zero_efforts(model: pin.Model, source: str):
    for joint in range(2, model.njoints):
        start, width = model.joints[joint].idx_v, model.joints[joint].nv
        if np.any(model.effortLimit[start : start + width] == 0):
            warn(f"{source}: joint '{model.names[joint]}' has <limit effort=\"0\">: an actuation clips its torque to 0")
