"""Waves: Airy kinematics against their closed forms, irregular seas, sums of currents, and bodies in waves."""

from __future__ import annotations

import base64
import math
import re
import warnings

import numpy as np
import pytest
from scipy import stats
from scipy.integrate import cumulative_trapezoid

import uvms_pin
from uvms_pin import errors
from uvms_pin.conventions import STANDARD_GRAVITY as G
from uvms_pin.currents import AiryWave, Current, IrregularSea, Sum, Uniform
from uvms_pin.waves import BAND, dispersion, from_table

EPS = np.finfo(float).eps


def ball(radius=0.3, density=1000.0):
    """A sphere of the water's density, its centre of buoyancy at its centre of gravity (a fluid particle's twin)."""
    mass = density * 4 / 3 * np.pi * radius**3
    inertia = 0.4 * mass * radius**2
    return uvms_pin.load_string(
        f'<robot name="ball"><uvms_pin frame_convention="frd"/><link name="hull"><inertial><mass value="{mass!r}"/>'
        f'<inertia ixx="{inertia!r}" iyy="{inertia!r}" izz="{inertia!r}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">'
        f'<fluid_density>{density}</fluid_density><link name="hull"><hydrodynamic_model><type>sphere</type>'
        f"<radius>{radius}</radius><linear_damping>-20 -20 -20 -1 -1 -1</linear_damping></hydrodynamic_model>"
        "</link></plugin></gazebo></robot>",
        source="ball",
    )


def closed_form(wave: AiryWave, t, p):
    """Velocity, time rate and gradient of one Airy wave written with cosh and sinh (Faltinsen 1990, table 2.1),
    ``z`` down: nothing shared with the implementation's exponential form."""
    a, omega, k, h = wave.height / 2, 2 * math.pi / wave.period, wave.wavenumber, wave.water_depth
    d = np.array([math.cos(wave.direction), math.sin(wave.direction)])
    theta = k * d @ p[:2] - omega * t + wave.phase
    if math.isinf(h):
        A = B = math.exp(-k * p[2])
    else:
        A, B = math.cosh(k * (h - p[2])) / math.sinh(k * h), math.sinh(k * (h - p[2])) / math.sinh(k * h)
    c, s = math.cos(theta), math.sin(theta)
    velocity = a * omega * np.r_[A * c * d, -B * s]
    rate = a * omega**2 * np.r_[A * s * d, B * c]
    gradient = np.zeros((3, 3))
    gradient[:2, :2] = -a * omega * k * A * s * np.outer(d, d)
    gradient[:2, 2] = gradient[2, :2] = -a * omega * k * B * c * d
    gradient[2, 2] = a * omega * k * A * s
    return velocity, rate, gradient


WAVES = [
    AiryWave(2.0, 8.0, direction=0.7, phase=0.3),
    AiryWave(1.5, 6.0, direction=-2.0, water_depth=12.0),
    AiryWave(0.8, 10.0, direction=3.0, water_depth=5.0, phase=-1.0),
]


@pytest.mark.parametrize("wave", WAVES, ids=repr)
def test_airy_kinematics_match_the_closed_forms(wave, rng):
    depth = min(wave.water_depth, 30.0)
    for _ in range(20):
        t, p = rng.uniform(0, 100), np.r_[rng.uniform(-50, 50, 2), rng.uniform(0, depth)]
        velocity, rate, gradient = closed_form(wave, t, p)
        scale = wave.height / 2 * (2 * math.pi / wave.period) / math.tanh(wave.wavenumber * depth)  # a omega A(0)
        # the two forms differ by a few ulp of the phase (|k x| + omega t + phi, up to 80 rad here) and of the profiles
        omega = 2 * math.pi / wave.period
        tolerance = 8 * EPS * (wave.wavenumber * np.abs(p[:2]).sum() + omega * t + abs(wave.phase) + 4) * scale
        np.testing.assert_allclose(wave.velocity(t, p), velocity, rtol=0, atol=tolerance)
        np.testing.assert_allclose(wave.time_rate(t, p), rate, rtol=0, atol=tolerance * omega)
        np.testing.assert_allclose(wave.gradient(t, p), gradient, rtol=0, atol=tolerance * wave.wavenumber)
        eta = (
            wave.height
            / 2
            * math.cos(
                wave.wavenumber * (p[0] * math.cos(wave.direction) + p[1] * math.sin(wave.direction))
                - 2 * math.pi / wave.period * t
                + wave.phase
            )
        )
        assert wave.elevation(t, p[0], p[1]) == pytest.approx(eta, abs=tolerance / scale * wave.height)


