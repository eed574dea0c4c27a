"""A simulated run that describes itself: its samples, its regions and its model.

A :class:`SimulationResult` keeps what is needed to draw and summarise it
without the scenario or the controller that made it: every region's shape
and distance at each sample (:class:`RegionRecord`), and the robot's
description, from which :meth:`SimulationResult.robot` rebuilds the robot.
Plots (:mod:`uvms_pin.plotting`), the summary (:mod:`uvms_pin.report`) and
the views (:mod:`uvms_pin.viz`) read nothing else.

A saved result is read defensively (:meth:`SimulationResult.load`): the
file must be a zip archive holding the arrays and the JSON record that
:meth:`SimulationResult.save` writes, with shapes that agree with each
other; anything else is a :class:`~uvms_pin.errors.ResultError` naming the
file and the key. A run stopped by Ctrl-C is kept as a *partial* result
(:attr:`SimulationResult.partial`).
"""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from dataclasses import dataclass, field
from numbers import Real
from pathlib import Path

import numpy as np

from .errors import DescriptionError, ModelFileNotFoundError, ResultError, UsageError
from .loader import load_description
from .options import SimOptions
from .regions import Drawable
from .validation import output_file, replace_atomically, write_error

__all__ = ["CURRENT_MONITORS", "RegionRecord", "RunInfo", "SimulationResult"]

#: The monitors of the current's velocity at the vehicle's origin, NED (m/s), in a run with a current.
CURRENT_MONITORS = ("current:north", "current:east", "current:down")


@dataclass(frozen=True)
class RegionRecord:
    """One region of a run, as drawn and summarised.

    Attributes:
        point: ``"vehicle"`` (on ``eta``) or ``"end_effector"`` (on ``p_e``).
        name: the region's name.
        repulsive: True for a region to stay out of.
        uses_attitude: True if it bounds an Euler angle (its distance is then partly in rad).
        drawables: the primitives that draw it.
        distance: (N,) how far outside it the point is at each sample (m, or
            rad on attitude axes; for a repulsive region, how deep inside the
            keep-out shape): 0 where the point satisfies it.
    """

    point: str
    name: str
    repulsive: bool
    uses_attitude: bool
    drawables: tuple[Drawable, ...]
    distance: np.ndarray

    @property
    def key(self) -> str:
        """``"<point>:<name>"``, the key of :attr:`SimulationResult.entry_times`."""
        return f"{self.point}:{self.name}"

    @classmethod
    def of(cls, region_set, region, series: np.ndarray) -> RegionRecord:
        """The record of ``region`` (in ``region_set``) along the (N, 6) poses ``series``."""
        return cls(
            region_set.point,
            region.name,
            region.repulsive,
            region.uses_attitude,
            tuple(region.drawables()),
            region.distance(series),
        )

    def to_dict(self) -> dict:
        """JSON-able description (without the distances, which are saved as an array)."""
        drawables = [
            {
                "kind": d.kind,
                "indices": list(d.indices),
                "center": np.asarray(d.center).tolist(),
                "size": np.asarray(d.size).tolist(),
                "repulsive": d.repulsive,
            }
            for d in self.drawables
        ]
        return {
            "point": self.point,
            "name": self.name,
            "repulsive": self.repulsive,
            "uses_attitude": self.uses_attitude,
            "drawables": drawables,
        }

    @classmethod
    def from_dict(cls, data: dict, distance: np.ndarray) -> RegionRecord:
        drawables = tuple(
            Drawable(
                d["kind"],
                tuple(d["indices"]),
                np.asarray(d["center"], float),
                np.asarray(d["size"], float),
                bool(d["repulsive"]),
            )
            for d in data["drawables"]
        )
        return cls(
            data["point"], data["name"], bool(data["repulsive"]), bool(data["uses_attitude"]), drawables, distance
        )


