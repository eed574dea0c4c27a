"""Read UUV Simulator's hydrodynamic block from a URDF.

The block is the one the ROS underwater world already uses::

    <gazebo>
      <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
        <fluid_density>1000</fluid_density>
        <link name="base_link">
          <volume>0.12479</volume>
          <center_of_buoyancy>0 0 0</center_of_buoyancy>
          <neutrally_buoyant>0</neutrally_buoyant>
          <hydrodynamic_model>
            <type>fossen</type>
            <added_mass>... 36 values, row-major ...</added_mass>
            <linear_damping>... 6 or 36 values ...</linear_damping>
            <quadratic_damping>... 6 or 36 values ...</quadratic_damping>
          </hydrodynamic_model>
        </link>
      </plugin>
    </gazebo>

Meaning of each tag, as uvms-pin reads it (docs/hydrodynamics.md has more):

* ``fluid_density`` (kg/m^3, default 1028 as in UUV Simulator). Unlike the
  plugin, it is used for every derived coefficient too.
* ``volume`` (m^3, default 0) and ``center_of_buoyancy`` (m, link frame,
  measured from the link origin; default 0 0 0).
* ``neutrally_buoyant``: when true the volume is ``link mass / rho``; a given
  ``<volume>`` that disagrees is overridden, as UUV Simulator does, but with
  a warning.
* ``flow_velocity_topic`` and ``use_global_current`` (currents) are accepted
  with a warning: the current comes from ``simulate(..., current=...)`` or a
  scenario's ``[current]`` table (:mod:`uvms_pin.currents`), not a topic.
  ``debug`` has no effect.
* ``fossen``: the whole of UUV Simulator's ``HMFossen``
  (``HydrodynamicModel.cc``, lines 223-357 and 463-494): ``added_mass`` (36),
  ``linear_damping``, ``linear_damping_forward_speed`` and
  ``quadratic_damping`` (6 = diagonal, or 36), all in the link frame about
  the link origin, damping with Fossen's negative signs (force ``+D nu``
  with ``D <= 0``). As upstream (lines 479-485), only the diagonal of a
  36-value quadratic damping acts: its off-diagonal entries are dropped,
  with a warning and a note. The forward-speed damping ``D_F`` acts as
  ``u D_F nu`` with ``u`` the relative surge speed; it dissipates only for
  the speeds :meth:`~uvms_pin.hydrodynamics.HydrodynamicBody.dissipative_surge_speeds`
  gives, which a warning and a note state. The run-time parameters of
  ``HMFossen`` (set through ROS services upstream,
  ``UnderwaterObjectROSPlugin.cc``) are read as tags of the block:
  ``scaling_added_mass`` ``s_a`` and ``offset_added_mass`` ``o_a`` give
  ``s_a (M_A + o_a I)`` (lines 490-494); ``offset_linear_damping``,
  ``offset_lin_forward_speed_damping`` and ``offset_nonlin_damping`` add
  ``o I`` to their matrix (Fossen's signs), and ``scaling_damping`` scales
  all three (lines 474-486); ``scaling_volume`` ``s_V`` and ``offset_volume``
  ``o_V`` give ``max(0, s_V (V + o_V))`` (``BuoyantObject.cc`` lines 224-227).
  A negative scaling is refused, as ``SetParam`` refuses it (lines 583-600).
* ``sphere`` (``radius``), ``cylinder`` (``radius``, ``length``, ``axis``
  in i/j/k) and ``spheroid`` (``radius``, ``length``, ``axis``, a prolate
  spheroid; optional ``quadratic_damping``): coefficients from geometry
  (:mod:`uvms_pin.hydrodynamics.shapes`) about the shape's centre, which is
  the centre of buoyancy; an optional ``linear_damping`` is about the same
  point. ``volume`` defaults to the shape's own.
* ``box`` (``width``, ``length``, ``height``: the extents along the link's
  x, y and z): a size a shape block leaves out is taken from it by UUV
  Simulator's rules (``HydrodynamicModel.cc``): the radius is the smallest
  extent, the length the largest, the axis that of the largest (x first on a
  tie). ``robot.notes`` lists every size so taken. A ``fossen`` block has no
  use for it: UUV Simulator uses it there only for partial submergence at
  the surface, which uvms-pin does not model (a warning says so).
* With ``frame_convention="flu"`` (ROS links, z up) the matrices are read in
  the link's FRD twin (rotated by pi about x), exactly as the plugin applies
  them, and ``center_of_buoyancy`` in the link's own axes.

Any other tag, a missing required one, a link that the model does not have,
or a value of the wrong size raises an error naming the file, the link, the
tag and the value. Nothing is ignored in silence.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..conventions import FLU_TO_FRD
from ..errors import DescriptionError, ParameterError, UnknownLinkError
from ..validation import warn
from ..xml_tags import TagReader, check_tags
from . import shapes
from .body import HydrodynamicBody

__all__ = ["UUV_DEFAULT_FLUID_DENSITY", "HydrodynamicBlock", "fluid_density", "read_uuv_plugin", "uuv_plugins"]

#: UUV Simulator's default fluid density (kg/m^3), sea water.
UUV_DEFAULT_FLUID_DENSITY = 1028.0
#: The densest fluid taken (kg/m^3): seven times mercury's. Far larger finite values (1e300)
#: overflow the buoyancy and added mass, which would surface later as a bad mass matrix.
LARGEST_FLUID_DENSITY = 1e5
#: The largest volume taken (m^3): a cube of :data:`~uvms_pin.hydrodynamics.shapes.LARGEST_SIZE`.
LARGEST_VOLUME = shapes.LARGEST_SIZE**3

_TOP_LEVEL_TAGS = {"fluid_density", "link", "flow_velocity_topic", "use_global_current", "debug"}
_LINK_TAGS = {"volume", "center_of_buoyancy", "neutrally_buoyant", "hydrodynamic_model", "box"}
#: ``HMFossen``'s run-time parameters and their defaults (``HydrodynamicModel.cc`` lines 252-310,
#: ``BuoyantObject.cc`` lines 41-42), read as tags of a ``fossen`` block.
_FOSSEN_FACTORS = {
    "scaling_added_mass": 1.0,
    "offset_added_mass": 0.0,
    "scaling_damping": 1.0,
    "offset_linear_damping": 0.0,
    "offset_lin_forward_speed_damping": 0.0,
    "offset_nonlin_damping": 0.0,
    "scaling_volume": 1.0,
    "offset_volume": 0.0,
}
_MODEL_TAGS = {
    "fossen": {
        "type",
        "added_mass",
        "linear_damping",
        "quadratic_damping",
        "linear_damping_forward_speed",
        *_FOSSEN_FACTORS,
    },
    "sphere": {"type", "radius", "linear_damping"},
    "cylinder": {"type", "radius", "length", "axis", "linear_damping"},
    "spheroid": {"type", "radius", "length", "axis", "linear_damping", "quadratic_damping"},
}
#: ``<box>``'s tags, in the order of the link axes they measure (UUV Simulator: width x, length y, height z).
_BOX_TAGS = ("width", "length", "height")
_AXIS_NAMES = "ijk"


@dataclass(frozen=True)
class HydrodynamicBlock:
    """The content of one URDF's hydrodynamic block.

    Attributes:
        fluid_density: rho (kg/m^3).
        bodies: one :class:`HydrodynamicBody` per ``<link>`` entry.
        notes: the sizes taken from ``<box>`` elements, one line per link.
    """

    fluid_density: float
    bodies: tuple[HydrodynamicBody, ...]
    notes: tuple[str, ...] = ()


def _is_uuv_plugin(plugin: ET.Element) -> bool:
    return plugin.get("name") == "uuv_plugin" or "underwater_object" in plugin.get("filename", "")


def uuv_plugins(element: ET.Element) -> list[ET.Element]:
    """The UUV hydrodynamic ``<plugin>`` elements under the ``<gazebo>`` children of ``element``."""
    return [p for g in element.findall("gazebo") for p in g.findall("plugin") if _is_uuv_plugin(p)]


def fluid_density(plugin: ET.Element, source: str) -> float:
    """The block's ``<fluid_density>`` (kg/m^3), UUV Simulator's default when absent.

    Raises:
        ParameterError: not a positive number.
    """
    density = TagReader(source, "<plugin>").scalar(plugin, "fluid_density", UUV_DEFAULT_FLUID_DENSITY)
    if density <= 0:
        raise ParameterError("must be > 0 kg/m^3", source=source, field="<fluid_density>", value=density)
    if density > LARGEST_FLUID_DENSITY:
        raise ParameterError(
            f"must be <= {LARGEST_FLUID_DENSITY:g} kg/m^3: no fluid is denser (buoyancy and added mass would overflow)",
            source=source,
            field="<fluid_density>",
            value=density,
        )
    return density


def read_uuv_plugin(
    robot: ET.Element,
    source: str,
    link_masses: Mapping[str, float],
    frame_convention: str = "frd",
) -> HydrodynamicBlock | None:
    """Parse the UUV Simulator block of a URDF.

    Args:
        robot: the ``<robot>`` element.
        source: file name, for messages.
        link_masses: dry mass (kg) of every link of the model, by name.
        frame_convention: ``"frd"`` (native) or ``"flu"`` (ROS).

    Returns:
        The block, or None if the URDF has none.

    Raises:
        DescriptionError: two blocks, or an unknown top-level tag.
        UnknownLinkError: a ``<link name>`` the model does not have.
        UnknownTagError: a tag that is not part of the schema above.
        ParameterError: a value of the wrong size, sign or kind.
    """
    plugins = uuv_plugins(robot)
    if not plugins:
        return None
    if len(plugins) > 1:
        raise DescriptionError(
            "a URDF may hold one UUV hydrodynamic block", source=source, field="<plugin>", value=len(plugins)
        )
    plugin = plugins[0]
    check_tags(plugin, _TOP_LEVEL_TAGS, source, "<plugin>", repeatable={"link"})
    _warn_currents(plugin, source)
    density = fluid_density(plugin, source)
    bodies, notes = [], []
    for element in plugin.findall("link"):
        name = element.get("name")
        if name not in link_masses:
            raise UnknownLinkError(
                f"is not a link of this model (links: {', '.join(sorted(link_masses))})",
                source=source,
                field="<plugin><link name>",
                value=name,
            )
        body, link_notes = _read_link(element, name, source, density, link_masses[name], frame_convention)
        bodies.append(body)
        notes.extend(link_notes)
    names = [b.link for b in bodies]
    duplicate = next((n for n in names if names.count(n) > 1), None)
    if duplicate is not None:
        raise DescriptionError(
            "appears in two <link> entries", source=source, field="<plugin><link name>", value=duplicate
        )
    return HydrodynamicBlock(density, tuple(bodies), tuple(notes))


def _warn_currents(plugin: ET.Element, source: str):
    for tag in ("flow_velocity_topic", "use_global_current"):
        if plugin.find(tag) is not None:
            warn(
                f"{source}: <plugin> <{tag}> is not read: uvms-pin takes the current from simulate(..., current=...) "
                "or a scenario's [current] table"
            )


class _Reader(TagReader):
    """A :class:`~uvms_pin.xml_tags.TagReader` that also reads 6x6 matrices and damping."""

    def matrix(self, element: ET.Element, tag: str, sizes: tuple[int, ...] = (6, 36)) -> np.ndarray | None:
        array = self.values(element, tag, sizes)
        if array is None:
            return None
        return np.diag(array) if array.size == 6 else array.reshape(6, 6)

    def damping(self, element: ET.Element, tag: str, offset: float = 0.0) -> np.ndarray:
        """A damping matrix in Fossen's sign plus ``offset`` times I, returned with the physical sign (>= 0)."""
        D = self.matrix(element, tag)
        D = (np.zeros((6, 6)) if D is None else D) + offset * np.eye(6)
        if np.any(np.diag(D) > 0):
            raise self.error(
                tag,
                self.text(element, tag),
                "has a positive diagonal entry"
                + (f" once its offset {offset:g} is added" if offset else "")
                + "; UUV Simulator's Fossen convention stores damping as "
                "hydrodynamic derivatives (X_u <= 0), so a positive value would add energy",
            )
        return -D


