"""The actuation pipeline (uvms_pin.actuation): its arguments, allocators and thrusters, and what it refuses."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import uvms_pin
from uvms_pin import errors
from uvms_pin.actuation import Actuation, BoundedLeastSquares, PseudoInverseClipping, thruster_matrix

PART_CASES = {
    "actuation_of_none": (lambda r: Actuation(None), errors.ParameterError, "robot = 'NoneType'"),
    "actuation_allocator_a_number": (lambda r: Actuation(r, 3), errors.ParameterError, "allocator = 'int'"),
    "actuation_allocator_mistyped": (
        lambda r: Actuation(r, "bounded_least_square"),
        errors.ParameterError,
        "did you mean 'bounded_least_squares'",
    ),
    "actuation_command_a_string": (
        lambda r: Actuation(r).command("full ahead"),
        errors.StateError,
        "tau = 'full ahead'",
    ),
}


@pytest.mark.parametrize("call,error,field", PART_CASES.values(), ids=PART_CASES.keys())
def test_bad_part(odin, call, error, field):
    with pytest.raises(error) as caught:
        call(odin)
    assert field in str(caught.value)


# -- allocators and thrusters (finding B10, and the minor ones) ------------------------------------------
@pytest.fixture(scope="module")
def rov():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load("workclass_rov")


def _ones(robot):
    return np.ones(len(robot.thrusters))


ACTUATION_CASES = {
    "limits_of_strings": (
        lambda r: PseudoInverseClipping(r.thruster_matrix(), ["a"] * len(r.thrusters), _ones(r)),
        r"PseudoInverseClipping: lower = \['a'",
    ),
    "complex_limits": (
        lambda r: PseudoInverseClipping(r.thruster_matrix(), -_ones(r) + 1j, _ones(r)),
        r"PseudoInverseClipping: lower = .*complex",
    ),
    "ragged_limits": (
        lambda r: PseudoInverseClipping(r.thruster_matrix(), [[-1.0], [-1.0, -1.0]], _ones(r)),
        r"PseudoInverseClipping: lower = ",
    ),
    "ragged_matrix": (
        lambda r: PseudoInverseClipping([[1.0], [0.0, 1.0]] * 3, [-1.0], [1.0]),
        r"PseudoInverseClipping: matrix = .*rows of equal length",
    ),
    "for_robot_of_none": (
        lambda r: PseudoInverseClipping.for_robot(None),
        r"PseudoInverseClipping: robot = 'NoneType': must be a uvms_pin Robot",
    ),
    "for_robot_with_an_unknown_keyword": (
        lambda r: BoundedLeastSquares.for_robot(r, foo=1),
        r"BoundedLeastSquares\.for_robot: foo = 1: is not a keyword here \(keywords: wrench_weights\)",
    ),
    "for_robot_with_another_allocators_keyword": (
        lambda r: PseudoInverseClipping.for_robot(r, wrench_weights=np.ones(6)),
        r"PseudoInverseClipping\.for_robot: wrench_weights = ",
    ),
    "thruster_matrix_of_none": (
        lambda r: thruster_matrix(None),
        r"thruster_matrix: thrusters: must be a sequence of Thruster",
    ),
    "thruster_matrix_of_numbers": (lambda r: thruster_matrix([1, 2]), r"thruster_matrix: thrusters = \[1, 2\]"),
    "command_clamp_of_three": (
        lambda r: dataclasses.replace(r.thrusters[0], command_clamp=(1, 2, 3)),
        r"thruster '.*' command_clamp = \(1, 2, 3\): must be a pair",
    ),
    "thrust_limits_a_number": (
        lambda r: dataclasses.replace(r.thrusters[0], thrust_limits=5.0),
        r"thruster '.*' thrust_limits = 5\.0: must be a pair",
    ),
    "thrust_limit_nan_says_inf_is_allowed": (
        lambda r: dataclasses.replace(r.thrusters[0], thrust_limits=(np.nan, 1.0)),
        r"<thrustMin> = nan: must be a number or \+-inf, not NaN",
    ),
    "dynamics_none": (
        lambda r: dataclasses.replace(r.thrusters[0], dynamics=None),
        r"thruster '.*' dynamics = 'NoneType': must be a RotorDynamics",
    ),
    "conversion_a_string": (
        lambda r: dataclasses.replace(r.thrusters[0], conversion="basic"),
        r"thruster '.*' conversion = 'str': must be a ThrustConversion",
    ),
    "thruster_id_a_string": (
        lambda r: dataclasses.replace(r.thrusters[0], thruster_id="x"),
        r"<thrusterID> = 'x': must be an integer",
    ),
    "thruster_name_none": (
        lambda r: dataclasses.replace(r.thrusters[0], name=None),
        r"thruster name: must be a string",
    ),
}


@pytest.mark.parametrize("call,field", ACTUATION_CASES.values(), ids=ACTUATION_CASES.keys())
def test_bad_actuation_argument(rov, call, field):
    with pytest.raises(errors.ParameterError, match=field):
        call(rov)


def test_valid_allocators_and_thrusters_keep_working(rov):
    m = len(rov.thrusters)
    unlimited = PseudoInverseClipping(rov.thruster_matrix(), np.full(m, -np.inf), np.full(m, np.inf))
    wrench = np.array([10.0, -5.0, 3.0, 0.5, -0.2, 1.0])
    # unlimited thrusts produce the wrench exactly (B B^+ = I: the ROV's eight thrusters span all six axes)
    np.testing.assert_allclose(unlimited.allocate(wrench).realised_wrench, wrench, atol=1e-9)
    weighted = BoundedLeastSquares.for_robot(rov, wrench_weights=np.ones(6))
    assert weighted.allocate(wrench).thrusts.shape == (m,)
    same = dataclasses.replace(
        rov.thrusters[0], command_clamp=[-1, 1], thruster_id=np.int64(rov.thrusters[0].thruster_id)
    )
    assert same.command_clamp == (-1.0, 1.0) and type(same.thruster_id) is int