def test_direction_is_the_heading_travelled_toward_and_z_is_down():
    """Toward the east (psi = pi/2): crests move east, and under a crest the water moves east; below the
    surface the motion decays with depth (z down), and in the wave's front the water rises (v_z < 0)."""
    wave = AiryWave(1.0, 8.0, direction=math.pi / 2)
    c = 2 * math.pi / 8.0 / wave.wavenumber  # phase speed (m/s)
    y = np.linspace(-c, 3 * c, 4001)
    crest = [y[np.argmax(wave.elevation(t, 0.0, y))] for t in (0.0, 1.0)]
    assert crest[1] - crest[0] == pytest.approx(c, abs=2 * (y[1] - y[0]))
    under = wave.velocity(0.0, [0.0, 0.0, 0.0])
    assert under[1] == pytest.approx(0.5 * 2 * math.pi / 8.0) and abs(under[0]) < 1e-15
    assert np.linalg.norm(wave.velocity(0.0, [0.0, 0.0, 10.0])) < np.linalg.norm(under)
    front = wave.velocity(0.0, [0.0, -0.25 * wave.wavelength, 1.0])  # a quarter wavelength ahead of the crest...
    assert front[2] > 0  # ...is behind it: the crest moves east, so at y < 0 the surface falls; ahead it rises
    assert wave.velocity(0.0, [0.0, 0.25 * wave.wavelength, 1.0])[2] < 0


def test_an_irregular_sea_is_the_sum_of_its_airy_components(rng):
    """The vectorised sum against one AiryWave per component (frequencies, headings, phases of the sea)."""
    sea = IrregularSea(1.5, 7.0, spreading=3.0, components=12, seed=8, water_depth=35.0)
    parts = [
        AiryWave(2 * a, 2 * math.pi / w, direction=b, water_depth=35.0, phase=p)
        for a, w, b, p in zip(sea.amplitudes, sea.frequencies, sea.headings, sea.phases)
    ]
    total = sum(parts)
    w, k = sea.frequencies.max(), sea.wavenumbers.max()
    coth = 1 / math.tanh(sea.wavenumbers.min() * 35.0)
    for _ in range(10):
        t, p = rng.uniform(0, 600), np.r_[rng.uniform(-80, 80, 2), rng.uniform(0, 35.0)]
        # the phases, computed in another order, differ by a few ulp of their size |k x| + omega t + 2 pi
        # (1e-13 rad at t = 600 s): that times each quantity's scale
        phase = 8 * EPS * (k * np.abs(p[:2]).sum() + w * t + 2 * math.pi)
        size = float(np.sum(sea.amplitudes)) * coth
        for method, scale in (("velocity", w), ("time_rate", w * w), ("gradient", w * k)):
            expected = getattr(total, method)(t, p)
            np.testing.assert_allclose(getattr(sea, method)(t, p), expected, rtol=0, atol=phase * size * scale)
        elevation = sum(wave.elevation(t, p[0], p[1]) for wave in parts)
        assert sea.elevation(t, p[0], p[1]) == pytest.approx(elevation, abs=phase * size)


