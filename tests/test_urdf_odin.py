"""The bundled ODIN model: its parameter table (urdf/odin_arm/README.md), and a simulation of it."""

from __future__ import annotations

import numpy as np
import pytest

import uvms_pin


def test_odin_parameters_match_the_table(odin):
    masses = {frame.name: frame for frame in odin.model.frames}
    assert "end_effector" in masses
    assert sum(inertia.mass for inertia in odin.model.inertias) == pytest.approx(126.0)
    bodies = {body.link: body for body in odin.hydrodynamics.bodies}
    assert bodies["base_link"].volume == pytest.approx(0.12479)
    np.testing.assert_allclose(
        [bodies[k].volume for k in ("arm_link_1", "arm_link_2", "load")], [4.398e-4, 3.770e-4, 3.534e-5], rtol=1e-3
    )
    np.testing.assert_allclose(bodies["arm_link_1"].added_mass[1, 1], 0.4398, rtol=1e-4)
    np.testing.assert_allclose(
        bodies["arm_link_1"].quadratic_damping, [0, 7.0, 7.0, 0, 9.378906e-3, 9.378906e-3], rtol=1e-6
    )
    # net weight of the whole system: 126 kg dry against the hull's and the cylinders' water
    displaced = 1000.0 * (0.12479 + np.pi * (0.02**2 * 0.35 + 0.02**2 * 0.30 + 0.015**2 * 0.05))
    q = odin.configuration(np.zeros(6))
    assert -odin.restoring_forces(q)[2] == pytest.approx((126.0 - displaced) * 9.81, rel=1e-12)


def test_straight_arm_reaches_seventy_centimetres(odin):
    q = odin.configuration(np.zeros(6), np.zeros(2))
    np.testing.assert_allclose(odin.end_effector(q)[:3], [0.20 + 0.70, 0, 0.20], atol=1e-14)


def test_odin_free_motion_for_ten_seconds(odin):
    q0 = odin.configuration([0.5, 0, 0.5, 0, 0, 0], [-0.5, 0.3])
    result = uvms_pin.simulate(odin, None, q0, np.r_[0.2, 0, 0.1, 0, 0.3, 0, 0.5, -0.5], 10.0)
    assert result.t[-1] == pytest.approx(10.0)
    assert np.all(np.isfinite(result.q))
    # damped and unforced: the mechanical energy T + U only falls (to integration error),
    # and the heavy system sinks (z grows in NED)
    energies = np.array([odin.kinetic_energy(q, z) + odin.potential_energy(q) for q, z in zip(result.q, result.zeta)])
    assert np.diff(energies).max() < 1e-6
    assert result.eta[-1, 2] > result.eta[0, 2] + 0.5
