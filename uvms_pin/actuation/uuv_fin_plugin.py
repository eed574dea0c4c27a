"""Read UUV Simulator's fin plugins from a URDF.

One block per fin, as ``uuv_gazebo_ros_plugins/urdf/fin_snippets.xacro`` writes it::

    <gazebo>
      <plugin name="eca_a9_fin0_model" filename="libuuv_fin_ros_plugin.so">
        <dynamics><type>FirstOrder</type><timeConstant>0.1</timeConstant></dynamics>
        <liftdrag><type>TwoLines</type><area>0.04155</area> ... </liftdrag>
        <current_velocity_topic>hydrodynamics/current_velocity</current_velocity_topic>
        <fin_id>0</fin_id>
        <link_name>eca_a9/fin0</link_name>
        <joint_name>eca_a9/fin0_joint</joint_name>
      </plugin>
    </gazebo>

The tags are those ``FinPlugin::Load`` reads (``uuv_gazebo_plugins/src/FinPlugin.cc``,
lines 48-129) and ``LiftDragModel.cc``'s two models; :mod:`uvms_pin.actuation.fin`
gives the model. As upstream:

* ``<fin_id>`` (>= 0), ``<link_name>``, ``<joint_name>``, ``<dynamics>`` and
  ``<liftdrag>`` are required (the plugin asserts them), and the joint
  carries the link; it is ``revolute`` (its ``<limit>`` bounds the command)
  or ``continuous`` (no bound);
* ``<current_velocity_topic>``, ``<input_topic>`` and ``<output_topic>`` are
  accepted and not read: the current comes from the simulation, and there
  are no topics (one warning for all fins);
* a ``<liftdrag>`` value left empty (ECA A9 writes ``<cda_stall></cda_stall>``)
  is read as 0, as sdformat's ``Get<double>`` returns it, with a warning.

Stricter than upstream, with an error naming the rule: an unknown tag or
``<type>``, a missing parameter, two fins with one id or one joint.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..errors import DescriptionError, UnknownLinkError
from ..urdf_checks import joint_axis, number_text
from ..validation import warn
from ..xml_tags import TagReader, check_tags
from .fin import LIFT_DRAG_MODELS, Fin, LiftDrag, TwoLinesLiftDrag
from .rotor import ROTOR_DYNAMICS, RotorDynamics
from .uuv_thruster_plugin import family_member

__all__ = ["FIN_PLUGIN_FILES", "FinPlugin", "fin_plugins", "read_fin_plugins"]

#: The plugin files whose blocks are fins (the ROS plugin and the plain Gazebo one read the same tags).
FIN_PLUGIN_FILES = ("libuuv_fin_ros_plugin.so", "libuuv_fin_plugin.so")
_TOPIC_TAGS = ("current_velocity_topic", "input_topic", "output_topic")
_PLUGIN_TAGS = {"fin_id", "link_name", "joint_name", "dynamics", "liftdrag", *_TOPIC_TAGS}
#: Joint types a fin may turn on.
_FIN_JOINT_TYPES = ("revolute", "continuous")


@dataclass(frozen=True)
class FinPlugin:
    """What one fin block says, before the model places it in the body frame (attributes as :class:`Fin`)."""

    name: str
    fin_id: int
    link: str
    joint: str
    axis: np.ndarray
    angle_limits: tuple[float, float]
    dynamics: RotorDynamics
    lift_drag: LiftDrag
    source: str

    def placed(self, link_to_body) -> Fin:
        """The :class:`Fin`, with its link's pose at angle 0 in the body frame ``link_to_body`` (``pin.SE3``)."""
        return Fin(
            name=self.name,
            fin_id=self.fin_id,
            link=self.link,
            joint=self.joint,
            position=link_to_body.translation.copy(),
            rotation=link_to_body.rotation.copy(),
            axis=self.axis,
            angle_limits=self.angle_limits,
            dynamics=self.dynamics,
            lift_drag=self.lift_drag,
            source=self.source,
        )


def fin_plugins(robot: ET.Element) -> list[ET.Element]:
    """The fin ``<plugin>`` elements under the ``<gazebo>`` children of ``robot``, in file order."""
    return [p for g in robot.findall("gazebo") for p in g.findall("plugin") if p.get("filename") in FIN_PLUGIN_FILES]


def read_fin_plugins(robot: ET.Element, source: str) -> tuple[FinPlugin, ...]:
    """Every fin block of a URDF, ordered by ``<fin_id>``.

    Raises:
        UnknownLinkError: a ``<link_name>`` or ``<joint_name>`` the description does not have.
        UnknownTagError: a tag the plugin does not read.
        ParameterError: a missing or bad value.
        DescriptionError: a joint that does not carry its link or is of another
            type, or two fins with one id or one joint.
    """
    links = {link.get("name") for link in robot.findall("link")}
    joints = {joint.get("name"): joint for joint in robot.findall("joint")}
    elements = fin_plugins(robot)
    plugins = tuple(_read_plugin(element, index, source, links, joints) for index, element in enumerate(elements))
    for attribute, what in (("fin_id", "<fin_id>"), ("joint", "<joint_name>")):
        values = [getattr(plugin, attribute) for plugin in plugins]
        repeated = next((value for value in values if values.count(value) > 1), None)
        if repeated is not None:
            raise DescriptionError("is given to two fins", source=source, field=f"fin plugin {what}", value=repeated)
    topics = sorted({tag for element in elements for tag in _TOPIC_TAGS if element.find(tag) is not None})
    if topics:
        warn(
            f"{source}: the fin plugins' {', '.join(f'<{tag}>' for tag in topics)} are not read: the current comes "
            "from simulate(..., current=...) or a scenario's [current] table, and the commands from the controller"
        )
    return tuple(sorted(plugins, key=lambda plugin: plugin.fin_id))


