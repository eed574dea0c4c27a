"""The paper's three runs (Figs. 5-9) and the 3-D scenario, checked against its claims.

A note on "ends inside": the potential of eq. (15) is flat at a region's
boundary (its stiffness there is 4 k eps^2: 0.1 N/m for the vehicle's square),
so a point that approaches from outside creeps in with a time constant of
(K_v + D) / (4 k eps^2): about 550 s for the square run, 1700 s for the
obstacle run. The theorem promises convergence to the closed region, and the
runs show exactly that: each point enters or comes within a few centimetres,
still closing, with the speed decayed; continued, the vehicle closes at the
rate that stiffness predicts. docs/paper_runs.md has the numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

import uvms_pin
from uvms_pin.scenario import load_scenario

#: Largest rise of V between samples that integration error explains: V is
#: O(1e3) J at the start and the integrator keeps ~1e-8 relative accuracy.
V_TOLERANCE = 1e-5


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in ("paper_square", "paper_circle", "paper_repulsive", "odin_3d"):
        scenario = load_scenario(name)
        out[name] = (scenario, scenario.run(progress=False))
    return out


def distances(scenario, result, k=-1):
    c = scenario.controller
    return [r.distance(result.eta[k]) for r in c.vehicle_regions.regions], [
        r.distance(result.p_e[k]) for r in c.end_effector_regions.regions
    ]


@pytest.mark.parametrize("name", ["paper_square", "paper_circle", "paper_repulsive", "odin_3d"])
def test_lyapunov_function_never_increases(runs, name):
    _, result = runs[name]
    assert np.diff(result.V).max() < V_TOLERANCE
    assert result.V[-1] < 1e-6 * result.V[0]


@pytest.mark.parametrize("name", ["paper_square", "paper_repulsive", "odin_3d"])
def test_lyapunov_rate_along_the_run_matches_eq_30(runs, name):
    """At states along the run, dV/dt of the closed loop against -zeta^T (K_v + D) zeta."""
    scenario, result = runs[name]
    robot, controller = scenario.robot, scenario.controller
    h = 1e-6  # central difference along the closed-loop flow: O(h^2) truncation
    for k in np.linspace(0, len(result.t) - 1, 25).astype(int)[1:]:
        q, zeta = result.q[k], result.zeta[k]
        terms = robot.evaluate(q, zeta)
        zeta_dot = terms.acceleration(controller.torque(terms))
        plus = robot.evaluate(robot.integrate(q, zeta, h), zeta + h * zeta_dot)
        minus = robot.evaluate(robot.integrate(q, zeta, -h), zeta - h * zeta_dot)
        rate = (controller.lyapunov(plus) - controller.lyapunov(minus)) / (2 * h)
        # round-off of V (up to 1e4 J) over 2h, and the prediction's own size
        assert rate == pytest.approx(controller.lyapunov_rate(terms), rel=1e-5, abs=1e-16 * result.V[0] / h * 10)


@pytest.mark.parametrize("name", ["paper_square", "paper_circle", "paper_repulsive"])
def test_paper_runs_converge_to_their_regions(runs, name):
    scenario, result = runs[name]
    vehicle, tip = distances(scenario, result)
    half = len(result.t) // 2
    vehicle_half, tip_half = distances(scenario, result, half)
    # within 5 cm of the 10 cm regions at the end, and still closing
    assert max(vehicle) < 0.05 and max(tip) < 0.05
    assert max(vehicle) <= max(vehicle_half) and max(tip) <= max(tip_half)
    assert np.linalg.norm(result.zeta[-1]) < 1e-3


def test_square_run_enters_both_regions(runs):
    _, result = runs["paper_square"]
    assert 0 < result.entry_times["vehicle:vehicle square"] < 10
    assert 0 < result.entry_times["end_effector:end-effector square"] < 10
    scenario = runs["paper_square"][0]
    assert scenario.controller.end_effector_regions.contains(result.p_e[-1])


def test_repulsive_run_keeps_out_of_the_obstacle(runs):
    _scenario, result = runs["paper_repulsive"]
    path = result.eta[:, [0, 2]]
    gap = np.linalg.norm(path - [3.0, 2.5], axis=1)
    assert gap.min() > 0.1  # never inside the obstacle circle
    assert gap.min() < 0.9  # it did enter the keep-out zone, and was pushed out of it
    assert gap[-1] > 0.9
    # the same run without the repulsive regions goes straight through the zone
    straight = np.linspace([0.5, 0.5], [5.5, 5.3], 200)
    assert np.linalg.norm(straight - [3.0, 2.5], axis=1).min() < gap.min()


@pytest.mark.parametrize("name", ["paper_square", "paper_circle", "paper_repulsive"])
def test_paper_runs_stay_planar(runs, name):
    _, result = runs[name]
    assert np.abs(result.eta[:, [1, 3, 5]]).max() < 1e-10
    assert np.abs(result.zeta[:, [1, 3, 5]]).max() < 1e-10


def test_three_dimensional_run_ends_in_every_region(runs):
    scenario, result = runs["odin_3d"]
    c = scenario.controller
    # inside, or on the boundary it reached from outside: a point that creeps onto a region's
    # edge ends within a hair of it (here the roll bound, 1e-8 rad)
    assert max(r.distance(result.eta[-1]) for r in c.vehicle_regions.regions) < 1e-6
    assert max(r.distance(result.p_e[-1]) for r in c.end_effector_regions.regions) < 1e-6
    assert np.linalg.norm(result.zeta[-1]) < 1e-3
    # out of the plane: the vehicle moved sideways and turned to bring its arm to the target
    assert abs(result.eta[-1, 1]) > 1.0 and abs(result.eta[-1, 5]) > 0.1


@pytest.mark.parametrize("name", ["paper_square", "paper_circle"])
def test_last_centimetres_close_at_the_rate_the_flat_potential_predicts(runs, name):
    """Continued for 3000 s, the vehicle creeps onto its region as 4 k eps^2 / (K_vV + D_u) predicts."""
    scenario, result = runs[name]
    robot, c = scenario.robot, scenario.controller
    more = uvms_pin.simulate(robot, c, result.q[-1], result.zeta[-1], 3000.0, progress=False, sample_rate=0.1)
    region = c.vehicle_regions.regions[0]
    k, eps = region.objectives[0].gain, getattr(region, "radius", None) or region.half_widths[0]
    surge_damping = robot.hydrodynamics.bodies[0].linear_damping[0, 0]  # the hull's 20 N s/m
    predicted = 4 * k * eps**2 / (c.damping[0] + surge_damping)
    tail = more.t > 1000.0  # past the arm's own transients
    distance = np.array([region.distance(eta) for eta in more.eta[tail]])
    measured = -np.polyfit(more.t[tail], np.log(distance), 1)[0]
    # the arm's links add their own drag and inertia coupling: a few percent
    assert measured == pytest.approx(predicted, rel=0.05)
    assert distance[-1] < 1e-3  # and the vehicle ends within a millimetre of its region
