"""Thrust allocation with saturation: from a body wrench to thrusts within their limits.

Every allocator maps a commanded body wrench ``tau = [F; M]`` (N, N m, FRD,
about the body origin) to thrusts ``f`` (N) with ``lower <= f <= upper``,
through the (6, m) thruster matrix ``B`` (:func:`~uvms_pin.actuation.thruster_matrix`),
and reports what it could not produce: ``tau - B f``.

* :class:`PseudoInverseClipping`: ``f = clip(B^+ tau)``, the Moore-Penrose
  solution with each thrust clipped on its own, as UUV Simulator's thruster
  manager does (``uuv_thruster_manager/src/uuv_thrusters/thruster_manager.py``).
  Clipping one thrust changes the direction of the wrench produced.
* :class:`DirectionPreservingScaling`: ``f = s B^+ tau`` with the largest
  ``s <= 1`` that keeps every thrust within its limits: a saturated command
  keeps its direction and loses magnitude (the uniform scaling the thruster
  manager's comments describe but never apply). The pseudo-inverse solution
  is not the longest one along that direction (Durham's direct allocation,
  J. Guid. Control Dyn. 16(4), 1993, finds that by linear programming).
* :class:`BoundedLeastSquares`: the nearest producible wrench, then the
  smallest thrusts that produce it (the sequential least squares of
  Härkegård, "Efficient active set algorithms for solving constrained least
  squares problems in aircraft control allocation", IEEE CDC 2002)::

      w* = B f1,  f1 in argmin { |W (B f - tau)|^2 : lower <= f <= upper }
      f  =      argmin { |f|^2 : B f = w*, lower <= f <= upper }

  When the pseudo-inverse's thrusts are within the limits they are the
  answer (they minimise both stages without bounds). Otherwise both stages
  are quadratic programs with bounds, solved by ProxSuite's dense
  ProxQP (Bambade et al., "PROX-QP: Yet another quadratic programming solver
  for robotics and beyond", RSS 2022; docs/thrusters.md says why this solver).

A thruster whose limits leave it no thrust (``lower = upper = 0``, a failed
one) takes no part: the pseudo-inverses are taken over the others.

The columns need not be thrusters': :meth:`Allocator.with_matrix` gives the
same allocator (same kind, same options) over another matrix and limits, so
that an effectiveness matrix that changes with the state (a fin's,
:class:`~uvms_pin.actuation.Actuation`) is taken as it is at each step.
"""

from __future__ import annotations

import inspect
import sys
import types
from abc import ABC, abstractmethod
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import AllocationError, ParameterError, StateError
from ..robot import Robot
from ..validation import keywords, samples, vector, warn
from ..validation import matrix as checked_matrix

__all__ = [
    "ALLOCATORS",
    "Allocation",
    "Allocator",
    "BoundedLeastSquares",
    "DirectionPreservingScaling",
    "PseudoInverseClipping",
]

#: ProxQP's stopping tolerance on the scaled problems (thrusts in units of the largest finite
#: limit): far below any thrust of interest, and well above what double precision resolves.
_QP_TOLERANCE = 1e-10
_QP_MAX_ITERATIONS = 10_000
#: A thrust within this fraction of its range from a limit counts as saturated.
_AT_LIMIT = 1e-9
#: Singular values of B below this fraction of the largest are treated as zero (numpy's pinv default scale).
_RANK_TOLERANCE = 1e-12


@dataclass(frozen=True)
class Allocation:
    """One allocation.

    Attributes:
        thrusts: (m,) thrusts (N), within their limits.
        realised_wrench: (6,) ``B f``: the body wrench they produce (N, N m).
        unrealised_wrench: (6,) the commanded wrench minus the realised one.
        saturated: (m,) True where a thrust sits at one of its limits.
    """

    thrusts: np.ndarray
    realised_wrench: np.ndarray
    unrealised_wrench: np.ndarray
    saturated: np.ndarray


