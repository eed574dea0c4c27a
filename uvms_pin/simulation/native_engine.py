"""The native engine: a whole run of a :class:`~uvms_pin.simulation.native_loop.NativeLoop` (or a
:class:`~uvms_pin.simulation.native_loop.CallbackLoop`) in one C++ call.

:func:`run` integrates, locates the events, re-bases, samples and records
in C++ (``cpp/run.hpp``), as :func:`~uvms_pin.simulation.integrate.integrate`
and :class:`~uvms_pin.simulation.record.Recorder` do over scipy, and gives
back what they give: an :class:`~uvms_pin.simulation.integrate.Integral`
and the series, under the same names. The integrator is DOP853
(``cpp/dop853.hpp``): Dormand and Prince's 8(5,3) pair with scipy's
step-size control, so that it takes the steps ``solve_ivp(method="DOP853")``
takes; its tableau is Hairer's published coefficients, read from scipy
(:func:`tableau`). Other methods run on scipy over the native right-hand
side (:class:`~uvms_pin.simulation.native_loop.ScipyLoop`).

Every :data:`CHECK_EVERY` accepted steps the C++ loop calls back, with the
GIL, to run Python's signal handlers (Ctrl-C stops the run at the end of
that step, as on the Python path) and to show progress.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from .. import _native
from ..errors import SimulationError
from .integrate import ENTRY_MARGIN, REBASE_ANGLE, Integral
from .native_loop import allocation_failure

__all__ = ["CHECK_EVERY", "NATIVE_METHODS", "run", "tableau"]

#: Accepted steps between two checks for Ctrl-C (a step of the paper's runs takes about 30 us natively).
CHECK_EVERY = 200
#: The methods the native integrator implements.
NATIVE_METHODS = ("DOP853",)
_FINISHED, _INTERRUPTED, _DIVERGED, _GAVE_UP, _NOT_FINITE = range(5)


@cache
def tableau() -> _native.Tableau:
    """Hairer's DOP853 coefficients (Hairer, Norsett and Wanner, "Solving Ordinary Differential Equations I",
    sec. II.10), as scipy publishes them in ``scipy.integrate._ivp.dop853_coefficients``."""
    from scipy.integrate._ivp import dop853_coefficients as hairer

    arrays = (hairer.A, hairer.B, hairer.C, hairer.D, hairer.E3, hairer.E5)
    return _native.Tableau(*(np.ascontiguousarray(array, dtype=float) for array in arrays))


def run(loop, start, state0, samples, duration: float, options, entry: dict, check) -> tuple[Integral, dict]:
    """Integrate and record ``loop`` (a :class:`~uvms_pin.simulation.native_loop.NativeLoop` or
    :class:`~uvms_pin.simulation.native_loop.CallbackLoop`) from ``start``
    (the evaluation at ``t = 0``) and the controller's ``state0`` to ``duration``.

    Args:
        samples: the sample times (s).
        options: the run's :class:`~uvms_pin.options.SimOptions`.
        entry: ``"<point>:<region>"`` -> entry time known at the start (0, or NaN); completed here.
        check: ``check(t, n_rhs) -> bool``, called every :data:`CHECK_EVERY` steps: True stops the run (Ctrl-C).

    Returns:
        The :class:`Integral` and the series of :meth:`Recorder.series <uvms_pin.simulation.record.Recorder.series>`.

    Raises:
        SimulationError: divergence, a non-finite state, or an integrator that gave up (with the time and the state).
    """
    nv = loop.robot.nv
    names = list(entry)
    try:
        out = _call(loop, start, state0, samples, duration, options, names, entry, check)
    except _native.AllocationFailed as exc:
        raise SimulationError(f"failed: {allocation_failure(exc)}", source="simulate", field="state") from None
    except _native.InputError as exc:  # a singular M, or a rate, a force or a sample's state that is not finite
        raise SimulationError(f"failed: {exc}", source="simulate", field="state", value=None) from None
    _raise_failure(out, options, nv)
    entry.update(zip(names, out["entry"]))
    stopped = out["t_end"] if out["status"] == _INTERRUPTED else None
    integral = Integral([out["t"]], list(out["q"]), [out["states"]], entry, out["rest_time"], stopped)
    V, monitors = loop.monitor_series(out, start, state0)
    series = {
        "eta": out["eta"],
        "p_e": out["p_e"],
        "zeta": out["states"][:, :nv],
        "tau": out["tau"],
        "V": V,
        "monitors": monitors,
        "actuators": _actuators(loop, out),
    }
    return integral, series


def _actuators(loop, out: dict) -> dict:
    """The thrusters' and fins' series of the run (record.py's ``_actuator_series``), from the C++ record's
    columns: the force requested (nv), the commands and the thrusts delivered (m each), saturated (1), then
    with k fins their commands, angles (k each) and forces (3 k)."""
    if loop.actuation is None:
        return {}
    native = loop.actuation.native
    nv, m, k = loop.robot.nv, native.n_thrusters, native.n_fins
    columns = out["actuators"]
    states = out["states"][:, out["states"].shape[1] - native.state_size :]
    requested = columns[:, :nv].copy()
    series = {
        "tau requested": requested,
        "unrealised": requested - out["tau"],
        "commands": columns[:, nv : nv + m].copy(),
        "thrusts": columns[:, nv + m : nv + 2 * m].copy(),
        "rotors": states[:, : native.rotor_size].copy(),
        "saturated": columns[:, nv + 2 * m].copy(),
    }
    if k:
        fins = columns[:, nv + 2 * m + 1 :]
        series["fin commands"] = fins[:, :k].copy()
        series["fin angles"] = fins[:, k : 2 * k].copy()
        series["fin forces"] = fins[:, 2 * k :].reshape(-1, k, 3).copy()
    return series


def _call(loop, start, state0, samples, duration: float, options, names: list, entry: dict, check) -> dict:
    """``_native.run`` of :func:`run`'s arguments (``names``: the entry conditions', in order)."""
    return _native.run(
        loop._loop,
        tableau(),
        duration,
        options.rtol,
        options.atol,
        options.rest_speed,
        options.max_speed,
        REBASE_ANGLE,
        ENTRY_MARGIN,
        list(map(float, samples)),
        *loop.regions(names),
        [float(entry[name]) for name in names],
        CHECK_EVERY,
        np.r_[np.zeros(loop.robot.nv), start.zeta, state0, np.zeros(loop.size - 2 * loop.robot.nv - state0.size)],
        lambda t: bool(check(t, loop.n_rhs)),
    )


def _raise_failure(out: dict, options, nv: int) -> None:
    """The Python path's errors for a native run that diverged, left the finite states or gave up."""
    status, t, y = out["status"], out["t_end"], out["y_end"]
    if status == _DIVERGED:
        raise SimulationError(
            f"diverged at t = {t:.6g} s: |zeta| > {options.max_speed:g}",
            source="simulate",
            field="zeta",
            value=y[nv : 2 * nv],
        )
    if status == _NOT_FINITE:
        raise SimulationError(f"the state is not finite at t = {t:.6g} s", source="simulate", field="state", value=y)
    if status == _GAVE_UP:
        raise SimulationError(
            f"the integrator gave up at t = {t:.6g} s (its step fell below 10 ulps of t); a state that grows "
            "without bound, or a stiff run (try method='Radau')",
            source="simulate",
            field="state",
            value=y,
        )