def central(f, x, h):
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.mark.parametrize(
    "wave",
    [*WAVES, IrregularSea(2.0, 8.0, spreading=5.0, seed=3, components=50, water_depth=40.0)],
    ids=repr,
)
def test_gradient_and_time_rate_are_the_derivatives_of_the_velocity(wave, rng):
    """Central differences of the velocity; the tolerance is their truncation error h^2/6 |v'''| plus round-off."""
    a_omega = float(np.sum(wave.amplitudes * wave.frequencies))  # bounds |v| near the surface (A(0) <= coth kh)
    k, omega = wave.wavenumbers.max(), wave.frequencies.max()
    coth = 1 / math.tanh(k * min(wave.water_depth, 1e3))
    h_x, h_t = 1e-2, 1e-2
    for _ in range(10):
        t, p = rng.uniform(0, 100), np.r_[rng.uniform(-50, 50, 2), rng.uniform(0.5, min(wave.water_depth, 20.0))]
        # each derivative brings a factor k (in space) or omega (in time): |v'''| <= a omega coth(kh) k^3
        space = 2 * (h_x**2 / 6 * a_omega * coth * k**3 + 4 * EPS * a_omega * coth / h_x)
        time = 2 * (h_t**2 / 6 * a_omega * coth * omega**3 + 4 * EPS * a_omega * coth / h_t)
        for j in range(3):
            step = np.eye(3)[j]
            numeric = central(lambda s, t=t, p=p, step=step: wave.velocity(t, p + s * step), 0.0, h_x)
            np.testing.assert_allclose(wave.gradient(t, p)[:, j], numeric, rtol=0, atol=space)
        numeric = central(lambda s, t=t, p=p: wave.velocity(t + s, p), 0.0, h_t)
        np.testing.assert_allclose(wave.time_rate(t, p), numeric, rtol=0, atol=time)


@pytest.mark.parametrize("wave", [*WAVES, IrregularSea(2.0, 8.0, spreading=2.0, seed=1, water_depth=25.0)], ids=repr)
def test_the_field_is_divergence_free_and_irrotational(wave, rng):
    n = wave.amplitudes.size
    for _ in range(20):
        t, p = rng.uniform(0, 1000), np.r_[rng.uniform(-100, 100, 2), rng.uniform(0, min(wave.water_depth, 30.0))]
        gradient = wave.gradient(t, p)
        # the trace sums 2 n terms of size at most a omega k coth(kh): round-off of that sum
        size = float(np.sum(wave.amplitudes * wave.frequencies * wave.wavenumbers)) / math.tanh(
            wave.wavenumbers.min() * min(wave.water_depth, 1e3)
        )
        assert abs(np.trace(gradient)) <= 4 * n * EPS * size
        np.testing.assert_allclose(gradient, gradient.T, rtol=0, atol=4 * n * EPS * size)


def test_the_dispersion_relation_holds_to_round_off():
    for period in np.geomspace(1.0, 30.0, 12):
        omega = 2 * math.pi / period
        assert dispersion(omega) == omega**2 / G
        for depth in np.geomspace(0.5, 5000.0, 15):
            k = dispersion(omega, depth)
            assert abs(G * k * math.tanh(k * depth) - omega**2) <= 1e-12 * omega**2


def test_deep_and_shallow_limits():
    # kh = 30: tanh(kh) = 1 - 2e-26, so the finite-depth wave is the deep one to round-off
    deep, finite = AiryWave(1.0, 4.0), AiryWave(1.0, 4.0, water_depth=30.0 / (4 * math.pi**2 / 16 / G))
    assert finite.wavenumber * finite.water_depth == pytest.approx(30.0)
    assert finite.wavenumber == deep.wavenumber
    for z in (0.0, 3.0, 20.0):
        p = np.array([2.0, -1.0, z])
        np.testing.assert_allclose(finite.velocity(1.3, p), deep.velocity(1.3, p), rtol=1e-14, atol=1e-16)
        np.testing.assert_allclose(finite.gradient(1.3, p), deep.gradient(1.3, p), rtol=1e-14, atol=1e-16)
    # shallow water, kh ~ 0.02: k = omega / sqrt(g h) (1 + (kh)^2 / 6 + O(kh)^4)
    shallow = AiryWave(0.1, 60.0, water_depth=2.0)
    kh = shallow.wavenumber * 2.0
    assert kh < 0.05
    assert shallow.wavenumber / (2 * math.pi / 60.0 / math.sqrt(G * 2.0)) - 1 == pytest.approx(kh**2 / 6, rel=0.01)
    # the sea bed is impermeable: no vertical velocity at z = h
    for wave in WAVES[1:]:
        for t in np.linspace(0.0, 10.0, 7):
            assert abs(wave.velocity(t, [3.0, 1.0, wave.water_depth])[2]) <= 16 * EPS * wave.height / wave.period


