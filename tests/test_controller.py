"""The region controller (eq. 23, two-block form), its Lyapunov function and its limits."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import REPO, box_b, random_state, refused
from scipy.optimize import least_squares

import uvms_pin
from uvms_pin import errors
from uvms_pin.controller import RegionController
from uvms_pin.currents import GaussMarkov, Uniform
from uvms_pin.regions import Box, Sphere
from uvms_pin.report import summary


def controller_3d(robot, **options):
    vehicle = [
        Sphere([3, 2, 4], 1.0, ("x", "y", "z"), 0.5, "vehicle sphere"),
        Box([0, 0], [0.2, 0.2], ("phi", "theta"), 50.0, "level"),
    ]
    end_effector = [Sphere([3.4, 2.3, 4.5], 0.1, ("x", "y", "z"), 50.0, "end-effector sphere")]
    return uvms_pin.RegionController(robot, vehicle=vehicle, end_effector=end_effector, damping=(60.0, 0.5), **options)


def test_torque_is_the_two_block_law(odin, rng):
    controller = controller_3d(odin)
    for _ in range(10):
        q, zeta = random_state(odin, rng)
        eta, p_e = odin.eta(q), odin.end_effector(q)
        gradient = np.r_[
            sum(r.potential_gradient(eta) for r in controller.vehicle_regions.regions),
            sum(r.potential_gradient(p_e) for r in controller.end_effector_regions.regions),
        ]
        expected = -odin.jacobian(q).T @ gradient - controller.damping * zeta + odin.restoring_forces(q)
        np.testing.assert_allclose(controller(q, zeta), expected, rtol=1e-10, atol=1e-9)


def test_end_effector_block_is_not_dropped(odin):
    """Erratum 1: with only P_V the end effector would feel nothing."""
    controller = controller_3d(odin)
    q = odin.configuration([3, 2, 4, 0, 0, 0], [-0.8, 0.4])  # vehicle inside its region, level
    assert controller.vehicle_regions.potential(odin.eta(q)) == 0
    tau = controller(q, np.zeros(odin.nv)) - odin.restoring_forces(q)
    assert np.abs(tau).max() > 1.0  # the end-effector potential still pulls


def test_regions_go_by_keyword_only(odin):
    """Swapped positional region lists can't be silently wrong: they are refused."""
    vehicle, end_effector = [Sphere([3, 2, 4], 1.0, name="v")], [Sphere([3.4, 2.3, 4.5], 0.1, name="e")]
    with pytest.raises(TypeError):
        uvms_pin.RegionController(odin, end_effector, vehicle, (60.0, 0.5))  # the old positional order
    controller = uvms_pin.RegionController(
        odin, vehicle=vehicle, end_effector=end_effector, damping=(60.0, 0.5), check_reachability=False
    )
    assert [r.point for r in controller.region_sets] == ["vehicle", "end_effector"]


def test_gravity_compensation_must_be_a_robot_by_type(odin):
    class LooksLikeARobot:
        nv = 8

        def restoring_forces(self, q):
            return np.zeros(8)

    with pytest.raises(errors.GainError, match="gravity_compensation = .*must be True, False or a Robot"):
        controller_3d(odin, gravity_compensation=LooksLikeARobot())


def test_gravity_compensation_options(odin, tmp_path, rng):
    q, zeta = random_state(odin, rng)
    exact, off = controller_3d(odin), controller_3d(odin, gravity_compensation=False)
    np.testing.assert_allclose(exact(q, zeta) - off(q, zeta), odin.restoring_forces(q), atol=1e-10)
    heavy = uvms_pin.load_string(odin.urdf.replace('<mass value="125.0"/>', '<mass value="130.0"/>'), source="heavy")
    other = controller_3d(odin, gravity_compensation=heavy)
    np.testing.assert_allclose(other(q, zeta) - off(q, zeta), heavy.restoring_forces(q), atol=1e-10)


@pytest.mark.parametrize("damping", [(35.0, 0.0), (-1.0, 0.1), np.ones(5)])
def test_damping_must_be_positive_and_well_sized(odin, damping):
    with pytest.raises(errors.GainError, match="RegionController: damping"):
        uvms_pin.RegionController(odin, vehicle=[Sphere([0, 0, 0], 1.0)], end_effector=[], damping=damping)


