"""Rotor dynamics and thrust curves: step responses against closed forms, and inverses.

Each model's ``rate`` is integrated with scipy at rtol 1e-12, so the error of
the integration itself is ~1e-11 of the state's size; the tolerances below
are 1e-9 of it, far above that and far below any modelling difference.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uvms_pin.actuation import (
    BasicConversion,
    BessaDynamics,
    DeadZoneConversion,
    FirstOrderDynamics,
    LinearInterpConversion,
    YoergerDynamics,
    ZeroOrderDynamics,
)

TIMES = np.linspace(0.0, 3.0, 61)


def step_response(dynamics, command, times=TIMES, initial=0.0):
    """The state under a held ``command``, integrated from the class's own ``rate``."""
    solution = solve_ivp(
        lambda t, s: np.atleast_1d(dynamics.rate(s[0], command)),
        (times[0], times[-1]),
        [initial],
        t_eval=times,
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
    )
    return solution.y[0]


def test_first_order_is_an_exponential():
    tau, u = 0.05, 300.0
    response = step_response(FirstOrderDynamics(tau), u, np.linspace(0, 0.3, 31))
    np.testing.assert_allclose(response, u * (1 - np.exp(-np.linspace(0, 0.3, 31) / tau)), rtol=1e-9, atol=1e-9 * u)
    # UUV Simulator's own test: 1 - 1/e after one time constant
    assert step_response(FirstOrderDynamics(tau), 1.0, np.array([0.0, tau]))[-1] == pytest.approx(
        1 - np.exp(-1), rel=1e-10
    )


def test_yoerger_is_a_tanh():
    """s' = beta u - alpha s|s| from rest: s = s_inf tanh(sqrt(alpha beta u) t), s_inf = sqrt(beta u / alpha)."""
    alpha, beta, u = 0.5, 2.0, 3.0
    s_inf = np.sqrt(beta * u / alpha)
    np.testing.assert_allclose(
        step_response(YoergerDynamics(alpha, beta), u),
        s_inf * np.tanh(np.sqrt(alpha * beta * u) * TIMES),
        rtol=1e-9,
        atol=1e-9 * s_inf,
    )
    # and backwards: a negative input, by symmetry
    np.testing.assert_allclose(
        step_response(YoergerDynamics(alpha, beta), -u),
        -s_inf * np.tanh(np.sqrt(alpha * beta * u) * TIMES),
        rtol=1e-9,
        atol=1e-9 * s_inf,
    )


def test_yoerger_keeps_its_time_scale_after_a_command_change():
    """UUV Simulator's Euler step grows with the time since its first call, and diverges after a
    command change once that exceeds the stability limit (docs/thrusters.md). A continuous model
    has no clock: from rest at u = 1, a step to 1.2 at t = 5 s follows the closed form from there."""
    alpha, beta = 0.5, 0.5
    model = YoergerDynamics(alpha, beta)
    s0 = float(model.steady_state(1.0))
    times = np.linspace(5.0, 10.0, 51)
    s_inf = np.sqrt(beta * 1.2 / alpha)
    expected = s_inf * np.tanh(np.sqrt(alpha * beta * 1.2) * (times - 5.0) + np.arctanh(s0 / s_inf))
    np.testing.assert_allclose(step_response(model, 1.2, times, initial=s0), expected, rtol=1e-9)


def test_bessa_without_quadratic_drag_is_a_first_order_lag():
    Jmsp, Kv1, Kt, Rm, u = 0.02, 0.1, 0.5, 2.0, 12.0
    tau, gain = Jmsp / Kv1, Kt / (Rm * Kv1)
    response = step_response(BessaDynamics(Jmsp, Kv1, 0.0, Kt, Rm), u)
    np.testing.assert_allclose(response, gain * u * (1 - np.exp(-TIMES / tau)), rtol=1e-9, atol=1e-9 * gain * u)


