"""Sweep specs: which runs of a scenario a study makes.

A spec is a TOML file (or the same mapping, already read), checked as
strictly as a scenario (:mod:`uvms_pin.scenario`)::

    [sweep]
    scenario = "paper_square"   # a bundled scenario, or a path (relative to this file)
    duration = 60.0             # optional: every run's length (s), instead of the scenario's
    samples = 0                 # random draws (Monte Carlo); 0 = no draws
    seed = 1                    # the draws' seed (an integer >= 0)
    save_results = false        # optional: also keep each run's result as an .npz

    [fixed]                     # optional: values every run takes (not swept: not columns)
    "simulation.rtol" = 1e-6

    [cases]                     # optional: zipped, case i takes the i-th value of every key
    "vehicle.0.half_widths" = [[0.1, 0.1], [0.01, 0.01]]
    "end_effector.0.half_widths" = [[0.1, 0.1], [0.01, 0.01]]

    [grid]                      # optional: the cartesian product of its lists
    "controller.damping" = [[20.0, 0.1], [35.0, 0.1]]

    [random]                    # one draw per sample and key
    "model.added_mass_scale" = { uniform = [0.7, 1.3] }

The keys are the scenario's own dotted keys (:func:`uvms_pin.scenario.override_keys`);
``[sweep] duration`` is the same as ``"scenario.duration"`` in ``[fixed]``.
The runs are every case, times every grid point, times every sample (in
that order; one of each when a table is empty or ``samples`` is 0).

The draws of sample ``s`` for key ``k`` come from a generator seeded with
``(seed, s, k)`` alone, so they do not depend on the order the runs are
made in, on how many workers make them, or on the other keys: a sweep's
numbers equal those of the same runs made one by one. A run's id is a hash
of its overrides, of the scenario file's content, and of the content of the
model files its ``[model]`` table names (``vehicle``, ``arm``: after the run's
overrides, resolved as the scenario resolves them; an arm given by an
example-robot-data name counts by its name). Two byte-identical scenarios
that name different ``robot.urdf`` files, or a model file edited between two
sweeps, therefore give other ids; a rerun into the same output directory
skips the ids it already holds (:mod:`.store`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import ModelFileNotFoundError, StudyError
from ..scenario import model_sources, override_keys, scenario_document, toml_document
from ..validation import TableReader, suggestion

__all__ = [
    "DISTRIBUTIONS",
    "MAX_RUNS",
    "Choice",
    "Distribution",
    "LogUniform",
    "Normal",
    "Run",
    "SweepSpec",
    "Uniform",
    "read_spec",
]

_SECTIONS = {"sweep", "fixed", "cases", "grid", "random"}
_SWEEP_KEYS = {"scenario", "duration", "samples", "seed", "save_results"}
#: The scenario key that [sweep] duration sets.
_DURATION = "scenario.duration"
#: The most runs one spec may ask for. At the measured 0.6-0.7 s of CPU per 60 s run
#: (docs/studies.md), 100,000 runs are 17-19 worker-hours, and their list of runs alone
#: some hundred MB on the client: a larger study is several sweeps.
MAX_RUNS = 100_000
#: The integers a table column holds (pyarrow's int64).
_INT64 = 2**63


# -- distributions ------------------------------------------------------------
class Distribution(ABC):
    """One random parameter of a Monte Carlo study: ``draw(rng)`` gives its value for one sample."""

    @abstractmethod
    def draw(self, rng: np.random.Generator):
        """One value: a float, or a list of floats for vector bounds (or one of a choice's values)."""


def _plain(value):
    """A draw as TOML-like data: a float, or a list of floats."""
    return value.tolist() if isinstance(value, np.ndarray) else float(value)


@dataclass(frozen=True, eq=False)
class Uniform(Distribution):
    """Uniform between ``low`` and ``high`` (numbers, or equal-length lists drawn entry by entry;
    an entry with ``low = high`` is held there)."""

    low: np.ndarray
    high: np.ndarray

    def draw(self, rng):
        return _plain(rng.uniform(self.low, self.high))


@dataclass(frozen=True, eq=False)
class LogUniform(Distribution):
    """``log x`` uniform between ``log low`` and ``log high`` (0 < low <= high): for scales and gains."""

    low: np.ndarray
    high: np.ndarray

    def draw(self, rng):
        return _plain(np.exp(rng.uniform(np.log(self.low), np.log(self.high))))


@dataclass(frozen=True, eq=False)
class Normal(Distribution):
    """Gaussian of mean ``mean`` and standard deviation ``std`` >= 0 (numbers, or equal-length
    lists; an entry with ``std = 0`` is held at its mean)."""

    mean: np.ndarray
    std: np.ndarray

    def draw(self, rng):
        return _plain(rng.normal(self.mean, self.std))


@dataclass(frozen=True)
class Choice(Distribution):
    """One of ``values``, each as likely."""

    values: tuple

    def draw(self, rng):
        return self.values[int(rng.integers(len(self.values)))]


#: Distribution name in a spec -> its class.
DISTRIBUTIONS = {"uniform": Uniform, "loguniform": LogUniform, "normal": Normal, "choice": Choice}


# -- runs ---------------------------------------------------------------------
@dataclass(frozen=True)
class Run:
    """One run of a sweep.

    Attributes:
        index: its place in the spec's order (0-based).
        sample: its Monte Carlo sample (None without draws).
        parameters: the swept keys and their values (the table's parameter columns).
        overrides: what is applied to the scenario: the parameters and the spec's fixed values.
        run_id: 16 hex digits of the hash of the overrides, the scenario's content
            and its model files' content (module docstring).
    """

    index: int
    sample: int | None
    parameters: dict
    overrides: dict
    run_id: str


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep spec (module docstring).

    Attributes:
        source: the spec file, or ``"<sweep spec>"`` for a mapping.
        scenario: the scenario file (absolute).
        scenario_digest: SHA-256 of the scenario file's bytes.
        duration: every run's length (s), or None for the scenario's own.
        samples, seed: the Monte Carlo draws.
        save_results: keep each run's result as an ``.npz``.
        fixed: key -> the value every run takes (``scenario.duration`` among them, with a duration).
        cases, grid: key -> list of values.
        random: key -> :class:`Distribution`.
        document: the spec's tables as read, its scenario as an absolute path (what ``spec.toml`` records).
        model: the scenario's own ``[model]`` table (before overrides).
    """

    source: str
    scenario: Path
    scenario_digest: str
    duration: float | None
    samples: int
    seed: int
    save_results: bool
    fixed: dict
    cases: dict
    grid: dict
    random: dict
    document: dict
    model: dict

    @property
    def parameters(self) -> list[str]:
        """The swept keys, in the order of the table's columns."""
        return [*self.cases, *self.grid, *self.random]

    def draws(self, sample: int) -> dict:
        """The random parameters of one sample (module docstring)."""
        return {
            key: distribution.draw(np.random.default_rng([self.seed, sample, _key_number(key)]))
            for key, distribution in self.random.items()
        }

    @cached_property
    def runs(self) -> list[Run]:
        """Every run, in order: cases, then grid points, then samples (worked out once)."""
        cases = list(zip(*self.cases.values())) or [()]
        points = list(itertools.product(*self.grid.values()))
        samples = range(self.samples) if self.samples else [None]
        runs = []
        for case, point, sample in itertools.product(cases, points, samples):
            parameters = {**dict(zip(self.cases, case)), **dict(zip(self.grid, point))}
            parameters.update({} if sample is None else self.draws(sample))
            overrides = {**parameters, **self.fixed}
            models = self._model_digests(overrides)
            runs.append(Run(len(runs), sample, parameters, overrides, run_id(self.scenario_digest, overrides, models)))
        return runs

    @property
    def model_files(self) -> dict[str, str]:
        """Every model file (or arm name) the runs are built from -> its SHA-256 (``"name"`` for an
        arm name, ``"missing"`` for a file that is not there), each read once, with :attr:`runs`."""
        self.runs  # noqa: B018 - fills the digests
        return dict(self._digests)

    @cached_property
    def _digests(self) -> dict[str, str]:
        return {}

    def _model_digests(self, overrides: Mapping) -> dict[str, str]:
        """``{role: digest}`` of the model files of a run with ``overrides`` (module docstring)."""
        model = {**self.model, **{key[6:]: value for key, value in overrides.items() if key.startswith("model.")}}
        digests = {}
        for role, source in model_sources(self.scenario, model).items():
            name = str(source)
            if name not in self._digests:
                self._digests[name] = _file_digest(source)
            digests[role] = self._digests[name]
        return digests


def _file_digest(source) -> str:
    """SHA-256 of a model file's bytes; ``"name"`` for an arm named, not a file; ``"missing"`` for no file."""
    if not isinstance(source, Path):
        return "name"
    try:
        # a regular file only: /dev/zero or a FIFO would never end; the run itself says what is wrong
        return hashlib.sha256(source.read_bytes()).hexdigest() if source.is_file() else "missing"
    except OSError:
        return "missing"


def run_id(scenario_digest: str, overrides: Mapping, models: Mapping | None = None) -> str:
    """The id of a run: 16 hex digits of SHA-256 over the scenario's digest, the sorted overrides and
    the model files' digests by role (module docstring)."""
    text = json.dumps(
        [scenario_digest, dict(sorted(overrides.items())), dict(sorted((models or {}).items()))],
        sort_keys=True,
        allow_nan=False,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _key_number(key: str) -> int:
    """A key as a number, for the seed of its draws."""
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:8], "little")


