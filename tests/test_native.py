"""The native plant (uvms_pin.native, cpp/) held to the Python path, model by model, state by state.

Tolerance: both paths evaluate the same formulas in double precision, in a
different order (Eigen's products against numba's loops, the LOCAL
Jacobians rotated column by column, the Jacobians' rates read from RNEA's
accelerations less gravity, the buoyancy applied body by body instead of by
Pinocchio's second gravity pass). Each entry of ``M``, ``n`` and ``g`` is a
sum of at most a few hundred products, so the two differ by some hundred
ulps of the largest term: about 1e-14 of it. The acceleration
``M^-1 (tau - n)`` can amplify that by up to cond(M) (6e6 for the Bravo's
light wrist on a 2.6 t vehicle), but only along M's softest directions,
where the acceleration itself is amplified as much: with a generic
right-hand side (random tau), the error relative to the largest
acceleration stays that of the inputs. Measured: at most 2e-14 (every
model, still water and the four currents). ``RELATIVE = 1e-12`` leaves a
factor of about 50 over that, and sits eight orders below any modelling
error (a dropped term changes the result at 1e-4 or more).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ECA_A9_XACRO, MODELS, load_fetched, load_model, random_state

import uvms_pin
from uvms_pin import _native
from uvms_pin.currents import Current, GaussMarkov, Process, Profile, Uniform
from uvms_pin.errors import StateError
from uvms_pin.kernels.potentials import QuadraticStack
from uvms_pin.kernels.potentials import region_control as compiled_region_control
from uvms_pin.native import NativePlant, native_current, quadratic_stack, region_control
from uvms_pin.resources import bundled, bundled_scenarios
from uvms_pin.scenario import load_scenario
from uvms_pin.validation import checked_finite
from uvms_pin.waves import AiryWave

RELATIVE = 1e-12
STATES = 8
_LOADED: dict = {}


def relative_error(native: np.ndarray, python: np.ndarray) -> float:
    """The largest difference, relative to the largest entry of the Python result."""
    return float(np.max(np.abs(native - python)) / np.max(np.abs(python)))


def _rexrov():
    from test_uuv_simulator_descriptions import load_rexrov

    return load_rexrov("rexrov_default")


def _fetched(name: str):
    """RexROV, or the ECA A9 (whose Fossen block has a forward-speed damping D_F)."""
    return _rexrov() if name == "rexrov" else load_fetched(ECA_A9_XACRO)


@pytest.fixture(scope="module", params=(*MODELS, "rexrov", "eca_a9"))
def pair(request):
    """A robot and its native plant, for every bundled model, UUV Simulator's RexROV and the ECA A9."""
    if request.param not in _LOADED:
        robot = _fetched(request.param) if request.param in ("rexrov", "eca_a9") else load_model(request.param)
        _LOADED[request.param] = robot, NativePlant(robot)
    return _LOADED[request.param]


class Linear(Current):
    """A current that varies in space and time, ``v_c = v0 + A x + b t``: a flow, gradient and time rate
    per body (the general case of uvms_pin.kernels.Flow)."""

    def __init__(self, rng):
        self.v0, self.A, self.b = rng.normal(0, 0.3, 3), rng.normal(0, 0.05, (3, 3)), rng.normal(0, 0.1, 3)

    def velocity(self, t, position):
        return self.v0 + self.A @ position + self.b * t

    def time_rate(self, t, position):
        return self.b

    def gradient(self, t, position):
        return self.A


def gauss_markov() -> GaussMarkov:
    """UUV Simulator's current with noisy, relaxing processes drawn every 0.5 s for 3 s (then held)."""
    return GaussMarkov(
        Process(0.5, 0.0, 1.0, mu=0.1, noise=0.6),
        Process(0.3, -np.pi, np.pi, mu=0.2, noise=1.0),
        Process(0.0, -0.4, 0.4, mu=0.1, noise=0.4),
        seed=7,
        step=0.5,
        duration=3.0,
    )


