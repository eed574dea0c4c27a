"""Currents: the dynamics in relative velocity, the three currents, and reaching regions in them."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import REPO, random_state, refused

import uvms_pin
from uvms_pin import errors
from uvms_pin.cli import main
from uvms_pin.currents import Current, GaussMarkov, Process, Profile, Uniform, from_table
from uvms_pin.regions import Box, Sphere
from uvms_pin.report import summary
from uvms_pin.scenario import load_scenario
from uvms_pin.viz import scene

DATA = REPO / "tests" / "data"


def test_galilean_invariance_in_a_uniform_constant_current(model, rng):
    """zeta_dot(zeta; v_c) = zeta_dot_still(zeta - [R^T v_c; 0]) + [-omega x R^T v_c; 0]: the bodies
    and the water translate together, so the relative motion is still-water motion."""
    for _ in range(6):
        q, zeta = random_state(model, rng)
        v_c = rng.normal(size=3) * 0.5
        tau = rng.normal(size=model.nv) * 20
        c = pin.XYZQUATToSE3(q[:7]).rotation.T @ v_c
        relative = zeta - np.r_[c, np.zeros(model.nv - 3)]
        expected = model.forward_dynamics(q, relative, tau) + np.r_[-np.cross(zeta[3:6], c), np.zeros(model.nv - 3)]
        # the same terms summed in another order: round-off relative to the accelerations' size
        np.testing.assert_allclose(
            model.forward_dynamics(q, zeta, tau, current=Uniform(v_c)), expected, rtol=1e-9, atol=1e-9
        )


def neutral_ball():
    """A sphere of water's density, its centre of buoyancy at its centre of gravity."""
    radius, density = 0.3, 1000.0
    mass = density * 4 / 3 * np.pi * radius**3
    inertia = 0.4 * mass * radius**2
    return uvms_pin.load_string(
        f'<robot name="ball"><uvms_pin frame_convention="frd"/><link name="hull"><inertial><mass value="{mass!r}"/>'
        f'<inertia ixx="{inertia!r}" iyy="{inertia!r}" izz="{inertia!r}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">'
        "<fluid_density>1000</fluid_density>"
        f'<link name="hull"><hydrodynamic_model><type>sphere</type><radius>{radius}</radius>'
        "<linear_damping>-20 -20 -20 -1 -1 -1</linear_damping></hydrodynamic_model></link>"
        "</plugin></gazebo></robot>",
        source="ball",
    )


def test_a_neutral_body_left_in_a_current_ends_moving_with_the_water():
    ball = neutral_ball()
    v_c = np.array([0.3, -0.2, 0.1])
    result = uvms_pin.simulate(
        ball, None, ball.configuration(np.zeros(6)), None, 120.0, current=Uniform(v_c), sample_rate=1.0
    )
    R = pin.XYZQUATToSE3(result.q[-1][:7]).rotation
    # linear damping 20 N s/m on (rho V + m_a) = 170 kg: the relative speed decays with a
    # time constant of 8.5 s (faster with the drag), so after 120 s it is below 1e-6 of the 0.4 m/s
    np.testing.assert_allclose(R @ result.zeta[-1, :3], v_c, atol=1e-6)
    assert np.abs(result.zeta[-1, 3:]).max() < 1e-9  # a centred, symmetric body is not turned


def test_an_accelerating_current_pushes_with_the_displaced_and_the_added_mass():
    """Held still in water accelerating at a: F = (rho V + m_a) a, 3/2 rho V a for a sphere.

    The two parts are the Froude-Krylov force and the added mass.
    """
    ball = neutral_ball()
    accelerating = Uniform([[0.0, 0.0, 0.0], [1.0, -0.5, 0.2]], times=[0.0, 10.0])  # a = (0.1, -0.05, 0.02) m/s^2
    q = ball.configuration(np.zeros(6))
    rho_V = ball.hydrodynamics.displaced_mass()
    hold = ball.inverse_dynamics(
        q, np.zeros(6), np.zeros(6), current=accelerating, t=0.0
    )  # still water at t = 0: no drag
    expected = -1.5 * rho_V * np.array([0.1, -0.05, 0.02])  # what must hold the body against the fluid's push
    np.testing.assert_allclose(hold[:3] - ball.restoring_forces(q)[:3], expected, rtol=1e-12, atol=1e-12)