def test_a_neutral_ball_follows_the_particle_orbit():
    """A body of the water's density, CB at CG, started with the water's velocity, moves as a fluid particle:
    in deep water its vertical excursion is 2 a e^(-k z), z the orbit's mean depth (Faltinsen 1990, table 2.1)."""
    body = ball()
    wave = AiryWave(0.5, 6.0, direction=0.4)
    start = np.array([1.0, 2.0, 5.0])
    result = uvms_pin.simulate(
        body,
        None,
        body.configuration(np.r_[start, 0.0, 0.0, 0.0]),
        np.r_[wave.velocity(0.0, start), 0.0, 0.0, 0.0],
        12.0,
        current=wave,
        sample_rate=50.0,
        progress=False,
    )
    z = result.q[:, 2]
    mean_depth = (z.max() + z.min()) / 2
    expected = 2 * wave.height / 2 * math.exp(-wave.wavenumber * mean_depth)
    # linear theory's orbit is closed to O(k a e^(-kz))^2 ~ 1e-4 (measured: 1e-4); 2 % is the bound
    assert z.max() - z.min() == pytest.approx(expected, rel=0.02)
    assert result.metadata["current"] == wave.describe()


# -- irregular seas --------------------------------------------------------------------------


def test_an_irregular_sea_has_the_variance_of_its_spectrum_and_a_seed_makes_it_again():
    t = np.arange(0.0, 1800.0, 0.25)
    sea = IrregularSea(2.0, 8.0, seed=0)
    record = sea.elevation(t, 0.0, 0.0)
    # the sea's variance sum a^2/2 is hs^2/16 by construction; the sample variance of one 30-min record
    # scatters about it by 3.3 % (measured over seeds 0-99), so 10 % is three of its standard deviations
    assert np.sum(sea.amplitudes**2) / 2 == pytest.approx(2.0**2 / 16, rel=1e-12)
    assert record.var() == pytest.approx(2.0**2 / 16, rel=0.10)
    again = IrregularSea(2.0, 8.0, seed=0)
    np.testing.assert_array_equal(again.elevation(t, 0.0, 0.0), record)
    np.testing.assert_array_equal(again.velocity(3.0, [1.0, 2.0, 4.0]), sea.velocity(3.0, [1.0, 2.0, 4.0]))
    assert not np.array_equal(IrregularSea(2.0, 8.0, seed=1).elevation(t, 0.0, 0.0), record)


def test_the_record_does_not_repeat():
    """Frequencies on a grid of step dw would repeat the record after 2 pi / dw; drawn within their bins they do not."""
    sea = IrregularSea(2.0, 8.0, seed=4)
    low, high = (edge * 2 * math.pi / 8.0 for edge in BAND)
    period = 2 * math.pi / ((high - low) / sea.components)
    t = np.arange(0.0, 600.0, 0.25)
    correlation = np.corrcoef(sea.elevation(t, 0.0, 0.0), sea.elevation(t + period, 0.0, 0.0))[0, 1]
    assert abs(correlation) < 0.3
    assert np.all(np.diff(sea.frequencies) > 0) and not np.allclose(
        np.diff(sea.frequencies), np.diff(sea.frequencies)[0]
    )


def test_the_spectra():
    wp = 2 * math.pi / 8.0
    omega = np.linspace(0.3, 3.0, 50)
    pm = IrregularSea(2.0, 8.0, spectrum="pierson_moskowitz")
    # Pierson-Moskowitz in hs and tp is normalised as written (DNV-RP-C205, 2010, sec. 3.5.5)
    np.testing.assert_allclose(
        pm.spectrum(omega), 5 / 16 * 4.0 * wp**4 * omega**-5 * np.exp(-1.25 * (wp / omega) ** 4), rtol=1e-12
    )
    for gamma in (1.0, 2.0, 3.3, 5.0, 7.0):
        jonswap = IrregularSea(2.0, 8.0, gamma=gamma)
        # the computed normalisation against DNV's approximation 1 - 0.287 ln gamma, good to 2 % for 1 <= gamma <= 7
        ratio = jonswap.spectrum(wp) / (pm.spectrum(wp) * gamma)
        assert ratio == pytest.approx(1 - 0.287 * math.log(gamma), rel=0.02)
        assert omega[np.argmax(jonswap.spectrum(omega))] == pytest.approx(wp, abs=omega[1] - omega[0])


