"""The bundled work-class ROV (RexROV's coefficients, a ROS/FLU description): its table, and runs."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import uvms_pin
from uvms_pin.scenario import load_scenario

WORKCLASS = Path(__file__).resolve().parents[1] / "urdf" / "workclass_rov" / "workclass_rov.urdf"


@pytest.fixture(scope="module")
def rov():
    return uvms_pin.load(WORKCLASS)


def test_workclass_parameters_match_the_table(rov):
    assert rov.frame_convention == "flu" and rov.nv == 6
    assert rov.model.inertias[1].mass == pytest.approx(1862.87)
    [hull] = rov.hydrodynamics.bodies
    assert hull.volume == 1.83826 and rov.hydrodynamics.fluid_density == 1028.0
    # Berg (2012) as UUV Simulator applies it: in the hull's FRD twin, symmetric, coupled
    M_A = hull.added_mass
    assert M_A[2, 2] == 3659.9 and M_A[0, 4] == -165.54 and M_A[1, 3] == 409.44
    np.testing.assert_array_equal(M_A, M_A.T)
    np.testing.assert_array_equal(np.diag(hull.linear_damping), [74.82, 69.48, 728.4, 268.8, 309.77, 105])


def test_workclass_floats_and_rights_itself(rov):
    """263 N positively buoyant, centre of buoyancy 0.3 m above the centre of gravity."""
    q = rov.configuration([0, 0, 10, 0, 0, 0])
    g = rov.restoring_forces(q)
    assert g[2] == pytest.approx(
        (1028.0 * 1.83826 - 1862.87) * 9.81, rel=1e-9
    )  # +: buoyancy up, in the sign of eq. (6)
    tilted = rov.configuration([0, 0, 10, 0.1, 0, 0])
    assert rov.restoring_forces(tilted)[3] > 0  # a righting moment opposes the roll


def test_published_rounding_asymmetry_is_averaged_with_a_warning(tmp_path):
    raw = (
        WORKCLASS.read_text().replace("10.7745\n", "10.774\n", 1).replace("   10.7745  21.019", "   10.775  21.019", 1)
    )
    assert "10.774\n" in raw and "10.775" in raw
    path = tmp_path / "rexrov_raw.urdf"
    path.write_text(raw)
    with pytest.warns(UserWarning, match=r"<added_mass> is asymmetric by 0.001 \(rounding in the published table\)"):
        robot = uvms_pin.load(path)
    assert robot.hydrodynamics.bodies[0].added_mass[2, 5] == pytest.approx(10.7745)


def test_workclass_free_motion_rises(rov):
    result = uvms_pin.simulate(rov, None, rov.configuration([0, 0, 10, 0, 0, 0]), None, 20.0)
    assert result.eta[-1, 2] < 10.0 - 0.1  # NED: it rises
    assert np.all(np.isfinite(result.q))


@pytest.fixture(scope="module")
def bravo_run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        scenario = load_scenario("workclass_bravo")
    return scenario, scenario.run(progress=False)


def test_workclass_bravo_scenario_reaches_its_regions(bravo_run):
    scenario, result = bravo_run
    c = scenario.controller
    assert scenario.robot.nv == 12
    assert np.diff(result.V).max() < 1e-5
    assert c.vehicle_regions.contains(result.eta[-1])  # inside the vehicle sphere, and level
    tip = c.end_effector_regions.regions[0]
    # the end effector creeps up to its sphere from outside, where the potential's pull vanishes
    # (docs/paper_runs.md): 1e-4 m is ten times the distance left at rest, so a slower approach fails
    assert tip.distance(result.p_e[-1]) < 1e-4
    assert np.linalg.norm(result.zeta[-1]) < 1e-3
    assert abs(result.eta[-1, 1] - result.eta[0, 1]) > 0.1  # a spatial run: it left the x-z plane