class LinearCurrent(Current):
    """``v_c(p, t) = v_0 + w t + G p``, G symmetric: a linear shear, irrotational as the model takes water to be."""

    def __init__(self, v_0, w, G):
        self.v_0, self.w, self.G = (np.asarray(x, dtype=float) for x in (v_0, w, G))
        assert np.array_equal(self.G, self.G.T)

    def velocity(self, t, position):
        return self.v_0 + self.w * t + self.G @ position

    def time_rate(self, t, position):
        return self.w

    def gradient(self, t, position):
        return self.G


SHEAR = np.array([[0.0, 0.0, 0.2], [0.0, -0.1, 0.05], [0.2, 0.05, 0.1]])  # 1/s


def test_a_ball_crossing_a_shear_current_feels_its_closed_form_force():
    """A neutral sphere at constant velocity ``V`` through the steady shear ``v_c = v_0 + G p``.

    Along its path the water it meets changes at ``G V``, so the added mass
    ``m_a = rho V / 2`` pushes with ``m_a G V``; the water's own acceleration
    ``G v_c`` pushes with ``rho V G v_c`` (Froude-Krylov); the drag is
    ``-(20 u_r + d_Q |u_r| u_r)`` on the relative velocity ``u_r`` in the
    body frame (``d_Q`` the sphere's quadratic drag, from UUV Simulator's
    drag coefficient). Not turning, with its centres at its centre, it needs
    no torque, and a pure translation has no rigid or Kirchhoff force
    (``u x* (m u) = 0`` for a diagonal ``m``). At 30 deg of yaw, forces in
    the body frame.
    """
    ball = neutral_ball()
    rho_V = ball.hydrodynamics.displaced_mass()
    current = LinearCurrent([0.1, -0.2, 0.05], np.zeros(3), SHEAR)
    position, V = np.array([1.5, -2.0, 4.0]), np.array([0.4, 0.3, -0.2])
    q = ball.configuration(np.r_[position, 0.0, 0.0, np.radians(30.0)])
    R = pin.XYZQUATToSE3(q[:7]).rotation
    v_c = current.velocity(0.0, position)
    u_r, d_Q = R.T @ (V - v_c), ball.hydrodynamics.bodies[0].quadratic_damping[:3]
    held = ball.inverse_dynamics(q, np.r_[R.T @ V, np.zeros(3)], np.zeros(6), current=current)
    expected = R.T @ (-0.5 * rho_V * SHEAR @ V - rho_V * SHEAR @ v_c) + 20.0 * u_r + d_Q * np.abs(u_r) * u_r
    # forces of ~100 N from sums of ~10 terms: round-off 100 x 10 x 1.1e-16 ~ 1e-13 N (measured: 5e-15 N)
    np.testing.assert_allclose(held[:3] - ball.restoring_forces(q)[:3], expected, rtol=0, atol=1e-13)
    np.testing.assert_allclose(held[3:] - ball.restoring_forces(q)[3:], 0.0, rtol=0, atol=1e-13)


