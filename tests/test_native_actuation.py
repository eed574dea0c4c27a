"""The native actuation (uvms_pin.native_actuation, cpp/actuation.hpp) held to the Python path, piece by piece.

Tolerances:

* a thruster's chain is scalar arithmetic done in numpy's order: 1e-12 relative (it is equal in practice);
* a vector that is a matrix product (the pseudo-inverse thrusts, a realised wrench) is summed in another
  order by Eigen than by numpy's BLAS: its entries differ by a few ulps of the largest term, so each vector
  is compared to 1e-12 of its largest entry;
* the bounded least squares stops where ProxQP's residuals are below eps_abs = 1e-10 on thrusts in units of
  the largest limit (allocation.py): two solves of one problem can differ by that residual over the smallest
  curvature of the problem (1 in the smallest-thrust stage, H = I), so thrusts agree to QP_TOLERANCE times the
  scale; the commands are then held at 1e-12 to the Python chain's command_for of the native thrusts.
"""

from __future__ import annotations

import copy
import itertools
import warnings

import numpy as np
import pytest
from conftest import ECA_A9_XACRO, LAUV_XACRO, load_fetched, refused
from test_thrusters import LAYOUT, make, vehicle
from test_thrusters import load as load_vehicle
from test_uuv_simulator_descriptions import load_rexrov

import uvms_pin
from uvms_pin import _native, errors
from uvms_pin.actuation import (
    ALLOCATORS,
    Actuation,
    BasicConversion,
    BessaDynamics,
    BoundedLeastSquares,
    DeadZoneConversion,
    FirstOrderDynamics,
    LinearInterpConversion,
    PseudoInverseClipping,
    YoergerDynamics,
    ZeroOrderDynamics,
)
from uvms_pin.actuation import allocation as allocation_module
from uvms_pin.native_actuation import (
    NativeActuation,
    native_actuation,
    native_allocator,
    native_curve,
    native_rotor,
    native_thruster,
)

RELATIVE = 1e-12
#: ProxQP's eps_abs (1e-10, allocation.py) with a margin of 10 for the residual-to-error factor (both builds run
#: the same iterations, so they agree far closer in practice: 5e-15 of the scale on 200 ODIN wrenches)
QP_TOLERANCE = 1e-9

ROTORS = {
    "zero_order": ZeroOrderDynamics(),
    "first_order": FirstOrderDynamics(0.1),
    "yoerger": YoergerDynamics(0.01, 5.0),
    "bessa": BessaDynamics(0.02, 0.05, 0.003, 0.5, 2.0),
    "bessa_no_linear_drag": BessaDynamics(0.02, 0.0, 0.003, 0.5, 2.0),
}
CURVES = {
    "basic": BasicConversion(0.001),
    "dead_zone": DeadZoneConversion(0.001, 0.002, -100.0, 400.0),
    "table": LinearInterpConversion([-100, -5, 5, 100], [-40, 0, 0, 60]),
    "falling_table": LinearInterpConversion([-50, 0, 20, 80], [30, 10, 10, -45]),
}
OPTIONS = {
    "plain": {},
    "clamped_negative_gain": {"command_clamp": (-200.0, 250.0), "gain": -1.5},
    "efficiencies_limits": {"thrust_efficiency": 0.8, "propeller_efficiency": 0.9, "thrust_limits": (-30.0, 40.0)},
    "no_thrust": {"thrust_efficiency": 0.0},
    "limits_without_zero": {"thrust_limits": (5.0, 20.0), "command_clamp": (-80.0, 80.0)},
}
CHAINS = {
    f"{r}-{c}-{o}": make(ROTORS[r], CURVES[c], **OPTIONS[o]) for r, c, o in itertools.product(ROTORS, CURVES, OPTIONS)
}


def assert_close(native, python, tolerance=RELATIVE, scale=None):
    """Equal to ``tolerance`` of ``scale``, a number or one per entry (by default the largest finite entry of
    ``python``), and infinite where ``python`` is."""
    native, python = np.asarray(native, dtype=float), np.asarray(python, dtype=float)
    assert native.shape == python.shape
    finite = np.isfinite(python)
    assert np.array_equal(native[~finite], python[~finite])
    if scale is None:
        scale = np.max(np.abs(python[finite]), initial=0.0)
    bound = tolerance * np.broadcast_to(scale, python.shape)[finite]
    assert np.all(np.abs(native[finite] - python[finite]) <= bound)


