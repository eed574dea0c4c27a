"""Compiled inner loops (numba), each beside the formula it implements and its plain twin.

Per evaluation of the model, the fluid terms of every hydrodynamic body are a
handful of 6-vector products, and every input needs a finiteness check.
Written with numpy each costs one interpreter round trip (about 1 us, more
than a third of Pinocchio's whole ``aba``), so these loops are compiled with
numba instead.

Every module here follows one pattern, as Crocoddyl keeps a Python
``*Derived`` twin of each C++ model in its unit tests:

* the module docstring states the formula, with its source;
* the compiled kernel implements it, and is the one runtime path;
* a ``*_reference`` function with the same signature implements it again in
  plain numpy, loop by loop as the formula reads, in ``tests/reference.py``
  (test code, not the package's). ``tests/test_kernels.py`` holds every
  kernel to its twin on every bundled model, and CI runs those tests once
  more with ``NUMBA_BOUNDSCHECK=1``.

Kernels take named structures (:class:`FluidModel`, :class:`Flow`,
:class:`QuadraticStack`: namedtuples of arrays) rather than long tuples of
positional arrays.

Modules: :mod:`.checks` (state checks), :mod:`.kinematics` (the position
rows of eq. 4), :mod:`.fluid` (the fluid's force and added mass),
:mod:`.dynamics` (the Cholesky solve of eq. 6),
:mod:`.potentials` (region potentials and the control law of eq. 23).

**Bound kernels.** numba finds the compiled version of a kernel from the
types of its arguments at every call, and for a namedtuple that search runs
in Python: it cost more than the kernel's own work. The hot calls (forward
dynamics, the control law) are therefore made through :func:`bind`, which
compiles a kernel once for the argument types the caller fixes and returns
the compiled entry point itself. Its callers pass arrays of exactly those
types (float64, C-contiguous, the same ranks), which the model guarantees.
"""

import numpy as np
from numba import typeof

from .checks import (
    POSITION_LIMIT,
    QUATERNION_TOLERANCE,
    STATE_FAR,
    STATE_FIRST,
    STATE_OK,
    STATE_Q_NOT_FINITE,
    STATE_QUATERNION,
    STATE_SECOND,
    all_finite,
    state_status,
)
from .dynamics import cholesky_solve, forward
from .fluid import Flow, FluidModel, fluid_terms
from .kinematics import task_space_positions
from .potentials import QuadraticStack, quadratic_potentials, region_control

__all__ = [
    "POSITION_LIMIT",
    "QUATERNION_TOLERANCE",
    "STATE_FAR",
    "STATE_FIRST",
    "STATE_OK",
    "STATE_QUATERNION",
    "STATE_Q_NOT_FINITE",
    "STATE_SECOND",
    "Flow",
    "FluidModel",
    "QuadraticStack",
    "all_finite",
    "bind",
    "cholesky_solve",
    "fluid_terms",
    "forward",
    "quadratic_potentials",
    "region_control",
    "state_status",
    "task_space_positions",
]


def bind(kernel, *arguments):
    """The compiled entry point of ``kernel`` for the types of ``arguments``.

    Calls the kernel once on copies of the array arguments (so that a kernel
    that works in place changes nothing), compiling it if needed, then
    returns the function numba compiled for those argument types, which
    skips the search by type at each call. Every later call must pass
    arrays of the same dtype, rank and memory layout (C or Fortran order:
    Pinocchio's rotations come in Fortran order), read-only or not; another
    would be misread. If this numba has no such entry point, the kernel itself.
    """
    copies = tuple(argument.copy(order="K") if isinstance(argument, np.ndarray) else argument for argument in arguments)
    kernel(*copies)
    compiled = kernel.overloads.get(tuple(typeof(argument) for argument in copies))
    return getattr(compiled, "entry_point", kernel)
