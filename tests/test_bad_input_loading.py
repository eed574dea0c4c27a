"""Bad input outside the simulation loop, answered: a link of mass 0 with an
inertia, an ill-conditioned mass matrix, a model path that is not a file, and a result drawn
with a robot that is not the one it was made with.
"""

from __future__ import annotations

import os
import re
import time
import warnings

import numpy as np
import pytest
from conftest import odin_text, scenario_variant, strip_hydrodynamics, write_urdf

from uvms_pin import load
from uvms_pin.errors import DescriptionError, ResultError, ScenarioError
from uvms_pin.loader import ILL_CONDITIONED
from uvms_pin.scenario import load_scenario

ARM_LINK_1_INERTIAL = (
    '<mass value="0.50"/>\n      <inertia ixx="1.0e-4" ixy="0" ixz="0" iyy="5.154167e-3" iyz="0" izz="5.154167e-3"/>'
)


def _inertial_of(text: str, link: str) -> str:
    """The ``<inertial>...</inertial>`` block of ``link`` in a URDF text."""
    match = re.search(rf'<link name="{link}">\s*(<inertial>.*?</inertial>)', text, re.DOTALL)
    assert match, link
    return match.group(1)


def test_a_link_of_mass_zero_with_an_inertia_is_a_massless_frame_with_a_warning(tmp_path):
    """As Gazebo reads it: the inertia is dropped. The model equals, bit for bit, the one whose link has no
    <inertial> at all; the warning and robot.notes name the link."""
    text = odin_text()
    assert ARM_LINK_1_INERTIAL in text
    zero = text.replace(ARM_LINK_1_INERTIAL, ARM_LINK_1_INERTIAL.replace('"0.50"', '"0"'), 1)
    without = text.replace(_inertial_of(text, "arm_link_1"), "", 1)
    with pytest.warns(UserWarning, match=r"links of mass 0 with a non-zero <inertia>, which no body has: arm_link_1;"):
        robot = load(write_urdf(tmp_path, zero))
    plain = load(write_urdf(tmp_path, without, "without.urdf"))
    q = robot.neutral_configuration
    q[7:] = [0.3, -0.7]
    assert robot.mass_matrix(q).tobytes() == plain.mass_matrix(q).tobytes()
    assert any("arm_link_1" in note and "Gazebo" in note for note in robot.notes)
    joint = robot.model.getJointId("arm_joint_1")
    assert np.all(robot.model.inertias[joint].inertia == 0.0)  # Pinocchio would have kept the 1e-4..5e-3 kg m^2


def test_an_ill_conditioned_mass_matrix_warns_with_its_condition_number_and_link(tmp_path):
    """Arm links of 1e-9 kg and no hydrodynamics: cond(M) far above 1e8; the warning names the number
    (checked against numpy's cond of the robot's own M) and the lightest link."""
    text = strip_hydrodynamics(odin_text())
    light = (
        '<inertial><mass value="1e-9"/>'
        '<inertia ixx="1e-13" ixy="0" ixz="0" iyy="1e-13" iyz="0" izz="1e-13"/></inertial>'
    )
    for link in ("arm_link_1", "arm_link_2", "load"):
        text = text.replace(_inertial_of(text, link), light, 1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = load(write_urdf(tmp_path, text))
    said = [str(w.message) for w in caught if "ill-conditioned" in str(w.message)]
    assert len(said) == 1, [str(w.message) for w in caught]
    condition = np.linalg.cond(robot.mass_matrix(robot.neutral_configuration))
    assert condition > 1e4 * ILL_CONDITIONED
    number = float(re.search(r"condition number (\S+) at the neutral", said[0]).group(1))
    assert number == pytest.approx(condition, rel=5e-3)  # printed to 3 digits
    assert re.search(r"moves link 'arm_link_[12]' most", said[0]), said[0]
    assert "\n" not in said[0]


def test_the_bundled_models_are_not_ill_conditioned(recwarn):
    load("odin_arm")
    load("workclass_rov")
    assert not [w for w in recwarn if "ill-conditioned" in str(w.message)]


@pytest.mark.parametrize("kind", ["directory", "fifo", "device"])
def test_a_model_path_that_is_not_a_file_is_named_for_what_it_is(tmp_path, kind):
    if kind == "directory":
        path, said = tmp_path / "robot.urdf", "a directory"
        path.mkdir()
    elif kind == "fifo":
        path, said = tmp_path / "robot.urdf", r"a FIFO \(named pipe\)"
        os.mkfifo(path)
    else:
        path, said = "/dev/zero", "a character device"
    with pytest.raises(DescriptionError, match=rf"is {said}, not a URDF or xacro file"):
        load(path)
    scenario = scenario_variant(tmp_path, 'vehicle = "odin_arm"', f'vehicle = "{path}"')
    with pytest.raises(ScenarioError, match=rf"is {said}, not a URDF or xacro file") as caught:
        load_scenario(scenario)
    assert "does not exist" not in str(caught.value)
    # a sweep spec of that scenario is read at once: its digest does not read /dev/zero or wait on the FIFO
    from uvms_pin.study import read_spec

    start = time.monotonic()
    plan = read_spec({"sweep": {"scenario": str(scenario), "duration": 1.0}, "grid": {"vehicle.0.gain": [2.5]}})
    assert time.monotonic() - start < 30.0 and set(plan.model_files.values()) == {"missing"}


def test_a_result_drawn_with_another_arm_of_the_same_nq_is_refused():
    """The result's description edited to a longer upper arm (same nq): its end-effector positions,
    recomputed on the first, middle and last samples, are not the recorded ones."""
    result = load_scenario("paper_square").run(duration=2.0, progress=False)
    result.check_robot(result.robot(), "test")  # its own robot fits
    other = result.model["urdf"].replace(
        '<origin xyz="0.35 0 0" rpy="0 0 0"/>', '<origin xyz="0.45 0 0" rpy="0 0 0"/>', 1
    )
    assert other != result.model["urdf"]
    result.model = {**result.model, "urdf": other}
    robot = result.robot()
    assert (robot.nq, robot.nv) == (result.q.shape[1], result.zeta.shape[1])
    with pytest.raises(
        ResultError, match=r"puts the end effector 0\.\d+ m from where the result recorded it at t = 0 s"
    ):
        result.check_robot(robot, "test")
    pytest.importorskip("meshcat")
    from uvms_pin.viz import scene

    with pytest.raises(ResultError, match="not the robot the run was made with"):
        scene(result)  # refused before any server starts
