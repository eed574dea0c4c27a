"""Closed-loop (or free) simulation on the configuration manifold, one concern per module:

* :mod:`.plant`: :class:`Plant`, the robot with its current and its actuation;
* :mod:`.loop`: :class:`ClosedLoop`, whose ``rhs`` is the one per-step path;
* :mod:`.integrate`: the integration on the manifold and its events;
* :mod:`.record`: the samples' series;
* :mod:`.native_loop` and :mod:`.native_engine`: the native engine, the
  loop's right-hand side and a whole run in C++ (``cpp/``);
* :mod:`.watch`: progress and stiffness, Ctrl-C, the memory budget;
* :mod:`.simulate`: :func:`simulate`, the four steps.
"""

from ..options import DEFAULT_ATOL, DEFAULT_RTOL, IMPLICIT_METHODS, METHODS, SimOptions
from ..result import RunInfo, SimulationResult
from .loop import ClosedLoop
from .plant import Actuated, Plant
from .simulate import simulate
from .watch import PROGRESS_INTERVAL, STIFF_RHS_RATE, SimulationInterrupted, sample_bytes

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_RTOL",
    "IMPLICIT_METHODS",
    "METHODS",
    "PROGRESS_INTERVAL",
    "STIFF_RHS_RATE",
    "Actuated",
    "ClosedLoop",
    "Plant",
    "RunInfo",
    "SimOptions",
    "SimulationInterrupted",
    "SimulationResult",
    "sample_bytes",
    "simulate",
]