def test_each_body_sees_a_linear_current_change_along_its_own_path(model, rng):
    """Every model in ``v_c = v_0 + w t + G p``, checked by finite differences in time along the motion.

    The added-mass inertia ``-M_A a_r`` must hold the rate of each body's
    relative twist ``u_r = u - [R_b^T v_c(p_b, t); 0]``, differentiated
    along the motion (``u_r`` only asks the current's velocity); the
    Froude-Krylov push, ``rho V R_b^T Dv_c/Dt`` at the centre of buoyancy,
    the water's material derivative, differentiated along the water's own
    path from the body's centre.
    """
    current = LinearCurrent([0.2, -0.1, 0.05], [0.01, 0.02, -0.01], SHEAR)
    hydro, data = model.hydrodynamics, model.model.createData()
    frames = [model.model.getFrameId(body.link, pin.BODY) for body in hydro.bodies]
    t, h = 3.0, 1e-6
    for _ in range(4):
        q, zeta = random_state(model, rng)
        zeta_dot = rng.normal(size=model.nv)
        parts = model.evaluate(q, zeta, t=t, current=current).fluid_wrenches(zeta_dot)
        ahead, behind = (
            model.evaluate(model.integrate(q, zeta, s), zeta + s * zeta_dot, t=t + s, current=current)
            .fluid_wrenches(zeta_dot)
            .relative_twist
            for s in (h, -h)
        )
        rates = (ahead - behind) / (2 * h)
        pin.framesForwardKinematics(model.model, data, q)
        for b, (body, frame) in enumerate(zip(hydro.bodies, frames)):
            pose = data.oMf[frame] * body.placement  # the body's frame h in the earth frame
            p, v_c = pose.translation, current.velocity(t, pose.translation)
            material = (current.velocity(t + h, p + h * v_c) - current.velocity(t - h, p - h * v_c)) / (2 * h)
            force = hydro.fluid_density * body.volume * pose.rotation.T @ material
            centre = body.placement.inverse() * body.center_of_buoyancy
            # u_r up to ~10 m/s from ~10 operations, over 2h: round-off 10 x 10 x 1.1e-16 / (2h) ~ 5e-9 m/s^2
            # (truncation O(h^2) ~ 1e-12), times |M_A|; measured up to 1.2e-9 |M_A|. The material derivative
            # of a linear current has no truncation: round-off 1.1e-16 |v_c| / h ~ 1e-10 m/s^2, times rho V
            size = max(1.0, np.abs(body.added_mass).max())
            np.testing.assert_allclose(parts.inertia[b], -body.added_mass @ rates[b], rtol=0, atol=1e-8 * size)
            np.testing.assert_allclose(
                parts.froude_krylov[b],
                np.r_[force, np.cross(centre, force)],
                rtol=0,
                atol=1e-9 * max(1.0, hydro.fluid_density * body.volume),
            )


def test_mass_rate_power_is_half_zeta_dM_dt_zeta_in_a_current(model, rng):
    """``terms.mass_rate_power = 1/2 zeta^T (dM/dt) zeta``, with ``dM/dt`` by central differences of ``T``
    along ``q_dot = zeta`` at a fixed ``zeta``: the term the record's ``dV/dt`` adds to
    ``zeta . (tau - n)`` (``V = T + P``), the same in a current as in still water."""
    current = Profile([0.0, 5.0, 12.0], [[0.3, 0.0, 0.0], [0.1, 0.2, 0.0], [-0.1, 0.1, 0.05]])
    h = 1e-5
    for _ in range(6):
        q, zeta = random_state(model, rng)
        terms = model.evaluate(q, zeta, current=current)
        ahead, behind = (model.kinetic_energy(model.integrate(q, zeta, s), zeta) for s in (h, -h))
        # truncation O(h^2) ~ 1e-10 T, round-off 2 x 1.1e-16 T / (2h) ~ 1e-11 T (measured: up to 1.3e-11 T)
        assert terms.mass_rate_power == pytest.approx((ahead - behind) / (2 * h), rel=0, abs=2e-10 * abs(ahead))


# -- the currents ------------------------------------------------------------------


def test_uniform_tables_interpolate_and_hold():
    current = Uniform([[0.0, 0.0, 0.0], [1.0, 2.0, 0.0]], times=[0.0, 4.0])
    np.testing.assert_allclose(current.velocity(1.0), [0.25, 0.5, 0.0])
    np.testing.assert_allclose(current.time_rate(1.0), [0.25, 0.5, 0.0])
    np.testing.assert_allclose(current.velocity(9.0), [1.0, 2.0, 0.0])
    np.testing.assert_allclose(current.time_rate(9.0), 0.0)
    with pytest.raises(errors.ParameterError, match="Uniform: times = .*must be strictly increasing"):
        Uniform([[0, 0, 0], [1, 0, 0]], times=[1.0, 1.0])
    with pytest.raises(errors.ParameterError, match="Uniform: velocity = .*has 2 values, expected 3"):
        Uniform([0.1, 0.2])


def gauss_markov(seed=3):
    return GaussMarkov(
        Process(0.3, 0.1, 0.5, 0.2, 0.05),
        Process(0.5, 0.2, 0.8, 0.1, 0.02),
        Process(0.0, -0.1, 0.1, 0.3, 0.01),
        seed=seed,
        step=0.1,
        duration=5000.0,
    )