def test_bessa_with_quadratic_drag_against_an_independent_integration_and_its_riccati_form():
    Jmsp, Kv1, Kv2, Kt, Rm, u = 0.02, 0.05, 0.003, 0.5, 2.0, 12.0
    response = step_response(BessaDynamics(Jmsp, Kv1, Kv2, Kt, Rm), u)
    # the published equation, typed here, through another integrator
    independent = solve_ivp(
        lambda t, s: (u * Kt / Rm - Kv1 * s - Kv2 * s * np.abs(s)) / Jmsp,
        (0, TIMES[-1]),
        [0.0],
        t_eval=TIMES,
        method="Radau",
        rtol=1e-12,
        atol=1e-14,
    ).y[0]
    np.testing.assert_allclose(response, independent, rtol=1e-8, atol=1e-8 * independent.max())
    # for s >= 0 it is s' = -p (s - s1)(s - s2), solved by separation
    p, q, r = Kv2 / Jmsp, Kv1 / Jmsp, u * Kt / (Rm * Jmsp)
    s1, s2 = (-q + np.sqrt(q**2 + 4 * p * r)) / (2 * p), (-q - np.sqrt(q**2 + 4 * p * r)) / (2 * p)
    E = s1 / s2 * np.exp(-p * (s1 - s2) * TIMES)
    np.testing.assert_allclose(response, (s1 - E * s2) / (1 - E), rtol=1e-9, atol=1e-9 * s1)


def test_zero_order_has_no_state_and_no_lag():
    model = ZeroOrderDynamics()
    assert model.state_size == 0
    np.testing.assert_array_equal(model.rotor_speed(0.0, [1.0, -2.0]), [1.0, -2.0])
    np.testing.assert_array_equal(model.rate(0.0, [1.0, -2.0]), [0.0, 0.0])


MODELS = [
    ZeroOrderDynamics(),
    FirstOrderDynamics(0.1),
    YoergerDynamics(0.5, 2.0),
    BessaDynamics(0.02, 0.05, 0.003, 0.5, 2.0),
    BessaDynamics(0.02, 0.05, 0.0, 0.5, 2.0),
    BessaDynamics(0.02, 0.0, 0.003, 0.5, 2.0),
]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"{m.uuv_type}{m.parameters()}")
def test_steady_state_is_at_rest_and_inverts(model):
    commands = np.array([-50.0, -1.0, -1e-6, 0.0, 1e-6, 2.0, 40.0])
    states = model.steady_state(commands)
    if model.state_size:
        np.testing.assert_allclose(model.rate(states, commands), 0.0, atol=1e-12 * np.abs(commands).max())
    np.testing.assert_allclose(
        model.steady_input(model.rotor_speed(states, commands)), commands, rtol=1e-12, atol=1e-18
    )
    assert np.all(np.diff(states) > 0)  # increasing: the thrust ranges rely on it
    np.testing.assert_array_equal(model.steady_state([-np.inf, np.inf]), [-np.inf, np.inf])


CONVERSIONS = [
    BasicConversion(0.00031),
    DeadZoneConversion(0.0002, 0.0003, -400.0, 900.0),
    LinearInterpConversion([-300, -100, -10, 10, 100, 300], [-20, -2, 0, 0, 3, 30]),
    LinearInterpConversion([0, 100, 200], [5, 0, -7]),  # a decreasing table
]


@pytest.mark.parametrize("conversion", CONVERSIONS, ids=lambda c: c.uuv_type)
def test_rotor_speed_for_inverts_the_thrust_curve(conversion):
    speeds = np.linspace(-400, 400, 81)
    thrusts = conversion.thrust(speeds)
    found = conversion.rotor_speed_for(thrusts)
    np.testing.assert_allclose(conversion.thrust(found), thrusts, rtol=1e-12, atol=1e-12)
    # no thrust is a stopped rotor where that gives no thrust (the dead zone, a flat stretch)
    if conversion.thrust(0.0) == 0:
        assert conversion.rotor_speed_for(0.0) == 0.0


def test_dead_zone_thresholds_act_on_w_abs_w():
    conversion = DeadZoneConversion(0.0002, 0.0003, -400.0, 900.0)
    # UUV Simulator's test: the edges at w = -sqrt(-deltaL) and sqrt(deltaR), zero thrust inside
    np.testing.assert_array_equal(conversion.thrust([-20.0, -19.9, 0.0, 29.9, 30.0]), 0.0)
    assert conversion.thrust(40.0) == pytest.approx(0.0003 * (1600 - 900))
    assert conversion.thrust(-40.0) == pytest.approx(0.0002 * (-1600 + 400))


def test_linear_interp_holds_its_ends_and_hits_its_knots():
    conversion = LinearInterpConversion([-1.0, 0.0, 2.0], [-4.0, 0.0, 6.0])
    np.testing.assert_array_equal(conversion.thrust([-5.0, -1.0, 0.0, 1.0, 2.0, 9.0, np.inf]), [-4, -4, 0, 3, 6, 6, 6])
    assert conversion.rotor_speed_for(100.0) == 2.0  # beyond the table: the nearest end