def _read_link(element, name, source, density, mass, frame_convention) -> tuple[HydrodynamicBody, tuple[str, ...]]:
    """One ``<link>`` entry's body, and its notes (sizes taken from ``<box>``, UUV Simulator's rules applied)."""
    where = f"link '{name}'"
    check_tags(element, _LINK_TAGS, source, where)
    reader = _Reader(source, where)
    model = element.find("hydrodynamic_model")
    if model is None:
        raise reader.error("hydrodynamic_model", None, "is required")
    kind = reader.text(model, "type")
    if kind not in _MODEL_TAGS:
        raise reader.error("hydrodynamic_model><type", kind, f"must be one of {', '.join(_MODEL_TAGS)}")
    model_reader = _Reader(source, f"{where} <hydrodynamic_model>")
    check_tags(model, _MODEL_TAGS[kind], source, f"{where} <hydrodynamic_model type={kind}>")
    cob = reader.values(element, "center_of_buoyancy", (3,))
    cob = np.zeros(3) if cob is None else cob
    box = _box_extents(element, source, where)
    frd_twin = FLU_TO_FRD if frame_convention == "flu" else pin.SE3.Identity()
    if kind == "fossen":
        if box is not None:
            warn(
                f"{source}: {where} <box> is not used by a fossen model: UUV Simulator uses it there only for "
                "partial submergence at the surface, and uvms-pin models a fully submerged system"
            )
        fossen = _fossen(model, model_reader)
        placement, notes = frd_twin, list(fossen.notes)
        volume = fossen.volume(_volume(element, reader, density, mass, None))
    else:
        shape, note = _shape(kind, model, model_reader, density, box)
        notes = [] if note is None else [f"{where}: {note}"]
        quadratic = shape.quadratic_damping
        if kind == "spheroid":
            quadratic, note = _diagonal_quadratic(model, model_reader)
            notes += [] if note is None else [note]
        fossen = _Fossen(shape.added_mass, model_reader.damping(model, "linear_damping"), np.zeros((6, 6)), quadratic)
        placement = pin.SE3(np.eye(3), cob) * frd_twin
        volume = _volume(element, reader, density, mass, shape.volume)
    body = HydrodynamicBody(
        link=name,
        added_mass=fossen.added_mass,
        linear_damping=fossen.linear,
        quadratic_damping=fossen.quadratic,
        volume=volume,
        center_of_buoyancy=cob,
        placement=placement,
        source=source,
        forward_speed_damping=fossen.forward,
    )
    return body, tuple(notes) + _forward_speed_note(body, source, where)