def assert_each(native, python):
    """Each entry to 1e-12 of itself (exactly where it is 0): scalar arithmetic in numpy's order."""
    assert_close(native, python, RELATIVE, np.abs(np.asarray(python, dtype=float)))


def elementwise(method, *arrays):
    return np.array([method(*values) for values in zip(*arrays)])


@pytest.fixture
def samples(rng):
    """Commands, rotor states and thrusts: random, beyond every clamp and limit, and the special points."""
    special = np.array([0.0, -0.0, 5.0, -5.0, 100.0, -100.0, 1e6, -1e6])
    commands = np.r_[rng.normal(scale=150.0, size=60), special]
    states = np.r_[rng.normal(scale=100.0, size=60), special]
    thrusts = np.r_[rng.normal(scale=50.0, size=60), special, 10.0, -45.0, 30.0, 60.0, -40.0]
    return commands, states, thrusts


@pytest.mark.parametrize("thruster", CHAINS.values(), ids=CHAINS.keys())
def test_each_chain_is_the_python_chain(thruster, samples):
    commands, states, thrusts = samples
    chain = native_thruster(thruster)
    for name, args in (
        ("thrust", (states, commands)),
        ("state_rate", (states, commands)),
        ("steady_state", (commands,)),
        ("steady_thrust", (commands,)),
        ("command_for", (thrusts,)),
    ):
        python = getattr(thruster, name)(*args)
        assert_each(elementwise(getattr(chain, name), *args), python)
    # an infinite held command: the rotor's steady state is infinite as Python's is
    assert_each(elementwise(chain.steady_state, [np.inf, -np.inf]), thruster.steady_state([np.inf, -np.inf]))


@pytest.mark.parametrize("rotor", ROTORS.values(), ids=ROTORS.keys())
def test_each_rotor_model_is_the_python_one(rotor, samples):
    commands, states, _ = samples
    native = native_rotor(rotor)
    assert native.state_size == rotor.state_size
    assert_each(elementwise(native.rate, states, commands), rotor.rate(states, commands))
    assert_each(elementwise(native.rotor_speed, states, commands), rotor.rotor_speed(states, commands))
    assert_each(elementwise(native.steady_state, commands), rotor.steady_state(commands))
    assert_each(elementwise(native.steady_input, states), rotor.steady_input(states))


@pytest.mark.parametrize("curve", CURVES.values(), ids=CURVES.keys())
def test_each_thrust_curve_is_the_python_one(curve, samples):
    _, speeds, thrusts = samples
    native = native_curve(curve)
    knots = getattr(curve, "input_values", np.zeros(0))
    speeds = np.r_[speeds, knots, np.inf, -np.inf]  # a table's knots are numpy.interp's special case
    assert_each(elementwise(native.thrust, speeds), curve.thrust(speeds))
    assert_each(elementwise(native.rotor_speed_for, thrusts), curve.rotor_speed_for(thrusts))


def test_a_part_of_a_users_class_has_no_native_twin(odin):
    class Mine(FirstOrderDynamics):
        pass

    class MyAllocator(PseudoInverseClipping):
        pass

    assert native_rotor(Mine(0.1)) is None and native_thruster(make(Mine(0.1))) is None
    assert native_actuation(Actuation(odin, MyAllocator.for_robot(odin))) is None
    assert native_allocator(None) is None
    with refused(errors.ParameterError, "actuation = 'str'"):
        NativeActuation("odin")


def test_a_native_part_with_the_wrong_parameters_is_refused():
    with pytest.raises(ValueError, match="parameters: has the wrong count"):
        _native.RotorModel(3, [1.0, 2.0])  # Bessa has five
    with pytest.raises(ValueError, match="kind: unknown"):
        _native.ThrustCurve(7, [], [], [], 1.0)
    with pytest.raises(ValueError, match="inputs: needs two or more knots"):
        _native.ThrustCurve(2, [], [0.0, 1.0], [0.0], 1.0)