@dataclass(frozen=True)
class RunInfo:
    """What made a run, typed (:attr:`SimulationResult.info`); its dict form is the result's metadata.

    Attributes:
        robot: the robot's name.
        t_final: the duration asked for (s).
        options: the :class:`~uvms_pin.options.SimOptions`.
        current, actuation: their descriptions (:meth:`Plant.describe <uvms_pin.simulation.Plant.describe>`), or None.
        joint_limits: per limited joint, its limits and whether the run left them (:func:`uvms_pin.limits.excursions`).
        stiff: right-hand sides per simulated second when the run was found stiff, else None.
        engine: the engine that ran (``"native"`` or ``"python"``; :func:`~uvms_pin.simulate`).
        engine_fallback: why the Python path ran where the native engine was asked for, else None.
        controller_engine: on the native engine, what computed the controller's force: ``"native"`` (the
            region law in C++) or ``"python"`` (a Python controller, called once per right-hand side by the
            native loop: ``simulation/native_loop.py``'s ``CallbackLoop``); None on the Python path.
        interrupted_at: the time Ctrl-C stopped the run (s), or None.
        recording_time: wall time (s) of recording the samples (the integration's is the result's ``wall_time``).
        run_time: wall time (s) of the whole :func:`~uvms_pin.simulate` call: checks, integration, recording.
    """

    robot: str
    t_final: float
    options: SimOptions
    current: dict | None = None
    actuation: dict | None = None
    joint_limits: dict = field(default_factory=dict)
    stiff: float | None = None
    engine: str = "python"
    engine_fallback: str | None = None
    controller_engine: str | None = None
    interrupted_at: float | None = None
    recording_time: float | None = None
    run_time: float | None = None

    def metadata(self) -> dict:
        """The flat dict a result keeps (and saves) as its metadata."""
        metadata = {"robot": self.robot, "t_final": self.t_final, **self.options.as_dict()}
        metadata.update(current=self.current, actuation=self.actuation, joint_limits=self.joint_limits)
        metadata["engine"] = self.engine
        if self.engine_fallback is not None:
            metadata["engine_fallback"] = self.engine_fallback
        if self.controller_engine is not None:
            metadata["controller_engine"] = self.controller_engine
        if self.stiff is not None:
            metadata["stiff"] = self.stiff
        if self.interrupted_at is not None:
            metadata.update(partial=True, interrupted_at=self.interrupted_at)
        for name in ("recording_time", "run_time"):
            if getattr(self, name) is not None:
                metadata[name] = getattr(self, name)
        return metadata

    @classmethod
    def of(cls, metadata: dict) -> RunInfo:
        """The record of a result's metadata (a result saved by hand may lack keys: defaults then)."""
        defaults = SimOptions()
        options = SimOptions(**{name: metadata.get(name, getattr(defaults, name)) for name in SimOptions.names()})
        return cls(
            robot=metadata.get("robot", ""),
            t_final=float(metadata.get("t_final", float("nan"))),
            options=options,
            current=metadata.get("current"),
            actuation=metadata.get("actuation"),
            joint_limits=metadata.get("joint_limits") or {},
            stiff=metadata.get("stiff"),
            engine=metadata.get("engine", "python"),
            engine_fallback=metadata.get("engine_fallback"),
            controller_engine=metadata.get("controller_engine"),
            interrupted_at=metadata.get("interrupted_at"),
            recording_time=metadata.get("recording_time"),
            run_time=metadata.get("run_time"),
        )


