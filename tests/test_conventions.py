"""The conventions' helpers (uvms_pin.conventions): the bad arguments they refuse."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_pin import conventions, errors

LIMITS_AND_CONVENTIONS_CASES = {
    "rotation_of_two_angles": (
        lambda r: conventions.rotation_body_to_earth([1, 2]),
        r"rotation_body_to_earth: euler = \[1, 2\]: has 2 values, expected 3",
    ),
    "euler_of_a_string": (lambda r: conventions.euler_from_rotation("R"), r"euler_from_rotation: rotation = 'R'"),
    "euler_of_a_2x2": (
        lambda r: conventions.euler_from_rotation(np.eye(2)),
        r"euler_from_rotation: rotation = .*expected \(3, 3\)",
    ),
    "euler_rates_of_a_string": (lambda r: conventions.euler_rate_matrix("x"), r"euler_rate_matrix: euler = 'x'"),
    "gravity_of_a_string": (
        lambda r: conventions.gravity_in_earth("g"),
        r"gravity_in_earth: g = 'g': must be a number",
    ),
}


@pytest.mark.parametrize("call,field", LIMITS_AND_CONVENTIONS_CASES.values(), ids=LIMITS_AND_CONVENTIONS_CASES.keys())
def test_bad_limits_or_conventions_argument(odin, call, field):
    with pytest.raises(errors.StateError, match=field):
        call(odin)
