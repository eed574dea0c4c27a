"""Scenarios as TOML files: model, start, regions, gains, run length.

A scenario file reads::

    [scenario]
    name = "paper_square"
    description = "..."
    duration = 600.0            # s

    [model]
    vehicle = "odin_arm"        # a bundled model, or a path relative to this file
    # arm = "bravo7_no_ee"      # optional: an arm to mount (a URDF or an example-robot-data
    # mount_link = "base_link"  #   name), with mount_xyz, mount_rpy, prefix, end_effector,
    #                           #   arm_hydrodynamics; see uvms_pin.assemble
    # added_mass_scale = 1.0    # optional model errors (> 0): the plant's added mass, damping
    # damping_scale = 1.0       #   (linear and quadratic) and volume are scaled, while the
    # volume_scale = 1.0        #   controller compensates with the nominal model

    [initial]
    eta = [0.5, 0.0, 0.5, 0.0, 0.0, 0.0]   # m, rad (NED, ZYX)
    joints = [-1.617, 1.173]               # rad
    # zeta = [...]                         # optional, zero by default

    [controller]
    damping = [35.0, 0.1]       # K_vV, K_vM (or nv values)
    gravity_compensation = true

    [[vehicle]]                 # the vehicle's regions, on eta
    type = "box"                # box, sphere, ellipsoid, halfspace, repulsive, intersection
    name = "vehicle box"
    axes = ["x", "z"]
    center = [5.5, 5.3]
    half_widths = [0.1, 0.1]
    gain = 2.5

    [[end_effector]]            # the end effector's regions, on p_e
    ...

    [joints]                    # optional: keep the joints inside their URDF limits (a joint-space box)
    limits = true               # RegionController(joint_limits=True)
    # margin = 0.1              # rad or m inside each limit; gain = 1000.0; potential = "distance"

    [simulation]                # optional: method, rtol, atol, sample_rate, rest_speed, max_speed (SimOptions)

    [actuation]                 # optional: the robot's thrusters, allocation and effort limits
    allocator = "bounded_least_squares"   # or pseudo_inverse_clipping, direction_preserving_scaling

    [current]                   # optional: an ocean current (uvms_pin.currents.from_table)
    type = "uniform"            # uniform, gauss_markov or profile
    velocity = [-0.2, 0.0, 0.0] # m/s, NED

    [waves]                     # optional: surface waves (uvms_pin.waves.from_table), added to any [current]
    hs = 2.0                    # m; type = "irregular" (JONSWAP by default), or "airy" with height, period
    tp = 8.0                    # s

Regions take ``margin`` (m) and ``potential`` (``"paper"`` or ``"distance"``);
``[controller]`` takes ``integral_gain`` (1/s) and ``integral_limit`` (N)
for region integral action (docs/currents.md).

Every key is checked: an unknown key, a value of the wrong size, a gain
that is not positive or an unknown axis fails with the file, the key and
the value in the message.

**Overrides.** ``load_scenario(path, overrides)`` changes values of the file
before the scenario is built, by dotted key: ``scenario.duration``,
``controller.damping``, ``initial.eta``, ``simulation.rtol``,
``model.added_mass_scale``; in an array of tables, by index:
``vehicle.0.gain``, ``end_effector.1.center``, and in an intersection
``vehicle.0.parts.1.radius``. :func:`override_keys` lists the keys a
scenario has. A key that names nothing is an error that suggests the closest
one; the values are checked by the same readers as the file's own.
"""

from __future__ import annotations