def test_unreachable_regions_are_refused(odin):
    vehicle = [Box([0.0, 0.0], [0.1, 0.1], ("x", "z"), 1.0, "vehicle box")]
    end_effector = [Box([3.0, 0.0], [0.1, 0.1], ("x", "z"), 1.0, "end-effector box")]  # 3 m away; the arm reaches 0.9 m
    with pytest.raises(
        errors.UnreachableRegionError,
        match=r"no configuration puts the vehicle in \['vehicle box'\] and the end effector in \['end-effector box'\]",
    ):
        uvms_pin.RegionController(odin, vehicle=vehicle, end_effector=end_effector, damping=(35.0, 0.1))


def test_reachability_search_finds_a_configuration_inside_everything(odin):
    controller = controller_3d(odin, check_reachability=False)
    q = controller.check_reachability()
    assert controller.vehicle_regions.values(odin.eta(q)).max() < 1e-8
    assert controller.end_effector_regions.values(odin.end_effector(q)).max() < 1e-8


def test_stall_where_the_pulls_cancel_is_reported(tmp_path):
    """Erratum 4: J^T [dP_V; dP_M] = 0 with nonzero potentials."""
    vehicle = uvms_pin.load_string(
        '<robot name="block"><uvms_pin frame_convention="frd"/><link name="hull"><inertial><mass value="10"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">'
        '<link name="hull"><volume>0.01</volume>'
        "<hydrodynamic_model><type>fossen</type>"
        "<linear_damping>-5 -5 -5 -1 -1 -1</linear_damping></hydrodynamic_model></link>"
        "</plugin></gazebo></robot>",
        source="block",
    )
    pull_forward = [Box([1.0], [0.1], ("x",), 1.0, "ahead")]
    pull_back = [Box([-1.0], [0.1], ("x",), 1.0, "behind")]  # the "end effector" is the hull itself
    controller = uvms_pin.RegionController(
        vehicle, vehicle=pull_forward, end_effector=pull_back, damping=(5.0, 1.0), check_reachability=False
    )
    report = controller.rest_report(vehicle.evaluate(vehicle.configuration(np.zeros(6))))
    assert report["stalled"] and not report["vehicle_inside"] and not report["end_effector_inside"]
    with pytest.raises(errors.UnreachableRegionError):
        controller.check_reachability()
    result = uvms_pin.simulate(
        vehicle, controller, vehicle.configuration(np.zeros(6)), np.zeros(6), 1.0, progress=False, rest_speed=1e-4
    )
    assert "STALLED" in summary(result)


def test_lyapunov_rate_prediction_matches_the_derivative_of_V(odin, rng):
    """Eq. (30) at a state: dV/dt along the closed loop = -zeta^T (K_v + D) zeta."""
    controller = controller_3d(odin)
    h = 1e-6  # near the regions V ~ 1e2 J: truncation ~1e-10, round-off ~1e-16 * 1e2 / h ~ 1e-8
    for _ in range(5):
        eta = np.r_[[3, 2, 4] + rng.uniform(-1.5, 1.5, 3), rng.uniform(-0.4, 0.4, 3)]
        q, zeta = odin.configuration(eta, rng.uniform(-1, 1, 2)), 0.3 * rng.normal(size=odin.nv)
        terms = odin.evaluate(q, zeta)
        zeta_dot = terms.acceleration(controller.torque(terms))
        plus, minus = (
            odin.evaluate(odin.integrate(q, zeta, h), zeta + h * zeta_dot),
            odin.evaluate(odin.integrate(q, zeta, -h), zeta - h * zeta_dot),
        )
        rate = (controller.lyapunov(plus) - controller.lyapunov(minus)) / (2 * h)
        assert rate == pytest.approx(controller.lyapunov_rate(terms), rel=1e-6, abs=1e-6)


def square(robot, half_width, **options):
    vehicle = [Box([5.5, 5.3], [half_width] * 2, ("x", "z"), 2.5, "vehicle")]
    end_effector = [Box([6.0, 6.0], [half_width] * 2, ("x", "z"), 0.6, "end effector")]
    return uvms_pin.RegionController(robot, vehicle=vehicle, end_effector=end_effector, damping=(35.0, 0.1), **options)