# -- allocators and the whole path on the bundled vehicles and the RexROV -------------------------------------
def _mixed_vehicle(efficiency=0.8):
    """Four thrusters of four chains (every rotor kind; Basic, dead zone and table curves), clamps and efficiencies;
    with ``efficiency`` 0, the second has failed (no thrust: the allocators leave it out)."""
    first = "<dynamics><type>FirstOrder</type><timeConstant>0.1</timeConstant></dynamics>"
    basic = "<conversion><type>Basic</type><rotorConstant>0.001</rotorConstant></conversion>"
    chains = (
        first + basic + "<clampMin>-250</clampMin><clampMax>250</clampMax><gain>-1.5</gain>",
        "<dynamics><type>ZeroOrder</type></dynamics>" + basic + f"<thrust_efficiency>{efficiency}</thrust_efficiency>",
        (
            "<dynamics><type>Yoerger</type><alpha>0.01</alpha><beta>5</beta></dynamics>"
            "<conversion><type>Bessa</type><rotorConstantL>0.001</rotorConstantL>"
            "<rotorConstantR>0.002</rotorConstantR><deltaL>-100</deltaL><deltaR>400</deltaR></conversion>"
            "<thrustMin>-30</thrustMin><thrustMax>40</thrustMax>"
        ),
        (
            "<dynamics><type>Bessa</type><Jmsp>0.02</Jmsp><Kv1>0.05</Kv1><Kv2>0.003</Kv2><Kt>0.5</Kt><Rm>2</Rm>"
            "</dynamics><conversion><type>LinearInterp</type><inputValues>-100 -5 5 100</inputValues>"
            "<outputValues>-40 0 0 60</outputValues></conversion><propeller_efficiency>0.9</propeller_efficiency>"
        ),
    )
    first_basic = first + basic
    return load_vehicle(vehicle(*(layout.replace(first_basic, chain) for layout, chain in zip(LAYOUT, chains))))


#: every vehicle with thrusters the repository holds: the bundled two, UUV Simulator's RexROV and the two AUVs'
#: propellers (tests/data), and two made here
ROBOTS = ("odin", "workclass", "rexrov", "eca_a9", "lauv", "mixed", "failed_thruster")
_LOADED: dict = {}


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    if request.param not in _LOADED:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            _LOADED[request.param] = {
                "odin": uvms_pin.load,
                "workclass": lambda: uvms_pin.load("workclass_rov"),
                "rexrov": lambda: load_rexrov("rexrov_default"),
                "eca_a9": lambda: _propeller_only(load_fetched(ECA_A9_XACRO)),
                "lauv": lambda: _propeller_only(load_fetched(LAUV_XACRO)),
                "mixed": _mixed_vehicle,
                "failed_thruster": lambda: _mixed_vehicle(efficiency=0.0),
            }[request.param]()
    return _LOADED[request.param]


def _propeller_only(auv):
    """The AUV without its fins: its propeller alone, allocated without a flow (tests/test_native_fins.py takes
    the fins)."""
    robot = copy.copy(auv)
    robot.fins = ()
    return robot


def test_an_actuation_with_fins_has_a_native_twin():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        auv = load_fetched(LAUV_XACRO)
    twin = native_actuation(Actuation(auv))
    assert auv.fins and twin.native.n_fins == len(auv.fins)
    assert twin.state_size == Actuation(auv).state_size == twin.native.rotor_size + len(auv.fins)


def taus(robot, rng, count=40):
    """Generalized forces from small (within every range) to ten times the thrusters' reach (saturating)."""
    ranges = np.array([t.thrust_range for t in robot.thrusters])
    reach = np.max(np.abs(ranges[np.isfinite(ranges)]), initial=100.0) * len(robot.thrusters)
    sizes = np.geomspace(1e-3, 10.0, count) * reach
    directions = rng.normal(size=(count, robot.nv))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return sizes[:, None] * directions


