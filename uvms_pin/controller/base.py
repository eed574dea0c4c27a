"""The controller protocol, written down once: :class:`Controller`.

A run (:func:`uvms_pin.simulate`) calls a controller through these hooks and
nothing else. Only :meth:`Controller.torque` must be written; every other
hook has a default that does nothing. Each hook has one signature:

* ``torque(terms, state) -> tau`` (nv,): the generalized force (N, N m) at
  one evaluation of the model (:class:`~uvms_pin.terms.Terms`);
* ``state_size``, ``initial_state() -> (k,)`` and ``state_rate(terms,
  state) -> (k,)``: a state of the controller's own (an integrator),
  integrated with the plant's. ``state`` is an empty array when
  ``state_size`` is 0;
* ``actuator_commands(terms, state) -> (commands, joint_torques)``: for a
  controller that drives the thrusters itself (``drives_actuators = True``)
  instead of asking for a force the allocation shares out
  (``docs/thrusters.md``); ``commands`` holds the thrusters' commands, then
  the fins' angle commands (rad) on a robot with fins;
* ``record(terms, state, tau) -> dict[str, float]``: values kept at each
  sample of a run, with ``tau`` (nv,) the force the plant received there
  (through thrusters, under saturation or a rotor's lag, not the one
  ``torque`` asked for); ``"V"``, a Lyapunov function, among them if the
  controller has one;
* ``entry_conditions() -> dict[str, callable]``: ``"<point>:<region>"`` ->
  ``condition(terms)``, <= 0 once the region is entered; a run records when
  each first is;
* ``region_records(eta, p_e) -> list[RegionRecord]``: the regions the
  controller steers to, as a result draws and summarises them, along the
  sampled poses (N, 6);
* ``check_start(terms, state)``: called once before a run with the start's
  evaluation; raises a typed error if the controller cannot run from there.

``record`` takes the state as every other per-evaluation hook does: a
stateful controller's record needs it (the region controller records its
integral).

An object that is not a :class:`Controller` but has ``torque(terms)``
(duck typing, as the README's ten-line controller) is checked once and
adapted by :func:`uvms_pin.controller.as_controller`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from ..errors import StateError
from ..validation import vector

__all__ = ["Controller", "ZeroTorque", "initial_state"]

_EMPTY = np.zeros(0)
_EMPTY.setflags(write=False)


class Controller(ABC):
    """The base of every controller (module docstring); subclass it and write :meth:`torque`."""

    #: True for a controller that gives thruster commands (:meth:`actuator_commands`) rather than a force.
    drives_actuators = False

    @property
    def state_size(self) -> int:
        """``k``: the size of the controller's own state (0: none)."""
        return 0

    def initial_state(self) -> np.ndarray:
        """The controller's state at the start (k,); empty by default."""
        return np.zeros(self.state_size)

    def state_rate(self, terms, state) -> np.ndarray:
        """The rate (k,) of the controller's state; empty by default (no state)."""
        return _EMPTY

    @abstractmethod
    def torque(self, terms, state) -> np.ndarray:
        """The generalized force (nv,) (N, N m) at one evaluation ``terms``, with the controller's ``state`` (k,)."""

    def actuator_commands(self, terms, state):
        """``(commands, joint_torques)`` for a controller that drives the thrusters itself.

        Called instead of :meth:`torque` when :attr:`drives_actuators` is True.
        """
        raise NotImplementedError(f"{type(self).__name__} does not drive the actuators (drives_actuators is False)")

    def record(self, terms, state, tau) -> dict:
        """Values (name -> number) kept at each sample; none by default."""
        return {}

    def entry_conditions(self) -> dict:
        """``"<point>:<region>"`` -> ``condition(terms)``, <= 0 once entered; none by default."""
        return {}

    def region_records(self, eta, p_e) -> list:
        """The controller's regions along the sampled poses (N, 6) (:class:`~uvms_pin.result.RegionRecord`)."""
        return []

    def check_start(self, terms, state) -> None:
        """Refuse a start the controller cannot run from (a typed error); nothing by default."""


class ZeroTorque(Controller):
    """Free motion: no control force."""

    def __init__(self, nv: int):
        self._zero = np.zeros(nv)
        self._zero.setflags(write=False)

    def torque(self, terms, state):
        return self._zero


def initial_state(controller: Controller, source: str = "simulate") -> np.ndarray:
    """The controller's state at the start (k,), checked: a vector of ``state_size`` finite numbers.

    Raises:
        StateError: ``initial_state()`` gives something else (field ``controller.initial_state()``).
    """
    state = state_vector(controller.initial_state(), source)
    if state.size != controller.state_size:
        raise StateError(
            f"has {state.size} entries, but the controller's state_size is {controller.state_size}",
            source=source,
            field="controller.initial_state()",
            value=state,
        )
    return state


def state_vector(state, source: str) -> np.ndarray:
    """``initial_state()``'s value as a vector of finite numbers (k,), or a StateError naming it."""
    field = "controller.initial_state()"
    try:
        length = None if isinstance(state, (str, bytes, dict)) else len(state)
    except TypeError:  # a number, a 0-d array
        length = None
    if length is None:
        raise StateError("must return a vector of numbers (k,)", source=source, field=field, value=state)
    return vector(state, length, field=field, source=source)