def currents(rng):
    """Steady, tabulated in time, stratified in depth, Gauss-Markov, their sum, and a general linear field."""
    flows = {
        "still": None,
        "uniform": Uniform([0.4, -0.3, 0.2]),
        "tabulated": Uniform([[0.0, 0.1, 0.0], [0.5, -0.2, 0.1], [0.2, 0.3, -0.1]], times=[0.0, 1.0, 2.0]),
        "profile": Profile([-5.0, 0.0, 5.0], [[0.3, 0.0, 0.0], [0.1, 0.2, 0.0], [-0.1, 0.1, 0.05]]),
        "gauss_markov": gauss_markov(),
        "linear": Linear(rng),
    }
    flows["sum"] = flows["uniform"] + flows["profile"] + flows["gauss_markov"]
    return flows


FLOWS = ["still", "uniform", "tabulated", "profile", "gauss_markov", "sum", "linear"]


def python_terms(robot, q, zeta, current, t):
    """The reference: the Python evaluation (Terms, numba kernels), which the getters no longer call."""
    return robot.evaluate(q, zeta, t=t, current=current)


@pytest.mark.parametrize("flow", FLOWS)
def test_forward_dynamics_is_the_python_path(pair, rng, flow):
    """Times from before the tables to past them: held ends, segments, and (Gauss-Markov) the drawn span."""
    robot, plant = pair
    current = currents(rng)[flow]
    for _ in range(STATES):
        q, zeta = random_state(robot, rng)
        tau, t = 50.0 * rng.normal(size=robot.nv), float(rng.uniform(-0.5, 3.5))
        python = python_terms(robot, q, zeta, current, t)
        native = plant.forward_dynamics(q, zeta, tau, current=current, t=t)
        assert relative_error(native, python.acceleration(tau)) < RELATIVE
        assert relative_error(plant.bias_forces(q, zeta, current=current, t=t), python.n) < RELATIVE


# -- the native currents --------------------------------------------------------------------------------


def python_rows(current, t, centres):
    """What the Python current gives at time t at each centre: its public protocol, point by point."""
    return tuple(
        np.array([getattr(current, method)(t, p) for p in centres]) for method in ("velocity", "time_rate", "gradient")
    )


def native_rows(current, t, centres):
    rows = np.empty((len(centres), 3)), np.empty((len(centres), 3)), np.empty((len(centres), 3, 3))
    native_current(current).rows(t, np.ascontiguousarray(centres, dtype=float), *rows)
    return rows


@pytest.mark.parametrize("flow", ["uniform", "tabulated", "profile", "gauss_markov", "sum"])
def test_a_native_current_gives_the_python_rows(rng, flow):
    """Same operations in the same order (numpy.interp's steps, scipy's PPoly evaluation of the Python side's
    own cubics, the sum's parts in order): measured, the rows agree to the last bit; RELATIVE bounds them.
    The times and depths include the tables' breakpoints and both held ends."""
    current = currents(rng)[flow]
    breakpoints = [-5.0, 0.0, 0.5, 1.0, 2.0, 3.0, 5.0]
    for t in [*rng.uniform(-1.0, 4.0, STATES), *breakpoints]:
        centres = np.c_[rng.normal(0.0, 3.0, (len(breakpoints), 2)), rng.permutation(breakpoints)]
        centres[0, 2] = rng.uniform(-8.0, 8.0)
        for native, python in zip(native_rows(current, t, centres), python_rows(current, t, centres)):
            np.testing.assert_allclose(native, python, rtol=0, atol=RELATIVE * max(np.max(np.abs(python)), 1.0))
    assert native_current(current).uniform == current.uniform


def test_the_gauss_markov_current_moves_as_drawn(rng):
    """Not a constant in disguise: within the drawn span the velocity changes, its time rate is its
    derivative (central difference with h = 1e-6 s: truncation h^2 |v^(3)| / 6 < 1e-11 and rounding
    1e-16 / h = 1e-10, so 1e-7 m/s^2 is loose), and past the span it holds the last draw at zero rate."""
    current = gauss_markov()
    h, centre = 1e-6, np.zeros((1, 3))
    for t in rng.uniform(0.1, 2.9, STATES):
        rate = native_rows(current, t, centre)[1]
        ahead, behind = native_rows(current, t + h, centre)[0], native_rows(current, t - h, centre)[0]
        np.testing.assert_allclose(rate, (ahead - behind) / (2 * h), rtol=0, atol=1e-7)
        assert np.linalg.norm(rate) > 1e-3
    held = native_rows(current, 10.0, centre)
    np.testing.assert_array_equal(held[0], native_rows(current, 3.0, centre)[0])
    np.testing.assert_array_equal(held[1], 0.0)