def test_shrinking_regions_gives_setpoint_control(odin):
    q0 = odin.configuration([0.5, 0, 0.5, 0, 0, 0], [-1.6167, 1.1726])
    setpoint = uvms_pin.RegionController.setpoint(
        odin,
        vehicle=[5.5, 0, 5.3, 0, 0, 0],
        end_effector=[6.0, 0, 6.0, 0, 0, 0],
        axes=("x", "z"),
        gains=(2.5, 0.6),
        damping=(35.0, 0.1),
    )
    reference = uvms_pin.simulate(odin, setpoint, q0, None, 30.0, sample_rate=2)
    gaps = []
    for half_width in (0.1, 0.03, 0.01, 0.003):
        run = uvms_pin.simulate(odin, square(odin, half_width), q0, None, 30.0, sample_rate=2)
        gaps.append(np.abs(run.eta[:, [0, 2]] - reference.eta[:, [0, 2]]).max())
    # the trajectories approach the setpoint controller's as the regions shrink
    assert all(b < a for a, b in itertools.pairwise(gaps))
    assert gaps[-1] < 0.05 * gaps[0]


def test_without_gravity_compensation_the_offset_is_what_the_potentials_predict(odin):
    """At rest 0 = -J^T grad P - g(q): solved statically, and reached dynamically."""
    controller = square(odin, 0.1, gravity_compensation=False)
    q0 = odin.configuration([5.5, 0, 5.3, 0, 0, 0], [-1.6167, 1.1726])
    run = uvms_pin.simulate(odin, controller, q0, None, 1500.0, sample_rate=0.2)
    assert np.linalg.norm(run.zeta[-1]) < 1e-4

    def residual(delta):
        q = odin.integrate(q0, delta, 1.0)
        gradient = np.r_[
            controller.vehicle_regions.gradient(odin.eta(q)),
            controller.end_effector_regions.gradient(odin.end_effector(q)),
        ]
        return (odin.jacobian(q).T @ gradient + odin.restoring_forces(q))[[0, 2, 4, 6, 7]]

    # start the static solve from the dynamic end state's neighbourhood, planar unknowns only
    start = np.zeros(odin.nv)
    solution = least_squares(
        lambda d: residual(np.array([d[0], 0, d[1], 0, d[2], 0, d[3], d[4]])),
        start[[0, 2, 4, 6, 7]],
        xtol=1e-14,
        ftol=1e-14,
    )
    d = solution.x
    predicted = odin.integrate(q0, np.array([d[0], 0, d[1], 0, d[2], 0, d[3], d[4]]), 1.0)
    assert np.abs(solution.fun).max() < 1e-8
    # the vehicle sinks below its box until the potentials hold its 3.5 N of net weight; x, inside
    # its band, is not determined by the statics (any x there is at rest), depth is
    final = odin.eta(run.q[-1])
    assert odin.eta(predicted)[2] > 5.4 + 0.5 and abs(final[0] - 5.5) < 0.1
    assert final[2] == pytest.approx(odin.eta(predicted)[2], abs=2e-3)
    assert odin.end_effector(run.q[-1])[2] == pytest.approx(odin.end_effector(predicted)[2], abs=2e-3)


def readme_block(marker: str) -> str:
    """The fenced Python block that follows ``<!-- readme-example: <marker> ...`` in the README."""
    text = (REPO / "README.md").read_text()
    after = text[text.index(f"<!-- readme-example: {marker}") :]
    start = after.index("```python\n") + len("```python\n")
    return after[start : after.index("```", start)]


def test_the_readme_custom_controller_runs_through_simulate(odin):
    """The README's own PD law, run as written: the vehicle settles at its goal pose."""
    namespace = {
        "np": np,
        "uvms_pin": uvms_pin,
        "robot": odin,
        "q": odin.configuration(eta=[0.5, 0, 0.5, 0, 0, 0], joints=[-1.6, 1.2]),
    }
    exec(readme_block("custom-controller"), namespace)  # noqa: S102 - the README's own block, run as a reader would
    hold = namespace["hold"]
    # a damped PD settles in about 20 s (omega_n = sqrt(K_p / m) ~ 0.5 rad/s): 60 s leaves millimetres
    np.testing.assert_allclose(hold.eta[-1], [1.0, 0.5, 2.0, 0, 0, 0.3], atol=5e-3)
    # a duck-typed controller: adapted once at the run's boundary to the one protocol
    adapted = uvms_pin.controller.as_controller(namespace["HoldPose"](odin, np.zeros(6)), odin.nv)
    assert isinstance(adapted, uvms_pin.Controller) and adapted.state_size == 0


