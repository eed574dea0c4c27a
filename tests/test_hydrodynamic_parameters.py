"""The UUV Simulator block: conventions, shape formulas, transport between frames."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import odin_text, replace_block, write_urdf

import uvms_pin
from uvms_pin.hydrodynamics import shapes
from uvms_pin.kernels import Flow, FluidModel, fluid_terms


def test_sphere_formula_gives_odins_hull_values(odin):
    hull = odin.hydrodynamics.bodies[0]
    sphere = shapes.sphere(0.31, 1000.0)
    # the URDF holds the table's values, rounded to 4 or 5 significant digits
    assert sphere.volume == pytest.approx(hull.volume, rel=1e-4)
    np.testing.assert_allclose(sphere.added_mass, hull.added_mass, rtol=1e-4)
    np.testing.assert_allclose(sphere.quadratic_damping[:3], hull.quadratic_damping[:3], rtol=1e-4)


def test_cylinder_formula_is_strip_theory():
    r, L, rho = 0.02, 0.35, 1000.0
    cylinder = shapes.cylinder(r, L, "i", rho)
    strip = rho * np.pi * r**2
    np.testing.assert_allclose(
        np.diag(cylinder.added_mass), [0, strip * L, strip * L, 0, strip * L**3 / 12, strip * L**3 / 12]
    )
    np.testing.assert_allclose(cylinder.quadratic_damping[:3], [0, 0.5 * rho * 2 * r * L, 0.5 * rho * 2 * r * L])
    assert cylinder.volume == pytest.approx(np.pi * r**2 * L)
    along_z = shapes.cylinder(r, L, "k", rho)
    np.testing.assert_allclose(np.diag(along_z.added_mass)[:3], [strip * L, strip * L, 0])


def test_shape_coefficients_are_transported_to_the_link_origin(odin, rng):
    """Kinetic energy of the fluid is frame-independent: 1/2 v_o^T M_o v_o = 1/2 v_c^T M_c v_c."""
    link = odin.hydrodynamics.bodies[1]  # arm_link_1: cylinder centred at its midpoint
    centre = np.array([0.175, 0, 0])
    np.testing.assert_allclose(link.placement.translation, centre)
    M_c = shapes.cylinder(0.02, 0.35, "i", 1000.0).added_mass
    M_o, _ = link.transported(link.placement)  # pose of the centre in the link frame
    for _ in range(5):
        v, w = rng.normal(size=(2, 3))
        v_centre = v + np.cross(w, centre)  # velocity of the midpoint, written out by hand
        assert 0.5 * np.r_[v, w] @ M_o @ np.r_[v, w] == pytest.approx(
            0.5 * np.r_[v_centre, w] @ M_c @ np.r_[v_centre, w], rel=1e-12
        )


def test_six_and_thirty_six_values_are_the_same_matrix(tmp_path):
    text = odin_text()
    diagonal = "<linear_damping>-20 -20 -20 -5 -5 -5</linear_damping>"
    full = " ".join(f"{v:g}" for v in np.diag([-20, -20, -20, -5, -5, -5]).ravel())
    a = uvms_pin.load(write_urdf(tmp_path, text, "a.urdf"))
    b = uvms_pin.load(
        write_urdf(tmp_path, text.replace(diagonal, f"<linear_damping>{full}</linear_damping>"), "b.urdf")
    )
    np.testing.assert_array_equal(
        a.hydrodynamics.kernel.body_linear_damping, b.hydrodynamics.kernel.body_linear_damping
    )


def test_damping_signs_are_flipped_to_physical(odin):
    hull = odin.hydrodynamics.bodies[0]
    np.testing.assert_array_equal(np.diag(hull.linear_damping), [20, 20, 20, 5, 5, 5])
    np.testing.assert_array_equal(hull.quadratic_damping, [75.48, 75.48, 75.48, 1, 1, 1])


def test_fluid_density_is_used_for_the_shapes(tmp_path):
    """UUV Simulator computes shape coefficients before it reads <fluid_density>; uvms-pin does not."""
    text = odin_text().replace("<fluid_density>1000.0</fluid_density>", "<fluid_density>1025.0</fluid_density>")
    robot = uvms_pin.load(write_urdf(tmp_path, text))
    link = robot.hydrodynamics.bodies[1]
    assert link.added_mass[1, 1] == pytest.approx(1025.0 * np.pi * 0.02**2 * 0.35)


def test_default_fluid_density_is_uuvs(tmp_path):
    text = odin_text().replace("<fluid_density>1000.0</fluid_density>", "")
    assert uvms_pin.load(write_urdf(tmp_path, text)).hydrodynamics.fluid_density == 1028.0


def test_neutrally_buoyant_link_floats_at_its_own_weight(tmp_path):
    block = (
        '<link name="load"><center_of_buoyancy>0.025 0 0</center_of_buoyancy>'
        "<neutrally_buoyant>1</neutrally_buoyant>"
        "<hydrodynamic_model><type>fossen</type></hydrodynamic_model></link>"
    )
    robot = uvms_pin.load(write_urdf(tmp_path, replace_block(odin_text(), "load", block)))
    load = robot.hydrodynamics.bodies[-1]
    assert 1000.0 * load.volume == pytest.approx(0.05)


def test_compiled_cross_product_matches_pinocchio(rng):
    """The kernel's Kirchhoff term against Pinocchio's Motion.cross(Force)."""
    J = np.eye(6)
    for _ in range(5):
        (twist,) = rng.normal(size=(1, 6))
        M_A = rng.normal(size=(6, 6))
        M_A = M_A @ M_A.T
        force, mass = np.zeros(6), np.zeros((6, 6))
        fluid = FluidModel(
            M_A[None],
            np.zeros(1, dtype=np.int64),
            np.eye(6)[None],
            M_A[None],
            np.zeros((1, 6, 6)),
            np.zeros((1, 6)),
            np.zeros(1),
            np.zeros((1, 3)),
            np.zeros((1, 6, 6)),
        )
        still = Flow(np.eye(3), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3, 3)))
        fluid_terms((J,), (np.zeros((6, 6)),), twist, np.zeros(6), fluid, still, mass, force)
        expected = pin.Motion(twist).cross(pin.Force(M_A @ twist)).vector
        np.testing.assert_allclose(force, expected, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(mass, M_A, rtol=1e-14)