def _forward_speed_note(body: HydrodynamicBody, source: str, where: str) -> tuple[str, ...]:
    """A warning, and the note, of the surge speeds at which a forward-speed damping dissipates."""
    if not np.any(body.forward_speed_damping):
        return ()
    low, high = body.dissipative_surge_speeds()
    note = (
        f"{where} <linear_damping_forward_speed>: the linear damping D_L + u D_F dissipates for relative surge "
        f"speeds u in [{low:.6g}, {high:.6g}] m/s; beyond them it adds energy, as in UUV Simulator "
        "(HydrodynamicModel.cc lines 474-477)"
    )
    warn(f"{source}: {note}")
    return (note,)


def _box_extents(element, source: str, where: str) -> np.ndarray | None:
    """The ``<box>`` extents (m) along the link's x, y and z, or None if there is no box.

    Raises:
        ParameterError: an extent missing (UUV Simulator would fall back on
            Gazebo's bounding box of the collision geometry, which uvms-pin
            does not compute), or not > 0.
    """
    box = element.find("box")
    if box is None:
        return None
    box_where = f"{where} <box>"
    check_tags(box, set(_BOX_TAGS), source, box_where)
    reader = TagReader(source, box_where)
    extents = np.array([reader.scalar(box, tag) for tag in _BOX_TAGS])
    for tag, extent in zip(_BOX_TAGS, extents):
        _check_size(reader, tag, float(extent))
    return extents