# -- the protocol: a subclass, a duck, a stateful controller -------------------------------------
class _HoldDepth(uvms_pin.Controller):
    """PD on the pose, with integral action on depth: ``s_dot = z - z_goal``, a pull ``-K_i s`` on z.

    The force is built on eta's rows of J (earth frame): ``tau = g - J_eta^T (K_p (eta - eta_goal) + K_i s e_z)
    - K_d zeta``. Without the integral a steady vertical drag holds the vehicle off by F / K_p.
    """

    def __init__(self, robot, eta_goal, integral: bool):
        self.eta_goal, self.integral = np.asarray(eta_goal, float), integral
        self.kp = np.array([200.0, 200.0, 200.0, 400.0, 400.0, 400.0])  # N/m, N m/rad
        self.kd = np.r_[np.full(6, 300.0), np.full(robot.n_joints, 5.0)]  # N s/m, N m s/rad
        self.ki = 100.0  # N/(m s)

    @property
    def state_size(self):
        return 1 if self.integral else 0

    def state_rate(self, terms, state):
        return np.array([terms.eta[2] - self.eta_goal[2]]) if self.integral else np.zeros(0)

    def torque(self, terms, state):
        pull = self.kp * (terms.eta - self.eta_goal)
        if self.integral:
            pull[2] += self.ki * state[0]
        return terms.g - terms.J[:6].T @ pull - self.kd * terms.zeta


#: A damping of 50 N s/m on the vehicle and 0.5 N m s/rad on the light arm joints (more there is stiff).
_DAMPING = np.array([50.0] * 6 + [0.5, 0.5])


class _OnlyTorque(uvms_pin.Controller):
    """The least a subclass writes: torque, with its (empty) state."""

    def torque(self, terms, state):
        return terms.g - _DAMPING * terms.zeta


class _DuckTorque:
    """Not a Controller at all: one method, one argument."""

    def torque(self, terms):
        return terms.g - _DAMPING * terms.zeta


def test_a_subclass_with_only_torque_and_a_duck_typed_controller_run_alike(odin):
    q0 = odin.configuration([0.5, 0.0, 2.0, 0.0, 0.0, 0.0], [-1.6, 1.2])
    zeta0 = np.r_[0.2, 0.0, 0.1, np.zeros(odin.nv - 3)]
    subclass = uvms_pin.simulate(odin, _OnlyTorque(), q0, zeta0, 5.0, progress=False)
    duck = uvms_pin.simulate(odin, _DuckTorque(), q0, zeta0, 5.0, progress=False)
    # the same law through the two doors: the same ODE, evaluated in the same order, bit for bit
    assert np.array_equal(subclass.q, duck.q) and subclass.n_rhs == duck.n_rhs
    # the damping takes the motion out: (m + m_A) / K_d ~ 5 s, so 5 s leaves about 1/e of the speed
    assert np.linalg.norm(subclass.zeta[-1]) < 0.5 * np.linalg.norm(zeta0)
    # a custom controller has no regions and no Lyapunov function: the result says so, it does not invent them
    assert subclass.regions == [] and subclass.entry_times == {} and np.isnan(subclass.V).all()


def test_integral_action_through_the_protocol_holds_a_depth_against_a_vertical_current(odin):

    current = Uniform([0.0, 0.0, 0.1])  # 0.1 m/s downwards: a steady drag on the vehicle and its arm
    eta_goal = np.array([0.5, 0.0, 2.0, 0.0, 0.0, 0.0])
    q0 = odin.configuration(eta_goal, [-1.6, 1.2])
    runs = {
        integral: uvms_pin.simulate(
            odin, _HoldDepth(odin, eta_goal, integral), q0, None, 40.0, current=current, progress=False
        )
        for integral in (False, True)
    }
    offset = {integral: abs(run.eta[-1, 2] - eta_goal[2]) for integral, run in runs.items()}
    # PD alone: the steady drag over K_p = 200 N/m leaves 1.4 cm (measured), well above 5 mm
    assert offset[False] > 5e-3
    # with the integral (slow mode K_i / K_p = 0.5 1/s) the error decays within seconds: 1e-7 m measured
    assert offset[True] < 1e-3
    assert np.abs(runs[True].eta[-50:, 2] - eta_goal[2]).max() < 1e-3