def test_cos_2s_spreading_draws_its_distribution():
    s = 4.0
    sea = IrregularSea(2.0, 8.0, spreading=s, direction=1.0, components=10_000, seed=5)
    spread = np.angle(np.exp(1j * (sea.headings - 1.0)))
    grid = np.linspace(-math.pi, math.pi, 20001)
    density = np.cos(grid / 2) ** (2 * s)
    cdf = cumulative_trapezoid(density, grid, initial=0.0)
    # a Kolmogorov-Smirnov test against D ~ cos^2s(theta/2), integrated here on a grid, not through the Beta law
    assert stats.kstest(spread, lambda x: np.interp(x, grid, cdf / cdf[-1])).pvalue > 1e-3
    long_crested = IrregularSea(2.0, 8.0, direction=1.0, seed=5)
    np.testing.assert_array_equal(long_crested.headings, 1.0)


# -- sums of currents ----------------------------------------------------------------------------


class Swirl(Current):
    """A user's current that varies in space: a solid-body rotation about the z axis."""

    def velocity(self, t, position):
        return 0.01 * np.array([-position[1], position[0], 0.0])

    def gradient(self, t, position):
        return 0.01 * np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


def test_currents_add():
    steady, wave, swirl = Uniform([0.2, -0.1, 0.0]), WAVES[1], Swirl()
    total = steady + wave + swirl
    assert isinstance(total, Sum) and total.parts == (steady, wave, swirl) and not total.uniform
    assert (Uniform([0.1, 0, 0]) + Uniform([0, 0.1, 0])).uniform
    assert sum([steady, wave]).parts == (steady, wave)
    p = np.array([3.0, -2.0, 4.0])
    for method in ("velocity", "time_rate", "gradient"):
        parts = sum(np.asarray(getattr(c, method)(2.5, p)) for c in (steady, wave, swirl))
        np.testing.assert_allclose(getattr(total, method)(2.5, p), parts, rtol=0, atol=1e-15)
    assert total.describe() == {"type": "sum", "parts": [steady.describe(), wave.describe(), swirl.describe()]}
    assert repr(total) == f"{steady!r} + {wave!r} + Swirl()"
    with pytest.raises(TypeError):
        steady + 1.0
    with pytest.raises(errors.ParameterError, match=r"Sum: parts\[1\] = 3: must be a uvms_pin.currents.Current"):
        Sum(steady, 3)


def test_the_bodies_of_a_model_see_the_sum(odin, rng):
    """Each body's flow in a sum is the sum of its parts' flows: the uniform rows, the per-body rows and the waves'."""
    total = Uniform([0.1, 0.0, 0.05]) + WAVES[0] + Swirl()
    q = odin.configuration(np.r_[2.0, 1.0, 6.0, 0.1, -0.1, 0.4], [0.3, -0.5])
    terms = odin.evaluate(q, rng.normal(size=odin.nv), t=4.0, current=total)
    flow = total.flow(terms)
    for i, centre in enumerate(terms.body_positions):
        np.testing.assert_allclose(flow.velocity[i], total.velocity(4.0, centre), rtol=0, atol=1e-15)
        np.testing.assert_allclose(flow.gradient[i], total.gradient(4.0, centre), rtol=0, atol=1e-15)
        np.testing.assert_allclose(flow.time_rate[i], total.time_rate(4.0, centre), rtol=0, atol=1e-15)
    still = odin.forward_dynamics(q, np.zeros(odin.nv), np.zeros(odin.nv), current=Uniform([0.0, 0.0, 0.0]))
    assert not np.allclose(odin.forward_dynamics(q, np.zeros(odin.nv), np.zeros(odin.nv), current=total, t=4.0), still)