# -- reading --------------------------------------------------------------------
def read_spec(spec) -> SweepSpec:
    """Read and check a sweep spec.

    Args:
        spec: a ``.toml`` file, or a mapping with the same tables.

    Raises:
        ModelFileNotFoundError: no such spec or scenario file.
        StudyError: an unknown key or table, a bad distribution, a key the
            scenario does not have, or a spec with no runs (the message
            names the field).
        ScenarioError: the scenario file itself is malformed.
    """
    source, document, base = _document(spec)
    TableReader(source, document, "", _SECTIONS, StudyError)
    header = TableReader(source, document.get("sweep", {}), "sweep", _SWEEP_KEYS, StudyError)
    scenario = header.get("scenario", required=True)
    if not isinstance(scenario, str):
        raise header.error("scenario", "must be a scenario name or path (a string)")
    local = base / scenario
    path, scenario_doc = scenario_document(local if local.is_file() else scenario)
    tables = {name: _table(source, document, name) for name in ("fixed", "cases", "grid", "random")}
    duration = None if header.get("duration") is None else header.number("duration", positive=True)
    _check_keys(source, tables, override_keys(scenario_doc), path, duration)
    spec = SweepSpec(
        source=source,
        scenario=path.resolve(),
        scenario_digest=hashlib.sha256(path.read_bytes()).hexdigest(),
        duration=duration,
        samples=header.integer("samples", 0, minimum=0),
        seed=header.integer("seed", 0, minimum=0),
        save_results=header.boolean("save_results", False),
        fixed=_fixed(source, tables["fixed"], duration),
        cases=_cases(source, tables["cases"]),
        grid={key: _values(source, f"grid.{_quoted(key)}", values) for key, values in tables["grid"].items()},
        random={key: _distribution(source, f"random.{_quoted(key)}", entry) for key, entry in tables["random"].items()},
        document={**document, "sweep": {**document.get("sweep", {}), "scenario": str(path.resolve())}},
        model=dict(scenario_doc.get("model", {})) if isinstance(scenario_doc.get("model"), dict) else {},
    )
    _check_runs(source, spec)
    return spec


