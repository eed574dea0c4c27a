"""Bad input to the regions, the region controller and ``simulate``'s controller protocol.

Adversarial cases in the style of test_fuzz.py: each one asserts the
error's class and that its message names the field at fault, as
``source: field = value``.
The valid edge cases next to them (no regions at all, a NumPy boolean, a
list for a state) must keep working.
"""

from __future__ import annotations

import numpy as np
import pytest

import uvms_pin
from uvms_pin import errors
from uvms_pin.controller import RegionController
from uvms_pin.currents import GaussMarkov
from uvms_pin.regions import Box, CustomRegion, Ellipsoid, RegionSet, RepulsiveSphere, Sphere


def _box(gain: float = 1.0) -> Box:
    return Box([5.5, 5.3], [0.1, 0.1], ("x", "z"), gain, "b")


def _controller(robot, **options) -> RegionController:
    """A controller on one vehicle box, not checked for reachability (the cases are about its arguments)."""
    return RegionController(
        robot, vehicle=[_box()], end_effector=[], damping=(1, 1), check_reachability=False, **options
    )


def _integral(robot) -> RegionController:
    return _controller(robot, integral_gain=1.0, integral_limit=1.0)


def _terms(robot):
    return robot.evaluate(robot.configuration([0.5, 0, 0.5, 0.1, 0.2, 0.3], [-1.6, 1.2]), np.full(robot.nv, 0.1))


def _square(y):
    return y[0] ** 2 - 1.0


def _custom(samples=((0.5,),), function=_square, gradient=lambda y: 2.0 * y):
    return CustomRegion(function, gradient, ("x",), samples)


def _gains(**options):
    return lambda r: RegionController(
        r, vehicle=[], end_effector=[], check_reachability=False, **{"damping": (1, 1), **options}
    )


NAN6 = np.full(6, np.nan)