# -- where the physics stops -----------------------------------------------------------------------


def test_a_body_above_the_surface_is_told_once_with_the_time():
    body, wave = ball(), AiryWave(1.0, 6.0)
    q = body.configuration(np.r_[0.0, 0.0, 0.2, 0.0, 0.0, 0.0])  # 0.2 m below the mean surface
    zero = np.zeros(6)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        body.forward_dynamics(q, zero, zero, current=wave, t=0.0)  # under a crest: below the surface
    trough = 3.0  # eta = -0.5 m at x = 0: the centre is above the surface
    with pytest.warns(
        UserWarning,
        match=r"body 'hull' is at depth z = 0.2 m, above the instantaneous surface "
        r"\(elevation -0.5 m\), at t = 3 s: .*partial submergence is not modelled",
    ):
        body.forward_dynamics(q, zero, zero, current=wave, t=trough)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        body.forward_dynamics(q, zero, zero, current=Uniform([0.1, 0, 0]) + wave, t=trough)  # the same wave: told


def test_a_body_below_the_sea_bed_is_told():
    body, wave = ball(), AiryWave(1.0, 6.0, water_depth=10.0)
    q = body.configuration(np.r_[0.0, 0.0, 10.5, 0.0, 0.0, 0.0])
    with pytest.warns(UserWarning, match=r"below the sea bed \(10 m\), at t = 1 s"):
        body.forward_dynamics(q, np.zeros(6), np.zeros(6), current=wave, t=1.0)


def test_steep_waves_are_warned():
    with pytest.warns(UserWarning, match="steeper than 1/7"):
        AiryWave(10.0, 4.0)
    with pytest.warns(UserWarning, match=r"above DNV-RP-C205's 0.0667 \(1/15\)"):
        IrregularSea(8.0, 6.0)
    with pytest.warns(UserWarning, match=r"above DNV-RP-C205's 0.04 \(1/25\)"):
        IrregularSea(18.0, 16.0)  # steepness 0.045: below 1/15, above the long waves' 1/25
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        IrregularSea(14.0, 16.0)  # 0.035


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: AiryWave(-1.0, 8.0), r"AiryWave: height = -1.0: must be > 0"),
        (lambda: AiryWave(1.0, "8"), r"AiryWave: period = '8': must be a number, not str"),
        (lambda: AiryWave(1.0, 8.0, water_depth=float("nan")), r"water_depth = nan: must be a number or \+-inf"),
        (lambda: AiryWave(1.0, 8.0, water_depth=-3.0), r"water_depth = -3.0: must be > 0"),
        (lambda: AiryWave(1.0, 8.0, direction=math.inf), r"direction = inf: must be a finite number"),
        (lambda: IrregularSea(2.0, 8.0, gamma=0.5), r"IrregularSea: gamma = 0.5: must be >= 1"),
        (lambda: IrregularSea(2.0, 8.0, spectrum="pierson_moskowitz", gamma=2.0), r"gamma = 2.0: .*Pierson-Moskowitz"),
        (lambda: IrregularSea(2.0, 8.0, spectrum="jonswapp"), r"spectrum = 'jonswapp'.*did you mean 'jonswap'"),
        (lambda: IrregularSea(2.0, 8.0, components=0), r"components = 0: must be >= 1"),
        (lambda: IrregularSea(2.0, 8.0, components=2.5), r"components = 2.5: must be an integer"),
        (lambda: IrregularSea(2.0, 8.0, components=10**6), r"components = 1000000: must be at most 10000"),
        (lambda: IrregularSea(2.0, 8.0, spreading=-1.0), r"spreading = -1.0: must be > 0"),
        (lambda: IrregularSea(2.0, 8.0, seed=-2), r"seed = -2: must be >= 0"),
        (lambda: dispersion(0.0), r"dispersion: omega = 0.0: must be > 0"),
    ],
)
def test_bad_waves_are_refused_by_name(build, message):
    with pytest.raises(errors.ParameterError, match=message):
        build()