def test_the_plant_reads_the_current_at_the_python_body_centres(pair, rng):
    """The centres from X_b's blocks (cpp/plant.cpp) against Terms.body_positions (Pinocchio's frames): one
    rotation and a sum per centre on the same placements, so rounding at the scale of the largest coordinate."""
    robot, plant = pair
    for _ in range(STATES):
        q, _ = random_state(robot, rng)
        expected = robot.evaluate(q).body_positions
        np.testing.assert_allclose(plant.body_centres(q), expected, rtol=0, atol=RELATIVE * np.max(np.abs(expected)))


class Steady(Uniform):
    """A subclass of a built-in current: it may override anything, so it keeps the Python path."""


def test_only_the_built_in_currents_have_a_native_twin(rng):
    wave = AiryWave(height=0.5, period=6.0)
    assert native_current(Uniform([0.1, 0.0, 0.0])) is not None
    for current in (Linear(rng), Steady([0.1, 0.0, 0.0]), wave, Uniform([0.1, 0.0, 0.0]) + wave, [0.1, 0.0, 0.0]):
        assert native_current(current) is None


def test_a_native_current_is_made_once_per_current():
    current = Profile([0.0, 5.0], [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0]])
    assert native_current(current) is native_current(current)


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: _native.UniformCurrent(np.array([0.0, 0.0]), np.zeros((2, 3))), "times"),
        (lambda: _native.UniformCurrent(np.zeros(0), np.zeros((2, 3))), "velocity"),
        (lambda: _native.ProfileCurrent(np.array([0.0, 1.0]), np.zeros((3, 3))), "depths"),
        (lambda: _native.GaussMarkovCurrent(np.array([0.0, 1.0]), np.zeros((2, 4, 3)), np.zeros(3)), "cubics"),
        (lambda: _native.SumCurrent([]), "parts"),
    ],
)
def test_a_native_current_refuses_a_table_it_cannot_read(build, field):
    with pytest.raises(_native.InputError, match=field):
        build()


def test_terms_are_the_python_path(pair, rng):
    robot, plant = pair
    for _ in range(STATES):
        q, _ = random_state(robot, rng)
        assert relative_error(plant.mass_matrix(q), robot.mass_matrix(q)) < RELATIVE
        assert relative_error(plant.restoring_forces(q), robot.restoring_forces(q)) < RELATIVE


def test_the_acceleration_solves_the_equation_of_motion(pair, rng):
    """Independent of the Python path: M zeta_dot + n = tau, from the native M and n."""
    robot, plant = pair
    q, zeta = random_state(robot, rng)
    tau = 50.0 * rng.normal(size=robot.nv)
    zeta_dot = plant.forward_dynamics(q, zeta, tau)
    residual = plant.mass_matrix(q) @ zeta_dot + plant.bias_forces(q, zeta) - tau
    assert np.max(np.abs(residual)) < RELATIVE * np.max(np.abs(tau))


def test_a_plant_in_still_water_at_rest_feels_only_weight_and_buoyancy(pair, rng):
    """n(q, 0) = g(q): the bias's buoyancy (body by body) is the gravity pass of the displaced-fluid model."""
    robot, plant = pair
    q, _ = random_state(robot, rng)
    assert relative_error(plant.bias_forces(q, np.zeros(robot.nv)), plant.restoring_forces(q)) < RELATIVE


@pytest.fixture(scope="module")
def odin_pair():
    robot = uvms_pin.load()
    return robot, NativePlant(robot)


def test_lists_and_other_floats_are_taken_as_the_python_path_takes_them(odin_pair, rng):
    robot, plant = odin_pair
    q, zeta = random_state(robot, rng)
    tau = rng.normal(size=robot.nv).astype(np.float32)
    converted = plant.forward_dynamics(q.tolist(), list(zeta), tau)
    np.testing.assert_array_equal(converted, plant.forward_dynamics(q, zeta, tau.astype(float)))
    assert relative_error(converted, robot.forward_dynamics(q.tolist(), list(zeta), tau)) < RELATIVE