REGION_CASES = {
    # the finite-difference check of a user gradient may not be skipped
    "custom_samples_none": (
        lambda r: CustomRegion(_square, lambda y: 30.0 * y, ("x",), None),
        errors.RegionError,
        "custom: samples: must be one or more points",
    ),
    "custom_samples_nan": (lambda r: _custom([[np.nan]]), errors.RegionError, "custom: samples = [[nan]]"),
    "custom_samples_inf": (lambda r: _custom([[np.inf]]), errors.RegionError, "custom: samples = [[inf]]"),
    "custom_samples_empty": (lambda r: _custom(np.zeros((0, 1))), errors.RegionError, "custom: samples = []"),
    "custom_samples_a_string": (lambda r: _custom("a"), errors.RegionError, "custom: samples = 'a'"),
    "custom_samples_ragged": (
        lambda r: CustomRegion(lambda y: y @ y - 1, lambda y: 2 * y, ("x", "z"), [[0.1], [0.1, 0.2]]),
        errors.RegionError,
        "custom: samples = ",
    ),
    "custom_samples_3d": (lambda r: _custom(np.zeros((1, 1, 1))), errors.RegionError, "custom: samples = "),
    "custom_gradient_nan": (
        lambda r: _custom(gradient=lambda y: np.array([np.nan])),
        errors.RegionError,
        "custom: gradient = [nan]",
    ),
    "custom_gradient_strings": (lambda r: _custom(gradient=lambda y: ["a"]), errors.RegionError, "custom: gradient = "),
    "custom_function_a_string": (
        lambda r: _custom(function=lambda y: "a"),
        errors.RegionError,
        "custom: function = 'a'",
    ),
    "custom_function_nan": (lambda r: _custom(function=lambda y: np.nan), errors.RegionError, "custom: function = nan"),
    "custom_function_a_vector": (
        lambda r: _custom(function=lambda y: y - 1.0),
        errors.RegionError,
        "custom: function = array([-0.5])",
    ),
    # sizes whose squares overflow a float
    "sphere_radius_1e308": (lambda r: Sphere([0, 0], 1e308, ("x", "z")), errors.RegionError, "sphere: radius = 1e+308"),
    "repulsive_margin_1e200": (
        lambda r: RepulsiveSphere([0, 0], 1.0, ("x", "z"), margin=1e200),
        errors.RegionError,
        "obstacle: margin = 1e+200",
    ),
    "box_half_width_1e200": (
        lambda r: Box([0, 0], [1.0, 1e200], ("x", "z")),
        errors.RegionError,
        "box: half_widths = 1e+200",
    ),
    "ellipsoid_semi_axis_1e200": (
        lambda r: Ellipsoid([0, 0], [1.0, 1e200], ("x", "z")),
        errors.RegionError,
        "ellipsoid: semi_axes = 1e+200",
    ),
    "ellipsoid_ragged_semi_axes": (
        lambda r: Ellipsoid([0, 0], [[1.0], [0, 1.0]], ("x", "z")),
        errors.RegionError,
        "ellipsoid: semi_axes = [[1.0], [0, 1.0]]",
    ),
    # a point that is not 6 finite numbers
    "region_set_evaluate_nan": (
        lambda r: RegionSet([_box()], "vehicle").evaluate(NAN6),
        errors.StateError,
        "RegionSet(vehicle).evaluate: x = ",
    ),
    "region_set_report_short": (
        lambda r: RegionSet([_box()], "vehicle").report([0, 0]),
        errors.StateError,
        "RegionSet(vehicle).report: x = [0, 0]",
    ),
    "region_set_report_nan": (
        lambda r: RegionSet([_box()], "vehicle").report(NAN6),
        errors.StateError,
        "RegionSet(vehicle).report: x = ",
    ),
    "region_set_contains_nan": (
        lambda r: RegionSet([_box()], "vehicle").contains(NAN6),
        errors.StateError,
        "RegionSet(vehicle).contains: x = ",
    ),
    "box_contains_none": (lambda r: _box().contains(None), errors.StateError, "b.values: x: is missing"),
    "box_contains_a_string": (lambda r: _box().contains("abc"), errors.StateError, "b.values: x = 'abc'"),
    "box_contains_nan": (lambda r: _box().contains(NAN6), errors.StateError, "b.values: x = "),
    "box_values_a_matrix": (lambda r: _box().values(np.zeros((2, 2))), errors.StateError, "b.values: x = "),
    "box_potential_short": (lambda r: _box().potential([1, 2, 3]), errors.StateError, "b.potential: x = [1, 2, 3]"),
    "box_potential_gradient_nan": (
        lambda r: _box().potential_gradient(NAN6),
        errors.StateError,
        "b.potential_gradient: x = ",
    ),
    "box_distance_nan": (lambda r: _box().distance(NAN6), errors.StateError, "b.distance: x = "),
    "box_distance_rows_nan": (
        lambda r: _box().distance(np.full((2, 6), np.nan)),
        errors.StateError,
        "b.distance: x = ",
    ),
    "box_distance_rows_of_five": (lambda r: _box().distance(np.zeros((2, 5))), errors.StateError, "b.distance: x = "),
    "custom_potential_nan": (lambda r: _custom().potential(NAN6), errors.StateError, "custom.potential: x = "),
    # booleans are not gains
    "damping_booleans": (_gains(damping=(True, True)), errors.GainError, "RegionController: damping = (True, True)"),
    "damping_numpy_booleans": (
        _gains(damping=np.ones(8, dtype=bool)),
        errors.GainError,
        "RegionController: damping = ",
    ),
    "damping_one_boolean_among_numbers": (
        _gains(damping=[1.0, True]),
        errors.GainError,
        "RegionController: damping = [1.0, True]",
    ),
    "integral_gain_true": (
        _gains(integral_gain=True, integral_limit=1.0),
        errors.GainError,
        "RegionController: integral_gain = True",
    ),
    # the controller's methods take an evaluation, and a state of its own shape
    "torque_of_a_string": (
        lambda r: _controller(r).torque("t"),
        errors.StateError,
        "RegionController.torque: terms = 'str'",
    ),
    "potential_of_none": (
        lambda r: _controller(r).potential(None),
        errors.StateError,
        "RegionController.potential: terms = 'NoneType'",
    ),
    "lyapunov_of_none": (
        lambda r: _controller(r).lyapunov(None),
        errors.StateError,
        "RegionController.lyapunov: terms = 'NoneType'",
    ),
    "lyapunov_rate_of_a_list": (
        lambda r: _controller(r).lyapunov_rate([]),
        errors.StateError,
        "RegionController.lyapunov_rate: terms = 'list'",
    ),
    "record_of_a_string": (
        lambda r: _controller(r).record("t"),
        errors.StateError,
        "RegionController.record: terms = 'str'",
    ),
    "entry_condition_of_a_string": (
        lambda r: _controller(r).entry_conditions()["vehicle:b"]("x"),
        errors.StateError,
        "entry condition vehicle:b: terms = 'str'",
    ),
    "torque_state_of_three": (
        lambda r: _integral(r).torque(_terms(r), np.zeros(3)),
        errors.StateError,
        "RegionController.torque: state = ",
    ),
    "torque_state_of_one": (
        lambda r: _integral(r).torque(_terms(r), np.zeros(1)),
        errors.StateError,
        "RegionController.torque: state = ",
    ),
    "torque_state_a_string": (
        lambda r: _integral(r).torque(_terms(r), "abc"),
        errors.StateError,
        "RegionController.torque: state = 'abc'",
    ),
    "torque_state_without_integral_action": (
        lambda r: _controller(r).torque(_terms(r), np.zeros(12)),
        errors.StateError,
        "RegionController.torque: state = ",
    ),
    "torque_state_a_string_without_integral_action": (
        lambda r: _controller(r).torque(_terms(r), "abc"),
        errors.StateError,
        "RegionController.torque: state = 'abc'",
    ),
    "state_rate_without_integral_action": (
        lambda r: _controller(r).state_rate(_terms(r), np.zeros(12)),
        errors.StateError,
        "RegionController: state_rate",
    ),
    "task_space_attitude_a_string": (
        lambda r: _terms(r).task_space("yes"),
        errors.StateError,
        "Terms.task_space: attitude = 'yes'",
    ),
    "task_space_attitude_one": (lambda r: _terms(r).task_space(1), errors.StateError, "Terms.task_space: attitude = 1"),
    # a time that is not finite is refused by name, not blamed on q
    "forward_dynamics_t_nan": (
        lambda r: r.forward_dynamics(*_state(r), np.zeros(r.nv), current=GaussMarkov(), t=np.nan),
        errors.StateError,
        "Robot.forward_dynamics: t = nan: must be a finite number",
    ),
    "evaluate_t_inf": (
        lambda r: r.evaluate(*_state(r), t=np.inf),
        errors.StateError,
        "Robot.evaluate: t = inf: must be a finite number",
    ),
    "evaluate_t_minus_inf": (
        lambda r: r.evaluate(*_state(r), t=float("-inf")),
        errors.StateError,
        "Robot.evaluate: t = -inf: must be a finite number",
    ),
}


