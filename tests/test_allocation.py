"""Thrust allocation with saturation, and the actuation path from a generalized force.

Random thruster layouts and wrenches are seeded. The bounded least squares is
solved to ProxQP's tolerance 1e-10 in units of the largest limit, so its
wrenches are checked to 1e-7 of the limits' scale; the pseudo-inverses are
exact to round-off.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import refused
from scipy.optimize import linprog, lsq_linear

import uvms_pin
from uvms_pin import errors
from uvms_pin.actuation import (
    ALLOCATORS,
    Actuation,
    BoundedLeastSquares,
    DirectionPreservingScaling,
    PseudoInverseClipping,
)
from uvms_pin.errors import AllocationError

ALL = (PseudoInverseClipping, DirectionPreservingScaling, BoundedLeastSquares)
TAM = (
    Path(__file__).resolve().parent
    / "data"
    / "uuv_simulator"
    / "uuv_thruster_manager"
    / "config"
    / "rexrov"
    / "TAM.yaml"
)


@pytest.fixture
def layout(rng):
    """A random 6 x 8 layout (full rank) with asymmetric limits around 0."""
    B = rng.normal(size=(6, 8))
    lower, upper = -rng.uniform(5, 10, 8), rng.uniform(5, 10, 8)
    return B, lower, upper


@pytest.mark.parametrize("cls", ALL)
def test_exact_when_the_pseudo_inverse_is_within_the_limits(cls, layout, rng):
    B, lower, upper = layout
    allocator = cls(B, lower, upper)
    for _ in range(10):
        wrench = B @ rng.uniform(-1, 1, 8)
        free = np.linalg.pinv(B) @ wrench
        assert np.all((free > lower) & (free < upper))
        allocation = allocator.allocate(wrench)
        np.testing.assert_allclose(allocation.realised_wrench, wrench, atol=1e-7 * 10)
        np.testing.assert_allclose(allocation.unrealised_wrench, wrench - B @ allocation.thrusts, atol=1e-12)
        # the smallest thrusts that produce the wrench: the pseudo-inverse's, for every allocator
        np.testing.assert_allclose(allocation.thrusts, free, atol=1e-6)
        assert not allocation.saturated.any()


def test_bounded_least_squares_is_exact_whenever_the_wrench_can_be_produced(layout, rng):
    """Wrenches of thrusts near the limits: the pseudo-inverse overshoots, the bounded solution does not."""
    B, lower, upper = layout
    allocator = BoundedLeastSquares(B, lower, upper)
    overshoots = 0
    for _ in range(20):
        near_limits = np.where(rng.random(8) < 0.5, lower, upper) * rng.uniform(0.8, 0.99, 8)
        wrench = B @ near_limits
        free = np.linalg.pinv(B) @ wrench
        overshoots += np.any((free < lower) | (free > upper))
        allocation = allocator.allocate(wrench)
        np.testing.assert_allclose(allocation.realised_wrench, wrench, atol=1e-7 * 10)
    assert overshoots >= 10  # the test exercises the case it is about


def reference_wrench(cls, B, lower, upper, wrench):
    """The wrench each allocator must realise, by another route than its own.

    The minimum-norm thrusts ``B^T (B B^T)^-1 tau`` clipped; the largest scale
    ``s`` in [0, 1] of them within the limits, as a linear program (scipy's
    HiGHS); the nearest producible wrench, unique as the projection on a
    convex set, from scipy's BVLS.
    """
    free = B.T @ np.linalg.solve(B @ B.T, wrench)
    if cls is PseudoInverseClipping:
        return B @ np.clip(free, lower, upper)
    if cls is DirectionPreservingScaling:
        scale = linprog([-1.0], A_ub=np.r_[free, -free][:, None], b_ub=np.r_[upper, -lower], bounds=[(0.0, 1.0)])
        return B @ (scale.x[0] * free)
    return B @ lsq_linear(B, wrench, bounds=(lower, upper), method="bvls", tol=1e-14).x


@pytest.mark.parametrize("cls", ALL)
def test_every_allocation_respects_the_limits(cls, layout, rng):
    B, lower, upper = layout
    allocator = cls(B, lower, upper)
    for _ in range(20):
        wrench = rng.normal(size=6) * 100
        allocation = allocator.allocate(wrench)
        assert np.all(allocation.thrusts >= lower) and np.all(allocation.thrusts <= upper)
        assert allocation.saturated.any()
        expected = reference_wrench(cls, B, lower, upper, wrench)
        # the bounded solution to 1e-7 of the limits' scale (module docstring; measured: 1e-8); the others
        # to round-off: two pseudo-inverses of a B of condition ~10-100 on thrusts ~10 N, 8 terms per
        # entry, ~1e-12 (measured: 7e-13; the linear program lands on the same vertex, 5e-14)
        tolerance = 1e-7 * 10 if cls is BoundedLeastSquares else 1e-11
        np.testing.assert_allclose(allocation.realised_wrench, expected, rtol=0, atol=tolerance)
        np.testing.assert_allclose(allocation.unrealised_wrench, wrench - expected, rtol=0, atol=tolerance)


def test_scaling_keeps_the_direction(layout, rng):
    B, lower, upper = layout
    allocator = DirectionPreservingScaling(B, lower, upper)
    for _ in range(20):
        wrench = rng.normal(size=6) * rng.uniform(1, 200)
        realised = allocator.allocate(wrench).realised_wrench
        scale = realised @ wrench / (wrench @ wrench)
        assert 0 < scale <= 1 + 1e-12
        np.testing.assert_allclose(realised, scale * wrench, atol=1e-10 * np.abs(wrench).max())
    clipped = PseudoInverseClipping(B, lower, upper).allocate(wrench).realised_wrench
    assert np.abs(clipped - (clipped @ wrench / (wrench @ wrench)) * wrench).max() > 1e-3  # clipping turns it


def test_bounded_least_squares_finds_the_nearest_wrench(layout, rng):
    """Against scipy's lsq_linear (BVLS, an independent active-set solver) on the same bounded problem,
    and no worse than the two pseudo-inverse allocations."""
    B, lower, upper = layout
    bounded = BoundedLeastSquares(B, lower, upper)
    others = [PseudoInverseClipping(B, lower, upper), DirectionPreservingScaling(B, lower, upper)]
    for _ in range(20):
        wrench = rng.normal(size=6) * 60
        error = np.linalg.norm(bounded.allocate(wrench).unrealised_wrench)
        reference = lsq_linear(B, wrench, bounds=(lower, upper), method="bvls", tol=1e-14)
        assert error == pytest.approx(np.linalg.norm(B @ reference.x - wrench), rel=1e-6, abs=1e-6)
        for other in others:
            assert error <= np.linalg.norm(other.allocate(wrench).unrealised_wrench) + 1e-6


def test_bounded_least_squares_then_minimises_the_thrust(rng):
    """Two identical thrusters side by side: any split produces the wrench; the smallest is the even one."""
    B = np.zeros((6, 3))
    B[0] = [1, 1, 0]
    B[1] = [0, 0, 1]
    allocation = BoundedLeastSquares(B, [-10, -10, -10], [10, 10, 2]).allocate([12, 5, 0, 0, 0, 0])
    np.testing.assert_allclose(allocation.thrusts, [6, 6, 2], atol=1e-7)
    np.testing.assert_allclose(allocation.unrealised_wrench, [0, 3, 0, 0, 0, 0], atol=1e-7)
    np.testing.assert_array_equal(allocation.saturated, [False, False, True])


def test_wrench_weights_choose_what_to_give_up():
    B = np.array([[1.0], [1.0], [0], [0], [0], [0]])  # one thruster pushing surge and sway alike
    heavy_surge = BoundedLeastSquares(B, [-10], [10], wrench_weights=[100, 1, 1, 1, 1, 1]).allocate([4, 0, 0, 0, 0, 0])
    assert heavy_surge.thrusts[0] == pytest.approx(4 * 100**2 / (100**2 + 1), rel=1e-7)


@pytest.mark.parametrize("cls", ALL)
def test_a_failed_thruster_takes_no_part(cls, layout, rng):
    B, lower, upper = layout
    lower, upper = lower.copy(), upper.copy()
    lower[3] = upper[3] = 0.0
    allocation = cls(B, lower, upper).allocate(B @ rng.uniform(-0.5, 0.5, 8))
    assert allocation.thrusts[3] == 0.0 and not allocation.saturated[3]


def test_pseudo_inverse_clipping_is_uuv_simulators_thruster_manager():
    """RexROV's manager: f = clip(pinv(TAM) tau, +-2000) in the FLU base link (thruster_manager.py);
    the same wrench in FRD through the work-class ROV's thrusters gives the same thrusts."""
    tam = np.array(yaml.safe_load(TAM.read_text())["tam"])
    rov = uvms_pin.load("workclass_rov")
    allocator = PseudoInverseClipping.for_robot(rov)
    flip = np.diag([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
    for tau_flu in ([800, 0, 0, 0, 0, 0], [3000, -1500, 2500, 300, -800, 1200], [0, 0, 0, 0, 0, 2000]):
        expected = np.clip(np.linalg.pinv(tam) @ tau_flu, -2000, 2000)
        # TAM.yaml's entries below 1e-3 are zeroed: the thrusts agree to ~1e-3 of their size
        np.testing.assert_allclose(
            allocator.allocate(flip @ tau_flu).thrusts, expected, rtol=0, atol=2e-3 * max(1.0, np.abs(expected).max())
        )


def test_odin_saturates_on_the_paper_square_runs_first_command(odin):
    """625 N of surge against four horizontal thrusters at 45 deg and 100 N: at most 4 x 100 cos 45 = 283 N."""
    allocation = BoundedLeastSquares.for_robot(odin).allocate([625, 0, 0, 0, 0, 0])
    assert allocation.realised_wrench[0] == pytest.approx(400 * np.cos(np.pi / 4), rel=1e-7)
    assert allocation.unrealised_wrench[0] == pytest.approx(625 - 400 * np.cos(np.pi / 4), rel=1e-7)


# -- the actuation path -------------------------------------------------------------------------
def test_actuation_allocates_clips_the_arm_and_inverts_the_thrusters(odin, rng):
    actuation = Actuation(odin)
    assert actuation.state_size == 8 and actuation.slices[3] == slice(3, 4)
    tau = np.r_[30.0, -20.0, 15.0, 2.0, -3.0, 4.0, 35.0, -5.0]  # joint 1 beyond its 20 N m
    command = actuation.command(tau)
    np.testing.assert_array_equal(command.joint_torques, [20.0, -5.0])
    np.testing.assert_allclose(command.tau[:6], tau[:6], atol=1e-6)  # a feasible wrench
    np.testing.assert_allclose(command.unrealised, tau - command.tau, atol=1e-12)
    assert command.unrealised[6] == pytest.approx(15.0)
    # the commands hold the allocated thrusts once the rotors settle
    state = actuation.steady_state(command.commands)
    np.testing.assert_allclose(actuation.state_rate(state, command.commands), 0.0, atol=1e-9)
    np.testing.assert_allclose(actuation.thrusts(state, command.commands), command.thrusts, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(
        actuation.generalized_force(command.thrusts, command.joint_torques), command.tau, atol=1e-12
    )
    # from rest the rotors lag: nothing yet, and a spin-up towards the commands
    rest = np.zeros(actuation.state_size)
    np.testing.assert_array_equal(actuation.thrusts(rest, command.commands), 0.0)
    np.testing.assert_allclose(actuation.state_rate(rest, command.commands), command.commands / 0.1)


@pytest.mark.parametrize("name", sorted(ALLOCATORS))
def test_actuation_takes_an_allocator_by_name(odin, name):
    assert type(Actuation(odin, name).allocator).name == name


BAD_ALLOCATORS = {
    "lower_above_upper": (
        lambda B: BoundedLeastSquares(B, [1, -1], [0, 1]),
        errors.ParameterError,
        r"BoundedLeastSquares: lower\[0\] = 1.0: is above upper\[0\] = 0 N",
    ),
    "limits_of_the_wrong_size": (
        lambda B: PseudoInverseClipping(B, [-1], [1]),
        errors.ParameterError,
        r"PseudoInverseClipping: lower = \[-1\]: must be 2 thrust limits",
    ),
    "range_without_zero": (
        lambda B: DirectionPreservingScaling(B, [1, -1], [2, 1]),
        errors.ParameterError,
        r"limits\[0\] = \(1.0, 2.0\): must contain 0 for a pseudo-inverse allocation",
    ),
    "no_thrusters": (
        lambda B: PseudoInverseClipping(np.zeros((6, 0)), [], []),
        errors.ParameterError,
        r"matrix = \(6, 0\): has no columns",
    ),
    "wrench_of_the_wrong_size": (
        lambda B: PseudoInverseClipping(B, [-1, -1], [1, 1]).allocate([1, 2, 3]),
        errors.StateError,
        r"PseudoInverseClipping.allocate: wrench = \[1, 2, 3\]: has 3 values, expected 6",
    ),
    "nan_wrench": (
        lambda B: BoundedLeastSquares(B, [-1, -1], [1, 1]).allocate([np.nan, 0, 0, 0, 0, 0]),
        errors.StateError,
        r"wrench = .*: has a NaN or infinite entry",
    ),
    "non_positive_weight": (
        lambda B: BoundedLeastSquares(B, [-1, -1], [1, 1], wrench_weights=[1, 1, 0, 1, 1, 1]),
        errors.ParameterError,
        r"wrench_weights = .*: must all be > 0",
    ),
}


@pytest.mark.parametrize("build,error,message", BAD_ALLOCATORS.values(), ids=BAD_ALLOCATORS.keys())
def test_bad_allocator_input(build, error, message):
    with pytest.raises(error, match=message):
        build(np.eye(6, 2))


def test_actuation_needs_thrusters_and_a_known_allocator(odin):
    bare = uvms_pin.Robot(odin.model, odin.hydrodynamics, odin.end_effector_frame, name="bare")
    with pytest.raises(errors.ParameterError, match=r"Actuation: robot = 'bare': has no thrusters"):
        Actuation(bare)
    with pytest.raises(
        errors.ParameterError,
        match=r"Actuation: allocator = 'least_squares': must be one of .*; did you mean 'bounded_least_squares'",
    ):
        Actuation(odin, "least_squares")
    with pytest.raises(
        errors.ParameterError,
        match=r"Actuation: allocator = \(6, 2\): must be an Allocator for this robot's 8 thrusters",
    ):
        Actuation(odin, PseudoInverseClipping(np.eye(6, 2), [-1, -1], [1, 1]))
    with pytest.raises(errors.StateError, match=r"Actuation.command: tau = .*: has 6 values, expected 8"):
        Actuation(odin).command(np.zeros(6))


# -- bad input ---------------------------------------------------------------------------------------


PART_CASES = {
    "allocator_matrix_a_string": (
        lambda r: PseudoInverseClipping("B", [0], [1]),
        errors.ParameterError,
        "matrix = 'B'",
    ),
}


@pytest.mark.parametrize("call,error,field", PART_CASES.values(), ids=PART_CASES.keys())
def test_bad_part(odin, call, error, field):
    with refused(error, field):
        call(odin)


# -- reproducibility ---------------------------------------------------------------------------------
# ProxSuite's vectorised builds (AVX2, AVX-512) give answers whose last bits depend on where the
# solver's workspace lies in memory, so the bounded least-squares allocator was not reproducible;
# :func:`uvms_pin.actuation.allocation._proxqp` loads the baseline build. The tests below hold the
# allocator to the same bits (test_simulation.py holds a whole thruster run, in fresh processes).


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


def test_solver_failure_names_the_wrench(odin):
    """A QP stopped at its iteration limit raises AllocationError naming the stage and the wrench asked for."""
    allocator = BoundedLeastSquares.for_robot(odin)
    allocator._problems[
        0
    ].settings.max_iter = 1  # one iteration cannot reach the 1e-10 tolerance on a saturated command
    wrench = np.array([900.0, -300.0, 250.0, 40.0, -30.0, 60.0])
    with pytest.raises(AllocationError, match=r"PROXQP_MAX_ITER_REACHED, nearest wrench stage") as caught:
        allocator.allocate(wrench)
    assert caught.value.field == "wrench"
    assert caught.value.value == wrench.tolist()
