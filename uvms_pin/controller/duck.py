"""Duck-typed controllers: an object with ``torque(terms)``, checked once and adapted to :class:`Controller`.

A controller need not subclass :class:`~uvms_pin.controller.Controller`: an
object with a ``torque(terms)`` method runs as it is (the README's ten-line
controller does). Its optional methods take the forms of the protocol
before it was written down (:mod:`uvms_pin.controller.base`):

* ``initial_state()`` and ``state_rate(terms, state)``; with a state,
  ``torque(terms, state)`` and ``record(terms, state)``;
* ``record(terms)``, optionally with a keyword ``tau``;
* ``entry_conditions()``;
* ``actuator_commands(terms)`` (or ``(terms, state)`` with a state).

:func:`as_controller` looks at the object once, at the boundary of a run,
refuses what cannot work with a :class:`~uvms_pin.errors.StateError`
naming the method, and returns a :class:`Controller` whose hooks call the
object's methods in their own forms. The run then calls the hooks and never
looks at the object again.
"""

from __future__ import annotations

import inspect

import numpy as np

from ..errors import StateError
from .base import Controller, ZeroTorque, state_vector

__all__ = ["as_controller"]


def as_controller(candidate, nv: int, source: str = "simulate") -> Controller:
    """``candidate`` as a :class:`Controller`: itself, a free-motion controller for None, or an adapted duck.

    Args:
        candidate: a :class:`Controller`, an object with ``torque(terms)``, or None (no force).
        nv: the plant's velocity size (the free-motion controller's zero force).
        source: where the controller was given (for the errors).

    Raises:
        StateError: an object without ``torque``, or whose optional methods cannot work together.
    """
    if candidate is None:
        return ZeroTorque(nv)
    if isinstance(candidate, Controller):
        return candidate
    if not callable(getattr(candidate, "torque", None)):
        raise StateError(
            "must have a torque(terms) method (uvms_pin.controller.Controller)",
            source=source,
            field="controller",
            value=type(candidate).__name__,
        )
    return _Adapted(candidate, source)


class _Adapted(Controller):
    """A duck-typed controller behind the hooks of :class:`Controller` (module docstring)."""

    def __init__(self, duck, source: str):
        self.duck, self.source = duck, source
        initial = getattr(duck, "initial_state", None)
        if initial is not None and not callable(initial):
            raise StateError(
                "must be a method returning the controller's state (k,)",
                source=source,
                field="controller.initial_state()",
                value=type(initial).__name__,
            )
        self._initial = initial
        self._size = 0 if initial is None else state_vector(initial(), source).size
        if self._size:
            self._check_stateful()
        self.drives_actuators = callable(getattr(duck, "actuator_commands", None))
        self._record = self._recorder(getattr(duck, "record", None))
        self._conditions = getattr(duck, "entry_conditions", dict)

    def _check_stateful(self) -> None:
        """A controller with a state needs ``state_rate(terms, state)`` and a ``torque(terms, state)`` that takes it."""
        duck = self.duck
        if not callable(getattr(duck, "state_rate", None)):
            raise StateError(
                "is missing: a controller with a state (initial_state()) must give its rate",
                source=self.source,
                field="controller.state_rate",
                value=None,
            )
        try:
            inspect.signature(duck.torque).bind(None, None)
        except TypeError:
            raise StateError(
                "must take the controller's state: torque(terms, state) (it has an initial_state())",
                source=self.source,
                field="controller.torque",
                value=str(inspect.signature(duck.torque)),
            ) from None
        except ValueError:  # a builtin without a signature: it is called as it is
            pass

    def _recorder(self, record):
        """``record`` in the protocol's form ``(terms, state, tau)``, from whichever of its forms the duck has."""
        if record is None:
            return None
        told, stateful = _takes_keyword(record, "tau"), self._size > 0
        if told:
            return (lambda t, s, tau: record(t, s, tau=tau)) if stateful else (lambda t, s, tau: record(t, tau=tau))
        return (lambda t, s, tau: record(t, s)) if stateful else (lambda t, s, tau: record(t))

    @property
    def state_size(self) -> int:
        return self._size

    def initial_state(self):
        return np.zeros(0) if self._initial is None else self._initial()

    def state_rate(self, terms, state):
        return self.duck.state_rate(terms, state)

    def torque(self, terms, state):
        return self.duck.torque(terms, state) if self._size else self.duck.torque(terms)

    def actuator_commands(self, terms, state):
        duck = self.duck
        return duck.actuator_commands(terms, state) if self._size else duck.actuator_commands(terms)

    def record(self, terms, state, tau):
        return {} if self._record is None else self._record(terms, state, tau)

    def entry_conditions(self):
        return self._conditions()


def _takes_keyword(function, name: str) -> bool:
    """True when ``function`` accepts the keyword argument ``name`` (the optional ``record(..., tau=)``)."""
    try:
        parameters = inspect.signature(function).parameters
    except (TypeError, ValueError):  # a builtin without a signature
        return False
    return name in parameters and parameters[name].kind in (
        inspect.Parameter.KEYWORD_ONLY,
        inspect.Parameter.POSITIONAL_OR_KEYWORD,
    )