def _read_plugin(element: ET.Element, index: int, source: str, links, joints) -> FinPlugin:
    name = element.get("name") or f"fin plugin {index}"
    where = f"fin plugin '{name}'"
    check_tags(element, _PLUGIN_TAGS, source, where)
    reader = TagReader(source, where)
    fin_id = reader.integer(element, "fin_id")
    if fin_id < 0:
        raise reader.error("fin_id", fin_id, "must be >= 0 (FinPlugin.cc asserts it)")
    link = reader.name(element, "link_name")
    if link not in links:
        raise UnknownLinkError(
            f"is not a link of this model (links: {', '.join(sorted(links))})",
            source=source,
            field=f"{where} <link_name>",
            value=link,
        )
    joint_name = reader.name(element, "joint_name")
    if joint_name not in joints:
        raise UnknownLinkError(
            f"is not a joint of this model (joints: {', '.join(sorted(joints))})",
            source=source,
            field=f"{where} <joint_name>",
            value=joint_name,
        )
    joint = joints[joint_name]
    _check_fin_joint(joint, link, source, where)
    lift_drag = family_member(_empty_as_zero(element, source, where), "liftdrag", LIFT_DRAG_MODELS, source, where)
    _warn_quirks(lift_drag, source, where)
    return FinPlugin(
        name=name,
        fin_id=fin_id,
        link=link,
        joint=joint_name,
        axis=joint_axis(joint, source),
        angle_limits=_angle_limits(joint, source),
        dynamics=family_member(element, "dynamics", ROTOR_DYNAMICS, source, where),
        lift_drag=lift_drag,
        source=source,
    )


def _check_fin_joint(joint: ET.Element, link: str, source: str, where: str):
    child = joint.find("child")
    field = f"{where} <joint_name>"
    if child is None or child.get("link") != link:
        carried = None if child is None else child.get("link")
        raise DescriptionError(
            f"does not carry the fin link '{link}' (its child is {carried!r})",
            source=source,
            field=field,
            value=joint.get("name"),
        )
    if joint.get("type") not in _FIN_JOINT_TYPES:
        raise DescriptionError(
            f"is a {joint.get('type')} joint; a fin turns on a {' or '.join(_FIN_JOINT_TYPES)} joint",
            source=source,
            field=field,
            value=joint.get("name"),
        )


def _angle_limits(joint: ET.Element, source: str) -> tuple[float, float]:
    """The joint's ``(lower, upper)`` (rad): what ``FinPlugin.cc`` limits the command to; none for ``continuous``."""
    limit = joint.find("limit")
    if joint.get("type") == "continuous" or limit is None:
        return (-np.inf, np.inf)
    name = joint.get("name")
    return tuple(
        number_text(limit.get(key, "0"), source, f"joint '{name}' <limit {key}>") for key in ("lower", "upper")
    )


def _empty_as_zero(element: ET.Element, source: str, where: str) -> ET.Element:
    """The plugin with each empty ``<liftdrag>`` value read as 0, as sdformat reads it, with a warning."""
    block = element.find("liftdrag")
    empty = (
        []
        if block is None
        else [child.tag for child in block if child.tag != "type" and not (child.text or "").strip()]
    )
    if not empty:
        return element
    warn(
        f"{source}: {where} <liftdrag> {', '.join(f'<{tag}>' for tag in empty)} is empty: read as 0, "
        "as sdformat's Get<double> returns it to UUV Simulator's LiftDragModel.cc"
    )
    element = copy.deepcopy(element)
    for child in element.find("liftdrag"):
        if child.tag in empty:
            child.text = "0"
    return element


def _warn_quirks(lift_drag: LiftDrag, source: str, where: str):
    """Warn where UUV Simulator's TwoLines model, followed as written, departs from a lift-drag polar."""
    if not isinstance(lift_drag, TwoLinesLiftDrag):
        return
    if lift_drag.cda != 0:
        warn(
            f"{source}: {where} <liftdrag> <cda> = {lift_drag.cda:g}: UUV Simulator's drag coefficient cda * alpha is "
            "odd in alpha (LiftDragModel.cc line 256): at alpha < 0 drag pushes along the flow; followed as written"
        )
    if lift_drag.cla_stall != lift_drag.cda_stall:
        warn(
            f"{source}: {where} <liftdrag> <cla_stall> = {lift_drag.cla_stall:g} differs from <cda_stall> = "
            f"{lift_drag.cda_stall:g}: below -alpha_stall UUV Simulator's lift uses cda_stall (LiftDragModel.cc 249); "
            "followed as written"
        )