import copy
import inspect
import json
import os
import re
import sys
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import limits
from .assembly import ARM_HYDRODYNAMICS, assemble
from .controller import RegionController
from .currents import CURRENT_KEYS, from_table
from .errors import ModelFileNotFoundError, ScenarioError, StateError, UvmsPinError
from .loader import FRAME_CONVENTIONS, load, model_path
from .options import SimOptions
from .regions import Box, Ellipsoid, HalfSpace, Intersection, Region, RepulsiveSphere, Sphere
from .resources import bundled, bundled_scenarios
from .simulation import SimulationInterrupted, SimulationResult, simulate
from .validation import TableReader, number, suggestion
from .waves import WAVE_KEYS
from .waves import from_table as waves_from_table

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "REGION_TYPES",
    "Scenario",
    "load_scenario",
    "model_sources",
    "override_keys",
    "scenario_document",
    "scenario_robot",
]

_SCENARIO_KEYS = {"name", "description", "duration"}
#: The [model] keys that scale the plant's hydrodynamics (Robot.perturbed), by its argument.
_SCALE_KEYS = {"added_mass": "added_mass_scale", "damping": "damping_scale", "volume": "volume_scale"}
_MODEL_KEYS = {
    "vehicle",
    "arm",
    "mount_link",
    "mount_xyz",
    "mount_rpy",
    "prefix",
    "end_effector",
    "arm_hydrodynamics",
    "frame_convention",
    *_SCALE_KEYS.values(),
}
#: The [model] keys that only mean something with an arm.
_ARM_KEYS = {"mount_link", "mount_xyz", "mount_rpy", "prefix", "arm_hydrodynamics"}
_INITIAL_KEYS = {"eta", "joints", "zeta"}
_CONTROLLER_KEYS = {"damping", "gravity_compensation", "check_reachability", "integral_gain", "integral_limit"}
#: The [joints] keys, and the RegionController arguments they set.
_JOINT_KEYS = {"limits": "joint_limits", "margin": "joint_margin", "gain": "joint_gain", "potential": "joint_potential"}
_SIMULATION_KEYS = set(SimOptions.names())
_ACTUATION_KEYS = {"allocator"}
#: The plain tables, with their keys, and the arrays of region tables.
_TABLES = {
    "scenario": _SCENARIO_KEYS,
    "model": _MODEL_KEYS,
    "initial": _INITIAL_KEYS,
    "controller": _CONTROLLER_KEYS,
    "joints": set(_JOINT_KEYS),
    "simulation": _SIMULATION_KEYS,
    "actuation": _ACTUATION_KEYS,
    "current": CURRENT_KEYS,
    "waves": WAVE_KEYS,
}
_REGION_LISTS = ("vehicle", "end_effector")
_SECTIONS = {*_TABLES, *_REGION_LISTS}

#: Region type -> (class, the keys it takes besides ``type``).
_SHAPING = {"margin", "potential"}
REGION_TYPES = {
    "box": (Box, {"name", "axes", "center", "half_widths", "gain"} | _SHAPING),
    "sphere": (Sphere, {"name", "axes", "center", "radius", "gain"} | _SHAPING),
    "ellipsoid": (Ellipsoid, {"name", "axes", "center", "semi_axes", "gain"} | _SHAPING),
    "halfspace": (HalfSpace, {"name", "axes", "normal", "point", "gain"} | _SHAPING),
    "repulsive": (RepulsiveSphere, {"name", "axes", "center", "radius", "gain"} | _SHAPING),
    "intersection": (Intersection, {"name", "parts"}),
}