def _document(spec) -> tuple[str, dict, Path]:
    """The spec's source name, its tables, and the folder its scenario path is relative to."""
    if isinstance(spec, Mapping):
        return "<sweep spec>", dict(spec), Path.cwd()
    if not isinstance(spec, (str, os.PathLike)):
        raise StudyError(
            "must be a sweep spec file, or its tables as a mapping",
            source="read_spec",
            field="spec",
            value=type(spec).__name__,
        )
    path = Path(spec)
    if not path.is_file():
        raise ModelFileNotFoundError("no such sweep spec", source=path, field="path", value=str(path))
    return str(path), toml_document(path, StudyError), path.parent


def _quoted(key) -> str:
    """A key as the spec writes it: ``"controller.damping"``."""
    return json.dumps(str(key))


def _table(source: str, document: dict, name: str) -> dict:
    table = document.get(name, {})
    if not isinstance(table, dict):
        raise StudyError("must be a table of scenario keys", source=source, field=name, value=table)
    return table


def _check_keys(source: str, tables: dict, keys: list[str], scenario: Path, duration):
    """Every key is one of the scenario's, and is given in one table."""
    seen = {}
    for name, table in tables.items():
        for key in table:
            field = f"{name}.{_quoted(key)}"
            if key not in keys:
                raise StudyError(
                    f"is not a key of the scenario {scenario}{suggestion(key, keys)}",
                    source=source,
                    field=field,
                    value=table[key],
                )
            if key in seen:
                raise StudyError(
                    f"is in [{seen[key]}] too: give each key in one table", source=source, field=field, value=table[key]
                )
            if key == _DURATION and duration is not None:
                raise StudyError(
                    "is set by [sweep] duration too: give one", source=source, field=field, value=table[key]
                )
            seen[key] = name


def _check_runs(source: str, spec: SweepSpec):
    if spec.random and not spec.samples:
        raise StudyError(
            "must be > 0 to draw the [random] parameters", source=source, field="sweep.samples", value=spec.samples
        )
    if spec.samples and not spec.random:
        raise StudyError(
            "asks for random samples, but the [random] table is empty",
            source=source,
            field="sweep.samples",
            value=spec.samples,
        )
    if not (spec.cases or spec.grid or spec.samples):
        raise StudyError(
            "is 0 and there is no [grid] or [cases]: the sweep has no runs",
            source=source,
            field="sweep.samples",
            value=spec.samples,
        )
    count = (
        max(spec.samples, 1)
        * math.prod(len(values) for values in spec.grid.values())
        * (len(next(iter(spec.cases.values()))) if spec.cases else 1)
    )
    if count > MAX_RUNS:
        field = "sweep.samples" if spec.samples > 1 else ("grid" if spec.grid else "cases")
        raise StudyError(
            f"makes {count:,} runs, more than the {MAX_RUNS:,} one spec may ask for "
            f"(about {count * 0.65 / 3600:,.0f} worker-hours at the "
            "measured 0.65 s per 60 s run): split the study into several sweeps",
            source=source,
            field=field,
            value=spec.samples if field == "sweep.samples" else count,
        )