class Allocator(ABC):
    """Maps a body wrench to thrusts within limits (module docstring).

    Args:
        matrix: the (6, m) thruster matrix ``B`` (m >= 1).
        lower, upper: (m,) thrust limits (N), ``lower <= upper``; infinite for none.
    """

    #: Its name in :data:`ALLOCATORS`.
    name: str

    def __init__(self, matrix, lower, upper):
        where = type(self).__name__
        try:
            shape = np.shape(matrix)
        except ValueError:  # ragged rows
            shape = ()
        if len(shape) != 2 or isinstance(matrix, (str, bytes)):
            raise ParameterError(
                "must be a (6, m) matrix of numbers, one column per thruster, with rows of equal length",
                source=where,
                field="matrix",
                value=matrix,
            )
        m = shape[1]
        self.matrix = checked_matrix(matrix, (6, m), field="matrix", source=where, error=ParameterError)
        if m == 0:
            raise ParameterError(
                "has no columns: there are no thrusters to allocate to",
                source=where,
                field="matrix",
                value=np.shape(matrix),
            )
        self.lower, self.upper = (
            self._limits(values, m, name) for values, name in ((lower, "lower"), (upper, "upper"))
        )
        above = np.flatnonzero(self.lower > self.upper)
        if above.size:
            i = int(above[0])
            raise ParameterError(
                f"is above upper[{i}] = {self.upper[i]:g} N",
                source=where,
                field=f"lower[{i}]",
                value=float(self.lower[i]),
            )
        self.active = self.upper > self.lower
        span = np.where(np.isfinite(self.upper - self.lower), self.upper - self.lower, 1.0)
        #: a thrust within round-off of a limit counts as at it (:attr:`Allocation.saturated`)
        self._at_lower, self._at_upper = self.lower + _AT_LIMIT * span, self.upper - _AT_LIMIT * span

    def _limits(self, values, m: int, name: str) -> np.ndarray:
        try:
            fits = np.shape(values) == (m,)
        except ValueError:  # ragged
            fits = False
        if not fits:
            raise ParameterError(
                f"must be {m} thrust limits (N), numbers or +-inf", source=type(self).__name__, field=name, value=values
            )
        array = samples(values, (m,), field=name, source=type(self).__name__, error=ParameterError)  # +-inf: no limit
        if np.any(np.isnan(array)):
            raise ParameterError(
                f"must be {m} thrust limits (N), numbers or +-inf, not NaN",
                source=type(self).__name__,
                field=name,
                value=values,
            )
        array.setflags(write=False)
        return array

    @classmethod
    def for_robot(cls, robot, **options) -> Allocator:
        """The allocator for a robot's thrusters: its thruster matrix, and each thruster's
        :attr:`~uvms_pin.actuation.Thruster.thrust_range` as limits.

        Args:
            robot: a :class:`~uvms_pin.robot.Robot` with thrusters.
            options: the allocator's own keywords (``wrench_weights`` of :class:`BoundedLeastSquares`).

        Raises:
            ParameterError: not a robot, a robot without thrusters, or a keyword the allocator does not take.
        """
        if not isinstance(robot, Robot):
            raise ParameterError(
                "must be a uvms_pin Robot", source=cls.__name__, field="robot", value=type(robot).__name__
            )
        allowed = [name for name in inspect.signature(cls).parameters if name not in ("matrix", "lower", "upper")]
        keywords(options, allowed, source=f"{cls.__name__}.for_robot", error=ParameterError)
        if not robot.thrusters:
            raise ParameterError(
                "has no thrusters (no thruster plugin in its description)",
                source=cls.__name__,
                field="robot",
                value=robot.name,
            )
        ranges = np.array([thruster.thrust_range for thruster in robot.thrusters])
        return cls(robot.thruster_matrix(), ranges[:, 0], ranges[:, 1], **options)

    def with_matrix(self, matrix, lower, upper) -> Allocator:
        """This allocator, with its own options, over another ``matrix`` (6, n) and limits (n,) (checked as built)."""
        return type(self)(matrix, lower, upper, **self.options())

    def options(self) -> dict:
        """The keywords it was built with beyond the matrix and the limits (none here)."""
        return {}

    def allocate(self, wrench) -> Allocation:
        """Thrusts for the body wrench ``wrench`` (6,) ``[F; M]`` (N, N m), FRD, about the body origin.

        Raises:
            StateError: a wrench of the wrong size, or not finite.
        """
        wrench = vector(wrench, 6, field="wrench", source=f"{type(self).__name__}.allocate", error=StateError)
        thrusts = np.clip(self._thrusts(wrench), self.lower, self.upper)
        realised = self.matrix @ thrusts
        saturated = self.active & ((thrusts <= self._at_lower) | (thrusts >= self._at_upper))
        return Allocation(thrusts, realised, wrench - realised, saturated)

    @abstractmethod
    def _thrusts(self, wrench: np.ndarray) -> np.ndarray:
        """The thrusts (m,) for ``wrench``, before the final clip to the limits (round-off only)."""


class _PseudoInverse(Allocator):
    """The Moore-Penrose solution over the thrusters that can push (0 must be within every range)."""

    def __init__(self, matrix, lower, upper):
        super().__init__(matrix, lower, upper)
        outside = np.flatnonzero((self.lower > 0) | (self.upper < 0))
        if outside.size:
            i = int(outside[0])
            raise ParameterError(
                f"must contain 0 for a pseudo-inverse allocation "
                f"(thruster {i} is [{self.lower[i]:g}, {self.upper[i]:g}] N)",
                source=type(self).__name__,
                field=f"limits[{i}]",
                value=(float(self.lower[i]), float(self.upper[i])),
            )
        self.pseudo_inverse = np.zeros((self.matrix.shape[1], 6))
        self.pseudo_inverse[self.active] = np.linalg.pinv(self.matrix[:, self.active], rcond=_RANK_TOLERANCE)

    def _free(self, wrench: np.ndarray) -> np.ndarray:
        return self.pseudo_inverse @ wrench