@dataclass
class Scenario:
    """A loaded scenario, ready to run.

    Attributes:
        name, description: from the file.
        source: the file's path.
        robot: the model.
        controller: the :class:`RegionController`.
        q0, zeta0: the initial state.
        duration: run length (s).
        options: keyword arguments for :func:`uvms_pin.simulate`.
    """

    name: str
    description: str
    source: Path
    robot: object
    controller: RegionController
    q0: np.ndarray
    zeta0: np.ndarray
    duration: float
    options: dict = field(default_factory=dict)

    def run(
        self, duration: float | None = None, progress: bool | None = None, engine: str = "native"
    ) -> SimulationResult:
        """Simulate the scenario, for its own duration unless one (s, > 0) is given, on ``engine``
        (:func:`uvms_pin.simulate`'s).

        Raises:
            ScenarioError: a ``duration`` that is not a number > 0.
            SimulationInterrupted: Ctrl-C; its result is this scenario's, partial.
        """
        if duration is not None:
            duration = number(duration, field="duration", source=f"{self.name}.run", error=ScenarioError, positive=True)
        try:
            result = simulate(
                self.robot,
                self.controller,
                self.q0,
                self.zeta0,
                self.duration if duration is None else duration,
                progress=progress,
                engine=engine,
                **self.options,
            )
        except SimulationInterrupted as stopped:
            self._describe(stopped.result)
            raise
        return self._describe(result)

    def _describe(self, result: SimulationResult) -> SimulationResult:
        """``result`` with the scenario's name, description and file in its metadata."""
        result.metadata.update(scenario=self.name, description=self.description, source=str(self.source.resolve()))
        return result


def _reader(source, table, where: str, allowed) -> TableReader:
    """A :class:`~uvms_pin.validation.TableReader` of a scenario file."""
    return TableReader(source, table, where, allowed, ScenarioError)


def load_scenario(path, overrides=None, *, robot_cache: dict | None = None, allow_xacro: bool = False) -> Scenario:
    """Read and check a scenario file.

    Args:
        path: the ``.toml`` file, or the name of a bundled scenario
            (``"paper_square"``).
        overrides: ``{dotted key: value}`` applied to the file before it is
            built (module docstring), e.g. ``{"controller.damping": [20.0, 0.1]}``.
        robot_cache: a dict in which the robots loaded are kept, by their
            ``[model]`` table (its scales aside), so that scenarios that share
            a model load it once. A robot is not thread-safe: give each thread
            its own dict.
        allow_xacro: build a ``.xacro`` model file (expanding one runs the Python
            code it holds: trust it as a program); refused by default.

    Raises:
        ModelFileNotFoundError: no such file.
        ScenarioError: a malformed file, an override that names no key or
            sets a bad value (the message names the key), or a xacro model
            without ``allow_xacro``.
    """
    path, document = scenario_document(path, overrides)
    try:
        return _build(path, document, robot_cache, allow_xacro)
    except ScenarioError as exc:
        raise _blamed(exc, overrides or {}) from None


def scenario_document(path, overrides=None) -> tuple[Path, dict]:
    """The file's path and its TOML document (a dict), with ``overrides`` applied: the table a
    scenario is built from, checked for its override keys but not yet built.

    Raises:
        ModelFileNotFoundError: no such file.
        ScenarioError: the file is not TOML, or an override names no key of it.
    """
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise ScenarioError(
            "must be a scenario file or the name of a bundled one", source="load_scenario", field="path", value=path
        )
    given = path = Path(path)
    if not path.is_file() and path.parent == Path(".") and path.suffix in ("", ".toml"):
        path = bundled("scenarios", f"{path.stem}.toml")  # a bundled scenario by name, with or without .toml
    if not path.is_file():
        names = bundled_scenarios()
        raise ModelFileNotFoundError(
            f"no such scenario file, nor a bundled scenario of that name (bundled scenarios: {', '.join(names)})"
            f"{suggestion(given.stem, names)}",
            source="load_scenario",
            field="path",
            value=str(given),
        )
    document = toml_document(path, ScenarioError)
    if overrides is not None and not isinstance(overrides, Mapping):
        raise ScenarioError(
            "must map dotted keys to values, e.g. {'controller.damping': [20.0, 0.1]}",
            source=path,
            field="overrides",
            value=overrides,
        )
    if overrides:
        document = copy.deepcopy(document)
        keys = override_keys(document)
        for key, value in overrides.items():
            _override(path, document, keys, key, value)
    return path, document