def test_from_table_builds_each_kind_of_waves():
    sea = from_table({"hs": 2.0, "tp": 8.0, "seed": 3, "spreading": 4.0, "water_depth": 50.0})
    assert isinstance(sea, IrregularSea) and sea.seed == 3 and sea.water_depth == 50.0
    wave = from_table({"type": "airy", "height": 1.0, "period": 7.0, "direction": 0.5})
    assert isinstance(wave, AiryWave) and wave.direction == 0.5
    for table, message in [
        ({"hs": 2.0}, r"waves: waves.tp: is required for irregular waves"),
        ({"hs": 2.0, "tp": 8.0, "hieght": 1.0}, r"waves.hieght = 1.0: is not a key of irregular waves"),
        ({"type": "airy", "height": 1.0, "period": 7.0, "hs": 2.0}, r"waves.hs = 2.0: is not a key of airy waves"),
        ({"type": "stokes", "hs": 2.0}, r"waves.type = 'stokes': must be one of irregular, airy"),
        ({"hs": 2.0, "tp": -8.0}, r"waves.tp = -8.0: must be > 0"),
    ]:
        with pytest.raises(errors.ParameterError, match=message):
            from_table(table)


# -- scenarios and sweeps ------------------------------------------------------------------------

WAVES_TABLE = "\n[waves]\nhs = 2.0\ntp = 8.0\nseed = 1\nwater_depth = 60.0\n"


def wave_scenario(tmp_path, extra="", head=""):
    """The paper's square run with ``extra`` appended (and ``head`` before its first table)."""
    from conftest import REPO

    path = tmp_path / "waves.toml"
    path.write_text(head + (REPO / "scenarios" / "paper_square.toml").read_text() + extra)
    return path


def test_a_scenario_runs_in_its_waves_and_its_current_added(tmp_path):
    from uvms_pin.report import summary
    from uvms_pin.scenario import load_scenario

    current = '\n[current]\ntype = "uniform"\nvelocity = [-0.2, 0.0, 0.0]\n'
    scenario = load_scenario(wave_scenario(tmp_path, WAVES_TABLE + current))
    sea = scenario.options["current"]
    assert isinstance(sea, Sum) and [type(part) for part in sea.parts] == [Uniform, IrregularSea]
    assert sea.parts[1].describe() == IrregularSea(2.0, 8.0, seed=1, water_depth=60.0).describe()
    result = scenario.run(duration=2.0, progress=False)
    assert result.metadata["current"] == sea.describe()
    # the vehicle at 0.5 m depth sees the orbital velocity on top of the current
    assert np.ptp(result.monitors["current:down"]) > 0.05
    assert "current: uniform + irregular-sea, mean" in summary(result)
    alone = load_scenario(wave_scenario(tmp_path, WAVES_TABLE), {"waves.hs": 1.0, "waves.tp": 6.0})
    assert isinstance(alone.options["current"], IrregularSea)
    assert (alone.options["current"].hs, alone.options["current"].tp) == (1.0, 6.0)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("\n[waves]\nhs = -2.0\ntp = 8.0\n", r"waves.toml: waves.hs = -2.0: must be > 0"),
        ("\n[waves]\nhs = 2.0\ntp = 8.0\nseeds = 1\n", r"waves.seeds = 1: is not a key of irregular waves.*'seed'"),
        ("\n[waves]\nhs = 2.0\n", r"waves.tp: is required"),
        ("waves = 3\n", r"waves = 3: must be a table"),
        ('\n[waves]\ntype = "airy"\nheight = 1.0\nperiod = "8"\n', r"waves.period = '8': must be a number"),
    ],
)
def test_a_bad_waves_table_is_refused_by_name(tmp_path, table, message):
    from uvms_pin.scenario import load_scenario

    with pytest.raises(errors.ScenarioError, match=message):
        head = table if table.startswith("waves =") else ""
        load_scenario(wave_scenario(tmp_path, "" if head else table, head))


