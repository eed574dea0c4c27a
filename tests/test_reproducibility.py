"""The same input gives the same answer, bit for bit.

ProxSuite's vectorised builds (AVX2, AVX-512) give answers whose last bits depend on where
the solver's workspace lies in memory, so the bounded least-squares allocator was not
reproducible; :func:`uvms_pin.actuation.allocation._proxqp` loads the baseline build. These
tests hold the allocator, and a whole thruster run, to the same bits in one process and in
fresh ones (whose heaps lie elsewhere: address-space layout is randomised per process).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys

import numpy as np
import pytest

from uvms_pin import load
from uvms_pin.actuation.allocation import BoundedLeastSquares
from uvms_pin.errors import AllocationError
from uvms_pin.scenario import load_scenario

#: A short run of the thruster scenario: long enough that the allocation saturates and the
#: adaptive steps depend on every bit of the thrusts (the issue's n_rhs differed within 20 s).
_SECONDS = 5.0
_RUN = f"""
import hashlib, numpy as np
from uvms_pin.scenario import load_scenario
result = load_scenario("paper_square_thrusters", {{"scenario.duration": {_SECONDS}}}).run(progress=False)
digest = hashlib.sha256()
for array in (result.t, result.q, result.zeta, result.tau):
    digest.update(np.ascontiguousarray(array).tobytes())
print(result.n_rhs, digest.hexdigest())
"""


def _fingerprint(result) -> tuple[int, str]:
    digest = hashlib.sha256()
    for array in (result.t, result.q, result.zeta, result.tau):
        digest.update(np.ascontiguousarray(array).tobytes())
    return result.n_rhs, digest.hexdigest()


@pytest.fixture(scope="module")
def odin():
    return load("odin_arm")


@pytest.fixture(scope="module")
def saturating_wrenches():
    rng = np.random.default_rng(22)
    return rng.normal(0.0, 400.0, (40, 6))  # N, N m: far beyond ODIN's +-100 N thrusters, so the QPs are solved


def test_allocators_of_one_problem_agree_bit_for_bit(odin, saturating_wrenches):
    """Twelve allocators (twelve workspaces at other addresses) give the same bits; so does one
    allocator fed the wrenches in reverse order (no state carried from one solve to the next)."""
    answers = []
    for _ in range(12):
        allocator = BoundedLeastSquares.for_robot(odin)
        answers.append(np.array([allocator.allocate(w).thrusts for w in saturating_wrenches]))
    reverse = np.array([allocator.allocate(w).thrusts for w in saturating_wrenches[::-1]])[::-1]
    assert np.any(np.abs(answers[0]) >= 100.0 - 1e-9), "the wrenches must saturate, or no QP is solved"
    for answer in [*answers[1:], reverse]:
        assert answer.tobytes() == answers[0].tobytes()


def test_proxsuite_baseline_build_is_loaded():
    """In a fresh process the allocator loads ProxSuite's baseline build, and leaves its real CPU check importable."""
    code = (
        "from uvms_pin.actuation.allocation import _proxqp; _proxqp(); import proxsuite; "
        "from proxsuite import instructionset; print(proxsuite._submodule.__name__, callable(instructionset.has_AVX2))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["proxsuite.proxsuite_pywrap", "True"]


def test_same_run_same_bits_in_one_process_and_in_three_others(tmp_path):
    """5 s of paper_square_thrusters, twice here and once in each of three fresh processes; the first of
    those compiles every numba kernel anew (an empty NUMBA_CACHE_DIR), the others load them from the
    cache: kernels compiled and kernels loaded give the same bits."""
    here = [
        _fingerprint(load_scenario("paper_square_thrusters", {"scenario.duration": _SECONDS}).run(progress=False))
        for _ in range(2)
    ]
    fresh = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    others = [
        subprocess.run([sys.executable, "-c", _RUN], capture_output=True, text=True, check=True, env=env).stdout.split()
        for env in (fresh, None, None)
    ]
    assert any((tmp_path / "numba").rglob("*.nbi")), "the first process did not compile its kernels"
    assert here[0] == here[1]
    assert all((int(n), digest) == here[0] for n, digest in others), (here, others)


def test_solver_failure_names_the_wrench(odin):
    """A QP stopped at its iteration limit raises AllocationError naming the stage and the wrench asked for."""
    allocator = BoundedLeastSquares.for_robot(odin)
    allocator._nearest.settings.max_iter = 1  # one iteration cannot reach the 1e-10 tolerance on a saturated command
    wrench = np.array([900.0, -300.0, 250.0, 40.0, -30.0, 60.0])
    with pytest.raises(AllocationError, match=r"PROXQP_MAX_ITER_REACHED, nearest wrench stage") as caught:
        allocator.allocate(wrench)
    assert caught.value.field == "wrench"
    assert caught.value.value == wrench.tolist()


def test_a_sweep_of_thruster_runs_equals_the_runs_made_alone(tmp_path):
    """The issue's sweep: its rows differed from the same runs made alone. Two 3 s runs on a local worker."""
    pytest.importorskip("distributed")
    from uvms_pin.study import read_spec, sweep

    spec = {
        "sweep": {"scenario": "paper_square_thrusters", "duration": 3.0},
        "grid": {"vehicle.0.gain": [2.5, 3.5]},
    }
    table = sweep(spec, out=tmp_path / "out", workers=1, progress=False)
    for run, n_rhs, tau in zip(read_spec(spec).runs, table["n_rhs"], table["max_abs_tau"]):
        alone = load_scenario("paper_square_thrusters", run.overrides).run(progress=False)
        assert (int(n_rhs), float(tau)) == (alone.n_rhs, float(np.abs(alone.tau).max()))