def scenario_robot(path, *, allow_xacro: bool = False):
    """The robot a scenario's ``[model]`` table describes (assembled, if it mounts an arm), without
    building its controller: what ``uvms-pin info SCENARIO`` describes.

    Raises:
        ModelFileNotFoundError: no such scenario, or a model file it names is missing.
        ScenarioError: a bad ``[model]`` table, or a xacro model without ``allow_xacro``.
    """
    path, document = scenario_document(path)
    table = _reader(path, document.get("model", {}), "model", _MODEL_KEYS)
    return _cached_model(path, table, None, allow_xacro)


def toml_document(path: Path, error=ScenarioError) -> dict:
    """The TOML document (a dict) of the file at ``path``.

    Raises:
        error: the file is not UTF-8 text, not valid TOML, or cannot be read.
    """
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise error(
            f"is not UTF-8 text (byte {exc.start}: {exc.reason}); TOML files are UTF-8",
            source=path,
            field="file",
            value=None,
        ) from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"is not valid TOML ({exc})", source=path, field="file", value=None) from None
    except OSError as exc:
        raise error(f"cannot be read ({exc.strerror})", source=path, field="file", value=None) from None


def override_keys(document: dict) -> list[str]:
    """Every dotted key an override may set in a scenario document (module docstring)."""
    keys = [f"{section}.{name}" for section, names in _TABLES.items() for name in sorted(names)]
    for section in _REGION_LISTS:
        entries = document.get(section, [])
        keys += _region_keys(entries, section) if isinstance(entries, list) else []
    return keys


def _region_keys(entries: list, prefix: str) -> list[str]:
    keys = []
    for i, entry in enumerate(entries):
        kind = entry.get("type") if isinstance(entry, dict) else None
        kind = kind if isinstance(kind, str) else None  # a bad type is the region reader's to report
        keys += [f"{prefix}.{i}.{name}" for name in sorted(REGION_TYPES.get(kind, (None, ()))[1])]
        if kind == "intersection" and isinstance(entry.get("parts"), list):
            keys += _region_keys(entry["parts"], f"{prefix}.{i}.parts")
    return keys


def _override(path: Path, document: dict, keys: list[str], key, value):
    """Set ``document[...]`` at the dotted ``key`` (one of ``keys``) to ``value``."""
    if key not in keys:
        where = "the scenario has no such key" if isinstance(key, str) else "must be a dotted key (a string)"
        raise ScenarioError(f"{where} to override{suggestion(key, keys)}", source=path, field=str(key), value=value)
    *route, name = key.split(".")
    node = document
    for step in route:
        node = node[int(step)] if isinstance(node, list) else node.setdefault(step, {})
    if not isinstance(node, dict):
        raise ScenarioError("must be a table to take an override", source=path, field=".".join(route), value=node)
    node[name] = value


def _blamed(exc: ScenarioError, overrides: dict) -> ScenarioError:
    """``exc``, saying which override set the value at fault (if one did)."""
    dotted = re.sub(r"\[(\d+)\]", r".\1", str(exc.field))  # the readers' vehicle[0].gain is vehicle.0.gain
    for key in overrides:
        if dotted == key or dotted.startswith(f"{key}."):
            return ScenarioError(
                f"{exc.reason} (set by the override {key!r})", source=exc.source, field=exc.field, value=exc.value
            )
    return exc