def test_gauss_markov_keeps_its_bounds_and_its_mean_and_a_seed_reproduces_it():
    current = gauss_markov()
    speed, horizontal, _vertical = current.states.T
    assert speed.min() >= 0.1 and speed.max() <= 0.5 and horizontal.min() >= 0.2 and horizontal.max() <= 0.8
    # x - mean is an AR(1) series with coefficient 1 - step mu = 0.98 and uniform noise of
    # standard deviation 0.05 / sqrt(12): its mean over n = 50 000 samples has standard error
    # sigma / (1 - 0.98) / sqrt(n) ~ 3e-3; 5 of them is the tolerance
    assert speed.mean() == pytest.approx(0.3, abs=0.015)
    assert np.std(speed) > 0.01  # and it does move
    np.testing.assert_array_equal(gauss_markov(3).states, current.states)
    assert not np.array_equal(gauss_markov(4).states, current.states)
    # NED from UUV Simulator's ENU angles: north = V sin h cos v, east = V cos h cos v, down = -V sin v
    k = 1234
    V, h, v = current.states[k]
    np.testing.assert_allclose(
        current.velocity(k * 0.1), [V * np.sin(h) * np.cos(v), V * np.cos(h) * np.cos(v), -V * np.sin(v)], atol=1e-12
    )
    # between two draws the interpolated speed stays between them, and the rate is the velocity's derivative
    fine = np.linspace(100.0, 110.0, 1001)
    speeds = np.array([np.linalg.norm(current.velocity(t)) for t in fine])
    assert speeds.min() >= 0.1 - 1e-12 and speeds.max() <= 0.5 + 1e-12
    h = 1e-6  # central differences of a C^1 cubic: O(h^2) truncation, round-off ~1e-16 / h
    for t in (100.05, 104.321, 109.99):
        numeric = (current.velocity(t + h) - current.velocity(t - h)) / (2 * h)
        np.testing.assert_allclose(current.time_rate(t), numeric, atol=1e-7)


def test_gauss_markov_is_read_from_uuv_simulators_world_file():
    """uuv_gazebo_worlds' empty_underwater.world, as shipped (tests/data/uuv_worlds)."""
    text = (DATA / "uuv_worlds" / "uuv_gazebo_worlds" / "worlds" / "empty_underwater.world").read_text()
    current = GaussMarkov.from_sdf(text, source="empty_underwater.world", duration=10.0)
    speed = current.processes[0]
    assert (speed.mean, speed.min, speed.max, speed.mu, speed.noise) == (0.0, 0.0, 5.0, 0.0, 0.0)
    np.testing.assert_array_equal(current.velocity(3.0), 0.0)
    with pytest.raises(errors.DescriptionError, match="has no <constant_current> block"):
        GaussMarkov.from_sdf("<sdf/>")


def test_gauss_markov_refuses_bad_parameters():
    with pytest.raises(errors.ParameterError, match=r"GaussMarkov: speed = .*needs min <= mean <= max"):
        GaussMarkov(Process(2.0, 0.0, 1.0))
    with pytest.raises(errors.ParameterError, match=r"speed.mu = 20.0: mu = 20 1/s must be below 1 / step"):
        GaussMarkov(Process(0.2, 0.0, 1.0, mu=20.0), step=0.1)


