"""The evaluation a Python controller reads on the native plant: :class:`NativeTerms`.

The native loop under a Python controller (``cpp/callback_loop.hpp``)
evaluates the plant in C++ and writes the state and the terms a controller
reads most into buffers it owns (its ``Evaluation``); :class:`Buffers` holds
numpy views of them, made once per loop. A :class:`NativeTerms` is one
evaluation as a :class:`~uvms_pin.terms.Terms`, the same read-only value the
Python path hands a controller:

* ``q``, ``zeta``, ``t``, the task space of eq. (4) (``eta``, ``p_e``,
  ``J``, ``task_space(attitude)``), ``g``, ``M``, ``n``, ``kinetic_energy``,
  ``mass_rate_power`` and ``acceleration(tau)`` are the native evaluation's numbers (held to
  :meth:`Robot.evaluate <uvms_pin.robot.Robot.evaluate>` at 1e-12 relative,
  ``tests/test_native_controller.py``), copied out of the buffers on first
  read: read-only, and this value's alone, as a ``Terms``'s arrays are;
* everything else a ``Terms`` offers (the bodies' twists, the fluid's
  wrenches, the base wrench, the still-water matrices, ...) comes from a
  Python evaluation of the same state (:meth:`Robot.evaluate
  <uvms_pin.robot.Robot.evaluate>`), made on first need.

The buffers hold the loop's latest evaluation only: once the loop has made
another, this one is stale, and takes whatever it has not read yet from its
Python evaluation (it keeps its own copies of ``q`` and ``zeta`` for that),
so that a value a controller keeps is never a wrong answer.
"""

from __future__ import annotations

import functools

import numpy as np

from .. import _native
from ..terms import Terms, _split

__all__ = ["Buffers", "NativeTerms"]


class Buffers:
    """Numpy views of a native loop's ``Evaluation`` (``cpp/callback_loop.hpp``), by its names.

    Args:
        loop: the ``_native.CallbackLoop``.
        robot: the robot it evaluates.
        current: the current it evaluates in, or None.

    Attributes:
        y, q_zeta, state, task, M, n, g, mass_rate: what the loop wrote (read-only views; ``q_zeta`` is
            ``[q, zeta]``, ``task`` the task-space buffer of :class:`~uvms_pin.terms.Terms`, ``[J, eta, p_e]``);
        tau, state_rate, values: what the law writes (the force, the state's rate, the entry conditions' values);
        applied: at a sample, the force that reached the plant (read-only).
        data: the working memory the terms' Python evaluations share.
        generation, t: the loop's evaluations so far and the latest one's time (s), which the law keeps: the
            loop writes its buffers just before it calls the law, and not at all for a state that is no state.
    """

    __slots__ = (
        "M",
        "applied",
        "current",
        "data",
        "g",
        "generation",
        "mass_rate",
        "n",
        "nq",
        "q_zeta",
        "robot",
        "state",
        "state_rate",
        "t",
        "task",
        "tau",
        "values",
        "y",
    )

    def __init__(self, loop: _native.CallbackLoop, robot, current):
        self.robot, self.current, self.nq = robot, current, robot.nq
        #: the working memory of the terms' Python evaluations (NativeTerms._reference)
        self.data = robot.create_data()
        self.generation, self.t = 0, 0.0
        for name, array in loop.views().items():
            if name not in ("tau", "state_rate", "values"):
                array.setflags(write=False)
            setattr(self, name, array)

    def _fresh(self, generation: int) -> bool:
        """Whether the loop's latest evaluation is still the one of ``generation``."""
        return self.generation == generation


def _frozen_copy(array: np.ndarray) -> np.ndarray:
    copy = array.copy()
    copy.setflags(write=False)
    return copy


class NativeTerms(Terms):
    """The native loop's latest evaluation, as a :class:`~uvms_pin.terms.Terms` (module docstring).

    Made by the loop's law (:class:`~uvms_pin.simulation.native_loop.CallbackLoop`), never by hand.

    Args:
        buffers: the loop's :class:`Buffers`.
        source: the name its errors carry (``"simulate"``).
    """

    __slots__ = ("_buffers", "_generation", "_python")

    def __init__(self, buffers: Buffers, source: str):  # no Terms.__init__: it has no working memory of its own
        self._buffers, self._generation, self._python = buffers, buffers.generation, None
        self._robot, self._current, self._source = buffers.robot, buffers.current, source
        state = _frozen_copy(buffers.q_zeta)
        self._q, self._zeta, self._t = state[: buffers.nq], state[buffers.nq :], buffers.t
        self._task = [None, None]
        self._g = self._M = self._n = None

    def _reference(self) -> Terms:
        """The Python evaluation of this state (:meth:`Robot.evaluate <uvms_pin.robot.Robot.evaluate>`), in the
        loop's shared working memory: made on first need, and again once another evaluation has reused it."""
        python, data = self._python, self._buffers.data
        if python is None or python._stamp != data.generation:
            python = self._python = self._robot.evaluate(
                self._q, self._zeta, t=self._t, current=self._current, data=data
            )
        return python

    def positions_and_jacobian(self, attitude: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        task = self._task
        cached = task[1] or task[attitude]
        if cached is not None:
            return cached
        buffers = self._buffers
        if not buffers._fresh(self._generation):
            cached = self._reference().positions_and_jacobian(attitude)
        else:
            values, nv = buffers.task.copy(), self._robot.nv
            if not attitude:  # Terms.task_space without the attitude: the angles and their rows (J, eta, p_e) zero
                values[3 * nv : 6 * nv] = values[9 * nv : 12 * nv] = 0.0
                values[12 * nv + 3 : 12 * nv + 6] = values[12 * nv + 9 :] = 0.0
            values.setflags(write=False)  # and the views made from it
            cached = _split(values, nv)
        task[attitude] = cached
        return cached

    @property
    def g(self) -> np.ndarray:
        if self._g is None:
            buffers = self._buffers
            self._g = _frozen_copy(buffers.g) if buffers._fresh(self._generation) else self._reference().g
        return self._g

    @property
    def mass_rate_power(self) -> float:
        buffers = self._buffers
        if buffers._fresh(self._generation):
            return float(buffers.mass_rate[0])
        return self._reference().mass_rate_power

    def _dynamics(self):
        """``M`` and ``n`` of the native evaluation (or, once stale, of the Python one)."""
        if self._M is None:
            buffers = self._buffers
            if buffers._fresh(self._generation):
                self._M, self._n = buffers.M.copy(), buffers.n.copy()
            else:
                reference = self._reference()
                self._M, self._n = reference.M, reference.n

    def acceleration(self, tau) -> np.ndarray:
        self._dynamics()  # then Terms.acceleration solves with M and n, its checks and errors its own
        return super().acceleration(tau)


#: The members of Terms a NativeTerms reads as Terms does, over its own q, zeta, t, task space, M and n.
_INHERITED = ("robot", "q", "zeta", "t", "current", "task_space", "eta", "p_e", "J", "M", "n", "kinetic_energy")


def _from_python(name: str):
    """Terms' member ``name`` on a NativeTerms: the Python evaluation's."""
    member = getattr(Terms, name)
    if isinstance(member, property):
        return property(lambda self: getattr(self._reference(), name), doc=member.__doc__)

    @functools.wraps(member)
    def method(self, *args, **kwargs):
        return getattr(self._reference(), name)(*args, **kwargs)

    return method


for _name in [name for name in vars(Terms) if not name.startswith("_")]:
    if _name not in vars(NativeTerms) and _name not in _INHERITED:
        setattr(NativeTerms, _name, _from_python(_name))