class PseudoInverseClipping(_PseudoInverse):
    """``clip(B^+ tau)``: each thrust clipped on its own (UUV Simulator's thruster manager)."""

    name = "pseudo_inverse_clipping"

    def _thrusts(self, wrench):
        return self._free(wrench)


class DirectionPreservingScaling(_PseudoInverse):
    """``s B^+ tau`` with the largest ``s`` in [0, 1] within the limits: the wrench keeps its direction."""

    name = "direction_preserving_scaling"

    def _thrusts(self, wrench):
        free = self._free(wrench)
        # A free thrust within the pseudo-inverse's round-off of the largest (a column the effective rank cut,
        # such as a fin's past stall) is no thrust: its sign carries nothing, and against a bound of 0 (a fin
        # at an end of its allocation range) it would scale the whole request to nothing.
        free = np.where(np.abs(free) <= _RANK_TOLERANCE * np.abs(free).max(initial=0.0), 0.0, free)
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(free > 0, self.upper / free, np.where(free < 0, self.lower / free, np.inf))
        return min(1.0, float(room.min())) * free


class BoundedLeastSquares(Allocator):
    """The nearest producible wrench, then the smallest thrusts for it (module docstring).

    Args:
        matrix, lower, upper: as :class:`Allocator`.
        wrench_weights: (6,) positive weights ``W`` of the wrench error's
            components (1 by default: one newton counts as one newton metre).
    """

    name = "bounded_least_squares"

    def __init__(self, matrix, lower, upper, wrench_weights=None):
        super().__init__(matrix, lower, upper)
        where = type(self).__name__
        weights = (
            np.ones(6)
            if wrench_weights is None
            else vector(wrench_weights, 6, field="wrench_weights", source=where, error=ParameterError)
        )
        if np.any(weights <= 0):
            raise ParameterError("must all be > 0", source=where, field="wrench_weights", value=weights.tolist())
        finite = np.abs(np.r_[self.lower, self.upper])
        finite = finite[np.isfinite(finite) & (finite > 0)]
        self.unlimited = bool(np.all(np.isinf(np.r_[self.lower, self.upper])))
        #: thrusts are solved for in units of the largest finite limit, so that the tolerance is relative
        self.scale = float(finite.max()) if finite.size else 1.0
        self.weights = weights
        self.weighted = weights[:, None] * self.matrix
        self.minimum_norm = np.linalg.pinv(self.weighted, rcond=_RANK_TOLERANCE)
        if not self.unlimited:
            _proxqp()  # imported now, in its baseline build, whatever is imported before the first saturated wrench

    def options(self):
        return {"wrench_weights": self.weights}

    @cached_property
    def _problems(self):
        """The two bounded stages' ProxQP problems, set up when a wrench first needs them."""
        proxqp = _proxqp()
        self._solved_status = proxqp.QPSolverOutput.PROXQP_SOLVED
        self._infeasible_status = proxqp.QPSolverOutput.PROXQP_PRIMAL_INFEASIBLE
        n = self.matrix.shape[1]
        left, singular, _ = np.linalg.svd(self.weighted)
        rank = int(np.sum(singular > _RANK_TOLERANCE * singular[0]))
        self.range_basis = left[:, :rank].T  # the equality B f = w* on range(B) only: rank rows, independent
        nearest = proxqp.dense.QP(n, 0, 0, True)
        smallest = proxqp.dense.QP(n, rank, 0, True)
        box = (self.lower / self.scale, self.upper / self.scale)
        nearest.init(self.weighted.T @ self.weighted, np.zeros(n), None, None, None, None, None, *box)
        smallest.init(np.eye(n), np.zeros(n), self.range_basis @ self.weighted, np.zeros(rank), None, None, None, *box)
        for problem in (nearest, smallest):
            problem.settings.eps_abs = _QP_TOLERANCE
            problem.settings.eps_rel = 0.0
            problem.settings.max_iter = _QP_MAX_ITERATIONS
        return nearest, smallest

    def _thrusts(self, wrench):
        free = self.minimum_norm @ (self.weights * wrench)
        if self.unlimited or np.all((free >= self.lower) & (free <= self.upper)):
            # the pseudo-inverse minimises the (weighted) wrench error and then the thrust over all
            # thrusts; within the limits it therefore solves both bounded stages
            return free
        nearest_problem, smallest_problem = self._problems
        target = self.weights * wrench / self.scale
        nearest = np.clip(
            self._solved(nearest_problem, wrench, g=-self.weighted.T @ target),
            self.lower / self.scale,
            self.upper / self.scale,
        )
        smallest = self._solved(smallest_problem, wrench, b=self.range_basis @ (self.weighted @ nearest))
        if smallest is None:
            # the second stage only picks, among the thrusts that give the nearest wrench, the smallest:
            # the first stage's thrusts give that wrench too
            _warn_once(
                f"{type(self).__name__}: ProxQP reported the smallest-thrusts stage without a solution for the "
                f"wrench {np.round(wrench, 6).tolist()} (N, N m); the nearest-wrench stage's thrusts are kept (the "
                "same wrench, not the smallest thrusts). Further such cases are not reported"
            )
            return self.scale * nearest
        return self.scale * smallest

    def _solved(self, problem, wrench: np.ndarray, **vectors) -> np.ndarray | None:
        """``problem``'s solution with ``vectors`` updated; an error names the ``wrench`` (the caller, the time).

        None where the smallest-thrusts stage is reported infeasible: its feasible set holds the first
        stage's solution, so that report is ProxQP's on an ill-conditioned equality (the fins' columns
        of a state's ``B``), and the caller keeps the first stage's thrusts.
        """
        problem.update(**vectors)
        problem.solve()
        status = problem.results.info.status
        if status == self._infeasible_status and problem is self._problems[1]:
            return None
        if status != self._solved_status:
            stage = "nearest wrench" if problem is self._problems[0] else "smallest thrusts"
            raise AllocationError(
                f"ProxQP stopped without a solution ({status.name}, {stage} stage, "
                f"{problem.results.info.iter} iterations) for the wrench [F; M] (N, N m) asked for",
                source=type(self).__name__,
                field="wrench",
                value=np.round(wrench, 6).tolist(),
            )
        return np.array(problem.results.x)