def _build(path: Path, document: dict, robot_cache, allow_xacro: bool) -> Scenario:
    """The scenario of a (checked) document."""
    _reader(path, document, "", _SECTIONS)
    header = _reader(path, document.get("scenario", {}), "scenario", _SCENARIO_KEYS)
    table = _reader(path, document.get("model", {}), "model", _MODEL_KEYS)
    nominal = _cached_model(path, table, robot_cache, allow_xacro)
    scales = {name: table.number(key, 1.0, positive=True) for name, key in _SCALE_KEYS.items()}
    robot = nominal if all(scale == 1.0 for scale in scales.values()) else nominal.perturbed(**scales)
    initial = _reader(path, document.get("initial", {}), "initial", _INITIAL_KEYS)
    q0 = robot.configuration(
        initial.vector("eta", 6, required=True), initial.vector("joints", robot.n_joints, np.zeros(robot.n_joints))
    )
    limits.check_within(robot, q0, source=path, field="initial.joints", error=ScenarioError)
    zeta0 = initial.vector("zeta", robot.nv, np.zeros(robot.nv))
    if robot is not nominal:
        _check_perturbed(path, robot, q0, zeta0, scales)
    controller = _controller(path, document, robot, nominal)
    simulation = _reader(path, document.get("simulation", {}), "simulation", _SIMULATION_KEYS)
    options = {
        "options": SimOptions.read(simulation.table, source=path, error=ScenarioError, prefix="simulation."),
        "current": _current(path, document),
        "actuation": _actuation(path, document, robot),
    }
    return Scenario(
        name=_name(path, header),
        description=header.string("description", "", empty=True),
        source=path,
        robot=robot,
        controller=controller,
        q0=q0,
        zeta0=zeta0,
        duration=header.number("duration", required=True, positive=True),
        options=options,
    )


def _check_perturbed(path: Path, robot, q0, zeta0, scales: dict):
    """Refuse scales that leave the plant without finite dynamics at the start (the key of the largest one named)."""
    try:
        robot.forward_dynamics(q0, zeta0, np.zeros(robot.nv))
    except StateError as exc:
        name = max(scales, key=lambda name: abs(np.log(scales[name])))
        raise ScenarioError(
            f"leaves the model without finite dynamics at the start ({exc.reason})",
            source=path,
            field=f"model.{_SCALE_KEYS[name]}",
            value=scales[name],
        ) from None


def _name(path: Path, header: TableReader) -> str:
    """The scenario's name: a plain name, since the CLI's default output folder is ``out/<name>``."""
    name = header.string("name", path.stem)
    if name in (".", "..") or any(separator in name for separator in ("/", "\\", "\0")):
        raise ScenarioError(
            "must be a plain name (no path separator): it names the output folder out/<name>",
            source=path,
            field="scenario.name",
            value=name,
        )
    return name


def _cached_model(path: Path, table: TableReader, robot_cache, allow_xacro: bool):
    """The nominal robot of the [model] table, from ``robot_cache`` when it holds it."""
    _refuse_xacro(path, model_sources(path, table.table), allow_xacro)  # a cached robot too
    if robot_cache is None:
        return _model(path, table)
    described = {key: value for key, value in table.table.items() if key not in _SCALE_KEYS.values()}
    key = (str(path.parent.resolve()), json.dumps(described, sort_keys=True, default=str))
    if key not in robot_cache:
        robot_cache[key] = _model(path, table)
    return robot_cache[key]


def model_sources(path: Path, model: Mapping) -> dict:
    """What a ``[model]`` table's robot is read from: ``{"vehicle": Path, "arm": Path or name}``
    (``"arm"`` only with one), resolved as the scenario at ``path`` resolves them: a path
    relative to the scenario's folder, else a bundled model (or, for the arm, an
    example-robot-data name). The values are not checked: a value that is not a string is left out."""
    sources = {}
    vehicle, arm = model.get("vehicle"), model.get("arm")
    if isinstance(vehicle, str) and vehicle.strip():
        local = path.parent / vehicle
        sources["vehicle"] = local if local.is_file() else model_path(vehicle)
    if isinstance(arm, str) and arm.strip():
        local = path.parent / arm
        sources["arm"] = local if local.is_file() else arm
    return sources


