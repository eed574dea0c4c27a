"""Read UUV Simulator's thruster plugins from a URDF.

One block per thruster, as ``uuv_gazebo_ros_plugins/urdf/thruster_snippets.xacro``
writes it::

    <gazebo>
      <plugin name="rexrov_0_thruster_model" filename="libuuv_thruster_ros_plugin.so">
        <linkName>rexrov/thruster_0</linkName>
        <jointName>rexrov/thruster_0_joint</jointName>
        <thrusterID>0</thrusterID>
        <dynamics><type>FirstOrder</type><timeConstant>0.05</timeConstant></dynamics>
        <conversion><type>Basic</type><rotorConstant>0.00031</rotorConstant></conversion>
        <!-- optional: clampMin, clampMax, thrustMin, thrustMax, gain,
             thrust_efficiency, propeller_efficiency -->
      </plugin>
    </gazebo>

The tags are those ``ThrusterPlugin::Load`` reads (``uuv_gazebo_plugins/src/ThrusterPlugin.cc``);
docs/thrusters.md gives their meaning. Where uvms-pin is stricter than the
plugin, it says so in an error instead of carrying on:

* ``<linkName>``, ``<jointName>``, ``<thrusterID>``, ``<dynamics>`` and
  ``<conversion>`` are required (the plugin dereferences a missing joint);
  the joint must exist, be ``continuous``, ``revolute`` or ``fixed``, and
  carry the link; two thrusters may not share an id;
* an unknown ``<type>`` or a missing parameter is an error (the plugin
  prints a line and crashes later);
* a minimum at or above its maximum drops both bounds, as the plugin does
  (``ThrusterPlugin.cc`` lines 117-122 for the clamp, 131-136 for the
  thrust), with a warning: UUV Simulator's tutorial writes ``0``/``0`` to
  mean no clamp, and LAUV's description ``3000``/``-3000``;
* an efficiency outside [0, 1] is an error (the plugin replaces it by 1);
* any other tag is an error.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..errors import DescriptionError, UnknownLinkError
from ..urdf_checks import joint_axis
from ..validation import warn
from ..xml_tags import TagReader, check_tags
from .conversion import THRUST_CONVERSIONS, ThrustConversion
from .rotor import ROTOR_DYNAMICS, RotorDynamics
from .thruster import UNLIMITED, Thruster

__all__ = ["THRUSTER_PLUGIN_FILES", "ThrusterPlugin", "family_member", "read_thruster_plugins", "thruster_plugins"]

#: The plugin files whose blocks are thrusters (the ROS plugin and the plain Gazebo one read the same tags).
THRUSTER_PLUGIN_FILES = ("libuuv_thruster_ros_plugin.so", "libuuv_thruster_plugin.so")
_PLUGIN_TAGS = {
    "linkName",
    "jointName",
    "thrusterID",
    "dynamics",
    "conversion",
    "clampMin",
    "clampMax",
    "thrustMin",
    "thrustMax",
    "gain",
    "thrust_efficiency",
    "propeller_efficiency",
}
#: Joint types a thruster may hang on (UUV Simulator's snippets use ``continuous``).
_THRUSTER_JOINT_TYPES = ("continuous", "revolute", "fixed")


@dataclass(frozen=True)
class ThrusterPlugin:
    """What one thruster block says, before the model places it in the body frame.

    Attributes:
        axis: (3,) the unit thrust axis in the thruster link's frame: the
            joint's ``<axis>`` (URDF's default ``1 0 0``, the link's x axis).
        others: as :class:`~uvms_pin.actuation.thruster.Thruster`.
    """

    name: str
    link: str
    joint: str
    thruster_id: int
    axis: np.ndarray
    dynamics: RotorDynamics
    conversion: ThrustConversion
    command_clamp: tuple[float, float]
    gain: float
    thrust_limits: tuple[float, float]
    thrust_efficiency: float
    propeller_efficiency: float
    source: str

    def placed(self, link_to_body) -> Thruster:
        """The :class:`Thruster`, with its link's pose in the body frame ``link_to_body`` (``pin.SE3``)."""
        return Thruster(
            name=self.name,
            link=self.link,
            joint=self.joint,
            thruster_id=self.thruster_id,
            position=link_to_body.translation.copy(),
            direction=link_to_body.rotation @ self.axis,
            dynamics=self.dynamics,
            conversion=self.conversion,
            command_clamp=self.command_clamp,
            gain=self.gain,
            thrust_limits=self.thrust_limits,
            thrust_efficiency=self.thrust_efficiency,
            propeller_efficiency=self.propeller_efficiency,
            source=self.source,
        )


def thruster_plugins(robot: ET.Element) -> list[ET.Element]:
    """The thruster ``<plugin>`` elements under the ``<gazebo>`` children of ``robot``, in file order."""
    return [
        p for g in robot.findall("gazebo") for p in g.findall("plugin") if p.get("filename") in THRUSTER_PLUGIN_FILES
    ]


