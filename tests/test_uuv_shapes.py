"""The spheroid's added mass, and the sizes UUV Simulator's shape blocks take from <box>."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import odin_text, replace_block, write_urdf
from scipy.integrate import quad

import uvms_pin
from uvms_pin import errors
from uvms_pin.hydrodynamics import shapes

RHO = 1000.0

#: Lamb, Hydrodynamics (1932), art. 373: a / b, k1, k2, k' of prolate spheroids, three decimals.
LAMB_TABLE = [
    (1.00, 0.500, 0.500, 0.000),
    (2.00, 0.209, 0.702, 0.240),
    (2.99, 0.122, 0.803, 0.465),
    (3.99, 0.082, 0.860, 0.608),
    (4.99, 0.059, 0.895, 0.701),
    (6.01, 0.045, 0.918, 0.764),
    (8.01, 0.029, 0.945, 0.840),
    (9.97, 0.021, 0.960, 0.883),
]


@pytest.mark.parametrize("ratio,k1,k2,k_rotation", LAMB_TABLE)
def test_spheroid_k_factors_match_lambs_table(ratio, k1, k2, k_rotation):
    # the table was computed by hand to three decimals; its entries agree with the closed
    # forms to 2e-3 (the largest gap, 0.002 in k2 at a/b = 2, is the table's own rounding)
    np.testing.assert_allclose(shapes.spheroid_k_factors(ratio), [k1, k2, k_rotation], atol=2.5e-3)


def lamb_integrals(a: float, b: float) -> tuple[float, float]:
    """alpha_0 and beta_0 from their definitions as integrals (Lamb 1932, art. 114), by quadrature."""
    alpha = a * b**2 * quad(lambda s: 1.0 / ((a**2 + s) ** 1.5 * (b**2 + s)), 0, np.inf, epsabs=0, epsrel=1e-13)[0]
    beta = a * b**2 * quad(lambda s: 1.0 / ((a**2 + s) ** 0.5 * (b**2 + s) ** 2), 0, np.inf, epsabs=0, epsrel=1e-13)[0]
    return alpha, beta


@pytest.mark.parametrize("ratio", [1.05, 1.2, 1.5, 3.0, 7.0, 20.0])
def test_k1_and_k2_from_lambs_integrals_by_quadrature(ratio):
    alpha, beta = lamb_integrals(ratio, 1.0)
    k1, k2, _ = shapes.spheroid_k_factors(ratio)
    # quadrature at 1e-13 against the closed forms (or, below e = 0.3, their series)
    np.testing.assert_allclose([k1, k2], [alpha / (2 - alpha), beta / (2 - beta)], rtol=1e-10)


@pytest.mark.parametrize("ratio", [1.2, 2.0, 5.0, 12.0])
def test_rotational_added_inertia_matches_fossens_closed_form(ratio):
    """Fossen (2011, ch. 6, the prolate spheroid), with m = rho V:

    A_55 = 1/5 (b^2 - a^2)^2 (beta_0 - alpha_0) m / (2 (a^2 - b^2) - (a^2 + b^2)(beta_0 - alpha_0)),
    a second, independent form of Lamb's k' times the fluid's moment of inertia."""
    a, b = ratio, 1.0
    alpha, beta = lamb_integrals(a, b)
    mass = RHO * 4 / 3 * np.pi * a * b**2
    fossen = 0.2 * (b**2 - a**2) ** 2 * (beta - alpha) * mass / (2 * (a**2 - b**2) - (a**2 + b**2) * (beta - alpha))
    spheroid = shapes.spheroid(b, 2 * a, "i", RHO)
    assert spheroid.added_mass[4, 4] == pytest.approx(fossen, rel=1e-9)
    assert spheroid.added_mass[5, 5] == spheroid.added_mass[4, 4] and spheroid.added_mass[3, 3] == 0


def test_spheroid_with_equal_axes_is_the_sphere():
    for stretch in (1.0, 1.0 + 1e-9):  # exactly, and where the series must avoid 0/0
        spheroid = shapes.spheroid(0.31, 2 * 0.31 * stretch, "j", RHO)
        np.testing.assert_allclose(spheroid.added_mass, shapes.sphere(0.31, RHO).added_mass, rtol=1e-8, atol=1e-8)
        assert spheroid.volume == pytest.approx(4 / 3 * np.pi * 0.31**3, rel=1e-8)


def test_k_factors_are_continuous_where_the_series_hands_over():
    e = 0.3
    ratio = 1 / np.sqrt(1 - e**2)
    # the series and the closed form agree to round-off on either side of e = 0.3
    np.testing.assert_allclose(
        shapes.spheroid_k_factors(ratio * (1 - 1e-12)), shapes.spheroid_k_factors(ratio * (1 + 1e-12)), rtol=1e-9
    )


def test_slender_spheroid_tends_to_strip_theory():
    k1, k2, k_rotation = shapes.spheroid_k_factors(1e4)
    assert k1 < 1e-6 and k2 == pytest.approx(1, abs=1e-6) and k_rotation == pytest.approx(1, abs=1e-5)


def test_spheroid_axis_puts_the_small_added_mass_along_it():
    along_z = shapes.spheroid(0.1, 0.6, "k", RHO)
    k1, k2, _ = shapes.spheroid_k_factors(3.0)
    volume = 4 / 3 * np.pi * 0.3 * 0.1**2
    np.testing.assert_allclose(
        np.diag(along_z.added_mass)[:3], [k2 * RHO * volume, k2 * RHO * volume, k1 * RHO * volume]
    )
    assert along_z.added_mass[5, 5] == 0 and along_z.added_mass[3, 3] > 0