def _refuse_xacro(path: Path, sources: dict, allow_xacro: bool):
    """A xacro model file is a program (module docstring of :mod:`uvms_pin.xacro_input`): run only if allowed."""
    for role, source in sources.items():
        if not allow_xacro and str(source).endswith(".xacro"):
            raise ScenarioError(
                f"is a xacro file, and expanding one runs the Python code it holds: pass allow_xacro=True "
                f"(uvms-pin run/sweep --allow-xacro) if you trust {source} as you would a program",
                source=path,
                field=f"model.{role}",
                value=str(source),
            )


def _model(path: Path, table: TableReader):
    """The robot of the [model] table: a vehicle file, with an arm mounted on it if one is named."""
    vehicle = table.string("vehicle", required=True)
    sources = model_sources(path, table.table)
    vehicle_path = sources["vehicle"]
    convention = table.choice("frame_convention", FRAME_CONVENTIONS, "auto")
    end_effector = table.string("end_effector")
    if table.get("arm") is None:
        alone = sorted(_ARM_KEYS & set(table.table))
        if alone:
            raise ScenarioError(
                "needs model.arm: it places an arm, and this model has none",
                source=path,
                field=f"model.{alone[0]}",
                value=table.table[alone[0]],
            )
    try:
        if table.get("arm") is None:
            return load(vehicle_path, end_effector=end_effector, frame_convention=convention)
        mount = pin.SE3(
            pin.rpy.rpyToMatrix(table.vector("mount_rpy", 3, np.zeros(3))), table.vector("mount_xyz", 3, np.zeros(3))
        )
        table.string("arm")  # checked
        with warnings.catch_warnings():
            # the collision defaults are kept in robot.notes; any other warning is the user's to see
            warnings.filterwarnings("ignore", "^.*default hydrodynamics from collision geometry", UserWarning)
            return assemble(
                vehicle_path,
                sources["arm"],
                mount=mount,
                mount_link=table.string("mount_link"),
                hydrodynamics=table.choice("arm_hydrodynamics", ARM_HYDRODYNAMICS, "collision"),
                prefix=table.string("prefix", "arm_", empty=True),
                end_effector=end_effector,
                frame_convention=convention,
            )
    except ModelFileNotFoundError as exc:
        raise ModelFileNotFoundError(
            f"names {exc.source}, which does not exist: {exc.reason}", source=path, field="model", value=vehicle
        ) from None
    except ScenarioError:
        raise
    except UvmsPinError as exc:
        raise ScenarioError(f"{exc}", source=path, field="model", value=vehicle) from None


def _controller(path: Path, document: dict, robot, nominal) -> RegionController:
    """The region controller on the plant ``robot``; its compensation uses the ``nominal`` model."""
    table = _reader(path, document.get("controller", {}), "controller", _CONTROLLER_KEYS)
    damping = table.get("damping", required=True)
    vehicle = [_region(path, entry, f"vehicle[{i}]") for i, entry in enumerate(_list(path, document, "vehicle"))]
    end_effector = [
        _region(path, entry, f"end_effector[{i}]") for i, entry in enumerate(_list(path, document, "end_effector"))
    ]
    compensate = table.boolean("gravity_compensation", True)
    joints = _reader(path, document.get("joints", {}), "joints", set(_JOINT_KEYS))
    joint_options = {_JOINT_KEYS[key]: joints.get(key) for key in _JOINT_KEYS if key in joints.table}
    try:
        return RegionController(
            robot,
            vehicle=vehicle,
            end_effector=end_effector,
            damping=damping,
            gravity_compensation=(nominal if robot is not nominal else True) if compensate else False,
            check_reachability=table.boolean("check_reachability", True),
            integral_gain=table.get("integral_gain"),
            integral_limit=table.get("integral_limit"),
            **joint_options,
        )
    except ScenarioError:
        raise
    except UvmsPinError as exc:
        table_key = {argument: f"joints.{key}" for key, argument in _JOINT_KEYS.items()}
        field = table_key.get(exc.field, f"controller.{exc.field}")
        raise ScenarioError(exc.reason, source=path, field=field, value=exc.value) from None


