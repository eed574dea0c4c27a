"""Joint limits (uvms_pin.limits) and the conventions' helpers (uvms_pin.conventions).

Bad arguments are refused; valid ones keep their answers.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import odin_text

import uvms_pin
from uvms_pin import conventions, errors, limits
from uvms_pin.report import summary

# -- bad arguments, and valid ones that keep their answers ---------------------------------------------
LIMITS_AND_CONVENTIONS_CASES = {
    "check_within_a_short_q": (
        lambda r: limits.check_within(r, np.zeros(3), source="probe", field="q0"),
        r"probe: q0 = array\(\[0\., 0\., 0\.\]\): has 3 values, expected 9",
    ),
    "excursions_of_strings": (lambda r: limits.excursions(r, "t", "q"), r"excursions: t = 't'"),
    "excursions_of_the_wrong_width": (
        lambda r: limits.excursions(r, np.zeros(3), np.zeros((3, 4))),
        r"excursions: q = .*has shape \(3, 4\), expected \(3, 9\)",
    ),
    "joint_limits_of_none": (
        lambda r: limits.joint_limits(None),
        r"joint_limits: robot = 'NoneType': must be a uvms_pin Robot",
    ),
}


@pytest.mark.parametrize("call,field", LIMITS_AND_CONVENTIONS_CASES.values(), ids=LIMITS_AND_CONVENTIONS_CASES.keys())
def test_bad_limits_or_conventions_argument(odin, call, field):
    with pytest.raises(errors.StateError, match=field):
        call(odin)


def test_limits_and_conventions_keep_their_answers(odin):
    q = odin.configuration(np.zeros(6), [0.5, -0.5])
    report = limits.excursions(odin, np.array([0.0, 1.0]), np.array([q, q]))
    assert all(entry["first_outside"] is None for entry in report.values())
    limits.check_within(odin, list(q), source="probe", field="q0")  # a list is a configuration too
    euler = np.array([0.1, -0.4, 0.3])
    R = conventions.rotation_body_to_earth(list(euler))
    np.testing.assert_allclose(conventions.euler_from_rotation(R), euler, atol=1e-14)  # round trip, to round-off
    np.testing.assert_allclose(
        conventions.euler_from_rotation(np.eye(3, dtype=int)), np.zeros(3), atol=0
    )  # integers convert


def test_a_run_that_leaves_the_joint_limits_is_reported(tmp_path):
    narrow = odin_text().replace('<limit lower="-3.14159" upper="3.14159"', '<limit lower="-1.7" upper="-1.5"', 1)
    robot = uvms_pin.load_string(narrow, source="narrow.urdf")
    q0 = robot.configuration([0.5, 0, 0.5, 0, 0, 0], [-1.6, 1.2])
    zeta0 = np.r_[np.zeros(6), 1.0, 0.0]  # the first joint turns at 1 rad/s: out of [-1.7, -1.5] within 0.1 s
    result = uvms_pin.simulate(robot, None, q0, zeta0, 1.0, progress=False)
    entry = result.metadata["joint_limits"]["arm_joint_1"]
    joint = result.q[:, 7]
    first = result.t[np.argmax(joint > -1.5)]
    assert entry["first_outside"] == pytest.approx(first) and 0 < first < 0.2
    assert entry["largest_excess"] == pytest.approx(joint.max() + 1.5)
    assert result.metadata["joint_limits"]["arm_joint_2"]["first_outside"] is None  # its limits are [-pi, pi]
    assert "arm_joint_1 left [-1.7, -1.5] rad at " in summary(result) and "reported, not enforced" in summary(result)
    reloaded = uvms_pin.SimulationResult.load(result.save(tmp_path / "limits.npz"))
    assert reloaded.metadata["joint_limits"] == result.metadata["joint_limits"]