@dataclass(repr=False)
class SimulationResult:
    """A simulated run, sampled on a uniform time grid (time along axis 0).

    Attributes:
        t: (N,) time (s).
        q: (N, nq) configuration.
        eta: (N, 6) vehicle pose, NED, ZYX Euler angles (m, rad).
        p_e: (N, 6) end-effector pose, earth frame (m, rad).
        zeta: (N, nv) body twist and joint rates (m/s, rad/s).
        tau: (N, nv) applied generalized force (N, N m).
        V: (N,) the controller's Lyapunov function (J); NaN without one.
        monitors: name -> (N,) series the controller records (objective
            values ``f:<name>`` and potentials ``P:<name>``, among others).
        entry_times: ``"<point>:<region>"`` -> first time (s) the region was
            entered (NaN: never). ``point`` is ``vehicle`` or ``end_effector``.
        rest_time: first time (s) the speed ``|zeta|`` fell below
            ``rest_speed`` after the start (NaN: never).
        n_rhs: number of right-hand-side evaluations.
        wall_time: wall-clock time of the integration (s).
        metadata: what made it (robot, scenario, the simulation's options).
        regions: the :class:`RegionRecord` s of the controller's regions.
        model: the robot's description (:attr:`uvms_pin.robot.Robot.description`).
        actuators: with thrusters (``simulate(..., actuation=...)``): ``"tau
            requested"`` (N, nv) the controller's force and ``"unrealised"``
            (N, nv) what the actuators did not produce of it (``tau`` is what
            reached the plant), ``"commands"`` and ``"thrusts"`` (N, m) per
            thruster (in ``metadata["actuation"]["thrusters"]`` order; N),
            ``"rotors"`` (N, r) the rotor states, ``"saturated"`` (N,) 1 where the
            allocation put a thrust (or a fin angle) at a limit; with fins,
            ``"fin commands"`` and ``"fin angles"`` (N, k) (rad) and ``"fin
            forces"`` (N, k, 3) each fin's lift and drag in the body frame (N,
            FRD, acting at the fin), in ``metadata["actuation"]["fins"]`` order.
            Empty without.
    """

    t: np.ndarray
    q: np.ndarray
    eta: np.ndarray
    p_e: np.ndarray
    zeta: np.ndarray
    tau: np.ndarray
    V: np.ndarray
    monitors: dict[str, np.ndarray] = field(default_factory=dict)
    entry_times: dict[str, float] = field(default_factory=dict)
    rest_time: float = float("nan")
    n_rhs: int = 0
    wall_time: float = 0.0
    metadata: dict = field(default_factory=dict)
    regions: list[RegionRecord] = field(default_factory=list)
    model: dict | None = None
    actuators: dict[str, np.ndarray] = field(default_factory=dict)

    _ARRAYS = ("t", "q", "eta", "p_e", "zeta", "tau", "V")

    def robot(self):
        """The robot of this run, rebuilt from its description (no file, no scenario needed).

        Raises:
            DescriptionError: the result holds no description.
        """
        if self.model is None:
            raise DescriptionError(
                "holds no robot description (it was made by hand)", source="SimulationResult", field="model", value=None
            )
        return load_description(self.model)

    def save(self, path) -> Path:
        """Write the result to ``path`` (``.npz``): arrays ``t q eta p_e zeta tau V``,
        ``monitor:<name>``, ``distance:<point>:<region>``, ``actuator:<name>``,
        and a JSON ``info`` record.

        The file is written whole or not at all: to a temporary file, then renamed over ``path``.

        Raises:
            UsageError: a path that cannot be written (checked before writing), or a write that
                failed (a full or read-only disk: ``path`` is then as it was).
        """
        path = output_file(path, field="path", source="SimulationResult.save").with_suffix(
            ".npz"
        )  # numpy would add it anyway
        info = {
            "entry_times": self.entry_times,
            "rest_time": self.rest_time,
            "n_rhs": self.n_rhs,
            "wall_time": self.wall_time,
            "metadata": self.metadata,
            "regions": [record.to_dict() for record in self.regions],
            "model": self.model,
        }
        arrays = {name: getattr(self, name) for name in self._ARRAYS}
        arrays.update({f"monitor:{name}": values for name, values in self.monitors.items()})
        arrays.update({f"distance:{record.key}": record.distance for record in self.regions})
        arrays.update({f"actuator:{name}": values for name, values in self.actuators.items()})
        try:
            replace_atomically(path, lambda temporary: _savez(temporary, info=json.dumps(info), **arrays))
        except OSError as exc:
            kept = "the file there is unchanged" if path.exists() else "nothing was written"
            raise UsageError(
                f"cannot be written: {write_error(exc)} ({exc.strerror}); {kept}",
                source="SimulationResult.save",
                field="path",
                value=str(path),
            ) from None
        return path

    @classmethod
    def load(cls, path) -> SimulationResult:
        """Read a result written by :meth:`save`, checked as it is read (module docstring).

        Raises:
            ModelFileNotFoundError: no such file.
            ResultError: not a zip archive (a truncated file, or not an
                ``.npz``), a key missing or unreadable, an ``info`` record that
                is not the JSON :meth:`save` writes, or arrays whose shapes
                disagree; the message names the file and the key.
        """
        if not isinstance(path, (str, os.PathLike)):
            raise ResultError("must be a result file's path", source="SimulationResult.load", field="path", value=path)
        path = Path(path)
        if not path.is_file():
            raise ModelFileNotFoundError("no such result file", source=path, field="path", value=str(path))
        if not zipfile.is_zipfile(path):
            raise ResultError(
                "is not a result file: not a zip archive (truncated, or not written by SimulationResult.save)",
                source=path,
                field="file",
                value=None,
            )
        with np.load(path, allow_pickle=False) as archive:
            read = _ArchiveReader(path, archive)
            info = read.info()
            arrays = {name: read.array(name) for name in cls._ARRAYS}
            monitors = read.series("monitor:")
            actuators = read.series("actuator:")
            regions = [read.region(i, record) for i, record in enumerate(info["regions"])]
        result = cls(
            **arrays,
            monitors=monitors,
            entry_times={k: float(v) for k, v in info["entry_times"].items()},
            rest_time=float(info["rest_time"]),
            n_rhs=int(info["n_rhs"]),
            wall_time=float(info["wall_time"]),
            metadata=info["metadata"],
            regions=regions,
            model=info["model"],
            actuators=actuators,
        )
        _check_shapes(result, path)
        return result

    def __repr__(self) -> str:
        status = "partial" if self.partial else "complete"
        name = self.metadata.get("scenario", self.metadata.get("robot", "?"))
        span = f"{self.t[-1] - self.t[0]:g} s" if self.t.size else "0 s"
        engine = self.metadata.get("engine", "python")
        return f"SimulationResult({self.t.size} samples, {span}, {name!r}, {status}, {engine} engine)"

    @property
    def info(self) -> RunInfo:
        """What made this run, typed (:class:`RunInfo`)."""
        return RunInfo.of(self.metadata)

    @property
    def partial(self) -> bool:
        """True for a run stopped before its end (by Ctrl-C): ``metadata["interrupted_at"]`` says when."""
        return bool(self.metadata.get("partial", False))

    def check_robot(self, robot, source: str):
        """Refuse a robot this result's configurations do not fit (a view, a page).

        Raises:
            ResultError: ``robot`` has another ``nq`` or ``nv``, a sample's
                configuration is not one of its (a quaternion off unit norm), or
                it puts the end effector elsewhere than the result recorded on
                the first, middle and last samples (another arm of the same
                ``nq``: a description that is not the one the run was made with).
        """
        nq, nv = self.q.shape[1], self.zeta.shape[1]
        if (robot.nq, robot.nv) != (nq, nv):
            raise ResultError(
                f"has nq = {robot.nq} and nv = {robot.nv}; the result's q has {nq} columns and its zeta {nv}",
                source=source,
                field="robot",
                value=robot.name,
            )
        norms = np.einsum("ij,ij->i", self.q[:, 3:7], self.q[:, 3:7])
        bad = np.flatnonzero(np.abs(norms - 1.0) > 1e-6)
        if bad.size:
            raise ResultError(
                f"sample {bad[0]} has a quaternion of norm {np.sqrt(norms[bad[0]]):.6g}: not a configuration",
                source=source,
                field="q",
                value=self.q[bad[0]],
            )
        self._check_end_effector(robot, source)

    def _check_end_effector(self, robot, source: str):
        """The end-effector positions ``robot`` gives on a few samples are those the result recorded."""
        for k in sorted({0, len(self.t) // 2, len(self.t) - 1}):
            if not np.all(np.isfinite(self.q[k])) or not np.all(np.isfinite(self.p_e[k, :3])):
                continue
            recorded = self.p_e[k, :3]
            gap = float(np.abs(robot.end_effector(self.q[k])[:3] - recorded).max())
            # the run recorded p_e from q by the same forward kinematics, so the robot it was made with gives
            # it again to round-off (1e-15 m per m of reach); a micrometre allows for a description read
            # back through another path, and another arm is off by the difference of its links (cm)
            if gap > _SAME_END_EFFECTOR * (1.0 + np.abs(recorded).max()):
                raise ResultError(
                    f"puts the end effector {gap:.3g} m from where the result recorded it at t = {self.t[k]:.6g} s "
                    f"(sample {k}): not the robot the run was made with (does the result's description name "
                    "another arm?)",
                    source=source,
                    field="robot",
                    value=robot.name,
                )

    @property
    def current(self) -> np.ndarray | None:
        """(N, 3) the current's velocity at the vehicle's origin, NED (m/s); None for a run in still water."""
        if not all(name in self.monitors for name in CURRENT_MONITORS):
            return None
        return np.column_stack([self.monitors[name] for name in CURRENT_MONITORS])

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time."""
        return (self.t[-1] - self.t[0]) / self.wall_time if self.wall_time > 0 else float("inf")


#: The JSON record's keys and the types their values must have.
_INFO = {
    "entry_times": dict,
    "rest_time": Real,
    "n_rhs": int,
    "wall_time": Real,
    "metadata": dict,
    "regions": list,
    "model": (dict, type(None)),
}
_REGION_KEYS = {"point", "name", "repulsive", "uses_attitude", "drawables"}
_DRAWABLE_KEYS = {"kind", "indices", "center", "size", "repulsive"}
#: A drawable's ``size`` by kind, for ``k`` indices: its shape, and whether its entries must be > 0.
_DRAWABLE_SIZES = {
    "sphere": (lambda k: (1,), True),
    "box": (lambda k: (k,), True),
    "ellipsoid": (lambda k: (k, k), False),
    "halfspace": (lambda k: (k,), False),
}
_POINTS = ("vehicle", "end_effector")
#: How far (m, per m from the origin) a robot may put the end effector from a result's record (check_robot).
_SAME_END_EFFECTOR = 1e-6
_NONE = type(None)
#: The metadata keys uvms-pin writes and reads back (the summary, the plots), and their types;
#: others are kept as they are.
_METADATA = {
    "robot": str,
    "scenario": str,
    "description": str,
    "method": str,
    "t_final": Real,
    "rtol": Real,
    "atol": Real,
    "sample_rate": Real,
    "rest_speed": Real,
    "max_speed": Real,
    "stiff": Real,
    "engine": str,
    "engine_fallback": str,
    "controller_engine": str,
    "interrupted_at": Real,
    "recording_time": Real,
    "run_time": Real,
    "partial": bool,
    "current": (dict, _NONE),
    "actuation": (dict, _NONE),
    "joint_limits": (dict, _NONE),
}
_JOINT_LIMIT = {"lower": Real, "upper": Real, "unit": str, "first_outside": (Real, _NONE), "largest_excess": Real}


class _ArchiveReader:
    """The members of a result archive, each read with a :class:`~uvms_pin.errors.ResultError` that names it."""

    def __init__(self, path: Path, archive):
        self.path, self.archive = path, archive

    def error(self, key: str, reason: str, value=None) -> ResultError:
        return ResultError(reason, source=self.path, field=key, value=value)

    def raw(self, key: str) -> np.ndarray:
        if key not in self.archive.files:
            raise self.error(
                key,
                f"is missing (the archive holds {', '.join(self.archive.files) or 'nothing'}): "
                "not a complete result file",
            )
        try:
            return self.archive[key]
        except ValueError as exc:
            raise self.error(key, f"cannot be read ({exc}); uvms-pin never reads pickled objects") from None
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
            raise self.error(key, f"cannot be read: the archive is damaged ({exc})") from None

    def array(self, key: str) -> np.ndarray:
        values = self.raw(key)
        if values.dtype.kind not in "fiu":
            raise self.error(key, f"must hold numbers, not {values.dtype}")
        return values.astype(float)

    def series(self, prefix: str) -> dict[str, np.ndarray]:
        return {key.split(":", 1)[1]: self.array(key) for key in self.archive.files if key.startswith(prefix)}

    def info(self) -> dict:
        raw = self.raw("info")
        try:
            info = json.loads(str(raw[()]) if raw.ndim == 0 else "")
        except ValueError as exc:
            raise self.error("info", f"is not the JSON record SimulationResult.save writes ({exc})") from None
        if not isinstance(info, dict):
            raise self.error("info", "must be a JSON object", type(info).__name__)
        for key, kind in _INFO.items():
            if key not in info:
                raise self.error(f"info.{key}", "is missing")
            if not _of_type(info[key], kind):
                raise self.error(f"info.{key}", "has the wrong type", info[key])
        for region, time in info["entry_times"].items():
            if not _of_type(time, Real):
                raise self.error(f"info.entry_times[{region!r}]", "must be a time (s) or NaN", time)
        self.metadata(info["metadata"])
        return info

    def metadata(self, metadata: dict):
        """The metadata keys uvms-pin reads back, each of its type (:data:`_METADATA`)."""
        for key, kind in _METADATA.items():
            if key in metadata and not _of_type(metadata[key], kind):
                raise self.error(f"info.metadata.{key}", "has the wrong type", metadata[key])
        for joint, entry in (metadata.get("joint_limits") or {}).items():
            if not isinstance(entry, dict) or not all(
                name in entry and _of_type(entry[name], kind) for name, kind in _JOINT_LIMIT.items()
            ):
                raise self.error(
                    f"info.metadata.joint_limits[{joint!r}]", f"must hold {', '.join(_JOINT_LIMIT)}", entry
                )

    def region(self, index: int, record) -> RegionRecord:
        key = f"info.regions[{index}]"
        if not isinstance(record, dict) or not _REGION_KEYS <= set(record) or not isinstance(record["drawables"], list):
            raise self.error(key, f"must hold {', '.join(sorted(_REGION_KEYS))}", record)
        if record["point"] not in _POINTS or not isinstance(record["name"], str):
            raise self.error(
                f"{key}.point", f"must be one of {', '.join(_POINTS)}, with a name (a string)", record["point"]
            )
        for drawable in record["drawables"]:
            if not isinstance(drawable, dict) or not _DRAWABLE_KEYS <= set(drawable):
                raise self.error(f"{key}.drawables", f"must each hold {', '.join(sorted(_DRAWABLE_KEYS))}", drawable)
            self.drawable(f"{key}.drawables", drawable)
        try:
            return RegionRecord.from_dict(record, self.array(f"distance:{record['point']}:{record['name']}"))
        except (TypeError, ValueError) as exc:
            raise self.error(key, f"cannot be read ({exc})", record) from None

    def drawable(self, key: str, drawable: dict):
        """A primitive the plots and views can draw: a known kind, axes 0-5, a centre and a size that fit them."""
        kind, indices = drawable["kind"], drawable["indices"]
        if kind not in _DRAWABLE_SIZES:
            raise self.error(f"{key}.kind", f"must be one of {', '.join(_DRAWABLE_SIZES)}", kind)
        if (
            not isinstance(indices, list)
            or not indices
            or len(set(map(repr, indices))) != len(indices)
            or not all(type(i) is int and 0 <= i < 6 for i in indices)
        ):
            raise self.error(f"{key}.indices", "must be distinct axes 0-5 (x y z phi theta psi)", indices)
        shape, positive = _DRAWABLE_SIZES[kind]
        for name, expected in (("center", (len(indices),)), ("size", shape(len(indices)))):
            try:
                values = np.asarray(drawable[name], dtype=float)
            except (TypeError, ValueError):
                values = np.full(0, np.nan)
            if (
                values.shape != expected
                or not np.all(np.isfinite(values))
                or (name == "size" and positive and np.any(values <= 0))
            ):
                raise self.error(
                    f"{key}.{name}",
                    f"must be {expected} finite numbers{' > 0' if name == 'size' and positive else ''} for a {kind}",
                    drawable[name],
                )


def _savez(path: Path, **arrays):
    """``numpy.savez`` to exactly ``path`` (through a file object, so that no ``.npz`` is appended to it)."""
    with open(path, "wb") as file:
        np.savez(file, **arrays)


def _of_type(value, kind) -> bool:
    """``isinstance``, with a bool counted only where ``bool`` is the kind asked for (not as a number)."""
    return isinstance(value, kind) and not (isinstance(value, bool) and kind is not bool)


def _check_shapes(result: SimulationResult, path: Path):
    """The arrays of a loaded result agree with each other: N samples of each, 7 + ... columns."""
    t = result.t
    if t.ndim != 1 or t.size < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ResultError("must be one or more finite, increasing times", source=path, field="t", value=None)
    n, nq, nv = t.size, result.q.shape[-1], result.zeta.shape[-1]
    arrays = {
        "q": (result.q, (n, nq)),
        "eta": (result.eta, (n, 6)),
        "p_e": (result.p_e, (n, 6)),
        "zeta": (result.zeta, (n, nv)),
        "tau": (result.tau, (n, nv)),
        "V": (result.V, (n,)),
    }
    arrays.update({f"monitor:{name}": (values, (n,)) for name, values in result.monitors.items()})
    arrays.update({f"distance:{record.key}": (record.distance, (n,)) for record in result.regions})
    for key, (values, shape) in arrays.items():
        if values.shape != shape:
            raise ResultError(
                f"has shape {values.shape}, expected {shape} ({n} samples)", source=path, field=key, value=None
            )
    if nq < 7 or nv < 6:
        raise ResultError(
            f"has {nq} columns: a configuration holds at least the vehicle's 7", source=path, field="q", value=None
        )
    for key in ("q", "eta", "p_e", "zeta", "tau"):  # simulate refuses a run whose series would not be finite
        if not np.all(np.isfinite(arrays[key][0])):
            raise ResultError("has a NaN or infinite entry", source=path, field=key, value=None)
    for name, values in result.actuators.items():
        if values.shape[:1] != (n,):
            raise ResultError(
                f"has {values.shape[:1]} rows, expected {n}", source=path, field=f"actuator:{name}", value=None
            )