def test_profile_interpolates_holds_and_refuses_an_unsorted_table():
    profile = Profile([0.0, 10.0, 20.0], [[0.2, 0.0, 0.0], [0.1, 0.1, 0.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(profile.velocity(0.0, [0, 0, 5.0]), [0.15, 0.05, 0.0])
    np.testing.assert_allclose(profile.velocity(0.0, [0, 0, 50.0]), 0.0)
    np.testing.assert_allclose(profile.velocity(0.0, [0, 0, -3.0]), [0.2, 0.0, 0.0])
    np.testing.assert_allclose(profile.gradient(0.0, [0, 0, 5.0])[:, 2], [-0.01, 0.01, 0.0])
    with pytest.raises(
        errors.ParameterError, match=r"Profile: depths = \[0.0, 20.0, 10.0\]: must be strictly increasing"
    ):
        Profile([0.0, 20.0, 10.0], np.zeros((3, 3)))


def test_profile_reads_daves_table():
    profile = Profile.read_dave(DATA / "dave" / "transientOceanCurrentDatabase.csv")
    assert profile.depths[0] == 0.0 and np.all(np.diff(profile.depths) > 0)
    np.testing.assert_array_equal(profile.velocities[:, 2], 0.0)


def test_a_body_in_a_profile_sees_its_own_current(odin):
    """Each body's current at its own depth: a profile is not a uniform current."""
    profile = Profile([0.0, 1.0], [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    q = odin.configuration([0, 0, 0.3, 0, 0, 0], [-1.57, 0.0])  # the arm hanging down, deeper than the hull
    terms = odin.evaluate(q, np.zeros(odin.nv), current=profile)
    depths = terms.body_positions[:, 2]
    relative = terms.fluid_wrenches(np.zeros(odin.nv)).relative_twist
    # at rest the relative twist is minus the current at each body's own depth (1 m/s per metre)
    assert np.ptp(depths) > 0.3
    for body, (depth, u) in enumerate(zip(depths, relative)):
        assert np.linalg.norm(u[:3]) == pytest.approx(np.clip(depth, 0, 1), abs=1e-12), body


# -- scenarios -----------------------------------------------------------------------


def test_scenario_current_table(tmp_path):
    text = (
        REPO / "scenarios" / "paper_square.toml"
    ).read_text() + '\n[current]\ntype = "uniform"\nvelocity = [-0.2, 0.0, 0.0]\n'
    path = tmp_path / "current.toml"
    path.write_text(text)
    scenario = load_scenario(path)
    assert isinstance(scenario.options["current"], Uniform)
    result = scenario.run(duration=5.0, progress=False)
    assert result.metadata["current"] == {"type": "uniform", "velocity": [-0.2, 0.0, 0.0]}
    np.testing.assert_allclose(result.monitors["current:north"], -0.2)
    assert "current: uniform, 0.2 m/s south" in summary(result)
    path.write_text(text.replace('type = "uniform"', 'type = "tidal"'))
    with pytest.raises(
        errors.ScenarioError,
        match=r"current.toml: current.type = 'tidal': must be one of uniform, gauss_markov, profile",
    ):
        load_scenario(path)
    path.write_text(text.replace("velocity = [-0.2", "velocty = [-0.2"))
    with pytest.raises(errors.ScenarioError, match=r"current.velocty = .*did you mean 'velocity'"):
        load_scenario(path)


def test_from_table_builds_each_current():
    assert isinstance(from_table({"type": "profile", "depths": [0, 1], "velocities": [[0, 0, 0], [1, 0, 0]]}), Profile)
    current = from_table(
        {
            "type": "gauss_markov",
            "speed": {"mean": 0.2, "min": 0.0, "max": 0.4, "mu": 0.1, "noise": 0.01},
            "seed": 2,
            "duration": 20.0,
        }
    )
    assert isinstance(current, GaussMarkov) and current.seed == 2


# -- reaching regions ------------------------------------------------------------------


def square_controller(robot, **options):
    potential = options.pop("potential", "paper")
    gains = options.pop("gains", (2.5, 0.6))
    margin = options.pop("margin", 0.0)
    vehicle = [Box([5.5, 5.3], [0.1, 0.1], ("x", "z"), gains[0], "vehicle square", margin=margin, potential=potential)]
    tip = [Box([6.0, 6.0], [0.1, 0.1], ("x", "z"), gains[1], "end-effector square", margin=margin, potential=potential)]
    return uvms_pin.RegionController(robot, vehicle=vehicle, end_effector=tip, damping=(35.0, 0.1), **options)


@pytest.mark.parametrize("name", ["paper_square", "paper_circle"])
def test_with_a_margin_the_paper_runs_end_strictly_inside(name):
    scenario = load_scenario(name)
    c = scenario.controller

    def with_margin(region):
        gain = region.objectives[0].gain
        if isinstance(region, Box):
            return Box(region.center, region.half_widths, ("x", "z"), gain, region.name, margin=0.02)
        return Sphere(region.center, region.radius, ("x", "z"), gain, region.name, margin=0.02)

    controller = uvms_pin.RegionController(
        scenario.robot,
        vehicle=[with_margin(r) for r in c.vehicle_regions.regions],
        end_effector=[with_margin(r) for r in c.end_effector_regions.regions],
        damping=c.damping,
    )
    options = dict(scenario.options, sample_rate=0.5)
    result = uvms_pin.simulate(scenario.robot, controller, scenario.q0, scenario.zeta0, 2000.0, **options)
    for region_set, pose in (
        (controller.vehicle_regions, result.eta[-1]),
        (controller.end_effector_regions, result.p_e[-1]),
    ):
        for region in region_set.regions:
            assert np.all(region.values(pose) < 0), region.name  # strictly inside its real boundary
    assert all(np.isfinite(t) for t in result.entry_times.values())


def test_the_papers_law_is_held_outside_by_a_current_and_integral_action_brings_it_in():
    scenario = load_scenario("paper_square")
    robot, against = scenario.robot, Uniform([-0.2, 0.0, 0.0])
    paper = uvms_pin.simulate(
        robot, square_controller(robot), scenario.q0, None, 300.0, current=against, sample_rate=1.0
    )
    # about 7 N of drag against a boundary stiffness of 0.1 N/m: a metre out (docs/currents.md)
    assert paper.regions[0].distance[-1] > 0.8 and np.isnan(paper.entry_times["vehicle:vehicle square"])
    integral = square_controller(
        robot, potential="distance", gains=(100.0, 10.0), margin=0.02, integral_gain=0.1, integral_limit=20.0
    )
    result = uvms_pin.simulate(robot, integral, scenario.q0, None, 300.0, current=against, sample_rate=1.0)
    assert result.entry_times["vehicle:vehicle square"] < 60.0
    # the integral settles the points on the 2 cm-shrunk boundaries: inside the real ones
    for region_set, pose in (
        (integral.vehicle_regions, result.eta[-1]),
        (integral.end_effector_regions, result.p_e[-1]),
    ):
        assert np.all(region_set.regions[0].values(pose) < 0)
    # the integral holds the drag: its x components add up to about the hull's 7 N
    assert result.monitors["z:0"][-1] + result.monitors["z:6"][-1] == pytest.approx(-7.3, abs=0.5)
    # and V's rate along the run is the power balance, integral term and current included
    measured = np.gradient(result.V, result.t)
    late = result.t > 100.0
    np.testing.assert_allclose(measured[late], result.monitors["dV/dt predicted"][late], atol=1e-3)


def test_integral_action_needs_its_bound():
    robot = load_scenario("paper_square").robot
    with pytest.raises(errors.GainError, match="integral_limit: is required with integral action"):
        square_controller(robot, integral_gain=0.1)
    with pytest.raises(errors.GainError, match=r"integral_gain\[0\] = -0.1: must be a positive number"):
        square_controller(robot, integral_gain=-0.1, integral_limit=5.0)


INTEGRAL_SCENARIO = """
[scenario]
name = "square_in_a_current"
description = "the paper's square against a 0.2 m/s current, distance potentials and region integral action"
duration = 120.0

[model]
vehicle = "odin_arm"

[initial]
eta = [0.5, 0.0, 0.5, 0.0, 0.0, 0.0]
joints = [-1.617, 1.173]

[controller]
damping = [35.0, 0.1]
integral_gain = 0.1
integral_limit = 20.0

[[vehicle]]
type = "box"
name = "vehicle square"
axes = ["x", "z"]
center = [5.5, 5.3]
half_widths = [0.1, 0.1]
gain = 100.0
margin = 0.02
potential = "distance"

[[end_effector]]
type = "box"
name = "end-effector square"
axes = ["x", "z"]
center = [6.0, 6.0]
half_widths = [0.1, 0.1]
gain = 10.0
margin = 0.02
potential = "distance"

[current]
type = "uniform"
velocity = [-0.2, 0.0, 0.0]
"""


def test_the_cli_runs_a_scenario_with_a_current_and_integral_action(tmp_path, capsys):

    path = tmp_path / "integral.toml"
    path.write_text(INTEGRAL_SCENARIO)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert "current: uniform, 0.2 m/s south" in printed
    assert "vehicle:vehicle square" in printed and "inside at the end" in printed
    assert (tmp_path / "out" / "paths_xz.png").stat().st_size > 0


@pytest.mark.parametrize(
    "old,new,message",
    [
        (
            "margin = 0.02\npotential",
            "margin = 0.5\npotential",
            r"vehicle\[0\].margin = 0.5: must be at most the smallest half-width \(0.1\)",
        ),
        (
            'potential = "distance"',
            'potential = "linear"',
            r"vehicle\[0\].potential = 'linear': must be one of paper, distance",
        ),
        ("integral_limit = 20.0\n", "", r"controller.integral_limit: is required with integral action"),
        (
            "integral_gain = 0.1",
            "integral_gain = [0.1, 0.2]",
            r"controller.integral_gain = \[0.1, 0.2\]: must be a positive scalar or 12 positive values",
        ),
    ],
)
def test_bad_region_and_integral_options(tmp_path, old, new, message):
    path = tmp_path / "bad.toml"
    assert old in INTEGRAL_SCENARIO
    path.write_text(INTEGRAL_SCENARIO.replace(old, new, 1))
    with pytest.raises(errors.ScenarioError, match=message):
        load_scenario(path)


def test_the_view_draws_the_current(tmp_path):
    pytest.importorskip("meshcat")

    path = tmp_path / "integral.toml"
    path.write_text(INTEGRAL_SCENARIO.replace("duration = 120.0", "duration = 2.0"))
    result = load_scenario(path).run(progress=False)
    shown = scene(result)
    try:
        transforms = shown._arrow_transforms(result.q[-1], result.tau[-1], result.current[-1])
        transform, length = transforms["current"]
        assert length == pytest.approx(5.0 * 0.2)  # CURRENT_SCALE m per m/s
        np.testing.assert_allclose(transform[:3, 1], [-1.0, 0.0, 0.0], atol=1e-12)  # along the water's velocity
    finally:
        shown.close()


# -- bad input ---------------------------------------------------------------------------------------


PART_CASES = {
    "uniform_current_a_string": (lambda r: Uniform("north"), errors.ParameterError, "velocity = 'north'"),
    "uniform_current_table_of_strings": (
        lambda r: Uniform([["a", 0, 0]], times=[0.0]),
        errors.ParameterError,
        "velocity = ",
    ),
    "profile_velocities_a_string": (
        lambda r: Profile([0.0, 1.0], "still"),
        errors.ParameterError,
        "velocities = 'still'",
    ),
    "gauss_markov_negative_seed": (lambda r: GaussMarkov(seed=-1), errors.ParameterError, "seed = -1"),
    "gauss_markov_seed_a_string": (lambda r: GaussMarkov(seed="a"), errors.ParameterError, "seed = 'a'"),
    "gauss_markov_speed_a_dict": (lambda r: GaussMarkov(speed={"mean": 0.2}), errors.ParameterError, "speed = "),
    "gauss_markov_too_many_draws": (lambda r: GaussMarkov(duration=1e12), errors.ParameterError, "duration = "),
    "current_table_none": (lambda r: from_table(None), errors.ParameterError, "current"),
    "current_table_mistyped_key": (
        lambda r: from_table({"type": "uniform", "velocty": [0, 0, 0]}),
        errors.ParameterError,
        "did you mean 'velocity'",
    ),
    "current_sdf_none": (lambda r: GaussMarkov.from_sdf(None), errors.DescriptionError, "<sdf>"),
}


@pytest.mark.parametrize("call,error,field", PART_CASES.values(), ids=PART_CASES.keys())
def test_bad_part(odin, call, error, field):
    with refused(error, field):
        call(odin)


SDF = "<world><plugin><constant_current><velocity><mean>0.2</mean></velocity></constant_current></plugin></world>"


DAVE_HEADER = "north,east,depth\n# stratified current\n# m/s, m/s, m\n"


def test_a_dave_table_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "dave.csv"
    path.write_bytes(DAVE_HEADER.encode() + b"0.1,0.0,\xff\n")
    with pytest.raises(errors.ParameterError, match=r"dave\.csv: path = .*: is not UTF-8 text"):
        Profile.read_dave(path)


def test_a_dave_table_with_only_its_header_says_so(tmp_path):
    path = tmp_path / "dave.csv"
    path.write_text(DAVE_HEADER)
    with pytest.raises(errors.ParameterError, match=r"dave\.csv: path = .*: has no data rows"):
        Profile.read_dave(path)


# -- custom currents that return the wrong thing -------------------------------------
def _current(uniform: bool, **methods):
    return type(
        "Custom", (Current,), {"uniform": uniform, "velocity": lambda self, t, p: np.array([0.1, 0.0, 0.0]), **methods}
    )()


CURRENT_CASES = {
    "uniform_velocity_of_two": (
        _current(True, velocity=lambda self, t, p: np.array([0.1, 0.0])),
        r"Custom: velocity\(t, position\) = .*shape \(3,\)",
    ),
    "uniform_gradient_of_three": (
        _current(True, gradient=lambda self, t, p: np.zeros(3)),
        r"Custom: gradient\(t, position\) = .*shape \(3, 3\)",
    ),
    "uniform_gradient_two_by_two": (
        _current(True, gradient=lambda self, t, p: np.zeros((2, 2))),
        r"Custom: gradient\(t, position\)",
    ),
    "uniform_time_rate_a_string": (
        _current(True, time_rate=lambda self, t, p: "abc"),
        r"Custom: time_rate\(t, position\) = 'abc'",
    ),
    "field_velocity_a_string": (
        _current(False, velocity=lambda self, t, p: "abc"),
        r"Custom: velocity\(t, position\) = 'abc'",
    ),
    "field_velocity_of_four": (
        _current(False, velocity=lambda self, t, p: np.zeros(4)),
        r"Custom: velocity\(t, position\) = array",
    ),
    "field_time_rate_of_two": (
        _current(False, time_rate=lambda self, t, p: np.zeros(2)),
        r"Custom: time_rate\(t, position\) = array\(\[0\., 0\.\]\)",
    ),
}


@pytest.mark.parametrize("current,field", CURRENT_CASES.values(), ids=CURRENT_CASES.keys())
def test_a_custom_current_of_the_wrong_shape_is_refused(odin, current, field):
    q = odin.configuration([0.5, 0, 0.5, 0.1, 0.2, 0.3], [-1.6, 1.2])
    with pytest.raises(errors.ParameterError, match=field):
        odin.forward_dynamics(q, np.full(odin.nv, 0.1), np.zeros(odin.nv), current=current)


@pytest.mark.parametrize("uniform", [True, False])
def test_a_custom_current_returning_lists_equals_uniform(odin, uniform):
    q, zeta = odin.configuration([0.5, 0, 0.5, 0.1, 0.2, 0.3], [-1.6, 1.2]), np.full(odin.nv, 0.1)
    custom = _current(uniform, velocity=lambda self, t, p: [0.1, 0, 0], gradient=lambda self, t, p: [[0] * 3] * 3)
    expected = odin.forward_dynamics(q, zeta, np.zeros(odin.nv), current=Uniform([0.1, 0.0, 0.0]))
    # the same flow rows reach the same kernels: equal to round-off only
    np.testing.assert_allclose(
        odin.forward_dynamics(q, zeta, np.zeros(odin.nv), current=custom), expected, rtol=1e-12, atol=1e-12
    )


CURRENT_ARGUMENT_CASES = {
    "profile_velocity_without_a_position": (
        lambda: Profile([0.0, 1.0], [[0, 0, 0], [1, 0, 0]]).velocity(0, None),
        errors.StateError,
        r"Profile\.velocity: position: is missing",
    ),
    "profile_gradient_at_a_string": (
        lambda: Profile([0.0, 1.0], [[0, 0, 0], [1, 0, 0]]).gradient(0, "abc"),
        errors.StateError,
        r"Profile\.gradient: position = 'abc'",
    ),
    "profile_table_without_depths": (
        lambda: from_table({"type": "profile"}),
        errors.ParameterError,
        r"Profile: depths: is required",
    ),
    "read_dave_of_none": (
        lambda: Profile.read_dave(None),
        errors.ParameterError,
        r"Profile\.read_dave: path: must be the path",
    ),
    "from_sdf_with_an_unknown_keyword": (
        lambda: GaussMarkov.from_sdf(SDF, foo=1),
        errors.ParameterError,
        r"GaussMarkov\.from_sdf: foo = 1: is not a keyword here \(keywords: seed, step, duration\)",
    ),
}


@pytest.mark.parametrize("call,error,field", CURRENT_ARGUMENT_CASES.values(), ids=CURRENT_ARGUMENT_CASES.keys())
def test_bad_current_argument(call, error, field):
    with pytest.raises(error, match=field):
        call()
