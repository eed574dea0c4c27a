"""A URDF checked whole, on its XML, before Pinocchio reads it.

Pinocchio reads URDF through urdfdom, which takes some descriptions it
should refuse and reads others wrongly without a word: an inertia written
``nan`` makes the whole ``<inertial>`` vanish (the link becomes massless), a
negative or impossible inertia is taken as it is, and with two roots or a
closed loop the only message is "not a valid URDF model", with no file
named. The loader (:func:`uvms_pin.loader.load_string`) therefore checks the
description here first, one concept per function:

* the document (:func:`check_document`): a ``<robot name>`` with links, each
  link and joint named once;
* the tree (:func:`check_tree`): every joint names a parent and a child that
  exist, no link has two parents, there is one root, and every link hangs
  from it (a closed loop leaves links that do not);
* each joint (:func:`check_joint`): a known type, a finite origin, a finite
  and non-zero axis for the types that have one, limits that are numbers
  with ``lower <= upper`` and ``effort, velocity >= 0``; a ``<mimic>`` tag
  is refused (:func:`check_no_mimic` says why);
* each inertia (:func:`check_inertial`): a finite mass ``>= 0`` and a
  finite, positive semi-definite inertia matrix. Principal moments that
  break the triangle inequality ``I1 + I2 >= I3`` (no rigid body has them)
  are taken as Gazebo and Pinocchio take them: :func:`impossible_inertias`
  names each such link, for a warning and ``robot.notes``;
* every moving part (:func:`check_moving_mass`, once the hydrodynamic block
  is read): what a joint moves has mass or added mass, else ``M(q)`` is
  singular.

Numbers are read as urdfdom reads them (:func:`number_text`), not as
Python's ``float`` does: a value urdfdom would refuse is refused here, so
that the model checked is the model Pinocchio builds. Masses and inertias
have an upper bound (:data:`LARGEST_MASS`, :data:`LARGEST_INERTIA`) beyond
which ``M(q)`` would overflow.

Every failure names the file, the element (``joint 'arm_joint_1' <axis
xyz>``) and the value: :class:`~uvms_pin.errors.DescriptionError` for the
structure, :class:`~uvms_pin.errors.UnknownLinkError` for a link that does
not exist, :class:`~uvms_pin.errors.ParameterError` for a value.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

from .errors import DescriptionError, ParameterError, UnknownLinkError

__all__ = [
    "INERTIA_KEYS",
    "JOINT_TYPES",
    "LARGEST_INERTIA",
    "LARGEST_MASS",
    "PLAIN_NUMBER",
    "check_document",
    "check_inertial",
    "check_joint",
    "check_moving_mass",
    "check_no_mimic",
    "check_tree",
    "check_urdf",
    "impossible_inertias",
    "joint_axis",
    "link_masses",
    "number_text",
    "vector_text",
]

#: URDF's joint types, and those of them that move along or about an ``<axis>``.
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
_AXIS_TYPES = ("revolute", "continuous", "prismatic", "planar")
#: Published inertias are rounded: a principal moment may fall short of positive, or of the
#: triangle inequality, by this fraction of the largest moment (a thin disc written to four
#: digits misses ``I1 + I2 = I3`` by about 1e-4 of it) before it counts as impossible.
_INERTIA_ROUNDING = 1e-3
#: The six entries of a URDF ``<inertia>``.
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
#: The largest link mass (kg) and inertia entry (kg m^2) taken: a thousand times the largest ship
#: (about 6.6e8 kg), and that mass at 1 km. Far larger finite values (1e300) make M(q) overflow,
#: which would otherwise surface later as "M(q) is not positive definite".
LARGEST_MASS = 1e12
LARGEST_INERTIA = 1e18


# -- numbers in attributes ---------------------------------------------------------------
#: One number as C++ writes it: a sign, ASCII decimal digits with an optional point, an optional
#: exponent. Python's ``float`` also takes ``0_45`` (45), non-ASCII digits, ``nan`` and ``inf``.
PLAIN_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: A number as urdfdom reads one (urdfdom_headers ``urdf_model/utils.h`` ``strToDouble``: a
#: classic-locale ``std::istream >> double`` that must reach the end of the text): leading C
#: whitespace, then :data:`PLAIN_NUMBER` and nothing after. What it refuses in an ``<inertial>``,
#: it drops whole with only a message, so the loader must refuse it too.
_URDFDOM_NUMBER = re.compile(r"[ \t\n\v\f\r]*" + PLAIN_NUMBER.pattern)


def number_text(text, source: str, field: str) -> float:
    """A finite number written in an attribute, read as urdfdom reads it (``_URDFDOM_NUMBER``).

    Raises:
        ParameterError: not a number as urdfdom writes one, or too large for a double.
    """
    if not isinstance(text, str) or not _URDFDOM_NUMBER.fullmatch(text):
        reason = (
            "is missing"
            if text is None
            else "is not a number as URDF writes one (ASCII digits, '.', an exponent, no spaces after)"
        )
        raise ParameterError(reason, source=source, field=field, value=text)
    value = float(text)
    if not np.isfinite(value):
        raise ParameterError("must be finite (it is too large for a double)", source=source, field=field, value=text)
    return value


def vector_text(text, source: str, field: str) -> np.ndarray:
    """Three finite numbers written in an attribute (``xyz``, ``rpy``), separated by spaces
    (urdfdom's ``Vector3::init`` splits on ``" "`` only).

    Raises:
        ParameterError: not three numbers, or one of them NaN or infinite.
    """
    values = [piece for piece in str(text).split(" ") if piece]
    if len(values) != 3:
        raise ParameterError("must be three numbers", source=source, field=field, value=text)
    return np.array([number_text(value, source, field) for value in values])


def _origin(element: ET.Element, source: str, where: str):
    """Check the ``<origin xyz rpy>`` of ``element``, if it has one."""
    origin = element.find("origin")
    if origin is not None:
        for key in ("xyz", "rpy"):
            vector_text(origin.get(key, "0 0 0"), source, f"{where} <origin {key}>")


# -- the whole description ---------------------------------------------------------------
def check_urdf(root: ET.Element, source: str):
    """Every check of this module that needs only the XML (all but :func:`check_moving_mass`).

    Raises:
        DescriptionError: the first problem found (a subclass names its kind).
    """
    check_document(root, source)
    check_tree(root, source)
    for joint in root.findall("joint"):
        check_joint(joint, source)
    for link in root.findall("link"):
        check_inertial(link, source)
        for part in (*link.findall("visual"), *link.findall("collision")):
            _origin(part, source, f"link '{link.get('name')}' <{part.tag}>")


def check_document(root: ET.Element, source: str):
    """A ``<robot>`` element with a name and at least one link; links and joints each named once.

    Raises:
        DescriptionError: another root element, no name, no link, or a name given twice.
    """
    if root.tag != "robot":
        raise DescriptionError(
            "must be the document's root element (a URDF is a <robot>)",
            source=source,
            field="<robot>",
            value=f"<{root.tag}>",
        )
    if not (root.get("name") or "").strip():
        raise DescriptionError(
            "is required (the robot's name)", source=source, field="<robot name>", value=root.get("name")
        )
    if not root.findall("link"):
        raise DescriptionError(
            "has no <link>: a URDF describes at least the vehicle's body",
            source=source,
            field="<robot>",
            value=root.get("name"),
        )
    for tag in ("link", "joint"):
        names = [element.get("name") for element in root.findall(tag)]
        for name in names:
            if not (name or "").strip():
                raise DescriptionError("is required", source=source, field=f"<{tag} name>", value=name)
            if names.count(name) > 1:
                raise DescriptionError(f"names two <{tag}> elements", source=source, field=f"<{tag} name>", value=name)


def check_tree(root: ET.Element, source: str):
    """The links form one tree: joints between existing links, one parent each, one root, no loop.

    Raises:
        UnknownLinkError: a joint's parent or child that is not a link.
        DescriptionError: a joint without its parent or child, a link with
            two parents, no root or several, or links in a closed loop.
    """
    links = [link.get("name") for link in root.findall("link")]
    parents = {}
    for joint in root.findall("joint"):
        parent, child = (_end(joint, tag, links, source) for tag in ("parent", "child"))
        if child in parents:
            raise DescriptionError(
                f"is the child of joints '{parents[child][1]}' and '{joint.get('name')}': "
                "a link has one parent in a tree",
                source=source,
                field=f"joint '{joint.get('name')}' <child link>",
                value=child,
            )
        parents[child] = (parent, joint.get("name"))
    roots = [link for link in links if link not in parents]
    if len(roots) > 1:
        raise DescriptionError(
            f"has {len(roots)} root links (links no joint has as its child): a URDF is one tree; join them with joints",
            source=source,
            field="<robot> root links",
            value=roots,
        )
    reached = _below(roots[0], parents) if roots else set()
    looped = [link for link in links if link not in reached]
    if looped:
        raise DescriptionError(
            "form a closed loop (each link of it is the child of the next): a URDF is a tree",
            source=source,
            field="<robot> joints",
            value=_cycle(looped[0], parents),
        )


def _cycle(link: str, parents: dict) -> list[str]:
    """The joints of the loop met going up from ``link`` (a link no root reaches), from each link's
    ``(parent, joint)``."""
    path = []
    while link not in path:
        path.append(link)
        link = parents[link][0]
    return [parents[member][1] for member in path[path.index(link) :]]


def _end(joint: ET.Element, tag: str, links, source: str) -> str:
    """The link a joint's ``<parent>`` or ``<child>`` names."""
    element = joint.find(tag)
    field = f"joint '{joint.get('name')}' <{tag} link>"
    name = None if element is None else element.get("link")
    if name is None:
        raise DescriptionError("is required", source=source, field=field, value=None)
    if name not in links:
        raise UnknownLinkError(
            f"is not a link of this description (links: {', '.join(links)})", source=source, field=field, value=name
        )
    return name


def _below(root: str, parents: dict) -> set[str]:
    """The links that hang from ``root`` (itself included), from each link's ``(parent, joint)``."""
    children: dict[str, list[str]] = {}
    for child, (parent, _) in parents.items():
        children.setdefault(parent, []).append(child)
    reached, todo = set(), [root]
    while todo:
        link = todo.pop()
        reached.add(link)
        todo.extend(children.get(link, []))
    return reached


# -- joints ----------------------------------------------------------------------------
def check_joint(joint: ET.Element, source: str):
    """A known type, a finite origin, a finite non-zero axis where the type has one, and numeric limits.

    Raises:
        DescriptionError: an unknown type or a ``<mimic>`` tag.
        ParameterError: an origin or axis that is not three finite numbers,
            a zero axis, or a limit that is not a number, ``lower > upper``,
            or a negative effort or velocity.
    """
    name = joint.get("name")
    where = f"joint '{name}'"
    kind = joint.get("type")
    if kind not in JOINT_TYPES:
        raise DescriptionError(
            f"must be one of {', '.join(JOINT_TYPES)}", source=source, field=f"{where} <joint type>", value=kind
        )
    check_no_mimic(joint, source)
    _origin(joint, source, where)
    if kind in _AXIS_TYPES:
        joint_axis(joint, source)
    limit = joint.find("limit")
    if limit is not None:
        _check_limit(limit, source, where)


def joint_axis(joint: ET.Element, source: str) -> np.ndarray:
    """A joint's unit axis (3,) in the joint frame: its ``<axis xyz>``, or URDF's default ``1 0 0``.

    Raises:
        ParameterError: not three finite numbers, or all zero (the axis is the
            direction the joint moves along or about).
    """
    element = joint.find("axis")
    text = "1 0 0" if element is None else element.get("xyz", "1 0 0")
    field = f"joint '{joint.get('name')}' <axis xyz>"
    axis = vector_text(text, source, field)
    with np.errstate(over="ignore"):  # a length that overflows is refused below
        norm = np.linalg.norm(axis)
    if not norm > 0:
        raise ParameterError(
            "must be three numbers, not all zero: it is the direction the joint moves along or about",
            source=source,
            field=field,
            value=text,
        )
    if not np.isfinite(norm):
        raise ParameterError(
            "is too long: its length overflows (write it as a unit vector)", source=source, field=field, value=text
        )
    return axis / norm


def _check_limit(limit: ET.Element, source: str, where: str):
    values = {
        key: number_text(limit.get(key), source, f"{where} <limit {key}>")
        for key in ("lower", "upper", "effort", "velocity")
        if limit.get(key) is not None
    }
    for key in ("effort", "velocity"):
        if values.get(key, 0.0) < 0:
            raise ParameterError("must be >= 0", source=source, field=f"{where} <limit {key}>", value=limit.get(key))
    if values.get("lower", 0.0) > values.get("upper", 0.0):
        raise ParameterError(
            f"is above upper = {values.get('upper', 0.0):g} (an unwritten bound is 0 in URDF)",
            source=source,
            field=f"{where} <limit lower>",
            value=limit.get("lower"),
        )


def check_no_mimic(joint: ET.Element, source: str):
    """Refuse a ``<mimic>`` joint: uvms-pin neither ignores one nor can support it yet.

    Pinocchio builds mimic joints (``buildModelFromXML(..., mimic=True)``),
    and its CRBA, RNEA, generalized gravity and joint Jacobians hold on them
    (checked against the model without the mimic, reduced by the mimic's
    constraint). But uvms-pin also needs ``computeCoriolisMatrix``, which on
    a mimic model (Pinocchio 4.1) gives a ``C`` with ``C zeta != n - g`` and
    ``dM/dt - 2C`` not skew-symmetric, and ``computePotentialEnergy`` and
    ``aba``, which refuse mimic joints. Read without its ``<mimic>`` tag, the
    joint would be an independent degree of freedom: a different robot.

    Raises:
        DescriptionError: the joint has a ``<mimic>`` tag.
    """
    mimic = joint.find("mimic")
    if mimic is not None:
        raise DescriptionError(
            f"is not supported: on mimic joints Pinocchio {pin.__version__}'s Coriolis matrix is wrong "
            "(C zeta != n - g) and its potential energy refuses them, and ignoring the tag would make the joint "
            "an independent degree of freedom; make it a joint of its own, or fixed",
            source=source,
            field=f"joint '{joint.get('name')}' <mimic joint>",
            value=mimic.get("joint"),
        )


# -- inertias ------------------------------------------------------------------------------
def check_inertial(link: ET.Element, source: str) -> float:
    """A link's dry mass (kg), 0 without an ``<inertial>``, once its inertia is checked.

    Raises:
        ParameterError: a mass that is not a finite number ``>= 0``, an
            inertia entry that is not a finite number, or an inertia matrix
            that is not positive semi-definite (beyond rounding,
            ``_INERTIA_ROUNDING``): a negative moment is no body's, and makes
            ``M(q)`` indefinite.
    """
    inertial = link.find("inertial")
    if inertial is None:
        return 0.0
    where = f"link '{link.get('name')}'"
    _origin(inertial, source, f"{where} <inertial>")
    mass_element = inertial.find("mass")
    mass = _mass(None if mass_element is None else mass_element.get("value"), source, f"{where} <inertial><mass>")
    moments = _principal_moments(inertial, source, where)
    if moments is not None and moments[0] < -_tolerance(moments):
        raise ParameterError(
            f"is not positive semi-definite (principal moments {_moments(moments)} kg m^2)",
            source=source,
            field=f"{where} <inertia>",
            value=_inertia_text(inertial),
        )
    return mass


def impossible_inertias(root: ET.Element, source: str) -> tuple[str, ...]:
    """One remark per link whose principal moments break the triangle inequality ``I1 + I2 >= I3``.

    No rigid body has such an inertia (ECA A9's published hull, ``0.6, 30,
    35`` kg m^2, is one), but Gazebo and Pinocchio take it, and ``M(q)`` stays
    positive definite while the moments are: it is loaded as it is. Call
    after :func:`check_urdf` (the inertias are then known to be numbers).
    """
    remarks = []
    for link in root.findall("link"):
        inertial = link.find("inertial")
        moments = None if inertial is None else _principal_moments(inertial, source, f"link '{link.get('name')}'")
        if moments is not None and moments[0] + moments[1] < moments[2] - _tolerance(moments):
            I1, I2, I3 = (f"{value:.6g}" for value in moments)
            remarks.append(
                f"link '{link.get('name')}' <inertia> breaks the triangle inequality I1 + I2 >= I3 of its principal "
                f"moments ({I1} + {I2} < {I3} kg m^2): no rigid body has it, but Gazebo and Pinocchio take it, "
                "and so does uvms-pin"
            )
    return tuple(remarks)


def _principal_moments(inertial: ET.Element, source: str, where: str) -> np.ndarray | None:
    """The ascending principal moments (kg m^2) of an ``<inertial>``'s ``<inertia>``, or None without one.

    Raises:
        ParameterError: an entry that is not a finite number, or too large.
    """
    element = inertial.find("inertia")
    if element is None:
        return None
    entries = {
        key: number_text(element.get(key), source, f"{where} <inertia {key}>") for key in INERTIA_KEYS
    }  # urdfdom needs all six
    for key, entry in entries.items():
        if abs(entry) > LARGEST_INERTIA:
            raise ParameterError(
                f"is above {LARGEST_INERTIA:g} kg m^2 in size, beyond any vehicle or arm "
                "(products in M(q) would overflow)",
                source=source,
                field=f"{where} <inertia {key}>",
                value=element.get(key),
            )
    return np.linalg.eigvalsh(
        [
            [entries["ixx"], entries["ixy"], entries["ixz"]],
            [entries["ixy"], entries["iyy"], entries["iyz"]],
            [entries["ixz"], entries["iyz"], entries["izz"]],
        ]
    )


def _tolerance(moments: np.ndarray) -> float:
    """How far a rounded table's moments may miss an inequality (``_INERTIA_ROUNDING`` of the largest)."""
    return _INERTIA_ROUNDING * max(abs(moments).max(), np.finfo(float).tiny)


def _inertia_text(inertial: ET.Element) -> str:
    element = inertial.find("inertia")
    return " ".join(f"{key}={element.get(key)}" for key in INERTIA_KEYS)


def _mass(text, source: str, field: str) -> float:
    mass = number_text(text, source, field)
    if not mass >= 0:
        raise ParameterError("must be a finite mass >= 0 kg", source=source, field=field, value=mass)
    if mass > LARGEST_MASS:
        raise ParameterError(
            f"is above {LARGEST_MASS:g} kg, beyond any vehicle or arm (products in M(q) would overflow)",
            source=source,
            field=field,
            value=text,
        )
    return mass


def _moments(moments) -> str:
    return "[" + ", ".join(f"{value:.6g}" for value in moments) + "]"


def link_masses(root: ET.Element, source: str) -> dict[str, float]:
    """Every link's dry mass (kg), by name (:func:`check_inertial` on each)."""
    return {link.get("name"): check_inertial(link, source) for link in root.findall("link")}


# -- what the joints move ----------------------------------------------------------------
def check_moving_mass(root: ET.Element, bodies, source: str):
    """Every moving part has mass or added mass, so that ``M(q)`` can be positive definite.

    The free-flyer moves the whole description, and each joint that is not
    fixed moves the links below it. With neither a dry mass nor an added
    mass among them, that part has no inertia and ``M`` is singular.

    Args:
        root: the description, with locked and thruster joints already fixed.
        bodies: the :class:`~uvms_pin.hydrodynamics.HydrodynamicBody` s (added mass).
        source: the file, for messages.

    Raises:
        DescriptionError: naming the joint and the links it moves.
    """
    masses = link_masses(root, source)
    inert = {link for link, mass in masses.items() if mass == 0.0}
    inert -= {body.link for body in bodies if np.any(body.added_mass != 0.0)}
    joints = root.findall("joint")
    parents = {
        joint.find("child").get("link"): (joint.find("parent").get("link"), joint.get("name")) for joint in joints
    }
    root_link = next(link for link in masses if link not in parents)
    parts = [(root_link, "the free-flyer (the vehicle's 6 DoF)")]
    parts += [
        (joint.find("child").get("link"), f"joint '{joint.get('name')}'")
        for joint in joints
        if joint.get("type") != "fixed"
    ]
    for link, mover in parts:
        moved = _below(link, parents)
        if moved <= inert:
            raise DescriptionError(
                "moves links that have neither mass nor added mass, so M(q) would be singular: "
                "give one an <inertial> or a hydrodynamic entry",
                source=source,
                field=mover,
                value=sorted(moved),
            )
