"""The native closed loop (uvms_pin.simulation.native_loop, cpp/loop.*) held to the Python one.

Tolerance of the right-hand side: the same 1e-12 relative as the native
plant's (tests/test_native.py derives it). The loop adds to the plant the
task space (a frame Jacobian and the Euler rates: a few products per entry),
the region law (a 12-term sum per entry of tau) and dDifference, each a few
ulps of its largest term. What does grow is the rounding of g: the law's
compensation g_c cancels the plant's g, leaving a net force far below
either. The native loop leaves g out of both (exactly cancelled); the
Python path computes g - n in floating point, whose rounding (~1e-16 of the
weight, 2.5e4 N on the work-class ROV) stays, and the Bravo's light wrist
(cond(M) ~ 6e6) turns it into acceleration. Measured over 250 seeded
states: at most 8e-15 of the largest rate on ODIN, 4.3e-13 on
workclass_bravo; 1e-12 holds both.

In a current the plant's rows come from the native twin of the current,
which agrees with the Python current to the last bit (tests/test_native.py),
so the same bound holds. Through the thrusters the law's force is allocated
(with its g: no cancellation then), commanded and delivered by the rotors:
the pseudo-inverse allocators and the chains repeat the Python operations
(1e-12 as above); the bounded least squares solves ProxQP's problems, whose
solutions agree to ProxQP's tolerance, measured at 5e-15 of the thrust
scale (tests/test_native_actuation.py): a thrust error of that size is an
acceleration error of the same relative size, inside 1e-12 too.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_native import currents

from uvms_pin import RegionController
from uvms_pin.regions import Box, Ellipsoid, HalfSpace, Intersection, RepulsiveSphere, Sphere
from uvms_pin.resources import bundled, bundled_scenarios
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import ClosedLoop, Plant
from uvms_pin.simulation.native_loop import NativeLoop, unsupported

RELATIVE = 1e-12
STATES = 6
#: the built-in currents with a native twin (tests/test_native.py's, still water and the user's class left out)
CURRENTS = ["uniform", "tabulated", "profile", "gauss_markov", "sum"]
THRUSTER_SCENARIOS = ["paper_square_thrusters", "paper_circle_thrusters", "paper_repulsive_thrusters"]
_SCENARIOS: dict = {}


def native_scenarios() -> list[str]:
    """The bundled scenarios the native loop covers: all of them, their thrusters and currents included."""
    names = [
        name for name in bundled_scenarios() if unsupported(scenario_plant(name), _scenario(name).controller) is None
    ]
    assert set(THRUSTER_SCENARIOS) <= set(names)
    return names


def scenario_plant(name: str, current=None) -> Plant:
    """The scenario's plant (its actuation, its current unless one is given)."""
    options = _scenario(name).options
    return Plant.checked(_scenario(name).robot, current or options.get("current"), options.get("actuation"))


def _scenario(name: str):
    if name not in _SCENARIOS:
        _SCENARIOS[name] = load_scenario(bundled("scenarios", name + ".toml"))
    return _SCENARIOS[name]


def relative_error(native: np.ndarray, python: np.ndarray) -> float:
    """The largest difference, relative to the largest entry of the Python rate."""
    return float(np.max(np.abs(native - python)) / np.max(np.abs(python)))


def random_y(rng, loop: ClosedLoop, speed: float = 0.5) -> np.ndarray:
    """A state near q_ref (delta of up to ~1 rad, as between two re-basings) with a random velocity and z,
    and rotor states around their steady states at random commands (rotor speeds of either sign)."""
    nv = loop.robot.nv
    extra = rng.normal(0.0, 5.0, loop.controller.state_size)
    rotors = np.zeros(0)
    if loop.actuation is not None:
        commands = rng.uniform(-1.0, 1.0, len(loop.actuation.thrusters))
        steady = loop.actuation.steady_state(commands)
        rotors = steady * rng.uniform(0.5, 1.5, steady.size)
    return np.r_[rng.uniform(-0.6, 0.6, nv), speed * rng.normal(size=nv), extra, rotors]