def _actuation(path: Path, document: dict, robot):
    """The ``[actuation]`` table's :class:`~uvms_pin.actuation.Actuation`, or None for forces of any size."""
    if "actuation" not in document:
        return None
    from .actuation import ALLOCATORS, Actuation

    table = _reader(path, document["actuation"], "actuation", _ACTUATION_KEYS)
    allocator = table.choice("allocator", ALLOCATORS, "bounded_least_squares")
    try:
        return Actuation(robot, allocator)
    except UvmsPinError as exc:
        raise ScenarioError(exc.reason, source=path, field="actuation", value=exc.value) from None


def _current(path: Path, document: dict):
    """The water's motion: the ``[current]`` table's current, plus the ``[waves]`` table's waves
    (:mod:`uvms_pin.currents`, :mod:`uvms_pin.waves`), or None for still water."""
    parts = [
        _flow_table(path, document, section, build)
        for section, build in (("current", from_table), ("waves", waves_from_table))
        if section in document
    ]
    return sum(parts) if parts else None


def _flow_table(path: Path, document: dict, section: str, build):
    """What ``build`` makes of the table ``section``, its errors as the scenario's."""
    table = document[section]
    if not isinstance(table, dict):
        raise ScenarioError("must be a table", source=path, field=section, value=table)
    try:
        return build(table, source=str(path))
    except UvmsPinError as exc:
        field = exc.field if str(exc.field).startswith(f"{section}.") else f"{section}.{exc.field}"
        raise ScenarioError(exc.reason, source=path, field=field, value=exc.value) from None


def _list(path: Path, document: dict, section: str) -> list:
    entries = document.get(section, [])
    if not isinstance(entries, list):
        raise ScenarioError("must be an array of tables ([[...]])", source=path, field=section, value=entries)
    return entries


def _region(path: Path, entry, where: str) -> Region:
    if not isinstance(entry, dict):
        raise ScenarioError("must be a table", source=path, field=where, value=entry)
    kind = entry.get("type")
    if not isinstance(kind, str) or kind not in REGION_TYPES:
        raise ScenarioError(f"must be one of {', '.join(REGION_TYPES)}", source=path, field=f"{where}.type", value=kind)
    cls, keys = REGION_TYPES[kind]
    reader = _reader(path, {k: v for k, v in entry.items() if k != "type"}, where, keys)
    arguments = dict(reader.table)
    if kind == "intersection":
        parts = arguments.get("parts", [])
        if not isinstance(parts, list):
            raise ScenarioError("must be an array of region tables", source=path, field=f"{where}.parts", value=parts)
        regions = [_region(path, part, f"{where}.parts[{i}]") for i, part in enumerate(parts)]
        return _built(path, entry, where, lambda: Intersection(*regions, name=arguments.get("name", "intersection")))
    missing = sorted(_required(cls) - set(arguments))
    if missing:
        raise ScenarioError(
            f"is missing {', '.join(missing)} (a {kind} region needs {', '.join(sorted(_required(cls)))})",
            source=path,
            field=where,
            value=entry,
        )
    return _built(path, entry, where, lambda: cls(**arguments))


def _built(path: Path, entry: dict, where: str, build) -> Region:
    """``build()``: a region, its errors named by the scenario's table ``where``."""
    try:
        return build()
    except UvmsPinError as exc:
        raise ScenarioError(exc.reason, source=path, field=f"{where}.{exc.field}", value=exc.value) from None
    except TypeError as exc:  # a value of a type the region's own checks did not foresee
        raise ScenarioError(f"has a value of the wrong type ({exc})", source=path, field=where, value=entry) from None


def _required(cls) -> set[str]:
    """The arguments a region class cannot do without (those with no default)."""
    parameters = inspect.signature(cls).parameters.values()
    return {
        p.name
        for p in parameters
        if p.default is inspect.Parameter.empty and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    }
