"""Ocean currents: the water's velocity in the NED earth frame (m/s), at a time and a place.

A current is anything with the small protocol of :class:`Current`:

* ``velocity(t, position) -> (3,)``: ``v_c`` (m/s, NED) at time ``t`` (s) and
  earth position ``position`` (3,) (m, NED);
* ``time_rate(t, position) -> (3,)``: ``dv_c/dt`` at a fixed point (m/s^2);
* ``gradient(t, position) -> (3, 3)``: ``G[i, j] = d v_c,i / d x_j`` (1/s);
  zero by default;
* ``uniform``: True when the velocity does not depend on the position (it
  is then evaluated once per evaluation of the model, not once per body).

The water is taken as irrotational. The dynamics in relative velocity, and
how each body sees the current, are in :mod:`uvms_pin.kernels.fluid` and
``docs/hydrodynamics.md``. Three currents come with uvms-pin:

* :class:`Uniform`: the same velocity everywhere, constant or tabulated in time;
* :class:`GaussMarkov`: UUV Simulator's first-order Gauss-Markov process on the
  speed and on the horizontal and vertical angles, with the parameters of its
  ``<constant_current>`` block (:meth:`GaussMarkov.from_sdf` reads one), seeded;
* :class:`Profile`: a depth-stratified table of velocities, linearly
  interpolated (DAVE's stratified current; :meth:`Profile.read_dave` reads
  DAVE's CSV file).

Waves are currents too: :class:`~uvms_pin.waves.AiryWave` and
:class:`~uvms_pin.waves.IrregularSea` live in :mod:`uvms_pin.waves` and are
re-exported here. Currents add: ``a + b`` (or ``sum(currents)``) is a
:class:`Sum`.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.interpolate import PchipInterpolator

from .errors import DescriptionError, ModelFileNotFoundError, ParameterError, StateError
from .kernels import Flow
from .validation import choice, integer, keywords, matrix, number, suggestion, vector

__all__ = [
    "CURRENT_KEYS",
    "Current",
    "GaussMarkov",
    "Process",
    "Profile",
    "Sum",
    "Uniform",
    "checked",
    "from_table",
]

_ZERO3 = np.zeros(3)
_FLOAT = np.dtype(np.float64)
#: The shape, and the unit, of what each method of a current returns.
_OUTPUT_SHAPES = {"velocity": (3,), "time_rate": (3,), "gradient": (3, 3)}
_OUTPUT_UNITS = {"velocity": "m/s, NED", "time_rate": "m/s^2, NED", "gradient": "1/s, G[i, j] = d v_i / d x_j"}
#: The most draws of each process a Gauss-Markov current makes (24 MB each of its two tables).
_MAX_DRAWS = 1e6


class Current(ABC):
    """The protocol of a current (module docstring); subclass it to write your own."""

    #: True when ``velocity`` does not depend on the position.
    uniform = False

    @abstractmethod
    def velocity(self, t: float, position: np.ndarray) -> np.ndarray:
        """``v_c`` (3,) in m/s, NED, at time ``t`` (s) and earth position ``position`` (m)."""

    def time_rate(self, t: float, position: np.ndarray) -> np.ndarray:
        """``dv_c/dt`` (3,) in m/s^2 at a fixed point; zero unless the current varies in time."""
        return _ZERO3

    def gradient(self, t: float, position: np.ndarray) -> np.ndarray:
        """``G = dv_c/dx`` (3, 3) in 1/s; zero unless the current varies in space."""
        return np.zeros((3, 3))

    def describe(self) -> dict:
        """A JSON-able description (kept in results and study tables)."""
        return {"type": type(self).__name__}

    def flow(self, terms) -> Flow:
        """The :class:`~uvms_pin.kernels.Flow` the bodies of an evaluation see.

        Each hydrodynamic body sees the current at the origin of its frame
        ``h`` (its centre for a shape, its link origin for a Fossen block).
        """
        robot, t = terms.robot, terms.t
        m = len(robot.hydrodynamics.bodies)
        rotation = np.ascontiguousarray(pin.XYZQUATToSE3(terms.q[:7]).rotation)
        self._observe(terms)
        rows = self._uniform_rows(t, m) if self.uniform else self._body_rows(t, terms.body_positions, m)
        return Flow(rotation, *rows)

    def _observe(self, terms) -> None:
        """Look at an evaluation before its flow is given (waves check that the bodies are below their surface)."""

    def _body_rows(self, t, centres, m):
        """The velocity, time rate and gradient at each of the ``m`` body centres (m, 3) at ``t``, one row per body."""
        return tuple(
            self._outputs(method, [getattr(self, method)(t, p) for p in centres], m) for method in _OUTPUT_SHAPES
        )

    def __add__(self, other):
        if not isinstance(other, Current):
            return NotImplemented
        return Sum(self, other)

    def __radd__(self, other):
        if isinstance(other, int) and other == 0:  # sum(currents) starts from 0
            return self
        return NotImplemented

    def _uniform_rows(self, t, m):
        """The velocity, time rate and gradient at ``t``, one row per body (C-contiguous, as the kernels read them)."""
        return tuple(
            np.tile(self._outputs(method, getattr(self, method)(t, None)), (m, 1, 1)[: 1 + len(shape)])
            for method, shape in _OUTPUT_SHAPES.items()
        )

    def _outputs(self, method: str, values, m: int | None = None) -> np.ndarray:
        """What ``method`` (``velocity``, ``time_rate`` or ``gradient``) returned, as a float array of its shape
        (``values`` is one return value, or with ``m`` a list of ``m``, one per body).

        The compiled kernels read the rows without bounds checks, so a
        subclass that returns the wrong shape is refused here.

        Raises:
            ParameterError: naming the current's class and the method.
        """
        shape = _OUTPUT_SHAPES[method] if m is None else (m, *_OUTPUT_SHAPES[method])
        if type(values) is np.ndarray and values.dtype == _FLOAT and values.shape == shape:
            return values  # the common case of a uniform current, converted by nothing
        try:
            array = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            array = None
        if array is not None and m == 0:
            return array.reshape(shape)
        if array is None or array.shape != shape:
            value = (
                values if m is None else next((v for v in values if np.shape(v) != _OUTPUT_SHAPES[method]), values[0])
            )
            raise ParameterError(
                f"must return a float array of shape {_OUTPUT_SHAPES[method]} ({_OUTPUT_UNITS[method]})",
                source=type(self).__name__,
                field=f"{method}(t, position)",
                value=value,
            )
        return array

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class Uniform(Current):
    """The same velocity everywhere: constant, or tabulated in time and linearly interpolated.

    Args:
        velocity: (3,) m/s NED for a steady current; or, with ``times``, the
            (N, 3) velocities at those times.
        times: (N,) increasing times (s). Before the first and after the last
            the velocity holds its end value.

    Raises:
        ParameterError: a velocity or table of the wrong shape, non-finite,
            or times that do not increase.
    """

    uniform = True

    def __init__(self, velocity, times=None):
        where = "Uniform"
        self._rows = {}
        if times is None:
            self.times = None
            self.velocities = vector(velocity, 3, field="velocity", source=where, error=ParameterError)[None]
        else:
            self.times = _increasing(
                vector(times, np.size(times), field="times", source=where, error=ParameterError), "times", where
            )
            self.velocities = matrix(
                velocity, (self.times.size, 3), field="velocity", source=where, error=ParameterError
            )

    def _uniform_rows(self, t, m):
        if self.times is not None:
            return super()._uniform_rows(t, m)
        cached = self._rows.get(m)  # a steady current: the same rows at every evaluation
        if cached is None:
            cached = self._rows[m] = super()._uniform_rows(t, m)
            for rows in cached:
                rows.setflags(write=False)  # shared by every evaluation in this current
        return cached

    def _segment(self, t):
        k = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, self.times.size - 2))
        return k, self.times[k + 1] - self.times[k]

    def velocity(self, t, position=None):
        if self.times is None:
            return self.velocities[0]
        return np.array([np.interp(t, self.times, self.velocities[:, i]) for i in range(3)])

    def time_rate(self, t, position=None):
        if self.times is None or self.times.size < 2 or not self.times[0] <= t < self.times[-1]:
            return _ZERO3
        k, span = self._segment(t)
        return (self.velocities[k + 1] - self.velocities[k]) / span

    def describe(self):
        if self.times is None:
            return {"type": "uniform", "velocity": self.velocities[0].tolist()}
        return {"type": "uniform", "times": self.times.tolist(), "velocity": self.velocities.tolist()}

    def __repr__(self):
        if self.times is None:
            return f"Uniform({np.round(self.velocities[0], 6).tolist()} m/s)"
        return f"Uniform(table of {self.times.size} times from {self.times[0]:g} to {self.times[-1]:g} s)"


@dataclass(frozen=True)
class Process:
    """One first-order Gauss-Markov process, as UUV Simulator's ``GaussMarkovProcess``.

    At each update, every ``step`` seconds::

        x <- mean + (1 - step mu) (x - mean) + noise (u - 1/2),   u ~ U(0, 1)

    then ``x`` is clamped to ``[min, max]``. It starts at ``mean``.

    UUV Simulator relaxes ``x`` towards zero (``x <- (1 - dt mu) x + ...``, so
    ``mean`` is only the starting value) and draws the noise at every physics
    step; uvms-pin relaxes it towards ``mean`` and draws at the fixed period
    ``step`` of :class:`GaussMarkov`, so that the process keeps its mean and
    does not depend on an integrator's steps.

    Attributes:
        mean, min, max: in the process's unit (m/s or rad); ``min <= mean <= max``.
        mu: relaxation rate (1/s), ``0 <= mu < 1 / step``.
        noise: amplitude of the uniform noise per update, ``>= 0``.
    """

    mean: float = 0.0
    min: float = -1.0
    max: float = 1.0
    mu: float = 0.0
    noise: float = 0.0

    def checked(self, where: str) -> Process:
        values = {
            name: number(getattr(self, name), field=f"{where}.{name}", source="GaussMarkov", error=ParameterError)
            for name in ("mean", "min", "max", "mu", "noise")
        }
        if (
            not values["min"] <= values["mean"] <= values["max"]
            or values["min"] == values["max"]
            and values["noise"] > 0
        ):
            raise ParameterError(
                "needs min <= mean <= max (and min < max for a noisy process)",
                source="GaussMarkov",
                field=where,
                value=values,
            )
        if values["mu"] < 0 or values["noise"] < 0:
            raise ParameterError("needs mu >= 0 and noise >= 0", source="GaussMarkov", field=where, value=values)
        return Process(**values)

    def series(self, n: int, step: float, rng: np.random.Generator) -> np.ndarray:
        """``n`` successive values, the first the mean."""
        values = np.empty(n)
        x, keep = self.mean, 1.0 - step * self.mu
        draws = rng.random(n)
        for k in range(n):
            values[k] = x
            x = min(self.max, max(self.min, self.mean + keep * (x - self.mean) + self.noise * (draws[k] - 0.5)))
        return values


class GaussMarkov(Current):
    """UUV Simulator's current: Gauss-Markov speed and angles (``UnderwaterCurrentPlugin.cc``), seeded.

    The velocity is ``V [cos h cos v, sin h cos v, sin v]`` in UUV Simulator's
    ENU world frame (``h`` from east towards north, ``v`` upwards), given
    here in NED: ``[V sin h cos v, V cos h cos v, -V sin v]``. The three
    processes are drawn every ``step`` seconds from ``seed`` and joined by
    scipy's monotone cubic (``PchipInterpolator``): between two draws each
    stays between them (so within its bounds), and the velocity and its time
    rate are continuous, which an adaptive integrator needs (with a rate that
    jumped at every draw it would take hundreds of steps there). The same
    seed gives the same current.

    Args:
        speed, horizontal_angle, vertical_angle: :class:`Process` es (m/s, rad, rad).
        seed: the random seed.
        step: update period (s), > 0.
        duration: how long (s) to draw the processes for; past it the current holds its last value.
    """

    uniform = True

    def __init__(
        self,
        speed=Process(0.0, 0.0, 1.0),
        horizontal_angle=Process(0.0, -np.pi, np.pi),
        vertical_angle=Process(0.0, -np.pi / 2, np.pi / 2),
        *,
        seed: int = 0,
        step: float = 1.0,
        duration: float = 3600.0,
    ):
        named = ((speed, "speed"), (horizontal_angle, "horizontal_angle"), (vertical_angle, "vertical_angle"))
        for process, name in named:
            if not isinstance(process, Process):
                raise ParameterError(
                    "must be a uvms_pin.currents.Process", source="GaussMarkov", field=name, value=process
                )
        self.processes = tuple(process.checked(name) for process, name in named)
        self.step = number(step, field="step", source="GaussMarkov", error=ParameterError, positive=True)
        self.duration = number(duration, field="duration", source="GaussMarkov", error=ParameterError, positive=True)
        self.seed = integer(seed, field="seed", source="GaussMarkov", error=ParameterError, minimum=0)
        if self.duration / self.step > _MAX_DRAWS:
            raise ParameterError(
                f"asks for {self.duration / self.step:.3g} draws of each process "
                f"({self.duration:g} s every {self.step:g} s), more than "
                f"{_MAX_DRAWS:.0e}: lengthen step or shorten duration",
                source="GaussMarkov",
                field="duration",
                value=self.duration,
            )
        for name, process in zip(("speed", "horizontal_angle", "vertical_angle"), self.processes):
            if process.mu * self.step >= 1:
                raise ParameterError(
                    f"mu = {process.mu:g} 1/s must be below 1 / step = {1 / self.step:g} 1/s",
                    source="GaussMarkov",
                    field=f"{name}.mu",
                    value=process.mu,
                )
        n = int(np.ceil(self.duration / self.step)) + 1
        rng = np.random.default_rng(self.seed)
        self.times = self.step * np.arange(n)
        #: (n, 3) the speed and the two angles at ``times``.
        self.states = np.column_stack([p.series(n, self.step, rng) for p in self.processes])
        self._states = PchipInterpolator(self.times, self.states, axis=0, extrapolate=False)
        self._last = (None, None)  # (t, _at(t)): velocity and time_rate ask for the same t in turn

    @property
    def interpolant(self) -> PchipInterpolator:
        """scipy's monotone cubic through :attr:`states` at :attr:`times` (a ``PPoly``; the native current,
        :func:`uvms_pin.native.native_current`, evaluates its pieces)."""
        return self._states

    def _at(self, t):
        """The speed and angles (3,) and their rates, held at the ends of the drawn span."""
        last_t, last = self._last
        if t == last_t:
            return last
        if t <= 0.0 or t >= self.times[-1]:
            at = self.states[0 if t <= 0.0 else -1], _ZERO3
        else:
            at = self._states(t), self._states(t, 1)
        self._last = (t, at)  # one assignment: safe for threads that share the current
        return at

    def velocity(self, t, position=None):
        (V, h, v), _ = self._at(t)
        return np.array([V * np.sin(h) * np.cos(v), V * np.cos(h) * np.cos(v), -V * np.sin(v)])

    def time_rate(self, t, position=None):
        (V, h, v), (dV, dh, dv) = self._at(t)
        sh, ch, sv, cv = np.sin(h), np.cos(h), np.sin(v), np.cos(v)
        return np.array(
            [
                dV * sh * cv + V * ch * cv * dh - V * sh * sv * dv,
                dV * ch * cv - V * sh * cv * dh - V * ch * sv * dv,
                -dV * sv - V * cv * dv,
            ]
        )

    @classmethod
    def from_sdf(cls, text: str, source: str = "<sdf>", **options) -> GaussMarkov:
        """The current of a UUV Simulator ``UnderwaterCurrentPlugin`` block (a world file, or the plugin element).

        Reads ``<constant_current>`` with ``<velocity>``, ``<horizontal_angle>``
        and ``<vertical_angle>``, each with ``<mean> <min> <max> <mu> <noiseAmp>``
        (missing ones keep the plugin's defaults).

        Raises:
            DescriptionError: no such block, or a value that is not a number.
        """
        if not isinstance(text, str):
            raise DescriptionError(
                "must be the SDF's text (a string)", source=source, field="<sdf>", value=type(text).__name__
            )
        keywords(options, ("seed", "step", "duration"), source="GaussMarkov.from_sdf", error=ParameterError)
        try:
            root = ET.fromstring(text)
        except ET.ParseError as exc:
            raise DescriptionError(f"is not valid XML ({exc})", source=source, field="<sdf>", value=None) from None
        block = root if root.tag == "constant_current" else root.find(".//constant_current")
        if block is None:
            raise DescriptionError(
                "has no <constant_current> block", source=source, field="<constant_current>", value=None
            )
        defaults = {
            "velocity": Process(0.0, 0.0, 1.0),
            "horizontal_angle": Process(0.0, -np.pi, np.pi),
            "vertical_angle": Process(0.0, -np.pi / 2, np.pi / 2),
        }
        processes = {}
        for name, default in defaults.items():
            element = block.find(name)
            values = dict(vars(default))
            if element is not None:
                for tag, key in (("mean", "mean"), ("min", "min"), ("max", "max"), ("mu", "mu"), ("noiseAmp", "noise")):
                    child = element.find(tag)
                    if child is not None:
                        try:
                            values[key] = float(child.text)
                        except (TypeError, ValueError):
                            raise DescriptionError(
                                "is not a number",
                                source=source,
                                field=f"<constant_current><{name}><{tag}>",
                                value=child.text,
                            ) from None
            processes[name] = Process(**values)
        return cls(processes["velocity"], processes["horizontal_angle"], processes["vertical_angle"], **options)

    def describe(self):
        return {
            "type": "gauss_markov",
            "seed": self.seed,
            "step": self.step,
            "processes": [vars(p) for p in self.processes],
        }

    def __repr__(self):
        return f"GaussMarkov(speed mean {self.processes[0].mean:g} m/s, seed {self.seed})"


class Profile(Current):
    """A depth-stratified current (DAVE's ``ocean_current`` table): velocities by depth, linearly interpolated.

    Above the shallowest and below the deepest row the velocity holds its end
    value (DAVE extrapolates above its first row; uvms-pin does not). The
    spatial gradient is the table's slope in depth, ``G[:, 2]``.

    Args:
        depths: (N,) increasing depths ``z`` (m, NED: positive down).
        velocities: (N, 3) ``v_c`` (m/s, NED) at those depths.

    Raises:
        ParameterError: depths that do not increase, or rows of the wrong size.
    """

    def __init__(self, depths, velocities):
        where = "Profile"
        for name, value in (("depths", depths), ("velocities", velocities)):
            if value is None:
                raise ParameterError("is required", source=where, field=name, value=None)
        depths = vector(depths, np.size(depths), field="depths", source=where, error=ParameterError)
        self.depths = _increasing(depths, "depths", where)
        self.velocities = matrix(
            velocities, (self.depths.size, 3), field="velocities", source=where, error=ParameterError
        )

    def velocity(self, t, position):
        z = _depth(position, "Profile.velocity")
        return np.array([np.interp(z, self.depths, self.velocities[:, i]) for i in range(3)])

    def gradient(self, t, position):
        G = np.zeros((3, 3))
        z = _depth(position, "Profile.gradient")
        if self.depths.size >= 2 and self.depths[0] <= z < self.depths[-1]:
            k = int(np.searchsorted(self.depths, z, side="right") - 1)
            G[:, 2] = (self.velocities[k + 1] - self.velocities[k]) / (self.depths[k + 1] - self.depths[k])
        return G

    @classmethod
    def read_dave(cls, path) -> Profile:
        """A profile from DAVE's stratified-current CSV: three header lines, then ``north, east, depth`` rows.

        The vertical velocity is zero.

        Raises:
            ModelFileNotFoundError: no such file.
            ParameterError: a row that is not three numbers, or depths that do not increase.
        """
        if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
            raise ParameterError(
                "must be the path of a DAVE current CSV file", source="Profile.read_dave", field="path", value=path
            )
        path = Path(path)
        if not path.is_file():
            raise ModelFileNotFoundError("no such file", source=path, field="path", value=str(path))
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise ParameterError(
                f"is not UTF-8 text (byte {exc.start}): a DAVE current table is a CSV text file",
                source=path,
                field="path",
                value=str(path),
            ) from None
        rows = []
        for number_, line in enumerate(text.splitlines()[3:], start=4):
            if not line.strip():
                continue
            try:
                north, east, depth = (float(v) for v in line.split(","))
            except ValueError:
                raise ParameterError(
                    "must be three numbers: north, east, depth", source=path, field=f"line {number_}", value=line
                ) from None
            rows.append((depth, north, east))
        if not rows:
            raise ParameterError(
                "has no data rows (after the three header lines, one 'north, east, depth' row per depth)",
                source=path,
                field="path",
                value=str(path),
            )
        table = np.array(rows, dtype=float).reshape(-1, 3)
        return cls(table[:, 0], np.c_[table[:, 1], table[:, 2], np.zeros(len(table))])

    def describe(self):
        return {"type": "profile", "depths": self.depths.tolist(), "velocities": self.velocities.tolist()}

    def __repr__(self):
        return f"Profile({self.depths.size} depths from {self.depths[0]:g} to {self.depths[-1]:g} m)"


class Sum(Current):
    """Currents added (``a + b``, or ``sum(currents)``): the velocities, time rates and gradients add.

    A sum of sums is flattened into one list of parts. It is uniform when
    every part is, and each part is evaluated as it would be alone (a
    uniform one once per evaluation, a wave at all the bodies in one call).

    Args:
        *parts: one or more currents.

    Raises:
        ParameterError: no part, or a part that is not a :class:`Current`.
    """

    def __init__(self, *parts):
        flat = []
        for i, part in enumerate(parts):
            if not isinstance(part, Current):
                raise ParameterError(
                    "must be a uvms_pin.currents.Current", source="Sum", field=f"parts[{i}]", value=part
                )
            flat.extend(part.parts if isinstance(part, Sum) else (part,))
        if not flat:
            raise ParameterError("needs at least one current", source="Sum", field="parts", value=parts)
        self.parts = tuple(flat)
        self.uniform = all(part.uniform for part in self.parts)

    def _total(self, method, t, position):
        return np.sum([part._outputs(method, getattr(part, method)(t, position)) for part in self.parts], axis=0)

    def velocity(self, t, position=None):
        return self._total("velocity", t, position)

    def time_rate(self, t, position=None):
        return self._total("time_rate", t, position)

    def gradient(self, t, position=None):
        return self._total("gradient", t, position)

    def _observe(self, terms):
        for part in self.parts:
            part._observe(terms)

    def _uniform_rows(self, t, m):
        return _added(part._uniform_rows(t, m) for part in self.parts)

    def _body_rows(self, t, centres, m):
        return _added(
            part._uniform_rows(t, m) if part.uniform else part._body_rows(t, centres, m) for part in self.parts
        )

    def describe(self):
        return {"type": "sum", "parts": [part.describe() for part in self.parts]}

    def __repr__(self):
        return " + ".join(repr(part) for part in self.parts)


def _added(rows):
    """The element-wise sum of several ``(velocity, time_rate, gradient)`` row triples (new arrays)."""
    return tuple(np.sum(group, axis=0) for group in zip(*rows))


def _depth(position, source: str) -> float:
    """The depth ``z`` (m) of an earth position (3,); the position checked only if it cannot be read
    (this runs once per body at every evaluation)."""
    try:
        return float(position[2])
    except (TypeError, IndexError, ValueError):
        pass
    return vector(position, 3, field="position", source=source)[2]


def _increasing(values: np.ndarray, field: str, source: str) -> np.ndarray:
    if values.size < 1 or np.any(np.diff(values) <= 0):
        raise ParameterError("must be strictly increasing", source=source, field=field, value=values.tolist())
    return values


#: The keys of a ``[current]`` table, by its ``type``.
_TABLE_KEYS = {
    "uniform": {"velocity", "times"},
    "gauss_markov": {"speed", "horizontal_angle", "vertical_angle", "seed", "step", "duration"},
    "profile": {"depths", "velocities"},
}
#: Every key a ``[current]`` table may hold (scenario overrides check them).
CURRENT_KEYS = {"type"}.union(*_TABLE_KEYS.values())


def checked(current, source: str) -> Current | None:
    """``current`` itself if it is a :class:`Current` or None (still water).

    Raises:
        StateError: anything else, named ``current`` in ``source``.
    """
    if current is not None and not isinstance(current, Current):
        raise StateError(
            "must be a uvms_pin.currents.Current, or None for still water",
            source=source,
            field="current",
            value=type(current).__name__,
        )
    return current


def from_table(table: dict, source: str = "current") -> Current:
    """A current from a scenario's ``[current]`` table (docs/hydrodynamics.md lists the keys).

    Raises:
        ParameterError: an unknown type or key, or a bad value.
    """
    if not isinstance(table, dict):
        raise ParameterError("must be a table", source=source, field="current", value=table)
    table = dict(table)
    kind = choice(
        table.pop("type", "uniform"), tuple(_TABLE_KEYS), field="current.type", source=source, error=ParameterError
    )
    for key in table:
        if key not in _TABLE_KEYS[kind]:
            raise ParameterError(
                f"is not a key of a {kind} current (keys: {', '.join(sorted(_TABLE_KEYS[kind]))})"
                f"{suggestion(key, sorted(_TABLE_KEYS[kind]))}",
                source=source,
                field=f"current.{key}",
                value=table[key],
            )
    if kind == "uniform":
        return Uniform(table.get("velocity"), table.get("times"))
    if kind == "profile":
        return Profile(table.get("depths"), table.get("velocities"))
    processes = {}
    for name in ("speed", "horizontal_angle", "vertical_angle"):
        entry = table.pop(name, None)
        if entry is None:
            continue
        if not isinstance(entry, dict) or not set(entry) <= {"mean", "min", "max", "mu", "noise"}:
            raise ParameterError(
                "must be a table of mean, min, max, mu, noise", source=source, field=f"current.{name}", value=entry
            )
        processes[name] = Process(**entry)
    return GaussMarkov(**processes, **table)


#: The waves, currents too, live in :mod:`uvms_pin.waves` (which needs :class:`Current`) and are re-exported here.
_WAVES = ("AiryWave", "IrregularSea", "LinearWaves")


def __getattr__(name):
    if name in _WAVES:
        from . import waves

        return getattr(waves, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