def test_a_sweep_takes_the_wave_keys(tmp_path):
    pytest.importorskip("pandas")
    from uvms_pin.study import read_spec

    path = wave_scenario(tmp_path, WAVES_TABLE)
    plan = read_spec(
        {"sweep": {"scenario": str(path), "duration": 2.0}, "grid": {"waves.hs": [1.0, 2.0], "waves.tp": [6.0, 8.0]}}
    )
    assert len(plan.runs) == 4 and plan.parameters == ["waves.hs", "waves.tp"]
    with pytest.raises(errors.StudyError, match=r"waves.hz.*did you mean 'waves.hs'"):
        read_spec({"sweep": {"scenario": str(path), "duration": 2.0}, "grid": {"waves.hz": [1.0]}})


# -- views ---------------------------------------------------------------------------------------


def test_a_description_rebuilds_its_waves_bit_for_bit():
    from uvms_pin.waves import waves_in

    sea, wave = IrregularSea(2.0, 8.0, seed=4, spreading=3.0, water_depth=40.0), WAVES[0]
    rebuilt = waves_in((Uniform([0.1, 0.0, 0.0]) + sea + wave).describe())
    assert [type(w) for w in rebuilt] == [IrregularSea, AiryWave]
    for old, new in zip((sea, wave), rebuilt):
        for name in ("amplitudes", "frequencies", "headings", "phases", "wavenumbers"):
            np.testing.assert_array_equal(getattr(new, name), getattr(old, name))
        assert new.water_depth == old.water_depth
    assert waves_in(Uniform([0.1, 0.0, 0.0]).describe()) == [] and waves_in(None) == []
    pm = IrregularSea(1.0, 6.0, spectrum="pierson_moskowitz", seed=2)
    np.testing.assert_array_equal(waves_in(pm.describe())[0].amplitudes, pm.amplitudes)


def test_the_view_draws_the_moving_surface(tmp_path):
    pytest.importorskip("meshcat")
    umsgpack = pytest.importorskip("umsgpack")
    from uvms_pin.viz import export_html, scene

    body, wave = ball(), AiryWave(1.0, 6.0, direction=0.5)
    start = np.array([0.0, 0.0, 3.0])
    result = uvms_pin.simulate(
        body, None, body.configuration(np.r_[start, 0, 0, 0]), None, 2.0, current=wave, sample_rate=10.0, progress=False
    )
    shown = scene(result)
    try:
        waves, centres, heading = shown._surface
        assert heading == 0.5 and len(centres) == 16
        from uvms_pin.viz.shapes import surface_transforms

        for t in (0.0, 1.3):
            transforms = surface_transforms(waves, t, centres, heading)
            for T, centre in zip(transforms, centres):
                # each strip sits on the surface (z = -eta, NED), tilted along the slope, its normal up (-z)
                assert T[2, 3] == pytest.approx(-wave.elevation(t, *centre), abs=1e-12)
                np.testing.assert_allclose(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-12)
                theta = wave.wavenumber * (centre @ [math.cos(0.5), math.sin(0.5)]) - 2 * math.pi / 6.0 * t
                slope = -wave.height / 2 * wave.wavenumber * math.sin(theta)  # d eta / d s along the heading
                # the strip's axis along the heading rises with the surface; a 5 cm central difference: (k h)^2/6 ~ 1e-4
                assert -T[2, 0] / math.hypot(*T[:2, 0]) == pytest.approx(slope, rel=1e-3, abs=1e-9)
                assert T[2, 2] < 0
    finally:
        shown.close()
    # the replay page's scene commands (msgpack, base64) set the strips and animate them
    commands = [
        umsgpack.unpackb(base64.b64decode(blob))
        for blob in re.findall(r'base64,([A-Za-z0-9+/=]+)"', export_html(result, tmp_path / "waves.html").read_text())
    ]
    assert {c["path"] for c in commands if c["type"] == "set_object"} >= {
        f"/meshcat/uvms/surface/{k}" for k in range(16)
    }
    animated = {a["path"] for c in commands if c["type"] == "set_animation" for a in c["animations"]}
    assert {f"/meshcat/uvms/surface/{k}" for k in range(16)} <= animated
    still = uvms_pin.simulate(body, None, body.configuration(np.r_[start, 0, 0, 0]), None, 0.5, progress=False)
    shown = scene(still)
    try:
        assert shown._surface is None
    finally:
        shown.close()
