"""Region objectives (eqs. 9-12), their potentials (13-22) and bad regions."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import box_b, refused

from uvms_pin import errors
from uvms_pin.regions import (
    Box,
    CustomRegion,
    Ellipsoid,
    HalfSpace,
    Intersection,
    RegionSet,
    RepulsiveSphere,
    Sphere,
)


def all_regions():
    return [
        Sphere([1.0, 2.0, 3.0], 0.5, gain=2.0, name="sphere"),
        Sphere([5.5, 5.3], 0.1, ("x", "z"), 2.0, "circle"),
        Box([5.5, 5.3], [0.1, 0.2], ("x", "z"), 2.5, "box"),
        HalfSpace([0.0, 0.0, 1.0], [0.0, 0.0, 4.0], gain=3.0, name="max depth"),
        Ellipsoid([1.0, 0.0, 2.0], [[0.5, 0.1, 0.0], [0.0, 0.3, 0.0], [0.0, 0.1, 0.8]], gain=1.5, name="ellipsoid"),
        RepulsiveSphere([3.0, 2.5], 0.9, ("x", "z"), 500.0, "zone"),
        Box([0.0, 0.1], [0.05, 0.05], ("phi", "theta"), 50.0, "level"),
        Intersection(Sphere([0, 0, 0], 1.0, name="a"), Sphere([1.5, 0, 0], 1.0, name="b"), name="lens"),
        CustomRegion(
            lambda y: y[0] ** 2 + 2 * y[1] ** 4 - 1.0,
            lambda y: np.array([2 * y[0], 8 * y[1] ** 3]),
            ("y", "z"),
            [[0.3, 0.2]],
            4.0,
            "custom",
        ),
    ]


@pytest.mark.parametrize("region", all_regions(), ids=lambda r: r.name)
def test_gradients_match_finite_differences(region, rng):
    h = 1e-6  # f is a polynomial of degree <= 4 with O(10) coefficients: error ~1e-10
    for _ in range(10):
        x = np.r_[rng.uniform(-1, 7, 3), rng.uniform(-0.5, 0.5, 3)]
        for objective in region.objectives:
            numeric = np.array([(objective.value(x + h * e) - objective.value(x - h * e)) / (2 * h) for e in np.eye(6)])
            np.testing.assert_allclose(objective.gradient(x), numeric, rtol=1e-6, atol=1e-6)
            numeric = np.array(
                [(objective.potential(x + h * e) - objective.potential(x - h * e)) / (2 * h) for e in np.eye(6)]
            )
            scale = max(1.0, np.abs(numeric).max())
            np.testing.assert_allclose(objective.potential_gradient(x), numeric, rtol=1e-6, atol=1e-6 * scale)


def test_paper_objective_functions():
    x = np.array([5.7, 9.0, 5.0, 0.3, -0.2, 1.0])
    # eq. 11: (x - x_o)^2 - eps^2 on x and z only
    box = Box([5.5, 5.3], [0.1, 0.1], ("x", "z"), 2.5)
    np.testing.assert_allclose(box.values(x), [0.2**2 - 0.01, 0.3**2 - 0.01])
    # eq. 15: P = k/2 max(0, f)^2 ; eq. 19: k max(0, f) df/dx
    assert box.potential(x) == pytest.approx(1.25 * ((0.04 - 0.01) ** 2 + (0.09 - 0.01) ** 2))
    np.testing.assert_allclose(box.potential_gradient(x), [2.5 * 0.03 * 0.4, 0, 2.5 * 0.08 * -0.6, 0, 0, 0])
    # eq. 9 on x-z, eq. 12 (repulsive)
    assert Sphere([5.5, 5.3], 0.1, ("x", "z")).values(x)[0] == pytest.approx(0.04 + 0.09 - 0.01)
    assert RepulsiveSphere([5.5, 5.3], 0.9, ("x", "z")).values(x)[0] == pytest.approx(0.81 - 0.13)


def test_potential_is_zero_inside_and_positive_outside():
    for region in all_regions():
        for objective in region.objectives:
            assert objective.potential(np.full(6, 100.0)) > 0 or objective.value(np.full(6, 100.0)) <= 0
    box = Box([0.0], [1.0], ("x",))
    assert box.contains(np.zeros(6)) and box.potential(np.r_[0.5, np.zeros(5)]) == 0


def test_region_set_matches_its_objectives(rng):
    regions = [r for r in all_regions() if r.name not in {"level"}]
    region_set = RegionSet(regions, "vehicle")
    for _ in range(10):
        x = np.r_[rng.uniform(-1, 7, 3), rng.uniform(-0.5, 0.5, 3)]
        P, gradient, values, potentials = region_set.evaluate(x)
        # the stack at once and each objective on its own: the same kernel, summed in another order
        assert P == pytest.approx(sum(o.potential(x) for o in region_set.objectives), rel=1e-12)
        np.testing.assert_allclose(potentials, [o.potential(x) for o in region_set.objectives], rtol=1e-12)
        assert P == pytest.approx(potentials.sum(), rel=1e-12)
        np.testing.assert_allclose(
            gradient, sum(o.potential_gradient(x) for o in region_set.objectives), rtol=1e-12, atol=1e-12
        )
        np.testing.assert_allclose(values, [o.value(x) for o in region_set.objectives], rtol=1e-12, atol=1e-12)


def test_distances():
    box = Box([0.0, 0.0], [1.0, 1.0], ("x", "z"))
    assert box.distance(np.array([4.0, 0, 5.0, 0, 0, 0])) == pytest.approx(5.0)  # (3, 4) off the corner
    assert Sphere([0, 0, 0], 1.0).distance(np.array([3.0, 0, 0, 0, 0, 0])) == pytest.approx(2.0)
    assert RepulsiveSphere([0, 0, 0], 1.0).distance(np.array([0.25, 0, 0, 0, 0, 0])) == pytest.approx(0.75)
    assert HalfSpace([0, 0, 2.0], [0, 0, 4.0]).distance(np.array([0, 0, 4.5, 0, 0, 0])) == pytest.approx(0.5)
    report = RegionSet([box], "vehicle").report(np.array([4.0, 0, 5.0, 0, 0, 0]))
    assert report[0].name == "box" and not report[0].inside and report[0].distance == pytest.approx(5.0)


def test_unknown_axis():
    with pytest.raises(errors.RegionError, match="box: axes = 'w': is not an axis"):
        Box([0.0], [1.0], ("w",), name="box")


def test_wrong_dimension():
    with pytest.raises(errors.RegionError, match=r"circle: center = \[1.0, 2.0, 3.0\]: has 3 values, expected 2"):
        Sphere([1.0, 2.0, 3.0], 0.1, ("x", "z"), name="circle")


@pytest.mark.parametrize("gain", [0.0, -1.0, float("nan"), "big"])
def test_gain_must_be_positive(gain):
    with pytest.raises(errors.GainError, match="gain = .*must be a positive number"):
        Sphere([0, 0, 0], 1.0, gain=gain, name="s")


def test_negative_size():
    with pytest.raises(errors.RegionError, match="radius = -0.1: must be >= 0"):
        Sphere([0, 0, 0], -0.1)
    with pytest.raises(errors.RegionError, match="half_widths = .*must be >= 0"):
        Box([0, 0], [0.1, -0.1], ("x", "z"))


def test_custom_region_with_a_wrong_gradient():
    with pytest.raises(errors.RegionError, match="bad: gradient = .*disagrees with finite differences"):
        CustomRegion(lambda y: y[0] ** 2 - 1, lambda y: np.array([y[0]]), ("x",), [[0.7]], name="bad")


def test_empty_intersection_cannot_be_reached():
    with pytest.raises(
        errors.UnreachableRegionError, match=r"lens: regions = \['a', 'b'\]: its parts \(a, b\) have no common point"
    ):
        Intersection(Sphere([0, 0, 0], 1.0, name="a"), Sphere([3, 0, 0], 1.0, name="b"), name="lens")


def test_objective_names_must_be_distinct():
    with pytest.raises(errors.RegionError, match="names two objectives"):
        RegionSet([Sphere([0, 0, 0], 1.0, name="s"), Sphere([1, 0, 0], 1.0, name="s")], "vehicle")


def test_empty_intersection_of_half_spaces_is_found():
    # Two half-spaces (no centre to start from): z >= 5 and z <= 4 share no point.
    below, above = HalfSpace([0, 0, -1], [0, 0, 5], name="below 5"), HalfSpace([0, 0, 1], [0, 0, 4], name="above 4")
    with pytest.raises(errors.UnreachableRegionError, match=r"slab: .*have no common point"):
        Intersection(below, above, name="slab")
    Intersection(HalfSpace([0, 0, -1], [0, 0, 3], name="below 3"), above, name="slab")  # 3 <= z <= 4: fine


def test_attitude_bounds_are_measured_the_short_way_round():
    # A yaw band centred near pi holds psi = -pi + 0.01: 0.06 rad away, not 2 pi - 0.06.
    yaw = Box([np.pi - 0.05], [0.1], ("psi",), 10.0, "heading")
    regions = RegionSet([yaw], "vehicle")
    eta = np.array([0, 0, 0, 0, 0, -np.pi + 0.01])
    assert yaw.contains(eta) and regions.contains(eta)
    assert regions.potential(eta) == 0.0
    outside = eta.copy()
    outside[5] = -np.pi + 0.1  # 0.15 rad from the centre the short way: 0.05 rad out
    assert yaw.distance(outside) == pytest.approx(0.05, abs=1e-12)
    f = 0.15**2 - 0.1**2
    assert regions.potential(outside) == pytest.approx(0.5 * 10.0 * f**2, rel=1e-12)
    assert regions.gradient(outside)[5] == pytest.approx(10.0 * f * 2 * 0.15, rel=1e-12)  # pulls psi back past pi


# -- bad input ---------------------------------------------------------------------------------------


PART_CASES = {
    "box_axes_a_string": (lambda r: _box_of(axes="xz"), errors.RegionError, "axes = 'xz'"),
    "box_axes_none": (lambda r: _box_of(axes=None), errors.RegionError, "axes"),
    "box_gain_a_boolean": (lambda r: _box_of(gain=True), errors.GainError, "gain = True"),
    "box_named_by_a_number": (lambda r: _box_of(name=3), errors.RegionError, "name = 3"),
    "box_centre_of_strings": (lambda r: _box_of(center=["1", "2"]), errors.RegionError, "center = "),
    "sphere_radius_nan": (lambda r: Sphere([1.0, 2.0], float("nan"), ("x", "z")), errors.RegionError, "radius = nan"),
    "empty_intersection": (lambda r: Intersection(), errors.RegionError, "parts"),
    "intersection_of_a_string": (lambda r: Intersection("sphere"), errors.RegionError, "parts[0]"),
    "ellipsoid_semi_axes_a_string": (
        lambda r: Ellipsoid([0.0, 0.0], "round", ("x", "z")),
        errors.RegionError,
        "semi_axes = 'round'",
    ),
    "custom_region_function_not_callable": (
        lambda r: CustomRegion("x**2 - 1", lambda y: 2 * y, ("x",), [[0.0]]),
        errors.RegionError,
        "function = 'str'",
    ),
}


@pytest.mark.parametrize("call,error,field", PART_CASES.values(), ids=PART_CASES.keys())
def test_bad_part(odin, call, error, field):
    with refused(error, field):
        call(odin)


# -- a box, varied one argument at a time ----------------------------------------------------------
def _box_of(**changes):
    arguments = {
        "center": [1.0, 2.0],
        "half_widths": [0.1, 0.1],
        "axes": ("x", "z"),
        "gain": 1.0,
        "name": "b",
        **changes,
    }
    return Box(**arguments)


# -- bad regions: their arguments and the points they are asked about --------------------------------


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
        lambda r: RegionSet([box_b()], "vehicle").evaluate(NAN6),
        errors.StateError,
        "RegionSet(vehicle).evaluate: x = ",
    ),
    "region_set_report_short": (
        lambda r: RegionSet([box_b()], "vehicle").report([0, 0]),
        errors.StateError,
        "RegionSet(vehicle).report: x = [0, 0]",
    ),
    "region_set_report_nan": (
        lambda r: RegionSet([box_b()], "vehicle").report(NAN6),
        errors.StateError,
        "RegionSet(vehicle).report: x = ",
    ),
    "region_set_contains_nan": (
        lambda r: RegionSet([box_b()], "vehicle").contains(NAN6),
        errors.StateError,
        "RegionSet(vehicle).contains: x = ",
    ),
    "box_contains_none": (lambda r: box_b().contains(None), errors.StateError, "b.values: x: is missing"),
    "box_contains_a_string": (lambda r: box_b().contains("abc"), errors.StateError, "b.values: x = 'abc'"),
    "box_contains_nan": (lambda r: box_b().contains(NAN6), errors.StateError, "b.values: x = "),
    "box_values_a_matrix": (lambda r: box_b().values(np.zeros((2, 2))), errors.StateError, "b.values: x = "),
    "box_potential_short": (lambda r: box_b().potential([1, 2, 3]), errors.StateError, "b.potential: x = [1, 2, 3]"),
    "box_potential_gradient_nan": (
        lambda r: box_b().potential_gradient(NAN6),
        errors.StateError,
        "b.potential_gradient: x = ",
    ),
    "box_distance_nan": (lambda r: box_b().distance(NAN6), errors.StateError, "b.distance: x = "),
    "box_distance_rows_nan": (
        lambda r: box_b().distance(np.full((2, 6), np.nan)),
        errors.StateError,
        "b.distance: x = ",
    ),
    "box_distance_rows_of_five": (lambda r: box_b().distance(np.zeros((2, 5))), errors.StateError, "b.distance: x = "),
    "custom_potential_nan": (lambda r: _custom().potential(NAN6), errors.StateError, "custom.potential: x = "),
}


@pytest.mark.parametrize("call,error,field", REGION_CASES.values(), ids=REGION_CASES.keys())
def test_bad_region_or_controller_argument(odin, call, error, field):
    with refused(error, field):
        call(odin)


def _square(y):
    return y[0] ** 2 - 1.0


def _custom(samples=((0.5,),), function=_square, gradient=lambda y: 2.0 * y):
    return CustomRegion(function, gradient, ("x",), samples)


NAN6 = np.full(6, np.nan)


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