def _bad_inputs(robot, rng):
    q, zeta = random_state(robot, rng)
    tau = rng.normal(size=robot.nv)
    with_nan = zeta.copy()
    with_nan[2] = np.nan
    skewed = q.copy()
    skewed[3:7] *= 1.01
    far = q.copy()
    far[0] = 2e9
    return {
        "short q": (q[:-1], zeta, tau),
        "long zeta": (q, np.r_[zeta, 0.0], tau),
        "tau as a matrix": (q, zeta, np.tile(tau, (2, 1))),
        "NaN in zeta": (q, with_nan, tau),
        "infinite tau": (q, zeta, np.full(robot.nv, np.inf)),
        "quaternion off unit norm": (skewed, zeta, tau),
        "far from the origin": (far, zeta, tau),
        "strings": (q, zeta, ["a"] * robot.nv),
        "None": (None, zeta, tau),
        "overflow": (q, np.full(robot.nv, 1e200), tau),
    }


@pytest.mark.parametrize(
    "case",
    [
        "short q",
        "long zeta",
        "tau as a matrix",
        "NaN in zeta",
        "infinite tau",
        "quaternion off unit norm",
        "far from the origin",
        "strings",
        "None",
        "overflow",
    ],
)
def test_bad_input_gets_the_python_paths_error(odin_pair, rng, case):
    robot, plant = odin_pair
    q, zeta, tau = _bad_inputs(robot, rng)[case]
    with pytest.raises(StateError) as python:
        python_forward_dynamics(robot, q, zeta, tau)
    for native_call in (plant.forward_dynamics, robot.forward_dynamics):  # the getter is the native plant's call
        with pytest.raises(StateError) as native:
            native_call(q, zeta, tau)
        assert native.value.field == python.value.field
        assert native.value.reason == python.value.reason


def test_a_bad_time_or_current_is_refused(odin_pair, rng):
    robot, plant = odin_pair
    q, zeta = random_state(robot, rng)
    with pytest.raises(StateError, match="t = nan"):
        plant.forward_dynamics(q, zeta, zeta, current=Uniform([0.1, 0.0, 0.0]), t=float("nan"))
    with pytest.raises(StateError, match="must be a uvms_pin.currents.Current"):
        plant.bias_forces(q, zeta, current=[0.1, 0.0, 0.0])


def test_the_compiled_plant_refuses_a_flow_of_the_wrong_size(odin_pair, rng):
    robot, plant = odin_pair
    q, zeta = random_state(robot, rng)
    m = len(robot.hydrodynamics.bodies)
    velocity, rate, gradient = np.zeros((m - 1, 3)), np.zeros((m, 3)), np.zeros((m, 3, 3))
    with pytest.raises(_native.InputError, match="one row per hydrodynamic body"):
        plant._plant.forward_dynamics_in_flow(q, zeta, zeta, velocity, rate, gradient, np.empty(robot.nv))
    with pytest.raises(_native.InputError, match="wrong shape"):
        plant._plant.forward_dynamics(q, zeta, zeta, np.empty(robot.nv + 1))


def test_a_plant_is_built_from_a_perturbed_robot_as_it_is(odin_pair, rng):
    """The models are passed whole (Pinocchio's binary archive) and the fluid arrays copied: a perturbed twin's
    plant has the twin's hydrodynamics, and the original's is unchanged."""
    robot, plant = odin_pair
    twin = robot.perturbed(added_mass=1.3, damping=0.7, volume=1.05)
    q, zeta = random_state(robot, rng)
    tau = rng.normal(size=robot.nv)
    twin_plant = NativePlant(twin)
    assert relative_error(twin_plant.forward_dynamics(q, zeta, tau), twin.forward_dynamics(q, zeta, tau)) < RELATIVE
    assert relative_error(plant.forward_dynamics(q, zeta, tau), robot.forward_dynamics(q, zeta, tau)) < RELATIVE
    assert relative_error(twin_plant.forward_dynamics(q, zeta, tau), plant.forward_dynamics(q, zeta, tau)) > 1e-3