def _proxqp():
    """ProxSuite's ``proxqp``, from its baseline (SSE2) build, so that a solve is reproducible bit for bit.

    ProxSuite's wheel carries three builds and loads, on import, the widest the CPU runs
    (AVX-512, AVX2, then the baseline). In the vectorised ones a solve's last bits depend on
    where its workspace lies in memory (a reduction starts with the elements before the first
    boundary of a vector register, and that split moves with the address), so two
    solvers of the same problem, in one process or in two, differ by round-off, and an
    adaptive integrator turns that into other steps (different ``n_rhs``). The baseline build's
    registers (16 bytes) match the heap's alignment, and its answers depend only on the problem.
    It is picked by answering ProxSuite's CPU check with "neither" while it is first imported.
    When ProxSuite was imported before (by other code), its build is kept, with a warning.
    """
    try:
        with _baseline_build() if "proxsuite" not in sys.modules else nullcontext():
            import proxsuite
        from proxsuite import proxqp
    except ImportError as exc:  # pragma: no cover - a core dependency, so only a broken environment
        raise ImportError("the bounded least-squares allocation needs ProxSuite: pip install proxsuite") from exc
    build = getattr(getattr(proxsuite, "_submodule", None), "__name__", "")
    if build.endswith(_VECTORISED) and build not in _warned:
        _warned.add(build)
        warn(
            f"ProxSuite was imported before uvms-pin's allocator, in its vectorised build {build}: bounded "
            "least-squares allocations then differ by round-off between runs (import uvms_pin.actuation first "
            "for results that are the same bit for bit)"
        )
    return proxqp


def _warn_once(message: str):
    """A warning the first time only (per process): one allocation per right-hand side would repeat it."""
    if "smallest-thrusts" not in _warned:
        _warned.add("smallest-thrusts")
        warn(message)


#: The suffixes of ProxSuite's vectorised builds (``proxsuite_pywrap_avx2``, ``proxsuite_pywrap_avx512``).
_VECTORISED = ("_avx2", "_avx512")
_warned: set[str] = set()


@contextmanager
def _baseline_build():
    """While ProxSuite is first imported, its CPU check (``proxsuite.instructionset``) says "no AVX"."""
    check = types.ModuleType("proxsuite.instructionset")
    check.has_AVX512F = check.has_AVX2 = lambda: False
    sys.modules["proxsuite.instructionset"] = check
    try:
        yield
    finally:
        del sys.modules["proxsuite.instructionset"]
        package = sys.modules.get("proxsuite")
        if package is not None and getattr(package, "instructionset", None) is check:
            del package.instructionset  # a later ``from proxsuite import instructionset`` gets the real one


#: The allocators by name.
ALLOCATORS: dict[str, type[Allocator]] = {
    cls.name: cls for cls in (PseudoInverseClipping, DirectionPreservingScaling, BoundedLeastSquares)
}
