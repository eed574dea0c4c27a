"""What watches a run from outside its right-hand side: progress and stiffness, Ctrl-C, the memory budget.

* :class:`Progress`: a bar on a terminal, otherwise a line on stderr every
  :data:`PROGRESS_INTERVAL` seconds; and a run that looks stiff (more than
  :data:`STIFF_RHS_RATE` right-hand sides per simulated second with an
  explicit method) is told, once and early, to use an implicit one. The
  method is never switched behind the user's back: it is part of what made
  the result (``metadata["method"]``).
* :class:`Interrupt`: Ctrl-C (SIGINT, in the main thread) stops the run at
  the end of the current step and raises :class:`SimulationInterrupted`,
  which carries the samples simulated so far as a result marked partial
  (``metadata["partial"]``); a second Ctrl-C interrupts at once.
* :func:`check_memory`: a run whose samples would not fit in memory is
  refused before it starts, with an estimate of their size (:func:`sample_bytes`).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path

import scipy

from ..errors import SimulationError
from ..options import IMPLICIT_METHODS
from ..validation import warn

__all__ = [
    "PROGRESS_INTERVAL",
    "STIFF_RHS_RATE",
    "Interrupt",
    "Progress",
    "SimulationInterrupted",
    "check_memory",
    "progress_mode",
    "sample_bytes",
]

#: Right-hand sides per simulated second past which a run with an explicit method is told it
#: looks stiff. Measured here: the bundled scenarios take 120-500 (the paper's square run 121,
#: the work-class ROV with its arm 321), the square run with an arm damping K_vM = 1e3 takes
#: 119,000 with DOP853 against 540 with Radau (0.25 s of wall time for 5 s, not 30 s).
STIFF_RHS_RATE = 5000.0
#: The stiffness check waits for this many right-hand sides (a second or two of wall time),
#: so that the rate is measured past the start's transient.
_STIFF_MIN_CALLS = 20_000
#: Seconds of wall time between two progress lines when stderr is not a terminal.
PROGRESS_INTERVAL = 10.0
#: Right-hand sides between two looks at the clock (the progress object's own work).
_CHECK_EVERY = 200
#: The share of this machine's memory a run's samples may take.
_MEMORY_SHARE = 0.5
#: Numbers a fin adds to each sample: its command, its angle and its force's 3 components
#: (``SimulationResult.actuators``' ``"fin commands"``, ``"fin angles"``, ``"fin forces"``).
_FIN_NUMBERS = 5
_SCIPY = str(Path(scipy.__file__).resolve().parent)


class Progress:
    """Progress over simulated time, and the watch for a stiff run (module docstring).

    ``update`` is called once per right-hand side; every ``_CHECK_EVERY``
    calls it looks at the clock: it moves the bar, or writes a line to
    stderr every :data:`PROGRESS_INTERVAL` seconds, and checks the rate of
    right-hand sides per simulated second.

    Args:
        t_final: the run's duration (s).
        mode: ``"bar"`` (tqdm), ``"lines"`` (stderr) or None (nothing shown).
        method: the ``solve_ivp`` method (an implicit one is never told it is stiff).
    """

    def __init__(self, t_final, mode, method):
        self.t_final, self.mode, self.method = t_final, mode, method
        self.bar, self.shown = None, 0.0
        self.restart()
        #: right-hand sides per simulated second when the run was found stiff (None: it was not)
        self.stiff = None
        if mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(
                total=float(t_final), unit="s sim", leave=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s"
            )

    def restart(self):
        """Forget the calls made before the integration (the kernels' first, compiling, call)."""
        self.calls, self.next_check = 0, _CHECK_EVERY
        self.start = self.last_line = time.monotonic()

    def update(self, t):
        self.calls += 1
        if self.calls >= self.next_check:
            self.next_check += _CHECK_EVERY
            self._check(float(t))

    def reached(self, t: float, calls: int):
        """The run is at ``t`` after ``calls`` right-hand sides (the native engine says so now and then)."""
        self.calls = calls
        self._check(float(t))

    def _check(self, t):
        now = time.monotonic()
        if (
            self.stiff is None
            and self.method not in IMPLICIT_METHODS
            and self.calls >= _STIFF_MIN_CALLS
            and t > 0
            and self.calls / t > STIFF_RHS_RATE
        ):
            self.stiff = self.calls / t
            warn(
                f"simulate: {self.stiff:.0f} right-hand-side evaluations per simulated second with {self.method}: "
                "the run looks "
                "stiff (a large damping or gain, or light links); an implicit method, method='Radau' (or 'BDF', "
                "'LSODA'), "
                "is likely much faster",
                skip=(_SCIPY,),
            )
        if self.bar is not None and t > self.shown:
            self.bar.update(t - self.shown)
            self.shown = t
        if self.mode == "lines" and now - self.last_line >= PROGRESS_INTERVAL:
            self.last_line = now
            wall = now - self.start
            left = f", about {wall * (self.t_final - t) / t:.0f} s to go" if t > 0 else ""
            print(
                f"simulate: {t:.6g} of {self.t_final:g} s simulated ({100 * t / self.t_final:.0f} %) in {wall:.0f} "
                f"s{left}",
                file=sys.stderr,
                flush=True,
            )

    def close(self):
        if self.bar is not None:
            self.bar.close()


def progress_mode(progress) -> str | None:
    """``progress`` (True, False or None) as a :class:`Progress` mode."""
    if progress is None:
        return "bar" if sys.stderr.isatty() else "lines"
    return "bar" if progress else None


class SimulationInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped :func:`simulate`; ``result`` holds what was simulated until then.

    A ``KeyboardInterrupt``, so that a script stops as it always does; the
    result is marked ``metadata["partial"] = True``, with the time it
    reached in ``metadata["interrupted_at"]`` (s).

    Attributes:
        result: the partial :class:`SimulationResult`.
    """

    def __init__(self, result):
        super().__init__(f"simulate: interrupted at t = {result.t[-1]:.6g} s of {result.metadata['t_final']:g} s")
        self.result = result


class Interrupt:
    """Ctrl-C as a terminal event: the run stops at the end of the step in which it came.

    While installed (in the main thread, over Python's default SIGINT
    handler only), the first SIGINT sets a flag and the second raises
    ``KeyboardInterrupt`` at once. The event is 1 until the flag is seen;
    then it is ``t_seen - t``: zero at the step's end and positive before it,
    so scipy's root finder puts the event at that step's end.
    """

    def __init__(self):
        self.requested = False
        self.seen = None
        self.previous = None

    def __enter__(self):
        if (
            threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler
        ):
            self.previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def event(self):
        def event(t, y):
            if not self.requested:
                return 1.0
            if self.seen is None:
                self.seen = t
            return self.seen - t

        event.terminal = True
        return event


def sample_bytes(
    robot,
    t_final: float,
    sample_rate: float,
    states: int = 0,
    monitors: int = 0,
    regions: int = 0,
    thrusters: int = 0,
    fins: int = 0,
) -> float:
    """An estimate of the memory (bytes) a run's samples take while its result is made.

    Per sample: ``t``, ``q``, ``eta``, ``p_e``, ``zeta``, ``tau`` and ``V``
    with their solver copy (``states`` extra state entries each), the
    ``monitors`` and ``regions`` series (the monitors first kept in a dict
    per sample, about 100 bytes an entry), the thrusters' series, the fins'
    (each fin's command, angle and 3 force components), and Python's
    overhead for the arrays kept per sample (about 400 bytes).
    """
    samples = t_final * sample_rate + 1.0
    nq, nv = robot.nq, robot.nv
    numbers = (
        1 + nq + 12 + 2 * nv + 1 + (2 * nv + states) + (nv + states) + monitors + regions + 2 * nv + 3 * thrusters + 1
    ) + _FIN_NUMBERS * fins
    return samples * (8.0 * numbers + 100.0 * monitors + 400.0)


def _memory_budget() -> float:
    """The bytes a run's samples may take: a share of this machine's memory (8 GiB if unknown)."""
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        memory = 16 * 2**30
    return _MEMORY_SHARE * memory


def check_memory(
    robot, t_final: float, sample_rate: float, states: int, monitors: int, regions: int, thrusters: int, fins: int = 0
):
    """Refuse a run whose samples would not fit in memory, before anything is allocated (:func:`sample_bytes`).

    Raises:
        SimulationError: the estimate is above a share of this machine's memory.
    """
    needed = sample_bytes(robot, t_final, sample_rate, states, monitors, regions, thrusters, fins)
    budget = _memory_budget()
    if needed > budget:
        samples = t_final * sample_rate + 1
        raise SimulationError(
            f"asks for {samples:.3g} samples ({t_final:g} s at {sample_rate:g} Hz), about {_size(needed)} to keep "
            f"them, more than the {_size(budget)} this machine can give a run: lower t_final or sample_rate",
            source="simulate",
            field="sample_rate",
            value=sample_rate,
        )


def _size(count: float) -> str:
    """A number of bytes in words (``"72.8 TiB"``)."""
    units = ("bytes", "KiB", "MiB", "GiB", "TiB")
    for unit in units[:-1]:
        if count < 1024:
            return f"{count:.3g} {unit}"
        count /= 1024
    return f"{count:.3g} {units[-1]}"