@pytest.mark.parametrize("name", ALLOCATORS)
def test_each_allocator_is_the_python_one(robot, name, rng):
    python = Actuation(robot, name)
    native = NativeActuation(Actuation(robot, name))  # its own Python allocator: the same history of calls
    bounded = name == "bounded_least_squares"
    tolerance = QP_TOLERANCE if bounded else RELATIVE
    saturated = 0
    for tau in taus(robot, rng):
        expected, got = python.command(tau), native.command(tau)
        # the thrusts to the solver's tolerance in its unit; a difference (what is left unrealised) to the
        # tolerance of the terms it is the difference of: the wrench, or tau, asked for
        assert_close(got.thrusts, expected.thrusts, tolerance, python.allocator.scale if bounded else None)
        wrench, size = np.max(np.abs(tau[:6])), np.max(np.abs(tau))
        assert_close(got.allocation.realised_wrench, expected.allocation.realised_wrench, tolerance, wrench)
        assert_close(got.allocation.unrealised_wrench, expected.allocation.unrealised_wrench, tolerance, wrench)
        assert_each(got.commands, [float(t.command_for(f)) for t, f in zip(robot.thrusters, got.thrusts)])
        assert_each(got.joint_torques, expected.joint_torques)
        assert_close(got.tau, expected.tau, tolerance, size)
        assert_close(got.unrealised, expected.unrealised, tolerance, size)
        assert got.allocation.saturated.dtype == bool
        np.testing.assert_array_equal(got.allocation.saturated, expected.allocation.saturated)
        saturated += bool(expected.allocation.saturated.any())
    limited = np.any(np.isfinite([t.thrust_range for t in robot.thrusters]))
    # both regimes were met, but on the RexROV, whose thrusters have no limits (the allocators' unlimited case)
    assert 0 < saturated < len(taus(robot, rng)) if limited else saturated == 0


def test_weighted_bounded_least_squares_is_the_python_one(odin, rng):
    weights = [1.0, 2.0, 0.5, 10.0, 3.0, 0.1]
    python = Actuation(odin, BoundedLeastSquares.for_robot(odin, wrench_weights=weights))
    native = NativeActuation(Actuation(odin, BoundedLeastSquares.for_robot(odin, wrench_weights=weights)))
    for tau in taus(odin, rng, count=20):
        assert_close(native.command(tau).thrusts, python.command(tau).thrusts, QP_TOLERANCE, python.allocator.scale)


def test_a_failed_thruster_takes_no_part():
    robot = _LOADED.get("failed_thruster") or _mixed_vehicle(efficiency=0.0)
    for name in ALLOCATORS:
        command = NativeActuation(Actuation(robot, name)).command(np.full(6, 50.0))
        assert command.thrusts[1] == 0.0 and command.commands[1] == 0.0 and not command.allocation.saturated[1]


def test_a_list_of_ints_is_converted_as_the_python_path_converts_it(odin):
    python, native = Actuation(odin), NativeActuation(Actuation(odin))
    tau = [10, -20, 30, 1, 2, 3, 4, 5]
    assert_close(native.command(tau).tau, python.command(tau).tau, QP_TOLERANCE, 1.0)


def test_the_response_is_the_python_one(robot, rng):
    python = Actuation(robot)
    native = NativeActuation(python)
    assert native.state_size == python.state_size
    for tau in taus(robot, rng, count=10):
        command = python.command(tau)
        state = rng.normal(scale=80.0, size=python.state_size)
        joints = rng.normal(scale=30.0, size=robot.n_joints)
        response, expected = (
            native.respond(state, command.commands, joints),
            python.respond(state, command.commands, joints),
        )
        assert_each(response.thrusts, expected.thrusts)
        assert_each(response.rate, expected.rate)
        assert response.fin_angles.shape == expected.fin_angles.shape == (0,)
        assert response.fin_wrenches.shape == expected.fin_wrenches.shape == (6, 0)
        # B f summed in another order: to 1e-12 of its largest term
        force, scale = response.tau, np.max(np.abs(python.matrix) @ np.abs(expected.thrusts))
        assert_close(force[:6], expected.tau[:6], RELATIVE, scale)
        assert_each(force[6:], expected.tau[6:])
        assert_each(native.thrusts(state, command.commands), python.thrusts(state, command.commands))
        assert_each(native.state_rate(state, command.commands), python.state_rate(state, command.commands))
        assert_each(native.steady_state(command.commands), python.steady_state(command.commands))
        assert native.saturates(command.commands) == python.saturates(command.commands)


def test_the_effort_limits_clip_the_arm(odin, rng):
    native = NativeActuation(Actuation(odin, "pseudo_inverse_clipping"))
    tau = np.r_[np.zeros(6), 25.0, -60.0]
    command = native.command(tau)
    np.testing.assert_array_equal(command.joint_torques, [20.0, -20.0])  # ODIN's <limit effort="20">
    np.testing.assert_array_equal(command.unrealised[6:], [5.0, -40.0])