def pair(robot, controller, q0, current=None, actuation=None):
    plant = Plant.checked(robot, current, actuation)
    assert unsupported(plant, controller) is None
    return ClosedLoop(plant, controller, q0), NativeLoop(plant, controller, q0)


def check_rates(rng, python: ClosedLoop, native: NativeLoop):
    for _ in range(STATES):
        # times over the test currents' tabulated spans (2 s, 3 s) and past them
        y, t = random_y(rng, python), float(rng.uniform(0.0, 4.0))
        expected = python.rhs(t, y)
        assert np.isfinite(expected).all()
        assert relative_error(native.rhs(t, y), expected) < RELATIVE
        assert np.allclose(native.configuration(y), python.configuration(y), rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", native_scenarios())
def test_rhs_is_the_python_loop_on_each_scenario(name, rng):
    scenario, plant = _scenario(name), scenario_plant(name)
    check_rates(rng, *pair(scenario.robot, scenario.controller, scenario.q0, plant.current, plant.actuation))


@pytest.mark.parametrize("flow", CURRENTS)
@pytest.mark.parametrize("name", ["paper_square", "odin_3d", "paper_circle_thrusters"])
def test_rhs_in_each_current_is_the_python_loop(name, flow, rng):
    """Steady, tabulated, depth profile, Gauss-Markov and their sum: the plant's flow rows from the C++
    current at each right-hand side (odin_3d reads attitude; the thrusters' run adds the actuation)."""
    scenario, actuation = _scenario(name), scenario_plant(name).actuation
    current = currents(rng)[flow]
    python, native = pair(scenario.robot, scenario.controller, scenario.q0, current, actuation)
    assert native.current is not None
    check_rates(rng, python, native)


@pytest.mark.parametrize("allocator", ["pseudo_inverse_clipping", "direction_preserving_scaling"])
def test_rhs_through_the_other_allocators(allocator, rng):
    scenario = _scenario("paper_square_thrusters")
    check_rates(rng, *pair(scenario.robot, scenario.controller, scenario.q0, None, allocator))


def test_the_thruster_states_have_rates(rng):
    """The rotor states follow the controller's in y, and their rates are the Python loop's (not zero)."""
    scenario = _scenario("paper_square_thrusters")
    actuation = scenario_plant("paper_square_thrusters").actuation
    python, native = pair(scenario.robot, scenario.controller, scenario.q0, None, actuation)
    assert native.size == python.rotors.stop == 2 * scenario.robot.nv + python.plant.rotor_size
    y = random_y(rng, python)
    rates = native.rhs(0.5, y)[python.rotors]
    assert np.all(rates != 0.0)
    assert relative_error(rates, python.rhs(0.5, y)[python.rotors]) < RELATIVE


def test_the_covered_scenarios_include_the_joint_box_and_attitude():
    """The scenario test above covers the joint box (paper_repulsive, workclass_bravo) and attitude bounds."""
    controllers = [_scenario(name).controller for name in native_scenarios()]
    assert any(c.joint_box is not None for c in controllers)
    assert any(c._attitude for c in controllers)


def test_rhs_with_every_region_type_both_shapes_and_integral_action(rng):
    """Every built-in region on both points, both potential shapes, attitude, a one-sided and a two-sided
    joint band (the distance shape), integral action with some z at their bound."""
    scenario = _scenario("odin_3d")
    robot = scenario.robot
    vehicle = [
        Sphere([3.0, 2.0, 4.0], 1.0, ("x", "y", "z"), 0.5, "sphere", potential="distance"),
        Box([0.0, 0.0], [0.2, 0.2], ("phi", "theta"), 50.0, "level"),
        Ellipsoid([1.0, 0.5], [0.5, 2.0], ("x", "psi"), 2.0, "ellipsoid", potential="distance"),
        RepulsiveSphere([2.0, 1.0], 0.8, ("x", "z"), 30.0, "obstacle", potential="distance"),
        RepulsiveSphere([0.5, 1.5], 0.5, ("y", "z"), 30.0, "paper obstacle"),
    ]
    end_effector = [
        HalfSpace([0.0, 0.0, 1.0], [0.0, 0.0, 6.0], ("x", "y", "z"), 5.0, "floor", potential="distance"),
        Intersection(
            Box([3.4, 2.3], [0.3, 0.4], ("x", "y"), 20.0, "corridor"),
            HalfSpace([1.0, 1.0], [3.0, 2.0], ("x", "psi"), 8.0, "side"),
            name="both",
        ),
        Ellipsoid([3.4, 2.3, 4.5], [0.2, 0.3, 0.4], ("x", "y", "z"), 40.0, "target"),
    ]
    for potential in ("paper", "distance"):
        controller = RegionController(
            robot,
            vehicle=vehicle,
            end_effector=end_effector,
            damping=[60.0, 0.5],
            check_reachability=False,
            integral_gain=np.linspace(0.5, 2.0, 12),
            integral_limit=4.0,
            joint_limits=True,
            joint_margin=0.3,
            joint_potential=potential,
        )
        python, native = pair(robot, controller, scenario.q0)
        check_rates(rng, python, native)


def test_rhs_without_gravity_compensation(rng):
    scenario = _scenario("paper_square")
    robot = scenario.robot
    controller = RegionController(
        robot,
        vehicle=scenario.controller.vehicle_regions,
        end_effector=scenario.controller.end_effector_regions,
        damping=[35.0, 0.1],
        gravity_compensation=False,
        check_reachability=False,
    )
    check_rates(rng, *pair(robot, controller, scenario.q0))


def test_rhs_compensating_another_models_gravity(rng):
    """A robustness study's plant: the law compensates the nominal model's g, the plant is perturbed."""
    scenario = _scenario("paper_circle")
    nominal = scenario.robot
    plant = nominal.perturbed(added_mass=1.3, damping=0.7, volume=1.05)
    controller = RegionController(
        plant,
        vehicle=scenario.controller.vehicle_regions,
        end_effector=scenario.controller.end_effector_regions,
        damping=[45.0, 0.1],
        gravity_compensation=nominal,
        check_reachability=False,
    )
    python, native = pair(plant, controller, scenario.q0)
    assert native.compensator is not None
    check_rates(rng, python, native)


def test_a_state_that_is_no_state_gets_a_nan_rate(rng):
    scenario = _scenario("paper_square")
    python, native = pair(scenario.robot, scenario.controller, scenario.q0)
    y = random_y(rng, python)
    y[0] = np.nan  # a configuration that is not finite
    assert np.isnan(python.rhs(0.0, y)).all() and np.isnan(native.rhs(0.0, y)).all()


def test_unsupported_says_why(rng):
    from test_native import Linear

    from uvms_pin.controller import as_controller

    scenario = _scenario("paper_square_thrusters")
    robot, controller, actuation = scenario.robot, scenario.controller, scenario.options["actuation"]
    assert "current without a native twin (Linear" in unsupported(Plant.checked(robot, Linear(rng)), controller)

    class Direct:  # a controller that commands the thrusters itself
        def torque(self, terms):
            return np.zeros(robot.nv)

        def actuator_commands(self, terms):
            return np.zeros(len(robot.thrusters)), np.zeros(robot.n_joints)

    direct = as_controller(Direct(), robot.nv)
    assert "drives the actuators" in unsupported(Plant.checked(robot, None, actuation), direct)
    assert unsupported(Plant.checked(robot), direct) is None  # its force, in Python, on the native plant


def test_an_actuation_with_fins_runs_natively():
    """The fins' model, flow and allocation are native (tests/test_native_fins.py holds them to the Python path)."""
    from conftest import ECA_A9_XACRO, load_fetched

    from uvms_pin.actuation import Actuation
    from uvms_pin.controller import as_controller

    robot = load_fetched(ECA_A9_XACRO)
    law = RegionController(
        robot, vehicle=[Box([0.3], [0.1], ("psi",), 5.0, "heading")], end_effector=[], damping=np.full(6, 10.0)
    )
    assert robot.fins and Actuation(robot).fins
    assert unsupported(Plant.checked(robot, None, Actuation(robot)), law) is None
    free = as_controller(None, robot.nv)  # a Python controller: its force in Python, the rest native
    assert unsupported(Plant.checked(robot, None, Actuation(robot)), free) is None