def _check_size(reader: TagReader, tag: str, size: float):
    """A shape's size (m): > 0, and at most :data:`~uvms_pin.hydrodynamics.shapes.LARGEST_SIZE`."""
    if size <= 0:
        raise reader.error(tag, size, "must be > 0 m")
    if size > shapes.LARGEST_SIZE:
        raise reader.error(
            tag,
            size,
            f"must be <= {shapes.LARGEST_SIZE:g} m, beyond any vehicle (its added mass and drag would overflow)",
        )


#: Published added-mass tables are rounded (RexROV's has 10.774 against 10.775): an
#: asymmetry below this fraction of the largest entry is averaged out, with a warning.
_ROUNDING_ASYMMETRY = 1e-5


class _Fossen(NamedTuple):
    """A block's ``M_A``, ``D_L``, ``D_F``, ``d_Q`` (physical sign), its volume factors and its notes."""

    added_mass: np.ndarray
    linear: np.ndarray
    forward: np.ndarray
    quadratic: np.ndarray
    volume_factors: tuple[float, float] = (1.0, 0.0)
    notes: tuple[str, ...] = ()

    def volume(self, volume: float) -> float:
        """``max(0, s_V (V + o_V))`` (``BuoyantObject::GetVolume``, lines 224-227)."""
        scaling, offset = self.volume_factors
        return max(0.0, scaling * (volume + offset))