# -- refusals --------------------------------------------------------------------------------------------------
def _message(call):
    with pytest.raises(errors.UvmsPinError) as caught:
        call()
    return type(caught.value), str(caught.value)


REFUSALS = {
    "tau_short": lambda a: a.command(np.zeros(3)),
    "tau_nan": lambda a: a.command(np.full(8, np.nan)),
    "tau_a_string": lambda a: a.command("full ahead"),
    "state_short": lambda a: a.respond(np.zeros(2), np.zeros(8), np.zeros(2)),
    "commands_infinite": lambda a: a.thrusts(np.zeros(8), np.full(8, np.inf)),
    "joints_long": lambda a: a.respond(np.zeros(8), np.zeros(8), np.zeros(5)),
    "saturates_short": lambda a: a.saturates([1.0]),
    "steady_state_a_dict": lambda a: a.steady_state({}),
}


@pytest.mark.parametrize("call", REFUSALS.values(), ids=REFUSALS.keys())
def test_a_refused_input_raises_the_python_paths_error(odin, call):
    python = Actuation(odin)
    assert _message(lambda: call(NativeActuation(python))) == _message(lambda: call(python))


def test_an_unsolved_qp_raises_the_python_allocation_error(odin):
    python = Actuation(odin)
    for problem in python.allocator._problems:
        problem.settings.max_iter = 1
    native = NativeActuation(python)  # copies the settings
    tau = np.r_[1e4, -3e3, 2e3, 50.0, -80.0, 120.0, 0.0, 0.0]
    kind, message = _message(lambda: native.command(tau))
    assert kind is errors.AllocationError
    assert message == _message(lambda: python.command(tau))[1]
    assert "nearest wrench stage" in message and "BoundedLeastSquares" in message


def _ill_conditioned_allocation() -> tuple[BoundedLeastSquares, np.ndarray]:
    """Eight thrusters of +-1 N whose last two columns are the first two within 1e-9, and a wrench that
    saturates them (seeded): B has full rank, but the smallest-thrusts stage's equality (B's range basis times
    B) is ill-conditioned, and ProxQP reports that stage PRIMAL_INFEASIBLE, though the first stage's thrusts
    satisfy it (seed 15 is the first of 0-19 for which it does)."""
    rng = np.random.default_rng(15)
    matrix = rng.normal(size=(6, 8))
    matrix[:, 6:] = matrix[:, :2] + 1e-9 * rng.normal(size=(6, 2))
    return BoundedLeastSquares(matrix, -np.ones(8), np.ones(8)), 100.0 * rng.normal(size=6)


def test_an_infeasible_second_stage_keeps_the_first_stages_thrusts_on_both_engines(monkeypatch):
    """Where ProxQP calls the smallest-thrusts stage infeasible, both engines keep the nearest-wrench stage's
    thrusts (clipped to the limits), the Python path with its one warning, and they agree to the QP tolerance."""
    monkeypatch.setattr(allocation_module, "_warned", set())  # the warning is once per process
    python, wrench = _ill_conditioned_allocation()
    with pytest.warns(UserWarning, match="smallest-thrusts stage without a solution"):
        expected = python.allocate(wrench)
    nearest, smallest = python._problems
    assert smallest.results.info.status == python._infeasible_status  # the path under test was taken
    # what ProxQP left in that stage is no answer (zero thrusts here): an engine that took it would differ by 1 N
    assert np.max(np.abs(python.scale * np.asarray(smallest.results.x) - expected.thrusts)) > 0.5
    first_stage = python.scale * np.clip(nearest.results.x, python.lower / python.scale, python.upper / python.scale)
    np.testing.assert_array_equal(expected.thrusts, first_stage)
    native, out = native_allocator(_ill_conditioned_allocation()[0]), _native.Command()
    native.allocate(wrench, out)
    assert_close(out.thrusts, expected.thrusts, QP_TOLERANCE, python.scale)
    assert_close(out.realised_wrench, expected.realised_wrench, QP_TOLERANCE, np.max(np.abs(wrench)))
