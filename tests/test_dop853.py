"""The native DOP853 (cpp/dop853.*) held to scipy's, step by step, on a closed-loop run.

Each step starts both integrators from the same (t, y, f, h): the native
one's. They then differ only by the order of the sums in each stage
(Eigen's loops against numpy's dot), a few ulps. On a step accepted at
its first trial, the accepted time is the same and the state the same to
~3e-15 of its largest entry (measured; 1e-12 allowed).

A step whose first trial is rejected is one where the light arm's fast
modes put the step at the edge of the method's stability region: there
the stages amplify rounding, and the retried step size comes from the
error estimate of a trial that blew up. scipy itself, restarted from a y
one ulp away, then lands up to ~1e-9 of the state's largest entry away
(measured on these runs' first 40 steps), and so does the native step
(2e-9); 1e-7 allowed for those, and the same number of rejected trials.

The next step's size cannot agree as closely: the error estimate
sum_j E5_j K_j cancels the rates K_j (~1.7e3 here) down to ~1e-10 on an
accurate step, so its rounding is ~eps |K| / |estimate|, up to ~1e-3 of
it, and the step size, which goes as estimate^(-1/8), inherits an eighth
of that: measured up to 6e-5 (1e-3 allowed). A free run of the two
drifts apart at that level, within the integration tolerance (the
whole-run tests compare runs).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import DOP853

from uvms_pin import _native
from uvms_pin.options import DEFAULT_ATOL, DEFAULT_RTOL
from uvms_pin.resources import bundled
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import Plant
from uvms_pin.simulation.native_engine import tableau
from uvms_pin.simulation.native_loop import NativeLoop

STEPS = 300
RELATIVE = 1e-12
STEP_SIZE = 1e-3
AT_THE_STABILITY_EDGE = 1e-7
STAGES = 12  # right-hand sides of one trial: 11 stages and the end point's rate


@pytest.fixture(scope="module")
def loop():
    scenario = load_scenario(bundled("scenarios", "paper_square.toml"))
    loop = NativeLoop(Plant(scenario.robot), scenario.controller, scenario.q0)
    return loop, np.r_[np.zeros(scenario.robot.nv), scenario.zeta0]


def test_the_native_steps_are_scipys(loop):
    loop, y0 = loop
    calls = [0]

    def counted(t, y):
        calls[0] += 1
        return loop.rhs(t, y)

    reference = DOP853(counted, 0.0, y0, 600.0, rtol=DEFAULT_RTOL, atol=DEFAULT_ATOL)
    native = _native.Dop853(loop._loop, tableau(), DEFAULT_RTOL, DEFAULT_ATOL)
    native.start(0.0, y0, 600.0)
    assert native.h_abs == pytest.approx(reference.h_abs, rel=1e-12)  # the same first step
    rng = np.random.default_rng(7)
    first_trials = 0
    for _ in range(STEPS):
        reference.t, reference.y, reference.f, reference.h_abs = native.t, native.y, native.f, native.h_abs
        before, native_before = calls[0], loop.n_rhs
        reference.step()
        scipy_calls, native_before = calls[0] - before, loop.n_rhs
        assert native.step() == 0
        assert loop.n_rhs - native_before == scipy_calls  # the same trials, rejected or not
        accepted_first = scipy_calls == STAGES
        first_trials += accepted_first
        tolerance = RELATIVE if accepted_first else AT_THE_STABILITY_EDGE
        assert native.t == pytest.approx(reference.t, rel=1e-15 if accepted_first else tolerance)
        assert np.max(np.abs(native.y - reference.y)) <= tolerance * np.max(np.abs(reference.y))
        if accepted_first:
            assert native.h_abs == pytest.approx(reference.h_abs, rel=STEP_SIZE)
        # the interpolant inside the step
        t = native.t_old + rng.uniform() * (native.t - native.t_old)
        expected = reference.dense_output()(t)
        assert np.max(np.abs(native.dense(t) - expected)) <= tolerance * np.max(np.abs(expected))
    assert native.t > 1.0  # the steps cover the start's fast transient and more
    assert first_trials > STEPS // 2


def test_the_interpolant_meets_the_steps_ends(loop):
    """Independent of scipy: the dense output equals the step's start and end states (Hairer's F_0 = y - y_old)."""
    loop, y0 = loop
    native = _native.Dop853(loop._loop, tableau(), DEFAULT_RTOL, DEFAULT_ATOL)
    native.start(0.0, y0, 600.0)
    for _ in range(5):
        before = native.y
        native.step()
        scale = np.max(np.abs(native.y))
        assert np.max(np.abs(native.dense(native.t) - native.y)) <= 1e-15 * scale  # Horner's rounding only
        assert np.array_equal(native.dense(native.t_old), before)  # x = 0: y_old exactly