def _fixed(source: str, table: dict, duration) -> dict:
    """The values every run takes: the [fixed] table's, and the [sweep] duration."""
    fixed = {key: _values(source, f"fixed.{_quoted(key)}", [value])[0] for key, value in table.items()}
    return fixed if duration is None else {**fixed, _DURATION: duration}


def _cases(source: str, table: dict) -> dict:
    cases = {key: _values(source, f"cases.{_quoted(key)}", values) for key, values in table.items()}
    lengths = {key: len(values) for key, values in cases.items()}
    if len(set(lengths.values())) > 1:
        raise StudyError(
            "must all have as many values (case i takes the i-th of each)", source=source, field="cases", value=lengths
        )
    return cases


def _values(source: str, field: str, values) -> list:
    """A non-empty list of swept values, all of one kind (they make one column of the table)."""
    if not isinstance(values, list) or not values:
        raise StudyError("must be a non-empty list of values", source=source, field=field, value=values)
    kinds = {_kind(value) for value in values}
    if None in kinds or len(kinds) > 1:
        raise StudyError(
            "must all be of one kind: finite numbers (integers within 64 bits), strings, booleans, "
            "or lists of numbers (or of strings)",
            source=source,
            field=field,
            value=values,
        )
    return values


def _kind(value) -> str | None:
    """The column kind of a value, or None for one a table cannot hold."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "number" if -_INT64 <= value < _INT64 else None
    if isinstance(value, float):
        return "number" if math.isfinite(value) else None
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        kinds = {_kind(entry) for entry in value}
        return f"list of {kinds.pop()}" if len(kinds) == 1 and kinds <= {"number", "string"} else None
    return None


def _distribution(source: str, field: str, entry) -> Distribution:
    """A [random] entry: ``{ uniform = [low, high] }``, ``loguniform``, ``normal`` or ``{ choice = [...] }``."""
    if not isinstance(entry, dict) or len(entry) != 1:
        raise StudyError(
            f"must be a table with one distribution: {{ name = [...] }}, name one of {', '.join(DISTRIBUTIONS)}",
            source=source,
            field=field,
            value=entry,
        )
    ((name, arguments),) = entry.items()
    field = f"{field}.{name}"
    if name not in DISTRIBUTIONS:
        raise StudyError(
            f"is not a distribution (one of {', '.join(DISTRIBUTIONS)}){suggestion(name, DISTRIBUTIONS)}",
            source=source,
            field=field,
            value=arguments,
        )
    if name == "choice":
        return Choice(tuple(_values(source, field, arguments)))
    first, second = _pair(source, field, arguments)
    # an entry of a vector may be held (std 0, or low = high), as long as something varies
    if name == "normal":
        if np.any(second < 0) or not np.any(second > 0):
            raise StudyError(
                "must be [mean, std] with std >= 0, not all 0", source=source, field=field, value=arguments
            )
        return Normal(first, second)
    if np.any(first > second) or not np.any(first < second) or (name == "loguniform" and np.any(first <= 0)):
        bound = "0 < low <= high" if name == "loguniform" else "low <= high"
        raise StudyError(
            f"must be [low, high] with {bound}, not all equal", source=source, field=field, value=arguments
        )
    with np.errstate(over="ignore", invalid="ignore"):
        spread = np.log(second / first) if name == "loguniform" else second - first
    if not np.all(np.isfinite(spread)):
        raise StudyError("has a range (high - low) too large for a double", source=source, field=field, value=arguments)
    return DISTRIBUTIONS[name](first, second)


def _pair(source: str, field: str, arguments) -> tuple[np.ndarray, np.ndarray]:
    """Two numbers, or two equal-length lists of numbers."""
    kinds = {_kind(value) for value in arguments} if isinstance(arguments, list) and len(arguments) == 2 else set()
    if kinds in ({"number"}, {"list of number"}):
        first, second = (np.asarray(value, dtype=float) for value in arguments)
        if first.shape == second.shape:
            return first, second
    raise StudyError(
        "must be two numbers, or two lists of numbers of one length", source=source, field=field, value=arguments
    )