# -- the getters ------------------------------------------------------------------------------------------


def python_forward_dynamics(robot, q, zeta, tau):
    """What Robot.forward_dynamics computed before it was native: the evaluation, its result checked."""
    terms = robot.evaluate(q, zeta)
    return checked_finite(terms.acceleration(tau), "Robot.forward_dynamics", "zeta_dot", q=q, zeta=zeta, tau=tau)


@pytest.mark.parametrize("flow", FLOWS)
def test_the_getters_are_the_python_evaluation(pair, rng, flow):
    """Each getter is one native call (or, in a current without a native twin, the evaluation itself)."""
    robot = pair[0]
    current = currents(rng)[flow]
    for _ in range(STATES):
        q, zeta = random_state(robot, rng)
        tau, t = 50.0 * rng.normal(size=robot.nv), float(rng.uniform(-0.5, 3.5))
        python = python_terms(robot, q, zeta, current, t)
        getter = robot.forward_dynamics(q, zeta, tau, current=current, t=t)
        assert relative_error(getter, python.acceleration(tau)) < RELATIVE
        assert relative_error(robot.bias_forces(q, zeta, current=current, t=t), python.n) < RELATIVE
    if flow == "linear":  # no native twin: the very evaluation, to the last bit
        np.testing.assert_array_equal(getter, python.acceleration(tau))


def test_the_state_getters_are_the_python_evaluation(pair, rng):
    """M, g and the task Jacobian J of eq. (4) (|theta| < 1 in random_state: T(Theta) is well away from its
    singularity, so J's entries are of order one and rounding is all that separates the two)."""
    robot = pair[0]
    for _ in range(STATES):
        q, _ = random_state(robot, rng)
        python = robot.evaluate(q)
        assert relative_error(robot.mass_matrix(q), python.M) < RELATIVE
        assert relative_error(robot.restoring_forces(q), python.g) < RELATIVE
        assert relative_error(robot.jacobian(q), python.J) < RELATIVE


def test_the_jacobian_is_the_derivative_of_the_task_positions(rng):
    """Independent of both paths' formulas: J zeta is d/dt [eta; p_e] along q(t) = integrate(q, zeta t), by a
    central difference (h = 1e-6 s: truncation h^2 |x^(3)| / 6 ~ 1e-12, rounding 1e-16 / h = 1e-10; 1e-7)."""
    robot, h = uvms_pin.load(), 1e-6

    def pose(q):
        return np.r_[robot.eta(q), robot.end_effector(q)]

    for _ in range(STATES):
        q, zeta = random_state(robot, rng)
        step = pose(robot.integrate(q, zeta, h)) - pose(robot.integrate(q, zeta, -h))
        step[[3, 4, 5, 9, 10, 11]] = (step[[3, 4, 5, 9, 10, 11]] + np.pi) % (2 * np.pi) - np.pi  # across +-pi
        np.testing.assert_allclose(robot.jacobian(q) @ zeta, step / (2 * h), rtol=0, atol=1e-7)


def test_the_getters_describe_the_robot_they_are_called_on(rng):
    """A perturbed twin, a copy, and a robot whose hydrodynamics are replaced each get a plant of their own."""
    robot = uvms_pin.load()
    q, zeta = random_state(robot, rng)
    tau = rng.normal(size=robot.nv)
    before = robot.forward_dynamics(q, zeta, tau)
    twin = robot.perturbed(added_mass=1.3, damping=0.7, volume=1.05)
    assert twin.native_plant is not robot.native_plant and robot.copy().native_plant is not robot.native_plant
    assert relative_error(twin.forward_dynamics(q, zeta, tau), python_forward_dynamics(twin, q, zeta, tau)) < RELATIVE
    robot.hydrodynamics = twin.hydrodynamics
    changed = robot.forward_dynamics(q, zeta, tau)
    assert relative_error(changed, python_forward_dynamics(robot, q, zeta, tau)) < RELATIVE
    assert relative_error(changed, before) > 1e-3


