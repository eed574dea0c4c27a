"""Mounting arms on vehicles: example-robot-data arms, URDF arms, default hydrodynamics, bad input."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import write_urdf

import uvms_pin
from uvms_pin import errors
from uvms_pin.hydrodynamics import shapes

pytest.importorskip("example_robot_data")

REPO = Path(__file__).resolve().parents[1]
WORKCLASS = REPO / "urdf" / "workclass_rov" / "workclass_rov.urdf"
FORWARD = pin.SE3(pin.rpy.rpyToMatrix(0, -np.pi / 2, 0), np.array([1.3, 0.0, -0.6]))

ARM = """<robot name="stick">
  <link name="base"><inertial><mass value="1.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.1 0.08 0.06"/></geometry></collision></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="stick"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <link name="stick"><inertial><origin xyz="0 0 0.25"/><mass value="2.0"/>
    <inertia ixx="0.04" iyy="0.04" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.03" length="0.5"/></geometry></collision></link>
</robot>"""


@pytest.fixture(scope="module")
def workclass_bravo():
    with pytest.warns(UserWarning, match="default hydrodynamics from collision geometry for 9 arm bodies"):
        return uvms_pin.assemble(
            WORKCLASS, "bravo7_no_ee", mount=FORWARD, prefix="bravo_", end_effector="contact_point"
        )


def test_assembled_robot_is_an_ordinary_robot(workclass_bravo, rng):
    robot = workclass_bravo
    assert isinstance(robot, uvms_pin.Robot) and robot.nv == 12 and robot.frame_convention == "flu"
    assert robot.model.frames[robot.end_effector_frame].name == "bravo_contact_point_frd"
    q = robot.configuration(np.r_[rng.uniform(-3, 3, 3), rng.uniform(-0.5, 0.5, 3)], rng.uniform(-1, 1, 6))
    zeta = rng.normal(size=robot.nv) * 0.2
    M = robot.mass_matrix(q)
    assert np.linalg.eigvalsh(M).min() > 0
    h = 1e-6
    numeric = (
        np.r_[robot.eta(robot.integrate(q, zeta, h)), robot.end_effector(robot.integrate(q, zeta, h))]
        - np.r_[robot.eta(robot.integrate(q, zeta, -h)), robot.end_effector(robot.integrate(q, zeta, -h))]
    ) / (2 * h)
    np.testing.assert_allclose(robot.jacobian(q) @ zeta, numeric, rtol=1e-6, atol=1e-7)
    S = (
        robot.mass_matrix(robot.integrate(q, zeta, 1e-5)) - robot.mass_matrix(robot.integrate(q, zeta, -1e-5))
    ) / 2e-5 - 2 * robot.coriolis_matrix(q, zeta)
    assert np.abs(S + S.T).max() < 1e-5 * np.abs(S).max()


def test_defaults_are_reported(workclass_bravo):
    notes = "\n".join(workclass_bravo.notes)
    assert "bravo_link3: bounding box of mesh" in notes and "cylinder along z" in notes
    assert "bravo_contact_point: no collision geometry, so no hydrodynamics" in notes
    assert "closed mesh: V =" in notes  # convex hulls give their own volume


def test_controller_and_simulation_work_unchanged(workclass_bravo):
    from uvms_pin.regions import Sphere

    robot = workclass_bravo
    q0 = robot.configuration([0, 0, 10, 0, 0, 0])
    goal = robot.end_effector(q0)[:3] + [0.2, 0.1, 0.1]
    controller = uvms_pin.RegionController(
        robot,
        vehicle=[Sphere([0, 0, 10], 1.0, gain=20.0, name="hold")],
        end_effector=[Sphere(goal, 0.2, gain=20.0, name="reach")],
        damping=(2000.0, 10.0),
    )
    result = uvms_pin.simulate(robot, controller, q0, None, 20.0, method="LSODA", sample_rate=2)
    assert np.diff(result.V).max() < 1e-6 and np.isfinite(result.V).all()


def test_cylinder_and_box_defaults_follow_the_documented_formulas(tmp_path):
    arm = write_urdf(tmp_path, ARM, "stick.urdf")
    with pytest.warns(UserWarning):
        robot = uvms_pin.assemble(
            REPO / "urdf" / "odin_arm" / "odin_arm.urdf",
            arm,
            mount=pin.SE3(np.eye(3), np.array([0, 0, 0.31])),
            prefix="stick_",
        )
    bodies = {b.link: b for b in robot.hydrodynamics.bodies}
    stick = shapes.cylinder(0.03, 0.5, "k", 1000.0)  # ODIN's water
    np.testing.assert_allclose(bodies["stick_stick"].added_mass, stick.added_mass)
    np.testing.assert_allclose(bodies["stick_stick"].center_of_buoyancy, [0, 0, 0.25])
    # a 0.1 x 0.08 x 0.06 box: a cylinder along x with the same cross-section, so the same volume
    base = bodies["stick_base"]
    assert base.volume == pytest.approx(0.1 * 0.08 * 0.06)
    np.testing.assert_allclose(
        base.added_mass, shapes.cylinder(np.sqrt(0.08 * 0.06 / np.pi), 0.1, "i", 1000.0).added_mass
    )
    assert robot.model.frames[robot.end_effector_frame].name == "stick_stick"


def test_no_default_hydrodynamics_when_asked(tmp_path):
    arm = write_urdf(tmp_path, ARM, "stick.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = uvms_pin.assemble(
            REPO / "urdf" / "odin_arm" / "odin_arm.urdf", arm, hydrodynamics="none", prefix="stick_"
        )
    assert not any(b.link.startswith("stick_") for b in robot.hydrodynamics.bodies)


def test_arm_with_its_own_hydrodynamic_block(tmp_path):
    block = (
        '<gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so"><link name="stick">'
        "<volume>0.002</volume><hydrodynamic_model><type>fossen</type></hydrodynamic_model></link></plugin></gazebo></robot>"
    )
    arm = write_urdf(tmp_path, ARM.replace("</robot>", block), "stick.urdf")
    with pytest.warns(UserWarning):
        robot = uvms_pin.assemble(REPO / "urdf" / "odin_arm" / "odin_arm.urdf", arm, prefix="stick_")
    bodies = {b.link: b for b in robot.hydrodynamics.bodies}
    assert bodies["stick_stick"].volume == 0.002  # the arm's own entry, renamed, not a default
    assert "stick_base" in bodies


def test_unknown_arm_name_lists_the_available_ones():
    with pytest.raises(
        errors.UnknownModelError,
        match=r"assemble: arm = 'bravo9': is neither a URDF file nor an example-robot-data robot "
        r"\(names: .*bravo7_no_ee.*ur5.*z1",
    ):
        uvms_pin.assemble(WORKCLASS, "bravo9")


def test_mount_link_that_does_not_exist():
    with pytest.raises(
        errors.UnknownLinkError,
        match=r"workclass_rov.urdf: mount_link = 'front_plate': is not a link of the vehicle "
        r"\(links: base_link, thruster_0, .*thruster_7\)",
    ):
        uvms_pin.assemble(WORKCLASS, "bravo7_no_ee", mount_link="front_plate")


def test_hydrodynamic_block_for_a_link_absent_from_the_assembled_model(tmp_path):
    entry = (
        '<link name="oberon7/link1"><volume>0.01</volume>'
        "<hydrodynamic_model><type>fossen</type></hydrodynamic_model></link>\n    </plugin>"
    )
    vehicle = write_urdf(tmp_path, WORKCLASS.read_text().replace("</plugin>", entry, 1), "rov.urdf")
    with (
        pytest.raises(
            errors.UnknownLinkError,
            match=r"rov.urdf\+example-robot-data:bravo7_no_ee: <plugin><link name> = 'oberon7/link1': "
            r"is not a link of this model \(links: .*bravo_link1",
        ),
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore")
        uvms_pin.assemble(vehicle, "bravo7_no_ee", prefix="bravo_", end_effector="contact_point")


def test_arm_with_several_tips_needs_an_end_effector():
    with pytest.raises(
        errors.DescriptionError,
        match=r"end_effector = \['contact_point', 'end_effector_ball'\]: the arm has several tips",
    ):
        uvms_pin.assemble(WORKCLASS, "bravo7_no_ee")