def _fossen(model, reader: _Reader) -> _Fossen:
    """UUV Simulator's ``HMFossen`` (module docstring), with its run-time parameters read as tags."""
    factors = {tag: reader.scalar(model, tag, default) for tag, default in _FOSSEN_FACTORS.items()}
    for tag in ("scaling_added_mass", "scaling_damping", "scaling_volume"):
        if factors[tag] < 0:
            raise reader.error(
                tag, factors[tag], "must be >= 0: UUV Simulator's SetParam refuses a negative scaling (lines 583-600)"
            )
    added_mass = reader.matrix(model, "added_mass", (36,))
    added_mass = np.zeros((6, 6)) if added_mass is None else _symmetrized(added_mass, reader)
    added_mass = factors["scaling_added_mass"] * (added_mass + factors["offset_added_mass"] * np.eye(6))
    scaling = factors["scaling_damping"]
    forward = reader.matrix(model, "linear_damping_forward_speed")
    forward = 0.0 if forward is None else forward
    forward = forward + factors["offset_lin_forward_speed_damping"] * np.eye(6)
    quadratic, note = _diagonal_quadratic(model, reader, factors["offset_nonlin_damping"])
    return _Fossen(
        added_mass=added_mass,
        linear=scaling * reader.damping(model, "linear_damping", factors["offset_linear_damping"]),
        forward=-scaling * forward,
        quadratic=scaling * quadratic,
        volume_factors=(factors["scaling_volume"], factors["offset_volume"]),
        notes=() if note is None else (note,),
    )


def _diagonal_quadratic(model, reader: _Reader, offset: float = 0.0) -> tuple[np.ndarray, str | None]:
    """The (6,) diagonal of ``<quadratic_damping>`` plus ``offset`` (physical sign; zeros if absent), and the
    note (also a warning) of the off-diagonal entries a 36-value table loses: UUV Simulator drops them
    (lines 479-485)."""
    quadratic = reader.damping(model, "quadratic_damping", offset)
    off_diagonal = quadratic - np.diag(np.diag(quadratic))
    if not np.any(off_diagonal):
        return np.diag(quadratic), None
    rows, cols = np.nonzero(off_diagonal)
    dropped = ", ".join(f"({row + 1},{col + 1}) = {-off_diagonal[row, col]:g}" for row, col in zip(rows, cols))
    note = (
        f"{reader.where} <quadratic_damping>: only the diagonal acts, as in UUV Simulator (HydrodynamicModel.cc "
        f"lines 479-485, a diagonal quadratic damping); off-diagonal entries dropped: {dropped}"
    )
    warn(f"{reader.source}: {note}")
    return np.diag(quadratic), note