@pytest.mark.parametrize(
    ("getter", "field"),
    [("mass_matrix", "q"), ("restoring_forces", "q"), ("jacobian", "q"), ("bias_forces", "zeta")],
)
def test_a_getter_names_itself_in_its_errors(odin_pair, rng, getter, field):
    robot = odin_pair[0]
    q, zeta = random_state(robot, rng)
    bad_q, bad_zeta = (q[:-1], zeta) if field == "q" else (q, np.r_[zeta, 0.0])
    with pytest.raises(StateError) as caught:
        getattr(robot, getter)(*((bad_q, bad_zeta) if getter == "bias_forces" else (bad_q,)))
    assert caught.value.field == field and f"Robot.{getter}" in str(caught.value)


# -- the region control law ---------------------------------------------------------------------------------


def random_stack(rng, m: int) -> QuadraticStack:
    """``m`` objectives of every kind distance_excess tells apart, each with either potential shape."""
    A, b, d = np.zeros((m, 6, 6)), np.zeros((m, 6)), np.zeros(m)
    for j in range(m):
        kind = j % 5
        axes = rng.choice(6, size=rng.integers(1, 4), replace=False)
        if kind == 0:  # a plane
            b[j], d[j] = rng.normal(size=6), rng.normal()
        elif kind in (1, 2):  # an ellipsoid, or a box axis
            A[j][axes, axes] = rng.uniform(0.5, 4.0, axes.size) if kind == 1 else 1.0
            d[j] = -rng.uniform(0.1, 1.0)
        elif kind == 3:  # a point
            A[j][axes, axes] = rng.uniform(0.5, 4.0, axes.size)
        else:  # the outside of a sphere
            A[j][axes, axes] = -1.0
            d[j] = rng.uniform(0.5, 2.0)
    c = rng.normal(0.0, 0.5, (m, 6))
    return QuadraticStack(A, b, c, d, rng.uniform(1.0, 50.0, m), rng.integers(0, 2, m).astype(np.int64))


def _stacks(rng):
    """The stacks of every bundled scenario's controller, and random ones."""
    for name in bundled_scenarios():
        controller = load_scenario(bundled("scenarios", f"{name}.toml")).controller
        yield name, controller.vehicle_regions.quadratic_stack, controller.end_effector_regions.quadratic_stack
    for m in (1, 5, 10):
        yield f"random {m}", random_stack(rng, m), random_stack(rng, m)


def test_region_control_is_the_compiled_law(rng):
    """Both follow the same operations in the same order: they agree to rounding, far inside RELATIVE."""
    for name, vehicle, end_effector in _stacks(rng):
        native_vehicle, native_end_effector = quadratic_stack(vehicle), quadratic_stack(end_effector)
        active = 0  # states where a potential pushes: the law's region part is exercised, not only K_v and g_c
        for _ in range(STATES):
            nv = int(rng.integers(6, 14))
            zeta, damping, compensation = rng.normal(size=nv), rng.uniform(0, 100, nv), rng.normal(0, 10, nv)
            J, extra = rng.normal(size=(12, nv)), rng.normal(size=12)
            eta, p_e = (
                np.r_[rng.normal(0, 2, 3), rng.uniform(-4, 4, 3)],
                np.r_[rng.normal(0, 2, 3), rng.uniform(-4, 4, 3)],
            )
            arguments = (zeta, J, eta, p_e, damping, compensation)
            expected = compiled_region_control(*arguments, vehicle, end_effector, extra)
            native = region_control(*arguments, native_vehicle, native_end_effector, extra)
            assert relative_error(native, expected) < RELATIVE, name
            active += not np.allclose(expected, compensation - damping * zeta - J.T @ extra, rtol=0, atol=1e-9)
        assert active > 0, name


def test_region_control_refuses_a_jacobian_of_the_wrong_size(rng):
    stack = quadratic_stack(random_stack(rng, 2))
    with pytest.raises(_native.InputError, match="J \\(12, nv\\)"):
        region_control(
            np.zeros(8),
            np.zeros((12, 7)),
            np.zeros(6),
            np.zeros(6),
            np.zeros(8),
            np.zeros(8),
            stack,
            stack,
            np.zeros(12),
        )