# -- the block: spheroid entries and sizes from <box> ---------------------------------------
def load_with_load_block(tmp_path, inner: str, link_extra: str = ""):
    block = (
        f'<link name="load"><center_of_buoyancy>0.025 0 0</center_of_buoyancy>{link_extra}'
        f"<hydrodynamic_model>{inner}</hydrodynamic_model></link>"
    )
    return uvms_pin.load(write_urdf(tmp_path, replace_block(odin_text(), "load", block)))


def body(robot, link="load"):
    return next(b for b in robot.hydrodynamics.bodies if b.link == link)


def test_spheroid_block(tmp_path):
    robot = load_with_load_block(
        tmp_path,
        "<type>spheroid</type><radius>0.015</radius><length>0.05</length><axis>i</axis>"
        "<quadratic_damping>-0.1 -0.7 -0.7 0 -0.001 -0.001</quadratic_damping>",
    )
    load = body(robot)
    expected = shapes.spheroid(0.015, 0.05, "i", 1000.0)
    np.testing.assert_allclose(load.added_mass, expected.added_mass, rtol=1e-12)
    np.testing.assert_array_equal(load.quadratic_damping, [0.1, 0.7, 0.7, 0, 0.001, 0.001])
    assert load.volume == pytest.approx(expected.volume)


BOX = "<box><width>0.3</width><length>0.1</length><height>0.2</height></box>"


@pytest.mark.parametrize(
    "kind,expected",
    [
        ("sphere", lambda: shapes.sphere(0.1, 1000.0)),  # radius: the smallest extent (y)
        ("cylinder", lambda: shapes.cylinder(0.1, 0.3, "i", 1000.0)),  # length the largest, along x
        ("spheroid", lambda: shapes.spheroid(0.1, 0.3, "i", 1000.0)),
    ],
)
def test_missing_sizes_come_from_the_box_by_uuv_simulators_rules(tmp_path, kind, expected):
    robot = load_with_load_block(tmp_path, f"<type>{kind}</type>", BOX)
    np.testing.assert_allclose(body(robot).added_mass, expected().added_mass, rtol=1e-12)
    notes = "\n".join(robot.notes)
    assert f"link 'load': {kind} radius 0.1 m" in notes and "taken from <box> (UUV Simulator's rules)" in notes
    if kind != "sphere":
        assert "length 0.3 m, axis i" in notes


def test_given_sizes_win_over_the_box(tmp_path):
    robot = load_with_load_block(tmp_path, "<type>cylinder</type><radius>0.015</radius><axis>k</axis>", BOX)
    np.testing.assert_allclose(body(robot).added_mass, shapes.cylinder(0.015, 0.3, "k", 1000.0).added_mass, rtol=1e-12)
    assert "cylinder length 0.3 m taken from <box>" in "\n".join(robot.notes)


def test_box_axis_is_the_largest_extent(tmp_path):
    box = "<box><width>0.1</width><length>0.2</length><height>0.5</height></box>"
    robot = load_with_load_block(tmp_path, "<type>cylinder</type>", box)
    np.testing.assert_allclose(body(robot).added_mass, shapes.cylinder(0.1, 0.5, "k", 1000.0).added_mass, rtol=1e-12)


def test_spheroid_without_axis_or_box_lies_along_x(tmp_path):
    robot = load_with_load_block(tmp_path, "<type>spheroid</type><radius>0.015</radius><length>0.05</length>")
    np.testing.assert_allclose(body(robot).added_mass, shapes.spheroid(0.015, 0.05, "i", 1000.0).added_mass, rtol=1e-12)


def test_a_fossen_block_with_a_box_warns_that_it_is_unused(tmp_path):
    text = odin_text().replace("<volume>0.12479</volume>", "<volume>0.12479</volume>" + BOX, 1)
    with pytest.warns(
        UserWarning,
        match=r"link 'base_link' <box> is not used by a fossen model: "
        r"UUV Simulator uses it there only for partial submergence",
    ):
        uvms_pin.load(write_urdf(tmp_path, text))


BAD_BLOCKS = {
    "no_size_and_no_box": (
        "<type>sphere</type>",
        "",
        errors.ParameterError,
        r"<radius>: is required \(or give the link a <box>",
    ),
    "box_missing_an_extent": (
        "<type>sphere</type>",
        "<box><width>0.3</width><length>0.1</length></box>",
        errors.ParameterError,
        r"link 'load' <box> <height>: is required",
    ),
    "box_extent_not_positive": (
        "<type>sphere</type>",
        BOX.replace("0.2", "-0.2"),
        errors.ParameterError,
        r"<box> <height> = -0.2: must be > 0 m",
    ),
    "unknown_box_tag": (
        "<type>sphere</type>",
        BOX.replace("<height>", "<depth>0.1</depth><height>"),
        errors.UnknownTagError,
        r"<box> tag = '<depth>'",
    ),
    "oblate_spheroid": (
        "<type>spheroid</type><radius>0.1</radius><length>0.1</length>",
        "",
        errors.ParameterError,
        r"<length> = 0.1: must be >= 2 <radius> = 0.2 m",
    ),
    "bad_axis": (
        "<type>spheroid</type><radius>0.01</radius><length>0.1</length><axis>x</axis>",
        "",
        errors.ParameterError,
        r"<axis> = 'x': must be i, j or k",
    ),
}


@pytest.mark.parametrize("inner,extra,error,message", BAD_BLOCKS.values(), ids=BAD_BLOCKS.keys())
def test_bad_shape_block(tmp_path, inner, extra, error, message):
    with pytest.raises(error, match=message):
        load_with_load_block(tmp_path, inner, extra)
