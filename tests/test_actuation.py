"""The actuation pipeline (uvms_pin.actuation): its arguments, allocators and thrusters, and what it refuses."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from conftest import odin_text, refused

import uvms_pin
from uvms_pin import errors
from uvms_pin.actuation import Actuation, BoundedLeastSquares, PseudoInverseClipping, thruster_matrix
from uvms_pin.report import summary
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import SimulationResult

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
    with refused(error, field):
        call(odin)


# -- allocators and thrusters ------------------------------------------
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


# -- the actuated loop: the controller's force through allocation, rotor dynamics and thrust, into the plant ----


def ideal_thrusters():
    """ODIN with rotors that follow their command at once, and thrusters and joints without limits."""
    text = odin_text().replace(
        "<dynamics><type>FirstOrder</type><timeConstant>0.1</timeConstant></dynamics>",
        "<dynamics><type>ZeroOrder</type></dynamics>",
    )
    text = (
        text.replace("<thrustMin>-100</thrustMin>", "")
        .replace("<thrustMax>100</thrustMax>", "")
        .replace('effort="20"', 'effort="1e9"')
    )
    assert "FirstOrder" not in text and "thrustMax" not in text and 'effort="20"' not in text
    return uvms_pin.load_string(text, source="odin with ideal thrusters")


def test_ideal_thrusters_apply_the_controllers_force():
    """Eight thrusters span the six body directions: without limits or lag the loop is the direct one."""
    robot = ideal_thrusters()
    square = load_scenario("paper_square")
    controller = uvms_pin.RegionController(
        robot,
        vehicle=square.controller.vehicle_regions,
        end_effector=square.controller.end_effector_regions,
        damping=(35.0, 0.1),
    )
    options = {"sample_rate": 2.0, "rtol": 1e-10, "atol": 1e-11}
    direct = uvms_pin.simulate(robot, controller, square.q0, None, 30.0, **options)
    actuated = uvms_pin.simulate(
        robot, controller, square.q0, None, 30.0, actuation=Actuation(robot, "pseudo_inverse_clipping"), **options
    )
    # the same ODE up to round-off in the allocation: the paths agree to the integration's accuracy
    np.testing.assert_allclose(actuated.eta, direct.eta, atol=1e-7)
    np.testing.assert_allclose(actuated.tau, direct.tau, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(actuated.actuators["unrealised"], 0.0, atol=1e-8)
    assert actuated.actuators["saturated"].max() == 0.0


class HoldCommand:
    """Commands every thruster at once, with one fixed command: the controller gives commands, not a force."""

    def __init__(self, robot, command):
        self.commands, self.joints = np.full(len(robot.thrusters), command), np.zeros(robot.n_joints)

    def torque(self, terms):  # the protocol's required method; not used when the thrusters are commanded
        raise AssertionError("actuator_commands should be used instead")

    def actuator_commands(self, terms):
        return self.commands, self.joints


def test_a_first_order_rotor_lags_its_command():
    """A held command u: the rotor speed u (1 - e^(-t / tau)), the thrust k w^2 (Basic conversion)."""
    robot = uvms_pin.load()
    thruster = robot.thrusters[0]
    tau, k = thruster.dynamics.time_constant, thruster.conversion.rotor_constant
    u = 200.0  # rad/s: 40 N at steady state, within the +-100 N range
    result = uvms_pin.simulate(
        robot,
        HoldCommand(robot, u),
        None,
        None,
        0.5,
        actuation=Actuation(robot),
        sample_rate=200.0,
        rtol=1e-11,
        atol=1e-12,
    )
    expected = k * (u * (1 - np.exp(-result.t / tau))) ** 2
    np.testing.assert_allclose(
        result.actuators["thrusts"], np.repeat(expected[:, None], len(robot.thrusters), axis=1), rtol=1e-7, atol=1e-9
    )
    np.testing.assert_allclose(result.actuators["commands"], u)


def test_a_saturated_run_stays_within_the_thrusters_and_says_what_it_left_undone():
    scenario = load_scenario("paper_square_thrusters")
    result = scenario.run(duration=20.0, progress=False)
    actuators, robot = result.actuators, scenario.robot
    assert np.abs(actuators["thrusts"]).max() <= 100.0 + 1e-9
    assert actuators["saturated"][:5].all()  # the paper's gains ask for 625 N at the start
    B = robot.thruster_matrix()
    np.testing.assert_allclose(result.tau[:, :6], actuators["thrusts"] @ B.T, atol=1e-9)
    np.testing.assert_allclose(actuators["unrealised"], actuators["tau requested"] - result.tau, atol=1e-12)
    text = summary(result)
    assert "thrusters: 8 through bounded_least_squares, saturated in" in text and "unrealised body wrench up to" in text


def test_arm_torques_are_clipped_at_their_effort_limits():
    robot = uvms_pin.load()

    class Wrench:
        def torque(self, terms):
            return np.r_[np.zeros(6), 1e3, -1e3]

    result = uvms_pin.simulate(robot, Wrench(), None, None, 0.2, actuation="pseudo_inverse_clipping", sample_rate=20.0)
    np.testing.assert_allclose(result.tau[:, 6:], np.tile([20.0, -20.0], (result.t.size, 1)))  # <limit effort="20">
    np.testing.assert_allclose(result.actuators["unrealised"][:, 6:], np.tile([980.0, -980.0], (result.t.size, 1)))


def test_an_actuated_result_round_trips(tmp_path):
    result = load_scenario("paper_square_thrusters").run(duration=3.0, progress=False)
    loaded = SimulationResult.load(result.save(tmp_path / "run.npz"))
    assert loaded.actuators.keys() == result.actuators.keys()
    for name, values in result.actuators.items():
        np.testing.assert_array_equal(loaded.actuators[name], values)
    assert loaded.metadata["actuation"]["allocator"] == "bounded_least_squares"
    assert summary(loaded) == summary(result)


def test_bad_actuation_options(tmp_path):
    robot = uvms_pin.load("workclass_rov")
    with pytest.raises(
        errors.StateError, match="simulate: actuation = 'dict': must be an Actuation, the name of an allocator, or None"
    ):
        uvms_pin.simulate(robot, None, None, None, 1.0, actuation={"allocator": "x"})
    with pytest.raises(
        errors.ParameterError,
        match="allocator = 'least_squares': must be one of .*did you mean 'bounded_least_squares'",
    ):
        uvms_pin.simulate(robot, None, None, None, 1.0, actuation="least_squares")
    text = (load_scenario("paper_square_thrusters").source).read_text()
    path = tmp_path / "bad.toml"
    path.write_text(text.replace('allocator = "bounded_least_squares"', 'allocator = "bounded"'))
    with pytest.raises(errors.ScenarioError, match=r"bad.toml: actuation.allocator = 'bounded': must be one of"):
        load_scenario(path)
    path.write_text(text.replace("[actuation]", "[actuation]\nthrusters = 2"))
    with pytest.raises(errors.ScenarioError, match=r"actuation.thrusters = 2: is not a key here"):
        load_scenario(path)


def test_a_robot_without_thrusters_has_no_actuation():
    from test_currents import neutral_ball

    with pytest.raises(errors.ParameterError, match="Actuation: robot = 'ball': has no thrusters"):
        uvms_pin.simulate(neutral_ball(), None, None, None, 1.0, actuation="bounded_least_squares")


def test_the_power_balance_uses_the_force_the_plant_received():
    """Saturated, with lagging rotors: V's rate is taken with the applied tau, not the requested one.

    That rate is ``zeta . (tau - n) + ...``.
    Integrated with the trapezoid rule at 400 Hz, the recorded rate must give back V's change. The
    rule's error is at most h^2 T max|V''| / 12, about 0.02 J here (h = 2.5 ms, T = 2.5 s,
    |V''| up to about 1.6e4 W/s in the first tenth of a second); the requested force, up to
    775 N away from the applied one, would miss by hundreds of joules.
    """
    from scipy.integrate import cumulative_trapezoid

    scenario = load_scenario("paper_square_thrusters")
    options = {**scenario.options, "sample_rate": 400.0}
    result = uvms_pin.simulate(scenario.robot, scenario.controller, scenario.q0, scenario.zeta0, 2.5, **options)
    assert result.actuators["saturated"].mean() > 0.5  # the run is saturated most of the time
    requested = [
        scenario.controller.torque(scenario.robot.evaluate(q, zeta))
        for q, zeta in zip(result.q[::100], result.zeta[::100])
    ]
    assert np.abs(np.array(requested) - result.tau[::100]).max() > 100.0  # so the two forces are far apart
    integrated = result.V[0] + cumulative_trapezoid(result.monitors["dV/dt predicted"], result.t, initial=0.0)
    np.testing.assert_allclose(integrated, result.V, atol=0.05)


def test_a_record_without_tau_is_called_as_before():
    """The keyword is optional: a controller whose ``record`` takes only the evaluation still gets it alone."""
    robot = load_scenario("paper_square").robot

    class Recorded:
        def torque(self, terms):
            return terms.g

        def record(self, terms):
            return {"depth": float(terms.eta[2])}

    result = uvms_pin.simulate(
        robot, Recorded(), robot.configuration([0, 0, 2.0, 0, 0, 0], np.zeros(robot.n_joints)), None, 1.0
    )
    np.testing.assert_allclose(result.monitors["depth"], 2.0, atol=1e-6)


@pytest.mark.parametrize("dynamics", ["FirstOrder", "ZeroOrder"])
def test_the_right_hand_sides_response_is_the_three_public_calls(dynamics):
    """``Actuation.respond`` (one check of each input) equals thrusts, generalized_force and state_rate, bit for bit."""
    text = odin_text()
    if dynamics == "ZeroOrder":
        text = text.replace(
            "<dynamics><type>FirstOrder</type><timeConstant>0.1</timeConstant></dynamics>",
            "<dynamics><type>ZeroOrder</type></dynamics>",
        )
    robot = uvms_pin.load_string(text, source=f"odin, {dynamics} rotors")
    actuation = Actuation(robot, "pseudo_inverse_clipping")
    rng = np.random.default_rng(3)
    for _ in range(20):
        state, commands, joints = (
            rng.normal(0, 30, actuation.state_size),
            rng.normal(0, 60, len(robot.thrusters)),
            rng.normal(0, 5, robot.n_joints),
        )
        response = actuation.respond(state, commands, joints)
        expected = actuation.thrusts(state, commands)
        np.testing.assert_array_equal(response.thrusts, expected)
        np.testing.assert_array_equal(response.tau, actuation.generalized_force(expected, joints))
        np.testing.assert_array_equal(response.rate, actuation.state_rate(state, commands))
        assert response.fin_angles.shape == (0,) and response.fin_wrenches.shape == (6, 0)
    assert (actuation.state_size > 0) == (dynamics == "FirstOrder")