def _symmetrized(matrix: np.ndarray, reader: _Reader) -> np.ndarray:
    asymmetry, scale = np.abs(matrix - matrix.T).max(), max(np.abs(matrix).max(), 1.0)
    if 0 < asymmetry <= _ROUNDING_ASYMMETRY * scale:
        warn(
            f"{reader.source}: {reader.where} <added_mass> is asymmetric by {asymmetry:.3g} "
            "(rounding in the published table): averaged with its transpose"
        )
        return 0.5 * (matrix + matrix.T)
    return matrix


#: UUV Simulator's rules for a size a shape block leaves out (HydrodynamicModel.cc, HMSphere,
#: HMCylinder, HMSpheroid): each from the (x, y, z) extents of the link's <box>.
_BOX_RULES = {
    "radius": lambda extents: float(extents.min()),
    "length": lambda extents: float(extents.max()),
    "axis": lambda extents: _AXIS_NAMES[int(np.argmax(extents))],  # x, then y, on a tie
}


def _shape(kind, model, reader: _Reader, density, box) -> tuple[shapes.ShapeCoefficients, str | None]:
    """The shape's coefficients, and a note of the sizes taken from ``box`` (None if none was)."""
    taken = {}

    def size(tag):
        given = reader.text(model, tag) if tag == "axis" else reader.values(model, tag, (1,))
        if given is not None:
            return given if tag == "axis" else float(given[0])
        if box is None:
            raise reader.error(tag, None, "is required (or give the link a <box>, from which UUV Simulator takes it)")
        taken[tag] = _BOX_RULES[tag](box)
        return taken[tag]

    radius = size("radius")
    _check_size(reader, "radius", radius)
    if kind == "sphere":
        return shapes.sphere(radius, density), _box_note(kind, taken)
    length = size("length")
    _check_size(reader, "length", length)
    if kind == "spheroid" and box is None and reader.text(model, "axis") is None:
        axis = "i"  # UUV Simulator's spheroid has no <axis>: it lies along the link's x axis
    else:
        axis = size("axis")
    if axis not in set(_AXIS_NAMES):
        raise reader.error("axis", axis, "must be i, j or k (the link axis the shape lies along)")
    if kind == "cylinder":
        return shapes.cylinder(radius, length, axis, density), _box_note(kind, taken)
    if length < 2.0 * radius:
        raise reader.error(
            "length",
            length,
            f"must be >= 2 <radius> = {2.0 * radius:g} m"
            ": the spheroid is prolate (length 2a along its axis, radius b across)",
        )
    return shapes.spheroid(radius, length, axis, density), _box_note(kind, taken)


def _box_note(kind: str, taken: dict) -> str | None:
    if not taken:
        return None
    sizes = ", ".join(f"{tag} {value:.6g} m" if tag != "axis" else f"axis {value}" for tag, value in taken.items())
    return f"{kind} {sizes} taken from <box> (UUV Simulator's rules)"


def _volume(element, reader: _Reader, density, mass, geometric_volume) -> float:
    given = reader.values(element, "volume", (1,))
    volume = geometric_volume if given is None else float(given[0])
    if volume is not None and volume < 0:
        raise reader.error("volume", volume, "must be >= 0 m^3")
    if volume is not None and volume > LARGEST_VOLUME:
        raise reader.error(
            "volume", volume, f"must be <= {LARGEST_VOLUME:g} m^3, beyond any vehicle (its buoyancy would overflow)"
        )
    if not reader.boolean(element, "neutrally_buoyant"):
        return 0.0 if volume is None else volume
    neutral = mass / density
    if given is not None and not np.isclose(volume, neutral, rtol=1e-9, atol=0.0):
        warn(
            f"{reader.source}: {reader.where} <volume> {volume:g} m^3 is overridden by "
            f"<neutrally_buoyant>: V = m / rho = {neutral:g} m^3"
        )
    return neutral
