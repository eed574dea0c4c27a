"""The links as Gazebo builds them from a URDF: fixed joints lumped into their parent.

Gazebo reads a URDF through sdformat's ``parser_urdf.cc``, which merges the
child of every ``fixed`` joint into its parent link, mass and inertia
included (``ReduceFixedJoints`` and ``ReduceInertialToParent``; the masses
add, sdformat ``src/parser_urdf.cc`` lines 410-471 and 743-748, commit
``2ace536``). A joint whose ``<gazebo reference="joint">`` holds
``<preserveFixedJoint>`` or ``<disableFixedJointLumping>`` set to ``true``,
``yes`` or ``1`` is kept (lines 1530-1548 and ``FixedJointShouldBeReduced``, 3471-3481). Only the
file's own fixed joints count: the locked and thruster joints the loader
rewrites as fixed are revolute or continuous in Gazebo, and stay links.

The UUV Simulator plugins then read the merged link: ``<neutrally_buoyant>``
takes its mass (``BuoyantObject.cc`` lines 66-79). :func:`lumped_masses` is
that mass for every link, computed before the loader rewrites any joint.
A block entry on a link Gazebo merges away is one UUV Simulator skips
("link not found", ``UnderwaterObjectPlugin.cc`` lines 122-128): uvms-pin
applies it on that link's frame, which its model keeps (ODIN's ``load``
is one), and that link's mass then counts for its own entry only
(``claimed`` in :func:`lumped_masses`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Collection, Mapping

__all__ = ["kept_fixed_joints", "lumped_masses"]

#: The ``<gazebo reference="joint">`` flags that keep a fixed joint (and its child link) apart.
_KEEP_FLAGS = ("preserveFixedJoint", "disableFixedJointLumping")


def kept_fixed_joints(root: ET.Element) -> set[str]:
    """The fixed joints a ``<gazebo reference>`` flag keeps from being lumped."""
    kept = set()
    for gazebo in root.findall("gazebo"):
        for flag in _KEEP_FLAGS:
            element = gazebo.find(flag)
            if element is not None and (element.text or "").strip().lower() in ("true", "yes", "1"):
                kept.add(gazebo.get("reference"))
    return kept


def _lumped_children(root: ET.Element) -> dict[str, list[str]]:
    """Each link's children across the fixed joints Gazebo lumps."""
    kept = kept_fixed_joints(root)
    children: dict[str, list[str]] = {}
    for joint in root.findall("joint"):
        if joint.get("type") == "fixed" and joint.get("name") not in kept:
            children.setdefault(joint.find("parent").get("link"), []).append(joint.find("child").get("link"))
    return children


def lumped_masses(root: ET.Element, masses: Mapping[str, float], claimed: Collection[str] = ()) -> dict[str, float]:
    """Every link's mass (kg) with the links lumped into it: Gazebo's mass of that link.

    Args:
        root: the description as written (before the loader rewrites any joint).
        masses: each link's own ``<inertial>`` mass, by name.
        claimed: the links with a hydrodynamic entry of their own. A link
            lumped into another but claimed keeps its mass (and what is
            lumped into it) for its own entry, so that no kilogram is made
            neutral twice. In a file Gazebo runs as written no such link
            exists (Gazebo skips its entry), and this changes nothing.

    Returns:
        ``{link: its mass plus that of every unclaimed link below it across
        lumped fixed joints}``.
    """
    children = _lumped_children(root)
    claimed = set(claimed)
    totals: dict[str, float] = {}
    for link in masses:
        total, below = 0.0, [link]
        while below:
            current = below.pop()
            total += masses[current]
            below.extend(child for child in children.get(current, []) if child not in claimed)
        totals[link] = total
    return totals
