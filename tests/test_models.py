"""Every description in tests/ and urdf/, bundled or fetched, through the same checks.

Each loads as it is; its mass matrix is positive definite; its power balance
holds, ``d/dt (T + U) = zeta . tau - P_damping`` with ``P_damping`` the power
the fluid's damping wrenches take from each body (``terms.fluid_wrenches``,
the forward-speed damping included); a short free drift stays finite.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import DATA, REPO, load_fetched, random_state

#: A file under robots/ that only defines a macro (the arm RexROV's file mounts): no robot of its own.
MACROS = {"oberon7_default.xacro"}
#: Every robot description kept in the repository: the bundled URDFs and the fetched xacro robots.
DESCRIPTIONS = sorted(
    path
    for path in [*REPO.glob("urdf/*/*.urdf"), *DATA.glob("*/*/robots/*.xacro"), *DATA.glob("*/*/*/robots/*.xacro")]
    if path.name not in MACROS
)


def test_every_description_is_listed():
    names = {path.name for path in DESCRIPTIONS}
    assert {"odin_arm.urdf", "workclass_rov.urdf", "rexrov_default.xacro", "rexrov_oberon7.xacro"} <= names
    assert {"eca_a9_default.urdf.xacro", "default.xacro"} <= names and len(DESCRIPTIONS) == 6


@pytest.fixture(scope="module", params=DESCRIPTIONS, ids=lambda path: path.name)
def described(request):
    return load_fetched(request.param)


def power_balance(robot, q, zeta, tau, h=1e-5):
    """``(d/dt (T + U), zeta . tau - P_damping)`` at one state, the rate by a central difference along the flow."""
    zeta_dot = robot.forward_dynamics(q, zeta, tau)
    parts = robot.evaluate(q, zeta).fluid_wrenches(zeta_dot)
    dissipated = -float(np.sum(parts.relative_twist * parts.damping))

    def energy(qk, zk):
        return robot.kinetic_energy(qk, zk) + robot.potential_energy(qk)

    rate = (
        energy(pin.integrate(robot.model, q, h * zeta), zeta + h * zeta_dot)
        - energy(pin.integrate(robot.model, q, -h * zeta), zeta - h * zeta_dot)
    ) / (2 * h)
    return rate, float(zeta @ tau) - dissipated, energy(q, zeta)


def test_mass_matrix_is_positive_definite(described, rng):
    for _ in range(5):
        q, _ = random_state(described, rng)
        M = described.mass_matrix(q)
        # summed from ~10 terms of up to |M|: round-off ~1e-15 |M|
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-13 * np.abs(M).max())
        assert np.linalg.eigvalsh(M).min() > 0


def test_power_balance(described, rng):
    for _ in range(5):
        q, zeta = random_state(described, rng)
        tau = rng.normal(size=described.nv) * 10
        rate, power, energy = power_balance(described, q, zeta, tau)
        # central difference: O(h^2) truncation, and round-off of T + U over 2h, ~1e-16 |T + U| / h
        assert rate == pytest.approx(power, rel=1e-6, abs=max(1e-6, 100 * 1e-16 * abs(energy) / 1e-5))


def test_a_short_drift_from_rest_is_finite(described):
    import uvms_pin

    result = uvms_pin.simulate(
        described, None, described.configuration(np.r_[0, 0, 20, 0, 0, 0], None), None, 2.0, progress=False
    )
    assert result.t[-1] == pytest.approx(2.0) and np.all(np.isfinite(result.zeta)) and np.all(np.isfinite(result.eta))
