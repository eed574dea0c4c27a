"""The joint-space box region (RegionController(joint_limits=True)): its potential, its proof, its runs."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import odin_text

import uvms_pin
from uvms_pin.controller import RegionController
from uvms_pin.controller.joint_box import JointBox
from uvms_pin.errors import GainError, ScenarioError
from uvms_pin.scenario import load_scenario

#: As tests/test_paper_runs.py: the largest rise of V between samples that integration error explains.
V_TOLERANCE = 1e-5


@pytest.fixture(scope="module")
def repulsive():
    return load_scenario("paper_repulsive")


def _outside(scenario, by: float = 0.3) -> np.ndarray:
    """The start with the first limited joint ``by`` rad past its box's upper side (inside its URDF range)."""
    box = scenario.controller.joint_box
    q = scenario.q0.copy()
    q[box.q_index[0]] = box.upper[0] + by
    return q


@pytest.mark.parametrize("shape", ["paper", "distance"])
def test_joint_box_gradient_is_the_derivative_of_its_potential(repulsive, shape):
    box = JointBox(repulsive.robot, margin=0.2, gain=3.0, potential=shape)
    rng = np.random.default_rng(7)
    h = 1e-6  # central differences: O(h^2) truncation on a potential of O(1) curvature
    for _ in range(20):
        q = repulsive.q0.copy()
        q[box.q_index] = rng.uniform(-3.5, 3.5, len(box))
        _, gradient, _ = box.evaluate(q)
        for i, index in enumerate(box.q_index):
            plus, minus = q.copy(), q.copy()
            plus[index] += h
            minus[index] -= h
            numeric = (box.evaluate(plus)[0] - box.evaluate(minus)[0]) / (2 * h)
            assert numeric == pytest.approx(gradient[i], rel=1e-6, abs=1e-6)


def test_joint_box_is_zero_inside_and_positive_outside(repulsive):
    box = JointBox(repulsive.robot, margin=0.1)
    assert box.evaluate(repulsive.q0)[0] == 0.0
    P, gradient, parts = box.evaluate(_outside(repulsive, 0.05))
    assert P > 0 and gradient[0] > 0 and parts[1] == 0.0  # pushes the joint back down; the other is free
    assert box.names == ["arm_joint_1", "arm_joint_2"]


def test_joint_box_refuses_a_margin_that_leaves_no_room(repulsive):
    with pytest.raises(GainError, match="joint_margin"):
        JointBox(repulsive.robot, margin=3.2)
    with pytest.raises(GainError, match="joint_margin"):
        JointBox(repulsive.robot, margin=-0.1)


def test_joint_limits_off_leaves_the_law_unchanged_and_on_adds_the_joint_force(repulsive):
    robot, c = repulsive.robot, repulsive.controller
    kwargs = {
        "vehicle": c.vehicle_regions,
        "end_effector": c.end_effector_regions,
        "damping": c.damping,
        "check_reachability": False,
    }
    off = RegionController(robot, **kwargs)
    on = RegionController(robot, joint_limits=True, **kwargs)
    zeta = np.linspace(-0.1, 0.1, robot.nv)
    inside = robot.evaluate(repulsive.q0, zeta)
    assert np.array_equal(off.torque(inside), on.torque(inside))  # P_J = 0 inside: the same bits
    outside = robot.evaluate(_outside(repulsive), zeta)
    expected = off.torque(outside) - on.joint_box.force(outside.q, robot.nv)
    assert np.array_equal(on.torque(outside), expected)
    assert np.count_nonzero(on.torque(outside) - off.torque(outside)) == 1  # one joint row, nothing else


