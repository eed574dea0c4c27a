"""ROS descriptions (FLU bodies) and xacro input give the same model as native files."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ODIN_URDF, flu_description, random_state, write_urdf

import uvms_pin
from uvms_pin import errors


@pytest.fixture(scope="module")
def flu_file(tmp_path_factory):
    """ODIN written as a ROS description, generated from the native file."""
    return write_urdf(tmp_path_factory.mktemp("flu"), flu_description(ODIN_URDF.read_text()), "odin_arm_flu.urdf")


@pytest.fixture(scope="module")
def flu_odin(flu_file):
    return uvms_pin.load(flu_file)


def test_flu_is_detected_without_a_marker(flu_odin, flu_file, odin):
    assert flu_odin.frame_convention == "flu" and odin.frame_convention == "frd"
    explicit = uvms_pin.load(flu_file, frame_convention="flu")
    assert explicit.nq == odin.nq


def test_flu_description_gives_the_native_model(flu_odin, odin, rng):
    """Same M, C, D, g, eta and p_e to round-off at random states."""
    for _ in range(10):
        q, zeta = random_state(odin, rng)
        tau = rng.normal(size=odin.nv)
        for name in ("mass_matrix", "restoring_forces", "eta", "end_effector", "jacobian"):
            np.testing.assert_allclose(
                getattr(flu_odin, name)(q), getattr(odin, name)(q), rtol=1e-12, atol=1e-12, err_msg=name
            )
        for name in ("coriolis_matrix", "damping_matrix", "bias_forces"):
            np.testing.assert_allclose(
                getattr(flu_odin, name)(q, zeta), getattr(odin, name)(q, zeta), rtol=1e-12, atol=1e-11, err_msg=name
            )
        np.testing.assert_allclose(
            flu_odin.forward_dynamics(q, zeta, tau), odin.forward_dynamics(q, zeta, tau), rtol=1e-10, atol=1e-10
        )


def test_reading_a_flu_file_as_native_gives_a_different_model(odin, flu_file):
    wrong = uvms_pin.load(flu_file, frame_convention="frd")
    q = odin.configuration([0, 0, 0, 0, 0.3, 0], [-0.5, 0.5])
    assert not np.allclose(wrong.restoring_forces(q), odin.restoring_forces(q))


def test_unknown_frame_convention():
    with pytest.raises(errors.DescriptionError, match="frame_convention = 'enu': must be one of auto, frd, flu"):
        uvms_pin.load(frame_convention="enu")


XACRO = """<?xml version="1.0"?>
<robot name="odin_hull" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="mass" default="125.0"/>
  <xacro:include filename="$(find odin_description)/urdf/hull.xacro"/>
  <xacro:hull mass="$(arg mass)" radius="0.31"/>
</robot>
"""
HULL = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="hull" params="mass radius">
    <uvms_pin frame_convention="frd"/>
    <link name="base_link">
      <inertial><origin xyz="0 0 0.02"/><mass value="${mass}"/>
        <inertia ixx="${0.4*mass*radius**2}" iyy="${0.4*mass*radius**2}"
          izz="${0.4*mass*radius**2}" ixy="0" ixz="0" iyz="0"/></inertial>
    </link>
    <gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
      <fluid_density>1000</fluid_density>
      <link name="base_link"><volume>${4/3*pi*radius**3}</volume>
        <hydrodynamic_model><type>sphere</type><radius>${radius}</radius>
        <linear_damping>-20 -20 -20 -5 -5 -5</linear_damping></hydrodynamic_model></link>
    </plugin></gazebo>
  </xacro:macro>
</robot>
"""


@pytest.fixture
def xacro_tree(tmp_path):
    pytest.importorskip("xacro")
    package = tmp_path / "odin_description"
    (package / "urdf").mkdir(parents=True)
    (package / "urdf" / "hull.xacro").write_text(HULL)
    main = tmp_path / "odin.urdf.xacro"
    main.write_text(XACRO)
    return main, package


def test_xacro_with_find_resolved_from_a_package_map(xacro_tree):
    main, package = xacro_tree
    robot = uvms_pin.load(main, packages={"odin_description": package}, xacro_args={"mass": "130.0"})
    assert robot.name == "odin_hull" and robot.nv == 6
    assert robot.model.inertias[1].mass == pytest.approx(130.0)
    hull = robot.hydrodynamics.bodies[0]
    assert hull.added_mass[0, 0] == pytest.approx(0.5 * 1000 * 4 / 3 * np.pi * 0.31**3)


def test_xacro_missing_include_names_the_file(xacro_tree):
    main, package = xacro_tree
    (package / "urdf" / "hull.xacro").unlink()
    with pytest.raises(errors.DescriptionError, match=r"odin.urdf.xacro: xacro: .*odin_description/urdf/hull.xacro"):
        uvms_pin.load(main, packages={"odin_description": package})


def test_xacro_unknown_package(xacro_tree):
    main, _ = xacro_tree
    with pytest.raises(
        errors.DescriptionError,
        match=r"packages = 'odin_description': \$\(find odin_description\) names a package with no directory",
    ):
        uvms_pin.load(main)


def test_xacro_argument_left_unset(xacro_tree):
    main, package = xacro_tree
    main.write_text(XACRO.replace('  <xacro:arg name="mass" default="125.0"/>\n', ""))
    with pytest.raises(errors.DescriptionError, match=r"odin.urdf.xacro: xacro argument 'mass': is used but not set"):
        uvms_pin.load(main, packages={"odin_description": package})