def read_thruster_plugins(robot: ET.Element, source: str) -> tuple[ThrusterPlugin, ...]:
    """Every thruster block of a URDF, ordered by ``<thrusterID>``.

    Args:
        robot: the ``<robot>`` element, before any joint is rewritten.
        source: the file, for messages.

    Raises:
        UnknownLinkError: a ``<linkName>`` or ``<jointName>`` the description does not have.
        UnknownTagError: a tag the plugin does not read.
        ParameterError: a missing or bad value (module docstring).
        DescriptionError: a joint that does not carry its link, or of another
            type, or two thrusters with one id or one joint.
    """
    links = {link.get("name") for link in robot.findall("link")}
    joints = {joint.get("name"): joint for joint in robot.findall("joint")}
    plugins = tuple(
        _read_plugin(element, index, source, links, joints) for index, element in enumerate(thruster_plugins(robot))
    )
    for attribute, what in (("thruster_id", "<thrusterID>"), ("joint", "<jointName>")):
        values = [getattr(plugin, attribute) for plugin in plugins]
        repeated = next((value for value in values if values.count(value) > 1), None)
        if repeated is not None:
            raise DescriptionError(
                "is given to two thrusters", source=source, field=f"thruster plugin {what}", value=repeated
            )
    return tuple(sorted(plugins, key=lambda plugin: plugin.thruster_id))


def _read_plugin(element: ET.Element, index: int, source: str, links, joints) -> ThrusterPlugin:
    name = element.get("name") or f"thruster plugin {index}"
    where = f"thruster plugin '{name}'"
    check_tags(element, _PLUGIN_TAGS, source, where)
    reader = TagReader(source, where)
    link = reader.name(element, "linkName")
    if link not in links:
        raise UnknownLinkError(
            f"is not a link of this model (links: {', '.join(sorted(links))})",
            source=source,
            field=f"{where} <linkName>",
            value=link,
        )
    joint_name = reader.name(element, "jointName")
    if joint_name not in joints:
        raise UnknownLinkError(
            f"is not a joint of this model (joints: {', '.join(sorted(joints))})",
            source=source,
            field=f"{where} <jointName>",
            value=joint_name,
        )
    axis = _thrust_axis(joints[joint_name], link, source, where)
    return ThrusterPlugin(
        name=name,
        link=link,
        joint=joint_name,
        thruster_id=reader.integer(element, "thrusterID"),
        axis=axis,
        dynamics=family_member(element, "dynamics", ROTOR_DYNAMICS, source, where),
        conversion=family_member(element, "conversion", THRUST_CONVERSIONS, source, where),
        command_clamp=_bounds(element, reader, "clampMin", "clampMax"),
        gain=reader.scalar(element, "gain", 1.0),
        thrust_limits=_bounds(element, reader, "thrustMin", "thrustMax"),
        thrust_efficiency=reader.scalar(element, "thrust_efficiency", 1.0),
        propeller_efficiency=reader.scalar(element, "propeller_efficiency", 1.0),
        source=source,
    )


def _thrust_axis(joint: ET.Element, link: str, source: str, where: str) -> np.ndarray:
    """The joint's unit axis in its child link's frame, after checking the joint carries ``link``."""
    field = f"{where} <jointName>"
    child = joint.find("child")
    if child is None or child.get("link") != link:
        carried = None if child is None else child.get("link")
        raise DescriptionError(
            f"does not carry the thruster link '{link}' (its child is {carried!r})",
            source=source,
            field=field,
            value=joint.get("name"),
        )
    if joint.get("type") not in _THRUSTER_JOINT_TYPES:
        raise DescriptionError(
            f"is a {joint.get('type')} joint; a thruster joint is {', '.join(_THRUSTER_JOINT_TYPES)}",
            source=source,
            field=field,
            value=joint.get("name"),
        )
    return np.array([1.0, 0.0, 0.0]) if joint.get("type") == "fixed" else joint_axis(joint, source)


def family_member(element: ET.Element, tag: str, family: dict, source: str, where: str):
    """The ``<dynamics>`` or ``<conversion>`` model (or a fin's ``<liftdrag>``): its ``<type>`` and its parameters."""
    block = element.find(tag)
    reader = TagReader(source, where)
    if block is None:
        raise reader.error(tag, None, "is required")
    block_where = f"{where} <{tag}>"
    block_reader = TagReader(source, block_where)
    kind = block_reader.text(block, "type")
    if kind not in family:
        raise block_reader.error("type", kind, f"must be one of {', '.join(family)}")
    cls = family[kind]
    check_tags(block, {"type", *cls.tags}, source, f"{block_where} type={kind}")
    values = []
    for parameter in cls.tags:
        if parameter in cls.table_tags:
            table = block_reader.values(block, parameter)
            if table is None:
                raise block_reader.error(parameter, None, "is required")
            values.append(table)
        else:
            values.append(block_reader.scalar(block, parameter))
    return cls(*values, source=source, where=f"{block_where} ")


def _bounds(element: ET.Element, reader: TagReader, low_tag: str, high_tag: str) -> tuple[float, float]:
    """``(min, max)`` from two optional tags; ``min >= max`` means none, as in UUV Simulator (with a warning)."""
    low = reader.scalar(element, low_tag, UNLIMITED[0])
    high = reader.scalar(element, high_tag, UNLIMITED[1])
    if low >= high:
        warn(
            f"{reader.source}: {reader.where} <{low_tag}> = {low:g} >= <{high_tag}> = {high:g}: UUV Simulator's "
            "ThrusterPlugin.cc drops both bounds when the minimum is not below the maximum, and so does uvms-pin"
        )
        return UNLIMITED
    return low, high
