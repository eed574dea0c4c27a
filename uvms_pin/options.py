"""The options of a run: :class:`SimOptions`, one dataclass with one set of defaults.

:func:`uvms_pin.simulate`, a scenario's ``[simulation]`` table, a study's
``simulation.*`` keys and a result's metadata all read and write these
fields, under these names.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from .errors import StateError
from .validation import choice, number

__all__ = ["DEFAULT_ATOL", "DEFAULT_RTOL", "ENGINES", "IMPLICIT_METHODS", "METHODS", "SimOptions"]

#: Default relative and absolute tolerances of ``solve_ivp``: they keep the
#: positions of the paper's runs within about 1e-6 m of a reference computed
#: at 1e-12 (checked in tests/test_simulation.py).
DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-9
#: The ``solve_ivp`` methods, and those of them for stiff problems.
METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
IMPLICIT_METHODS = ("Radau", "BDF", "LSODA")
#: The engines that run a loop (:func:`uvms_pin.simulate`'s ``engine``, not an option of the run's physics):
#: ``"native"``, the C++ loop (docs/architecture.md, "The native core"), and ``"python"``, the reference.
ENGINES = ("native", "python")


@dataclass(frozen=True)
class SimOptions:
    """How a run is integrated and sampled.

    Attributes:
        method: the ``solve_ivp`` method (:data:`METHODS`); an explicit Runge-Kutta by default.
        rtol, atol: ``solve_ivp``'s relative and absolute tolerances.
        sample_rate: output samples per second (Hz).
        rest_speed: ``|zeta|`` below which the system counts as at rest.
        max_speed: ``|zeta|`` past which, on an accepted step, the run stops as diverged.
    """

    method: str = "DOP853"
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    sample_rate: float = 10.0
    rest_speed: float = 1e-3
    max_speed: float = 1e3

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The fields' names: the keys of a scenario's ``[simulation]`` table."""
        return tuple(field.name for field in fields(cls))

    @classmethod
    def read(cls, values: dict, *, source: str, error=StateError, prefix: str = "") -> SimOptions:
        """The options of ``values`` (name -> raw value; a name left out takes its default), each
        checked by its own name (``prefix + name``) with ``error``.

        Raises:
            error: a value that is not one of the field's (a method not in :data:`METHODS`; a
                number that is not > 0; an ``rtol`` of 1 or more, which accepts any step).
        """
        defaults = cls()

        def positive(name: str) -> float:
            value = values.get(name, getattr(defaults, name))
            return number(value, field=prefix + name, source=source, error=error, positive=True)

        rtol = positive("rtol")
        if rtol >= 1.0:
            raise error(
                "must be below 1: a relative tolerance of 1 or more accepts any step (try 1e-6 to 1e-9)",
                source=source,
                field=prefix + "rtol",
                value=values.get("rtol"),
            )
        method = choice(
            values.get("method", defaults.method), METHODS, field=prefix + "method", source=source, error=error
        )
        numbers = {name: positive(name) for name in ("atol", "sample_rate", "rest_speed", "max_speed")}
        return cls(method=method, rtol=rtol, **numbers)

    @property
    def implicit(self) -> bool:
        """True for a method for stiff problems (:data:`IMPLICIT_METHODS`)."""
        return self.method in IMPLICIT_METHODS

    def as_dict(self) -> dict:
        """The fields as a JSON-able dict (a result's metadata holds them)."""
        return asdict(self)