def _state(robot):
    terms = _terms(robot)
    return terms.q, terms.zeta


@pytest.mark.parametrize("call,error,field", REGION_CASES.values(), ids=REGION_CASES.keys())
def test_bad_region_or_controller_argument(odin, call, error, field):
    with pytest.raises(error) as caught:
        call(odin)
    assert field in str(caught.value)


# -- simulate and the controller protocol -----------------------------------------------------
class _Free:
    """A controller of the protocol giving no force; the cases below each break one method."""

    def torque(self, terms, state=None):
        return np.zeros(terms.robot.nv)


def _protocol(**methods):
    return type(
        "Broken", (_Free,), {name: (lambda self, *a, value=value, **k: value) for name, value in methods.items()}
    )()


class _TermsOnly:
    """A stateful controller whose torque forgets the state."""

    def torque(self, terms):
        return np.zeros(terms.robot.nv)

    def initial_state(self):
        return np.zeros(2)

    def state_rate(self, terms, state):
        return np.zeros(2)


class _NoRate(_Free):
    def initial_state(self):
        return np.zeros(2)


SIMULATE_CASES = {
    "initial_state_a_string": (
        _protocol(initial_state="abc"),
        errors.StateError,
        "simulate: controller.initial_state() = 'abc': must return a vector of numbers",
    ),
    "initial_state_a_number": (
        _protocol(initial_state=3.0),
        errors.StateError,
        "simulate: controller.initial_state() = 3.0",
    ),
    "initial_state_a_0d_array": (
        _protocol(initial_state=np.array(1.0)),
        errors.StateError,
        "simulate: controller.initial_state() = array(1.): must return a vector",
    ),
    "initial_state_a_matrix": (
        _protocol(initial_state=np.zeros((2, 2))),
        errors.StateError,
        "simulate: controller.initial_state() = ",
    ),
    "initial_state_nan": (
        _protocol(initial_state=[np.nan]),
        errors.StateError,
        "simulate: controller.initial_state() = [nan]",
    ),
    "stateful_torque_takes_only_terms": (_TermsOnly(), errors.StateError, "simulate: controller.torque = '(terms)'"),
    "stateful_without_state_rate": (_NoRate(), errors.StateError, "simulate: controller.state_rate: is missing"),
    "record_a_list": (_protocol(record=[1.0]), errors.StateError, "simulate: controller.record() = 'list'"),
    "record_a_string_value": (
        _protocol(record={"a": "x"}),
        errors.StateError,
        "simulate: controller.record()['a'] = 'x'",
    ),
    "record_a_vector_value": (
        _protocol(record={"a": [1.0, 2.0]}),
        errors.StateError,
        "simulate: controller.record()['a'] = [1.0, 2.0]",
    ),
    "entry_conditions_a_list": (
        _protocol(entry_conditions=["a"]),
        errors.StateError,
        "simulate: controller.entry_conditions() = 'list'",
    ),
    "entry_condition_not_callable": (
        _protocol(entry_conditions={"vehicle:b": 0.0}),
        errors.StateError,
        "simulate: controller.entry_conditions()['vehicle:b'] = 'float'",
    ),
}


