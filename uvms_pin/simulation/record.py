"""Recording a run at its samples: :class:`Recorder`.

After the integration, each sample is evaluated once more (in the loop's
working memory): the poses, the force that reached the plant, what the
actuators did, the controller's :meth:`~uvms_pin.controller.Controller.record`
values and the current at the vehicle. Nothing here runs inside the
right-hand side.
"""

from __future__ import annotations

from numbers import Real

import numpy as np

from ..errors import StateError
from ..result import CURRENT_MONITORS

__all__ = ["Recorder", "checked_record", "monitor_series"]


class Recorder:
    """The series of a run, from its samples.

    Args:
        loop: the :class:`~uvms_pin.simulation.ClosedLoop` that was integrated.
    """

    def __init__(self, loop):
        self.loop = loop

    def series(self, t, q, states) -> dict:
        """The series (time along axis 0) at the samples ``t`` (N,), ``q`` (N, nq) and ``states``
        (N, len(y) - nv): ``y`` without ``delta``.

        Returns:
            ``{"eta", "p_e", "zeta", "tau", "V", "monitors", "actuators"}``.

        Raises:
            StateError: a ``record()`` value that is not a number (at any sample), naming the key.
        """
        loop = self.loop
        robot, controller, current = loop.robot, loop.controller, loop.current
        nv = robot.nv
        eta, p_e, tau, records, actuated = [], [], [], [], []
        for tk, qk, yk in zip(t, q, states):
            terms = robot.evaluation(qk, yk[:nv].copy(), float(tk), current, loop.data, "simulate")
            y = np.concatenate((robot.zero_v, yk))
            eta.append(terms.eta)
            p_e.append(terms.p_e)
            if loop.actuation is None:
                tau.append(loop.applied(terms, y))
            else:
                actuated.append(loop.actuate(terms, y))
                tau.append(actuated[-1].applied)
            values = controller.record(terms, loop.state(y), tau[-1])
            if current is not None:
                values.update(zip(CURRENT_MONITORS, current.velocity(float(tk), terms.eta[:3])))
            records.append(values)
        V, monitors = monitor_series(records, len(t))
        actuators = states[:, loop.rotors.start - nv : loop.rotors.stop - nv]
        return {
            "eta": np.array(eta),
            "p_e": np.array(p_e),
            "zeta": states[:, :nv],
            "tau": np.array(tau),
            "V": V,
            "monitors": monitors,
            "actuators": _actuator_series(loop.actuation, actuated, actuators),
        }


def monitor_series(records: list, samples: int) -> tuple[np.ndarray, dict]:
    """``V`` (NaN where the controller records none) and the other monitors, as series (N,), of the
    ``record()`` values of ``samples`` samples, each checked (:func:`checked_record`)."""
    monitors = _monitors(records)
    return monitors.pop("V", np.full(samples, np.nan)), monitors


def checked_record(values) -> dict:
    """``record()``'s values at the start: a dict of names to numbers (each becomes a series)."""
    field = "controller.record()"
    if not isinstance(values, dict):
        raise StateError(
            "must return a dict of name -> number", source="simulate", field=field, value=type(values).__name__
        )
    for name, value in values.items():
        if not _is_number(value):
            raise StateError(
                "must be a number (each value becomes a series of the result)",
                source="simulate",
                field=f"{field}[{name!r}]",
                value=value,
            )
    return values


def _is_number(value) -> bool:
    return isinstance(value, (Real, np.number)) or (
        isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "biuf"
    )


def _monitors(records: list) -> dict:
    """The records as series (N,), each entry of each sample checked to be a number (:func:`checked_record`)."""
    if not records:
        return {}
    names = records[0]
    try:
        return {name: np.array([r[name] for r in records], dtype=float) for name in names}
    except (TypeError, ValueError, KeyError):
        for record in records:  # find the sample and the key at fault
            checked_record(record)
            if record.keys() != names.keys():
                raise StateError(
                    f"must give the same keys at every sample ({', '.join(names)})",
                    source="simulate",
                    field="controller.record()",
                    value=sorted(record),
                ) from None
        raise


def _actuator_series(actuation, actuated, states) -> dict:
    """The thrusters' and fins' series of a run with an actuation (:attr:`SimulationResult.actuators`)."""
    if actuation is None:
        return {}
    requested, applied = np.array([a.requested for a in actuated]), np.array([a.applied for a in actuated])
    series = {
        "tau requested": requested,
        "unrealised": requested - applied,
        "commands": np.array([a.commands for a in actuated]),
        "thrusts": np.array([a.thrusts for a in actuated]),
        "rotors": states[:, : actuation.rotor_size],
        "saturated": np.array([a.saturated for a in actuated], dtype=float),
    }
    if actuation.fins:
        series["fin commands"] = np.array([a.fin_commands for a in actuated])
        series["fin angles"] = np.array([a.fin_angles for a in actuated])
        series["fin forces"] = np.array([a.fin_forces for a in actuated])
    return series