def test_a_region_controller_refuses_a_plant_it_was_not_built_for(odin):
    rov = uvms_pin.load(REPO / "urdf" / "workclass_rov" / "workclass_rov.urdf")
    controller = controller_3d(odin, check_reachability=False)
    with pytest.raises(errors.StateError, match=r"simulate: controller = 'RegionController': was built for 'odin"):
        uvms_pin.simulate(rov, controller, None, None, 0.1, progress=False)
    # a perturbed copy of its own robot (model errors) is the same plant structure: accepted
    uvms_pin.simulate(odin.perturbed(added_mass=1.1), controller, None, None, 0.1, progress=False)


def test_a_nan_in_the_integral_state_is_named_as_the_state(odin):
    controller = controller_3d(odin, check_reachability=False, integral_gain=0.1, integral_limit=10.0)
    terms = odin.evaluate(odin.neutral_configuration)
    with pytest.raises(errors.StateError, match=r"RegionController.torque: state: has a NaN"):
        controller.torque(terms, np.r_[np.nan, np.zeros(11)])


# -- bad input ---------------------------------------------------------------------------------------


PART_CASES = {
    "controller_regions_not_regions": (
        lambda r: uvms_pin.RegionController(r, vehicle=[1], end_effector=[], damping=(1, 1)),
        errors.RegionError,
        "vehicle[0]",
    ),
    "controller_damping_a_string": (
        lambda r: uvms_pin.RegionController(r, vehicle=[], end_effector=[], damping="high"),
        errors.GainError,
        "damping = 'high'",
    ),
    "controller_check_reachability_a_string": (
        lambda r: uvms_pin.RegionController(r, vehicle=[], end_effector=[], damping=(1, 1), check_reachability="no"),
        errors.GainError,
        "check_reachability = 'no'",
    ),
    "setpoint_of_a_string": (
        lambda r: uvms_pin.RegionController.setpoint(
            r, vehicle="home", end_effector=np.zeros(6), axes=("x", "z"), gains=(1, 1), damping=(1, 1)
        ),
        errors.RegionError,
        "vehicle = 'home'",
    ),
    "reachability_from_no_start": (
        lambda r: uvms_pin.RegionController(
            r, vehicle=[], end_effector=[], damping=(1, 1), check_reachability=False
        ).check_reachability(starts=0),
        errors.GainError,
        "starts = 0",
    ),
    "rest_report_of_a_string": (
        lambda r: uvms_pin.RegionController(
            r, vehicle=[], end_effector=[], damping=(1, 1), check_reachability=False
        ).rest_report("at rest"),
        errors.StateError,
        "terms = 'str'",
    ),
}


@pytest.mark.parametrize("call,error,field", PART_CASES.values(), ids=PART_CASES.keys())
def test_bad_part(odin, call, error, field):
    with refused(error, field):
        call(odin)


# -- bad regions and controllers ---------------------------------------------------------------------


def _controller(robot, **options) -> RegionController:
    """A controller on one vehicle box, not checked for reachability (the cases are about its arguments)."""
    return RegionController(
        robot, vehicle=[box_b()], end_effector=[], damping=(1, 1), check_reachability=False, **options
    )


def _integral(robot) -> RegionController:
    return _controller(robot, integral_gain=1.0, integral_limit=1.0)


def _terms(robot):
    return robot.evaluate(robot.configuration([0.5, 0, 0.5, 0.1, 0.2, 0.3], [-1.6, 1.2]), np.full(robot.nv, 0.1))


def _gains(**options):
    return lambda r: RegionController(
        r, vehicle=[], end_effector=[], check_reachability=False, **{"damping": (1, 1), **options}
    )


REGION_CASES = {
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
    with refused(error, field):
        call(odin)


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


PROTOCOL_CASES = {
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


@pytest.mark.parametrize("controller,error,field", PROTOCOL_CASES.values(), ids=PROTOCOL_CASES.keys())
def test_bad_controller_for_simulate(odin, controller, error, field):
    with refused(error, field):
        uvms_pin.simulate(odin, controller, None, None, 0.1, progress=False)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the start's record() sees the same overflow
def test_a_gain_whose_potential_overflows_at_the_start_is_named(odin):
    # k max(0, f) df/dx overflows for k = 1e308 with f = 25 m^2 at the start
    controller = RegionController(
        odin, vehicle=[box_b(gain=1e308)], end_effector=[], damping=(35, 0.1), check_reachability=False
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