@pytest.mark.parametrize("controller,error,field", SIMULATE_CASES.values(), ids=SIMULATE_CASES.keys())
def test_bad_controller_for_simulate(odin, controller, error, field):
    with pytest.raises(error) as caught:
        uvms_pin.simulate(odin, controller, None, None, 0.1, progress=False)
    assert field in str(caught.value)


@pytest.mark.parametrize("rtol", [1.0, 2.5, 1e308])
def test_a_relative_tolerance_of_one_or_more_is_refused(odin, rtol):
    # with rtol >= 1 any step passes, and the run "diverges" for no reason of its own
    with pytest.raises(errors.StateError, match=r"simulate: rtol = .*: must be below 1"):
        uvms_pin.simulate(odin, None, None, None, 0.1, rtol=rtol, progress=False)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the start's record() sees the same overflow
def test_a_gain_whose_potential_overflows_at_the_start_is_named(odin):
    # k max(0, f) df/dx overflows for k = 1e308 with f = 25 m^2 at the start
    controller = RegionController(
        odin, vehicle=[_box(gain=1e308)], end_effector=[], damping=(35, 0.1), check_reachability=False
    )
    q0 = odin.configuration([0.5, 0, 0.5, 0, 0, 0], [-1.6, 1.2])
    with pytest.raises(
        errors.GainError,
        match=r"simulate: vehicle:b\.x gain = 1e\+308: makes the potential gradient of 'b\.x' overflow",
    ):
        uvms_pin.simulate(odin, controller, q0, None, 0.1, progress=False)


# -- the valid edge cases next to them ------------------------------------------------------------
def test_no_regions_are_trivially_reachable_and_a_run_without_them_holds_still(odin):
    # with gravity compensation and no potential, a start at rest stays at rest
    controller = RegionController(odin, vehicle=[], end_effector=[], damping=(1, 1))
    assert np.array_equal(controller.check_reachability(), odin.neutral_configuration)
    q0 = odin.configuration([0.5, 0, 0.5, 0.1, 0.2, 0.3], [-1.6, 1.2])
    result = uvms_pin.simulate(odin, controller, q0, None, 0.5, progress=False)
    # the only force is g - g: |zeta| stays at round-off (1e-9 is far above it, far below motion)
    assert np.abs(result.zeta).max() < 1e-9
    assert result.entry_times == {}


def test_a_numpy_boolean_and_a_list_state_still_work(odin):
    terms = _terms(odin)
    eta, _p_e, J = terms.task_space(np.True_)
    assert np.array_equal(eta, terms.eta) and J.shape == (12, odin.nv)
    controller = _integral(odin)
    state = np.linspace(-2.0, 2.0, 12)
    assert np.array_equal(controller.torque(terms, state.tolist()), controller.torque(terms, state))
    plain = _controller(odin)  # its own empty initial state is one it takes
    assert np.array_equal(plain.torque(terms, plain.initial_state()), plain.torque(terms))


def test_a_custom_region_checks_its_gradient_at_finite_samples_only():
    # a NaN sample used to skip the check (nan > tol is False); finite ones still catch a wrong gradient
    with pytest.raises(errors.RegionError, match=r"custom: samples = \[\[0\.5\], \[nan\]\]"):
        CustomRegion(_square, lambda y: 30.0 * y, ("x",), [[0.5], [np.nan]])
    with pytest.raises(errors.RegionError, match="custom: gradient = .*disagrees with finite differences"):
        CustomRegion(_square, lambda y: 30.0 * y, ("x",), [[0.5]])
    # a 0-d array is a number for f: f = 2^2 - 1 = 3 outside, P = k/2 f^2 = 4.5 with k = 1
    region = CustomRegion(lambda y: np.array(y[0] ** 2 - 1.0), lambda y: 2.0 * y, ("x",), [[0.5], [2.0]])
    x = np.zeros(6)
    x[0] = 2.0
    assert region.potential(x) == pytest.approx(4.5, rel=1e-12)  # a few float operations: round-off only
    assert not region.contains(x)