def test_lyapunov_with_the_joint_box_decreases_as_eq_30_says(repulsive):
    """d/dt (T + P_V + P_M + P_J) along the closed-loop flow, by central differences, against
    -zeta^T (K_v + D) zeta and against the record's power balance, at a state where P_J > 0."""
    robot, c = repulsive.robot, repulsive.controller
    zeta = np.r_[0.2, 0.0, -0.1, 0.0, 0.05, 0.0, 0.4, -0.3]
    q = _outside(repulsive)
    terms = robot.evaluate(q, zeta)
    assert c.record(terms)["P:joint limits"] > 1.0
    h = 1e-6  # O(h^2) truncation
    zeta_dot = terms.acceleration(c.torque(terms))
    plus = robot.evaluate(robot.integrate(q, zeta, h), zeta + h * zeta_dot)
    minus = robot.evaluate(robot.integrate(q, zeta, -h), zeta - h * zeta_dot)
    rate = (c.lyapunov(plus) - c.lyapunov(minus)) / (2 * h)
    predicted = c.lyapunov_rate(terms)
    assert predicted < 0
    # round-off of V (O(1e2) J) over 2h: 1e-14 relative of V / 1e-6 s ~ 1e-6 W
    assert rate == pytest.approx(predicted, rel=1e-5, abs=1e-5)
    assert c.record(terms)["dV/dt predicted"] == pytest.approx(predicted, rel=1e-9, abs=1e-9)
    assert c.record(terms)["V"] == pytest.approx(c.lyapunov(terms), rel=1e-12)


@pytest.mark.parametrize("name", ["paper_repulsive", "workclass_bravo"])
def test_bundled_runs_keep_every_limited_joint_within_its_limits(name):
    scenario = load_scenario(name)
    assert scenario.controller.joint_box is not None
    result = scenario.run(progress=False)
    report = result.metadata["joint_limits"]
    assert report and all(entry["first_outside"] is None for entry in report.values()), report
    # joint_limits on keeps V non-increasing on the paper's run (and the Bravo's)
    assert np.diff(result.V).max() < V_TOLERANCE
    assert result.V[-1] < 1e-6 * result.V[0]
    assert "P:joint limits" in result.monitors


def test_scenario_joints_table_is_read_and_checked():
    scenario = load_scenario("paper_square", {"joints.limits": True, "joints.margin": 0.3, "joints.gain": 5.0})
    box = scenario.controller.joint_box
    assert box.margin == 0.3 and box.gain == 5.0
    assert load_scenario("paper_square").controller.joint_box is None
    with pytest.raises(ScenarioError, match="joints.margin"):
        load_scenario("paper_square", {"joints.limits": True, "joints.margin": 4.0})
    with pytest.raises(ScenarioError, match="joints.limits"):
        load_scenario("paper_square", {"joints.limits": "yes"})


@pytest.mark.parametrize("name", ["paper_square", "paper_circle"])
def test_joint_limits_on_keep_v_non_increasing_on_the_paper_runs(name):
    """The paper's other two runs with the joint box turned on (their files leave it off)."""
    result = load_scenario(name, {"joints.limits": True}).run(progress=False)
    assert np.diff(result.V).max() < V_TOLERANCE
    assert result.V[-1] < 1e-6 * result.V[0]
    assert all(entry["first_outside"] is None for entry in result.metadata["joint_limits"].values())
    # the power balance the record keeps (P_J's rate included) is what V did: dV/dt <= 0 at every sample
    assert result.monitors["dV/dt predicted"].max() <= 0.0


def test_a_one_sided_limit_is_a_half_line(tmp_path):
    """A joint whose file writes only its lower bound: pushed up below it, free above it, at any height."""
    text = odin_text()
    bounds = '<limit lower="-3.14159" upper="3.14159" effort="20" velocity="2"/>'
    assert text.count(bounds) == 2
    path = tmp_path / "odin_one_sided.urdf"
    path.write_text(text.replace(bounds, '<limit lower="-1.0" effort="20" velocity="2"/>', 1))
    robot = uvms_pin.load(path)
    for shape in ("paper", "distance"):
        box = JointBox(robot, margin=0.1, gain=2.0, potential=shape)
        assert box.names == ["arm_joint_1", "arm_joint_2"] and np.isinf(box.half_width[0])
        q = robot.neutral_configuration.copy()
        q[box.q_index[0]] = 50.0  # far above the one bound: no potential
        assert box.evaluate(q)[0] == 0.0
        q[box.q_index[0]] = -1.3  # 0.4 below the box's lower side (-1.0 + 0.1): k/2 e^2, pushed up
        P, gradient, _ = box.evaluate(q)
        assert P == pytest.approx(0.5 * 2.0 * 0.4**2) and gradient[0] == pytest.approx(-2.0 * 0.4)
