"""Surface waves as currents: linear (Airy) waves and irregular seas, in the NED earth frame.

A wave is a :class:`~uvms_pin.currents.Current`: every hydrodynamic body
sees the orbital velocity at its own centre, with its time rate and its
gradient (the Froude-Krylov force and the added mass's share follow, see
``docs/currents.md``). ``uvms_pin.currents`` re-exports the classes.

Conventions (:mod:`uvms_pin.conventions`): ``x`` north, ``y`` east, ``z``
down, so the depth ``z`` is positive below the mean surface; the elevation
``eta`` is up. A component of amplitude ``a``, angular frequency ``omega``
and wavenumber ``k`` travels toward the heading ``beta`` (rad from north,
clockwise, as ``psi``), ``d = (cos beta, sin beta)``, with the phase
``theta = k d . (x, y) - omega t + phi``. In water of depth ``h`` (``inf``
for deep water), with::

    A(z) = cosh k(h - z) / sinh kh,   B(z) = sinh k(h - z) / sinh kh    (both e^(-kz) in deep water)

the linear (Airy) kinematics are (Faltinsen, *Sea Loads on Ships and
Offshore Structures*, 1990, table 2.1; Dean and Dalrymple, *Water Wave
Mechanics for Engineers and Scientists*, 1991, ch. 3), in NED:

* elevation (up): ``eta = a cos theta``;
* velocity: ``v = a omega [A cos theta d, -B sin theta]``;
* time rate at a fixed point: ``dv/dt = a omega^2 [A sin theta d, B cos theta]``;
* gradient ``G[i, j] = d v_i / d x_j``:
  ``-a omega k [[A sin theta d d^T, B cos theta d], [B cos theta d^T, -A sin theta]]``,

with ``omega^2 = g k tanh kh`` (``k = omega^2 / g`` in deep water). The
gradient is symmetric with zero trace: the field is irrotational and
divergence-free. ``A`` and ``B`` are evaluated as
``(e^(-kz) +- e^(-k(2h - z))) / (1 - e^(-2kh))``, which holds in deep and
finite water alike and never overflows.

**Where the physics stops.** The kinematics are linear: they hold below
the mean surface for waves of small steepness. Between the mean surface and
a crest the same formulas are used as they are; Wheeler stretching is left
out on purpose (``docs/currents.md`` says why). A body whose centre rises
above the instantaneous surface (or, in finite depth, goes below the sea
bed) is told once, with the time: partial submergence is not modelled, and
such a body keeps all its buoyancy. ``g`` is
:data:`uvms_pin.conventions.STANDARD_GRAVITY`, the one the models are built
with.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import scipy
from scipy.integrate import quad
from scipy.optimize import brentq

from .conventions import STANDARD_GRAVITY
from .currents import Current
from .errors import ParameterError
from .validation import choice, integer, number, suggestion, warn

__all__ = ["WAVE_KEYS", "AiryWave", "IrregularSea", "LinearWaves", "dispersion", "from_table", "waves_in"]

#: The frequency band an irregular sea is discretised on, in units of the peak frequency:
#: below 0.5 the spectra hold 2e-9 of their variance, above 3 about 1 % (JONSWAP) to 1.5 % (Pierson-Moskowitz).
BAND = (0.5, 3.0)
#: The most components an irregular sea may have (each evaluation costs bodies x components cosines).
MAX_COMPONENTS = 10_000
#: Breaking limits (warned, not refused): a regular wave steeper than H / L = 1/7 (Michell), and a sea state
#: steeper than 2 pi Hs / (g Tp^2) = 1/15 at Tp <= 8 s to 1/25 at Tp >= 15 s, linear in Tp between
#: (DNV-RP-C205, 2010, sec. 3.5.5).
_BREAKING_STEEPNESS = 1.0 / 7.0
_SEA_STEEPNESS = ((8.0, 1.0 / 15.0), (15.0, 1.0 / 25.0))
_SPECTRA = ("jonswap", "pierson_moskowitz")
_SCIPY = str(Path(scipy.__file__).resolve().parent)


def dispersion(omega: float, water_depth: float = math.inf, g: float = STANDARD_GRAVITY) -> float:
    """The wavenumber ``k`` (rad/m) of the linear dispersion relation ``omega^2 = g k tanh(k h)``.

    Deep water (``h = inf``) gives ``k = omega^2 / g``. Otherwise the root is
    bracketed by ``[k0, k0 + omega / sqrt(g h)]`` with ``k0 = omega^2 / g``
    (``tanh x >= x / (1 + x)`` puts the root below the upper end) and found by
    Brent's method (scipy) to a relative 4 ulp.

    Args:
        omega: angular frequency (rad/s), > 0.
        water_depth: ``h`` (m), > 0, or ``inf``.
    """
    omega = number(omega, field="omega", source="dispersion", error=ParameterError, positive=True)
    water_depth = _water_depth(water_depth, "dispersion")
    g = number(g, field="g", source="dispersion", error=ParameterError, positive=True)
    k0 = omega**2 / g
    if math.isinf(water_depth) or math.tanh(k0 * water_depth) == 1.0:
        return k0  # tanh(kh) = 1 in floating point for every k >= k0
    upper = k0 + omega / math.sqrt(g * water_depth)
    return brentq(lambda k: k * math.tanh(k * water_depth) - k0, k0, upper, xtol=1e-300, rtol=4 * np.finfo(float).eps)


class LinearWaves(Current):
    """A sum of linear (Airy) components (module docstring): the base of :class:`AiryWave` and :class:`IrregularSea`.

    Attributes:
        amplitudes: (n,) ``a`` (m).
        frequencies: (n,) ``omega`` (rad/s).
        wavenumbers: (n,) ``k`` (rad/m), from :func:`dispersion`.
        headings: (n,) ``beta`` (rad): the heading each component travels toward.
        phases: (n,) ``phi`` (rad).
        water_depth: ``h`` (m), ``inf`` for deep water.
    """

    def _components(self, amplitudes, frequencies, headings, phases, water_depth):
        """Keep the components (n,) and the weights every evaluation multiplies by (the closed forms' factors)."""
        self.amplitudes, self.frequencies, self.headings, self.phases = (
            np.asarray(values, dtype=float) for values in (amplitudes, frequencies, headings, phases)
        )
        self.water_depth = water_depth
        self.wavenumbers = k = np.array([dispersion(omega, water_depth) for omega in self.frequencies])
        d = np.column_stack([np.cos(self.headings), np.sin(self.headings)])  # (n, 2)
        self._kd = k[:, None] * d  # (n, 2): theta = x . kd - omega t + phi
        speed = self.amplitudes * self.frequencies  # a omega (m/s)
        sw, sk = speed * self.frequencies, speed * k
        dd = (d[:, :, None] * d[:, None, :]).reshape(-1, 4)  # d d^T, row-major
        # (A cos) @ -> horizontal velocity; (A sin) @ -> horizontal rate, horizontal gradient, G_zz;
        # (B cos) @ -> vertical rate, G_xz and G_yz; (B sin) @ -> vertical velocity
        self._weights = (
            speed[:, None] * d,
            np.column_stack([sw[:, None] * d, -sk[:, None] * dd, sk]),
            np.column_stack([sw, -sk[:, None] * d]),
            -speed,
        )
        if not math.isinf(water_depth):
            scale = 1.0 / -np.expm1(-2.0 * k * water_depth)  # 1 / (1 - e^(-2kh))
            self._far = (k, 2.0 * water_depth, scale)
        self._last = (None, None)
        self._warned = set()

    def elevation(self, t, x, y):
        """The surface's elevation ``eta`` (m, up) at time ``t`` (s) and north, east ``x``, ``y`` (m).

        The arguments broadcast: a grid of points, a series of times, or both.
        """
        t, x, y = (np.asarray(value, dtype=float)[..., None] for value in (t, x, y))
        theta = x * self._kd[:, 0] + y * self._kd[:, 1] - self.frequencies * t + self.phases
        return np.cos(theta) @ self.amplitudes

    def _trig(self, t, centres):
        """``cos theta`` and ``sin theta`` (m, n) at the centres (m, 3), kept for the next call at the same time
        and centres (an evaluation's surface check and its flow ask in turn)."""
        key = (t, centres.tobytes())
        last_key, last = self._last
        if key == last_key:
            return last
        theta = centres[:, :2] @ self._kd.T + (self.phases - self.frequencies * t)
        trig = (np.cos(theta), np.sin(theta))
        self._last = (key, trig)  # one assignment: safe for threads that share the waves
        return trig

    def _profiles(self, z):
        """``A(z)`` and ``B(z)`` (m, n) at the depths ``z`` (m, 1) (equal, ``e^(-kz)``, in deep water)."""
        near = np.exp(-self.wavenumbers * z)
        if math.isinf(self.water_depth):
            return near, near
        k, twice, scale = self._far
        far = np.exp(-k * (twice - z))
        return (near + far) * scale, (near - far) * scale

    def _body_rows(self, t, centres, m):
        centres = np.asarray(centres, dtype=float).reshape(m, 3)
        cos, sin = self._trig(t, centres)
        A, B = self._profiles(centres[:, 2:])
        horizontal_cos, horizontal_sin, vertical_cos, vertical_sin = self._weights
        along_sin = (A * sin) @ horizontal_sin  # (m, 7)
        along_cos = (B * cos) @ vertical_cos  # (m, 3)
        velocity = np.column_stack([(A * cos) @ horizontal_cos, (B * sin) @ vertical_sin])
        rate = np.column_stack([along_sin[:, :2], along_cos[:, 0]])
        gradient = np.empty((m, 3, 3))
        gradient[:, :2, :2] = along_sin[:, 2:6].reshape(m, 2, 2)
        gradient[:, :2, 2] = gradient[:, 2, :2] = along_cos[:, 1:]
        gradient[:, 2, 2] = along_sin[:, 6]
        return velocity, rate, gradient

    def _at(self, t, position, which: int):
        """One of velocity (0), time rate (1) and gradient (2) at one earth position (3,)."""
        return self._body_rows(t, np.reshape(position, (1, 3)), 1)[which][0]

    def velocity(self, t, position):
        return self._at(t, position, 0)

    def time_rate(self, t, position):
        return self._at(t, position, 1)

    def gradient(self, t, position):
        return self._at(t, position, 2)

    def _observe(self, terms):
        """Warn once (each kind) when a body's centre is above the instantaneous surface or below the sea bed."""
        if len(self._warned) == 2:
            return
        centres = np.asarray(terms.body_positions, dtype=float).reshape(-1, 3)
        if not len(centres):
            return
        eta = self._trig(terms.t, centres)[0] @ self.amplitudes
        checks = {
            "surface": (centres[:, 2] < -eta, "above the instantaneous surface (elevation {eta:.3g} m)"),
            "bed": (centres[:, 2] > self.water_depth, f"below the sea bed ({self.water_depth:g} m)"),
        }
        for kind, (outside, where) in checks.items():
            if kind in self._warned or not outside.any():
                continue
            self._warned.add(kind)
            i = int(np.argmax(outside))
            body = terms.robot.hydrodynamics.bodies[i].link
            warn(
                f"{self!r}: the centre of body '{body}' is at depth z = {centres[i, 2]:.3g} m, "
                f"{where.format(eta=eta[i])}, at t = {terms.t:.6g} s: the linear wave kinematics hold below the "
                "surface, and partial submergence is not modelled (the body keeps all its buoyancy); told once",
                skip=(_SCIPY,),  # an evaluation inside a run is called back by solve_ivp
            )

    def _depth_description(self):
        return None if math.isinf(self.water_depth) else self.water_depth


class AiryWave(LinearWaves):
    """One linear (Airy) wave: ``eta = H/2 cos(k d . x - omega t + phase)``, ``omega = 2 pi / period``.

    Args:
        height: ``H`` (m), crest to trough, > 0.
        period: ``T`` (s), > 0.
        direction: the heading the wave travels toward (rad from north, clockwise, as ``psi``).
        water_depth: ``h`` (m), > 0, or ``math.inf`` for deep water.
        phase: ``phi`` (rad).

    Raises:
        ParameterError: a value that is not a number, or out of range (named).

    Warns:
        UserWarning: a wave steeper than ``H / L = 1/7``, which breaks.
    """

    def __init__(self, height, period, *, direction=0.0, water_depth=math.inf, phase=0.0):
        where = "AiryWave"
        self.height = number(height, field="height", source=where, error=ParameterError, positive=True)
        self.period = number(period, field="period", source=where, error=ParameterError, positive=True)
        self.direction = number(direction, field="direction", source=where, error=ParameterError)
        self.phase = number(phase, field="phase", source=where, error=ParameterError)
        depth = _water_depth(water_depth, where)
        self._components([self.height / 2], [2 * math.pi / self.period], [self.direction], [self.phase], depth)
        self.wavenumber = float(self.wavenumbers[0])
        self.wavelength = 2 * math.pi / self.wavenumber
        if self.height / self.wavelength > _BREAKING_STEEPNESS:
            warn(
                f"AiryWave: height = {self.height:g} m over a wavelength of {self.wavelength:.3g} m is steeper than "
                f"1/7: such a wave breaks, and linear kinematics do not describe it"
            )

    def describe(self):
        return {
            "type": "airy_wave",
            "height": self.height,
            "period": self.period,
            "direction": self.direction,
            "water_depth": self._depth_description(),
            "phase": self.phase,
        }

    def __repr__(self):
        depth = "deep water" if math.isinf(self.water_depth) else f"{self.water_depth:g} m deep"
        return f"AiryWave(H {self.height:g} m, T {self.period:g} s, toward {self.direction:g} rad, {depth})"


class IrregularSea(LinearWaves):
    """An irregular sea: ``components`` Airy waves drawn from a JONSWAP or Pierson-Moskowitz spectrum, seeded.

    **The spectrum** (DNV-RP-C205, 2010, sec. 3.5.5), with ``omega_p = 2 pi / tp``::

        S(omega) = A_gamma 5/16 hs^2 omega_p^4 omega^-5 exp(-5/4 (omega_p / omega)^4) gamma^r,
        r = exp(-(omega - omega_p)^2 / (2 sigma^2 omega_p^2)),  sigma = 0.07 (omega <= omega_p), 0.09 above,

    in m^2 s/rad; Pierson-Moskowitz is ``gamma = 1``. ``A_gamma`` is computed
    (by quadrature) so that ``S`` integrates to ``hs^2 / 16`` (DNV's
    ``1 - 0.287 ln gamma`` approximates it).

    **The discretisation.** The band ``BAND = [0.5, 3] omega_p`` is cut into
    ``components`` bins of equal width ``dw``, and each component's frequency
    is drawn uniformly within its bin. Equally spaced frequencies would make
    the record repeat every ``2 pi / dw`` (10 min for 200 components at
    ``tp = 8 s``); frequencies drawn at random have no common period, so the
    record does not repeat, within a run or at all. The amplitudes are
    ``a_n = sqrt(2 S(omega_n) dw)``, scaled together so that the sea's
    variance ``sum a_n^2 / 2`` is ``hs^2 / 16`` exactly (the 1-1.5 % of the
    variance outside the band, and the jitter of the Riemann sum, are put
    back). The phases are uniform on ``[0, 2 pi)``.

    **Spreading.** With ``spreading = s`` each component travels toward its
    own heading ``direction + theta``, ``theta`` drawn from the cos-2s
    distribution ``D(theta) ~ cos^(2s)(theta / 2)`` on ``(-pi, pi]`` (as
    ``cos^2(theta / 2) ~ Beta(s + 1/2, 1/2)``, with a random sign): one
    heading per frequency (single summation), so the sea stays ergodic and
    its variance is the same. Without it every component travels toward
    ``direction`` (long-crested).

    The draws, all from ``numpy.random.default_rng(seed)`` in a fixed order
    (frequencies, phases, then headings), make the same sea bit for bit for
    the same arguments.

    Args:
        hs: significant wave height (m), ``4 sqrt(m0)``, > 0.
        tp: peak period (s), > 0.
        spectrum: ``"jonswap"`` or ``"pierson_moskowitz"``.
        gamma: JONSWAP's peak enhancement, >= 1 (None for 3.3); not given for Pierson-Moskowitz.
        components: the number of components, 1 to ``MAX_COMPONENTS``.
        spreading: the cos-2s exponent ``s`` (> 0), or None for a long-crested sea.
        seed: the random seed (an integer >= 0).
        direction: the mean heading the sea travels toward (rad from north, clockwise).
        water_depth: ``h`` (m), > 0, or ``math.inf`` for deep water.

    Raises:
        ParameterError: a value that is not of its kind, or out of range (named).

    Warns:
        UserWarning: a sea steeper than DNV-RP-C205's limit, ``2 pi hs / (g tp^2)`` from 1/15 (``tp <= 8 s``)
            to 1/25 (``tp >= 15 s``).
    """

    def __init__(
        self,
        hs,
        tp,
        *,
        spectrum="jonswap",
        gamma=None,
        components=200,
        spreading=None,
        seed=0,
        direction=0.0,
        water_depth=math.inf,
    ):
        where = "IrregularSea"
        self.hs = number(hs, field="hs", source=where, error=ParameterError, positive=True)
        self.tp = number(tp, field="tp", source=where, error=ParameterError, positive=True)
        self.spectrum_name = choice(spectrum, _SPECTRA, field="spectrum", source=where, error=ParameterError)
        self.gamma = _gamma(gamma, self.spectrum_name, where)
        self.components = integer(components, field="components", source=where, error=ParameterError, minimum=1)
        if self.components > MAX_COMPONENTS:
            raise ParameterError(
                f"must be at most {MAX_COMPONENTS}", source=where, field="components", value=components
            )
        self.spreading = (
            None
            if spreading is None
            else number(spreading, field="spreading", source=where, error=ParameterError, positive=True)
        )
        self.seed = integer(seed, field="seed", source=where, error=ParameterError, minimum=0)
        self.direction = number(direction, field="direction", source=where, error=ParameterError)
        depth = _water_depth(water_depth, where)
        steepness = 2 * math.pi * self.hs / (STANDARD_GRAVITY * self.tp**2)
        (short, steep), (long, gentle) = _SEA_STEEPNESS
        limit = float(np.interp(self.tp, [short, long], [steep, gentle]))
        if steepness > limit:
            warn(
                f"IrregularSea: hs = {self.hs:g} m at tp = {self.tp:g} s has a steepness 2 pi hs / (g tp^2) = "
                f"{steepness:.3g}, above DNV-RP-C205's {limit:.3g} (1/{1 / limit:.3g}): such a sea breaks"
            )
        self.peak_frequency = 2 * math.pi / self.tp
        self._scale = 1.0
        self._scale = self.hs**2 / 16 / self._variance()
        self._components(*self._draw(), depth)

    def spectrum(self, omega):
        """``S(omega)`` (m^2 s/rad) at angular frequencies ``omega`` (rad/s, > 0; arrays broadcast)."""
        omega = np.asarray(omega, dtype=float)
        wp = self.peak_frequency
        sigma = np.where(omega <= wp, 0.07, 0.09)
        peak = self.gamma ** np.exp(-((omega - wp) ** 2) / (2 * sigma**2 * wp**2))
        return self._scale * 5 / 16 * self.hs**2 * wp**4 * omega**-5.0 * np.exp(-1.25 * (wp / omega) ** 4) * peak

    def _variance(self) -> float:
        """``integral S d omega`` (m^2), by quadrature: up to the peak's neighbourhood, across it, and the tail."""
        edges = (0.0, 0.8 * self.peak_frequency, 1.25 * self.peak_frequency, math.inf)
        parts = (
            quad(self.spectrum, a, b, epsabs=0.0, epsrel=1e-12, limit=200)[0] for a, b in itertools.pairwise(edges)
        )
        return sum(parts)

    def _draw(self):
        """The amplitudes, frequencies, headings and phases (n,) of the components (class docstring)."""
        rng = np.random.default_rng(self.seed)
        n = self.components
        low, high = (edge * self.peak_frequency for edge in BAND)
        width = (high - low) / n
        frequencies = low + width * (np.arange(n) + rng.random(n))
        phases = 2 * math.pi * rng.random(n)
        weights = self.spectrum(frequencies) * width
        amplitudes = np.sqrt(2 * self.hs**2 / 16 * weights / weights.sum())
        headings = np.full(n, self.direction)
        if self.spreading is not None:
            spread = 2 * np.arccos(np.sqrt(rng.beta(self.spreading + 0.5, 0.5, n)))
            headings += np.where(rng.random(n) < 0.5, -spread, spread)
        return amplitudes, frequencies, headings, phases

    def describe(self):
        return {
            "type": "irregular_sea",
            "hs": self.hs,
            "tp": self.tp,
            "spectrum": self.spectrum_name,
            "gamma": self.gamma if self.spectrum_name == "jonswap" else None,
            "components": self.components,
            "spreading": self.spreading,
            "seed": self.seed,
            "direction": self.direction,
            "water_depth": self._depth_description(),
        }

    def __repr__(self):
        depth = "deep water" if math.isinf(self.water_depth) else f"{self.water_depth:g} m deep"
        return (
            f"IrregularSea({self.spectrum_name}, Hs {self.hs:g} m, Tp {self.tp:g} s, {self.components} components, "
            f"seed {self.seed}, {depth})"
        )


def _water_depth(value, where: str) -> float:
    """A water depth (m): > 0, ``inf`` for deep water."""
    return number(value, field="water_depth", source=where, error=ParameterError, finite=False, positive=True)


def _gamma(value, spectrum: str, where: str) -> float:
    if spectrum == "pierson_moskowitz":
        if value is not None:
            raise ParameterError(
                "is JONSWAP's peak enhancement: Pierson-Moskowitz has none (it is gamma = 1)",
                source=where,
                field="gamma",
                value=value,
            )
        return 1.0
    gamma = 3.3 if value is None else number(value, field="gamma", source=where, error=ParameterError)
    if gamma < 1:
        raise ParameterError("must be >= 1 (1 is Pierson-Moskowitz)", source=where, field="gamma", value=value)
    return gamma


#: The keys of a ``[waves]`` table, by its ``type``, and the class each builds.
_TABLE_KEYS = {
    "irregular": (
        IrregularSea,
        {"hs", "tp", "spectrum", "gamma", "components", "spreading", "seed", "direction", "water_depth"},
    ),
    "airy": (AiryWave, {"height", "period", "direction", "water_depth", "phase"}),
}
_REQUIRED = {"irregular": ("hs", "tp"), "airy": ("height", "period")}
#: Every key a ``[waves]`` table may hold (scenario overrides check them).
WAVE_KEYS = {"type"}.union(*(keys for _, keys in _TABLE_KEYS.values()))


def from_table(table: dict, source: str = "waves") -> LinearWaves:
    """The waves of a scenario's ``[waves]`` table (``docs/currents.md`` lists the keys).

    ``type = "irregular"`` (the default) is an :class:`IrregularSea` (``hs``
    and ``tp`` required), ``type = "airy"`` an :class:`AiryWave` (``height``
    and ``period`` required); the other keys are their keyword arguments.

    Raises:
        ParameterError: an unknown type or key, a missing one, or a bad value, named ``waves.<key>``.
    """
    if not isinstance(table, dict):
        raise ParameterError("must be a table", source=source, field="waves", value=table)
    table = dict(table)
    kind = choice(
        table.pop("type", "irregular"), tuple(_TABLE_KEYS), field="waves.type", source=source, error=ParameterError
    )
    cls, keys = _TABLE_KEYS[kind]
    for key in table:
        if key not in keys:
            raise ParameterError(
                f"is not a key of {kind} waves (keys: {', '.join(sorted(keys))}){suggestion(key, sorted(keys))}",
                source=source,
                field=f"waves.{key}",
                value=table[key],
            )
    for key in _REQUIRED[kind]:
        if key not in table:
            raise ParameterError(f"is required for {kind} waves", source=source, field=f"waves.{key}", value=None)
    try:
        return cls(**table)
    except ParameterError as exc:
        raise ParameterError(exc.reason, source=source, field=f"waves.{exc.field}", value=exc.value) from None


#: A description's ``type`` -> the waves it rebuilds.
_DESCRIBED = {"airy_wave": AiryWave, "irregular_sea": IrregularSea}


def waves_in(description) -> list[LinearWaves]:
    """The waves of a current's :meth:`~uvms_pin.currents.Current.describe` dict (a run's
    ``metadata["current"]``), rebuilt: none, one, or those among the parts of a sum.

    The draws of an irregular sea come from its seed, so the sea rebuilt is the
    one the run met, bit for bit. Views use it to draw the surface from a
    result alone.

    Raises:
        ParameterError: a wave's description that does not build (named as its constructor names it).
    """
    if not isinstance(description, dict):
        return []
    kind = description.get("type")
    if kind == "sum":
        return [wave for part in description.get("parts", []) for wave in waves_in(part)]
    if kind not in _DESCRIBED:
        return []
    fields = {key: value for key, value in description.items() if key != "type"}
    if fields.get("water_depth") is None:
        fields["water_depth"] = math.inf
    return [_DESCRIBED[kind](**fields)]
