"""Hydrodynamic parameters from geometry: the BEM against closed forms, the transport, the written file.

The closed forms are Lamb's (Hydrodynamics, 6th ed., 1932, art. 373; the
sphere's 1/2 rho V is its a = b case, Newman 1977 sec. 4.13), written out
here from the integrals, independently of uvms_pin.hydrodynamics.shapes.
"""

from __future__ import annotations

import re
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state

import uvms_pin
from uvms_pin import cli
from uvms_pin.errors import ModelFileNotFoundError, UnknownLinkError
from uvms_pin.hydrodynamics import bem, estimate, geometry, write_description
from uvms_pin.resources import bundled_model

trimesh = pytest.importorskip("trimesh")
pytest.importorskip("capytaine")

RHO = 1000.0


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    """Every test starts cold, with its own cache."""
    monkeypatch.setenv(bem.CACHE_VARIABLE, str(tmp_path / "cache"))


def lamb(aspect_ratio: float) -> tuple[float, float, float]:
    """Lamb's k1, k2, k' of a prolate spheroid of semi-axes a = aspect_ratio b (Lamb 1932, art. 373)."""
    e = np.sqrt(1.0 - 1.0 / aspect_ratio**2)
    alpha = 2.0 * (1.0 - e**2) / e**3 * (0.5 * np.log((1 + e) / (1 - e)) - e)
    beta = 1.0 / e**2 - (1.0 - e**2) / (2.0 * e**3) * np.log((1 + e) / (1 - e))
    k_rotation = e**4 * (beta - alpha) / ((2.0 - e**2) * (2.0 * e**2 - (2.0 - e**2) * (beta - alpha)))
    return alpha / (2.0 - alpha), beta / (2.0 - beta), k_rotation


def spheroid_mesh(a: float, b: float):
    """A finely tessellated spheroid (5120 triangles, volume within 0.2 %), long axis along x."""
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    mesh.apply_scale([a, b, b])
    return mesh


@pytest.mark.parametrize("aspect_ratio", [1.0, 2.0, 5.0])
def test_sphere_and_prolate_spheroids_within_one_percent(aspect_ratio):
    b = 0.2
    a = aspect_ratio * b
    result = bem.added_mass(spheroid_mesh(a, b), RHO)
    volume = 4.0 / 3.0 * np.pi * a * b**2
    if aspect_ratio == 1.0:
        k1 = k2 = 0.5
        k_rotation = 0.0
    else:
        k1, k2, k_rotation = lamb(aspect_ratio)
    inertia = k_rotation * RHO * volume * (a**2 + b**2) / 5.0
    expected = np.array([k1, k2, k2, 0.0, inertia / (RHO * volume), inertia / (RHO * volume)]) * RHO * volume
    diagonal = np.diag(result.matrix)
    # the 1 % the issue asks; measured 0.53 % at the default 600 panels
    np.testing.assert_allclose(diagonal[:3], expected[:3], rtol=0.01)
    if aspect_ratio > 1.0:
        np.testing.assert_allclose(diagonal[4:], expected[4:], rtol=0.01)
    # about its own axis a body of revolution moves no fluid: the roll term is noise, below 1 %
    # of the transverse one (or, for the sphere, of rho V times its squared radius); a sphere
    # moves none about any axis
    turning = [3] if aspect_ratio > 1.0 else [3, 4, 5]
    assert np.all(np.abs(diagonal[turning]) <= 0.01 * max(expected[4], RHO * volume * b**2))
    assert result.panels == bem.DEFAULT_PANELS and np.allclose(result.matrix, result.matrix.T)
    # the estimated error of each group bounds the known error of its terms (measured: 0.4 % against
    # an estimate of 0.8 % on the sphere, 0.5 % against 1.9 % on the 2:1 spheroid's rotations)
    terms = result.term_errors()
    known = np.abs(diagonal - expected) / np.where(expected > 0, expected, np.nan)
    assert np.nanmax(known[:3]) <= terms["translational"]
    if aspect_ratio > 1.0:
        assert np.nanmax(known[4:]) <= terms["rotational"]
    else:
        assert np.isnan(terms["rotational"])  # a sphere's rotations are zeros: left out, not estimated


def test_transport_gives_the_coupling_a_moved_body_shows():
    """The added mass about the centre, moved by X^T M X, equals the BEM's own about the link origin.

    The two solves share the panels and differ only in the centre of the rotation modes,
    whose boundary conditions are linear in it: they agree to round-off.
    """
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    mesh.apply_scale([0.3, 0.15, 0.1])
    mesh.apply_translation([0.4, -0.25, 0.6])
    about_centre = bem._solve(mesh, mesh.center_mass)
    about_origin = bem._solve(mesh, np.zeros(3))
    moved = geometry.transported(about_centre, mesh.center_mass)
    assert np.abs(moved[:3, 3:]).max() > 0.1 * np.abs(moved[:3, :3]).max()  # the coupling is there
    np.testing.assert_allclose(moved, about_origin, rtol=0, atol=1e-6 * np.abs(about_origin).max())
    # and the centred body has (to the BEM's noise) none: a centre of symmetry decouples
    assert np.abs(about_centre[:3, 3:]).max() < 1e-3 * np.abs(about_centre[:3, :3]).max()


LINK = """
  <link name="{name}">
    <inertial><mass value="{mass}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="{xyz}" rpy="{rpy}"/><geometry>{geometry}</geometry></collision>
  </link>"""


def description(tmp_path, vehicle_mesh="hull.stl", arm_geometry=None, block=""):
    """A ROS (FLU) description whose vehicle and arm link are meshes, written in ``tmp_path``."""
    body = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    body.apply_scale([0.6, 0.35, 0.25])
    body.export(tmp_path / "hull.stl")
    arm = trimesh.creation.box(extents=[0.3, 0.08, 0.06])
    arm.export(tmp_path / "arm.stl")
    arm_geometry = arm_geometry or '<mesh filename="arm.stl" scale="1 1 1"/>'
    links = LINK.format(
        name="base_link", mass=200.0, i=10.0, xyz="0 0 0", rpy="0 0 0", geometry=f'<mesh filename="{vehicle_mesh}"/>'
    ) + LINK.format(name="arm_link", mass=8.0, i=0.1, xyz="0.15 0 0.02", rpy="0 0 0.3", geometry=arm_geometry)
    text = f"""<?xml version="1.0"?>
<robot name="meshes">{links}
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/><child link="arm_link"/><origin xyz="0.7 0 -0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
  </joint>{block}
</robot>
"""
    path = tmp_path / "meshes.urdf"
    path.write_text(text)
    return path


def test_hydro_command_writes_a_description_that_loads_with_the_power_balance(tmp_path, rng, capsys):
    path, out = description(tmp_path), tmp_path / "meshes_hydro.urdf"
    assert cli.main(["hydro", str(path), "--out", str(out)]) == 0
    assert "2 links estimated" in capsys.readouterr().out
    text = out.read_text()
    for words in ("<!-- added_mass: hull.stl: capytaine", "panels extrapolated", "estimated error", "DNV-RP-H103"):
        assert words in text
    for entry in written_entries(out):
        numbers = [(index, e) for index, e in enumerate(entry.iter()) if isinstance(e.tag, str) and numeric(e.text)]
        assert len(numbers) == 6, entry.get("name")  # volume, centre, neutrally_buoyant, the three matrices
        for index, element in numbers:
            before = list(entry.iter())[index - 1]
            assert before.tag is ET.Comment and before.text.strip().startswith(f"{element.tag}:"), element.tag
    robot = uvms_pin.load(out)
    found = estimate(path, progress=False)
    for body in robot.hydrodynamics.bodies:
        # read back in the FRD twin, moved to the link frame: the estimate, to the 9 digits written
        np.testing.assert_allclose(body.transported(body.placement)[0], found[body.link].body.added_mass, atol=1e-8)
    h = 1e-5
    for _ in range(4):
        q, zeta = random_state(robot, rng)
        M = robot.mass_matrix(q)
        assert np.linalg.eigvalsh(M).min() > 0
        tau = rng.normal(size=robot.nv) * 10
        zeta_dot = robot.forward_dynamics(q, zeta, tau)

        def energy(qk, zk):
            return robot.kinetic_energy(qk, zk) + robot.potential_energy(qk)

        q_plus, q_minus = pin.integrate(robot.model, q, zeta * h), pin.integrate(robot.model, q, -zeta * h)
        # a central difference: O(h^2) truncation, O(1e-16 |E| / h) round-off (as tests/test_model_properties.py)
        rate = (energy(q_plus, zeta + h * zeta_dot) - energy(q_minus, zeta - h * zeta_dot)) / (2 * h)
        power = zeta @ tau - zeta @ robot.damping_matrix(q, zeta) @ zeta
        assert rate == pytest.approx(power, rel=1e-6, abs=max(1e-6, 100 * 1e-16 * abs(energy(q, zeta)) / h))


def written_entries(path):
    """The ``<link>`` entries of the UUV block of a written file, with their comments."""
    root = ET.parse(path, ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))).getroot()
    return [entry for plugin in root.iter("plugin") for entry in plugin.findall("link")]


def numeric(text) -> bool:
    try:
        return text is not None and len([float(v) for v in text.split()]) > 0
    except ValueError:
        return False


def test_a_second_estimate_comes_from_the_cache(tmp_path, capsys):
    path = description(tmp_path)
    start = time.perf_counter()
    cold = estimate(path, progress=False)
    cold_seconds = time.perf_counter() - start
    assert capsys.readouterr().err == ""
    start = time.perf_counter()
    warm = estimate(path)
    assert time.perf_counter() - start < 0.5 * cold_seconds
    assert "hydrodynamics from geometry: 100%" in capsys.readouterr().err  # the progress bar over the links
    assert all(w.seconds == 0.0 and "(cached)" in w.sources["added_mass"] for w in warm.values())
    for name in cold:
        np.testing.assert_array_equal(warm[name].body.added_mass, cold[name].body.added_mass)


def test_an_existing_block_is_kept_unless_replaced(tmp_path):
    block = """
  <gazebo><plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
    <fluid_density>1000</fluid_density>
    <link name="base_link"><volume>0.2</volume><hydrodynamic_model><type>sphere</type><radius>0.36</radius>
    </hydrodynamic_model></link>
  </plugin></gazebo>"""
    path = description(tmp_path, block=block)
    _, kept = write_description(path, tmp_path / "kept.urdf", progress=False)
    assert list(kept) == ["arm_link"]
    assert uvms_pin.load(tmp_path / "kept.urdf").hydrodynamics.bodies[0].volume == 0.2
    assert cli.main(["hydro", str(path), "--out", str(tmp_path / "replaced.urdf"), "--replace"]) == 0
    replaced = {entry.get("name"): entry for entry in written_entries(tmp_path / "replaced.urdf")}
    assert sorted(replaced) == ["arm_link", "base_link"]
    assert replaced["base_link"].find("hydrodynamic_model/type").text == "fossen"


def test_a_box_primitive_off_the_link_origin_is_transported_exactly(tmp_path):
    """The same box, centred or moved by an origin: the moved one is the centred one transported.

    At 192 panels the box (12 triangles) is split twice and never decimated, so both are
    the same panels moved; they differ in the last digits of their coordinates, which the
    solver's quadrature turns into 1.2e-5 of the largest entry (measured): 1e-4 is allowed.
    """

    def link(xyz):
        return ET.fromstring(
            f'<link name="l"><collision><origin xyz="{xyz}"/><geometry><box size="0.3 0.1 0.05"/></geometry>'
            "</collision></link>"
        )

    centred = geometry.estimate_link(link("0 0 0"), RHO, "test", panels=192).body
    moved = geometry.estimate_link(link("0.2 -0.1 0.3"), RHO, "test", panels=192).body
    expected = geometry.transported(centred.added_mass, [0.2, -0.1, 0.3])
    np.testing.assert_allclose(moved.added_mass, expected, rtol=0, atol=1e-4 * np.abs(expected).max())
    np.testing.assert_allclose(moved.center_of_buoyancy, [0.2, -0.1, 0.3], atol=1e-12)
    assert moved.volume == pytest.approx(0.3 * 0.1 * 0.05, rel=1e-12)
    # translational drag 1/2 rho C_D A on the box's faces (DNV's cube 1.05)
    np.testing.assert_allclose(moved.quadratic_damping[:3], 0.5 * RHO * 1.05 * np.array([0.005, 0.015, 0.03]))


def test_strip_integration_gives_the_slender_cylinder_formula():
    """A long cylinder about a transverse axis: 1/2 rho C_D 2 r L^4 / 32 (its ends add about (2r/L)^3)."""
    cylinder = trimesh.creation.cylinder(radius=0.02, height=2.0, sections=64)
    drag = geometry.rotational_drag(cylinder, RHO, 1.0)
    strips = 0.5 * RHO * 1.0 * 2 * 0.02 * 2.0**4 / 32
    # the panels' centroids stand at 0.999 r and sample the length at 1 panel a side: 1 %
    np.testing.assert_allclose(drag[:2], strips, rtol=0.01)


def test_assemble_with_bem_gives_every_bravo_link_an_estimate(rng):
    """The Bravo 7's meshes (example-robot-data) through ``assemble(..., hydrodynamics="bem")``."""
    pytest.importorskip("example_robot_data")
    mount = pin.SE3(pin.rpy.rpyToMatrix(0, -np.pi / 2, 0), np.array([1.3, 0.0, -0.6]))
    workclass = bundled_model("workclass_rov")
    with pytest.warns(UserWarning, match="BEM estimates from collision geometry for 9 arm bodies"):
        robot = uvms_pin.assemble(
            workclass, "bravo7_no_ee", mount=mount, prefix="bravo_", end_effector="contact_point", hydrodynamics="bem"
        )
    arm = [b for b in robot.hydrodynamics.bodies if b.link.startswith("bravo_")]
    assert len(arm) == 9 and all(b.volume > 0 and b.added_mass[0, 0] > 0 for b in arm)
    assert sum("capytaine" in note for note in robot.notes) == 9
    solved = [re.search(r"(\d+) / (\d+) / (\d+) panels", note) for note in robot.notes if "capytaine" in note]
    # the finest mesh has at most twice the triangles of a mesh drawn with up to 2 DEFAULT_PANELS of them
    largest = 2 * bem.DRAWN * bem.DEFAULT_PANELS
    assert all(int(found[1]) < int(found[2]) < int(found[3]) <= largest for found in solved)
    q, _ = random_state(robot, rng)
    assert np.linalg.eigvalsh(robot.mass_matrix(q)).min() > 0


def test_a_missing_mesh_is_a_typed_error(tmp_path):
    path = description(tmp_path, vehicle_mesh="nowhere.stl")
    with pytest.raises(ModelFileNotFoundError, match=r"link 'base_link' <collision> 0 <mesh filename> = 'nowhere.stl'"):
        estimate(path, progress=False)
    with pytest.raises(UnknownLinkError, match="links = \\['wrist'\\]"):
        estimate(description(tmp_path), links=["wrist"], progress=False)


def test_a_mesh_with_a_hole_is_hulled_with_a_warning(tmp_path):
    box = trimesh.creation.box(extents=[0.3, 0.08, 0.06])
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-1])  # one triangle short of closed
    open_box.export(tmp_path / "open.stl")
    path = description(tmp_path, arm_geometry='<mesh filename="open.stl"/>')
    with pytest.warns(UserWarning, match=r"link 'arm_link' <collision> 0 mesh open.stl is not watertight: .*volume"):
        found = estimate(path, links="arm_link", progress=False)
    # the hull is the box again, to the STL's single precision
    assert found["arm_link"].body.volume == pytest.approx(0.3 * 0.08 * 0.06, rel=1e-6)


@pytest.mark.parametrize("missing", ["capytaine", "threadpoolctl", "trimesh"])
def test_without_the_extra_the_error_says_what_to_install(tmp_path, monkeypatch, capsys, missing):
    path, box = description(tmp_path), trimesh.creation.box()
    monkeypatch.setitem(sys.modules, missing, None)  # import fails as if not installed
    install = r"pip install 'uvms-pin\[bem\]'"
    with pytest.raises(ImportError, match=install):
        bem.added_mass(box, RHO)
    with pytest.raises(ImportError, match=install):
        estimate(path, progress=False)
    # the command prints it on one line and fails
    assert cli.main(["hydro", str(path), "--out", str(tmp_path / "out.urdf")]) != 0
    assert re.search(f"ImportError: .*{install}", capsys.readouterr().err)


def test_assemble_with_bem_without_the_extra_says_what_to_install(monkeypatch):
    pytest.importorskip("example_robot_data")
    monkeypatch.setitem(sys.modules, "capytaine", None)
    with pytest.raises(ImportError, match=r"pip install 'uvms-pin\[bem\]'"):
        uvms_pin.assemble(
            bundled_model("workclass_rov"), "bravo7_no_ee", end_effector="contact_point", hydrodynamics="bem"
        )


def box_link(geometry_text: str, xyz="0 0 0", rpy="0 0 0"):
    return ET.fromstring(
        f'<link name="l"><collision><origin xyz="{xyz}" rpy="{rpy}"/><geometry>{geometry_text}</geometry>'
        "</collision></link>"
    )


def blocks(rotation: np.ndarray) -> np.ndarray:
    return np.kron(np.eye(2), rotation)


@pytest.mark.parametrize("suffix", ["stl", "obj", "dae"])
def test_a_mesh_file_with_scale_and_origin_is_the_scaled_box_rotated_and_moved(tmp_path, suffix):
    """A 0.15 x 0.1 x 0.08 box mesh, scaled by (2, 1, 0.5) and placed by a turned origin, against the
    0.3 x 0.1 x 0.04 box primitive centred at the link origin, rotated (R M R^T per block) and transported.

    At 192 panels both are the 12 triangles split twice, so they differ only in the last digits of
    their coordinates (single precision in an STL: 6e-8): 1e-4 of the largest entry, as for the box above.
    """
    if suffix == "dae":
        pytest.importorskip("collada")
    trimesh.creation.box(extents=[0.15, 0.1, 0.08]).export(tmp_path / f"part.{suffix}")
    xyz, rpy = np.array([0.1, 0.2, -0.3]), np.array([0.3, -0.2, 0.5])
    placed = geometry.estimate_link(
        box_link(f'<mesh filename="part.{suffix}" scale="2 1 0.5"/>', " ".join(map(str, xyz)), " ".join(map(str, rpy))),
        RHO,
        "test",
        package_dirs=[str(tmp_path)],
        panels=192,
    ).body
    centred = geometry.estimate_link(box_link('<box size="0.3 0.1 0.04"/>'), RHO, "test", panels=192).body
    rotation = pin.rpy.rpyToMatrix(*rpy)
    expected = geometry.transported(blocks(rotation) @ centred.added_mass @ blocks(rotation).T, xyz)
    np.testing.assert_allclose(placed.added_mass, expected, rtol=0, atol=1e-4 * np.abs(expected).max())
    assert placed.volume == pytest.approx(0.3 * 0.1 * 0.04, rel=1e-6)
    np.testing.assert_allclose(placed.center_of_buoyancy, xyz, atol=1e-7)


def test_a_sphere_primitive_takes_the_closed_form_moved_to_the_link_origin():
    """1/2 rho V on the translations about its centre, moved by the exact transport: the coupling
    ``m [c]x`` and ``-m [c]x^2`` of a point added mass m at c (Featherstone 2008, sec. 2.16)."""
    radius, centre = 0.1, np.array([0.2, 0.0, -0.1])
    body = geometry.estimate_link(
        box_link(f'<sphere radius="{radius}"/>', " ".join(map(str, centre))), RHO, "test", panels=192
    ).body
    volume = 4.0 / 3.0 * np.pi * radius**3
    m = 0.5 * RHO * volume
    skew = pin.skew(centre)
    expected = np.block([[m * np.eye(3), -m * skew], [m * skew, -m * skew @ skew]])
    np.testing.assert_allclose(body.added_mass, expected, rtol=1e-12, atol=1e-15)
    assert body.volume == pytest.approx(volume, rel=1e-12)
    np.testing.assert_allclose(body.center_of_buoyancy, centre, atol=1e-12)


def test_a_sphere_off_the_link_origin_has_the_drag_of_its_sweep():
    """Turning about an axis through the link origin, a sphere at distance c is swept at w c: the moment
    of its drag is 1/2 rho C_D pi r^2 c^3. Its speed varies by r / c = 10 % across it, which moves the
    moment at second order, about 1 %: 2 % is allowed. About its own centre it meets no pressure drag."""
    radius, lever = 0.05, 0.5
    turned = geometry.estimate_link(box_link(f'<sphere radius="{radius}"/>', f"{lever} 0 0"), RHO, "test").body
    centred = geometry.estimate_link(box_link(f'<sphere radius="{radius}"/>'), RHO, "test").body
    sweep = 0.5 * RHO * geometry.DRAG_COEFFICIENTS["sphere"] * np.pi * radius**2 * lever**3
    np.testing.assert_allclose(turned.quadratic_damping[4:], sweep, rtol=0.02)
    # about x the sphere turns about its own centre; what remains is its facets' tilt, below 1e-4 of the sweep
    assert (
        np.all(np.abs(centred.quadratic_damping[3:]) < 1e-4 * sweep) and abs(turned.quadratic_damping[3]) < 1e-4 * sweep
    )
    # translation: 1/2 rho C_D pi r^2 on every axis, the closed form's
    np.testing.assert_allclose(turned.quadratic_damping[:3], 0.5 * RHO * 0.5 * np.pi * radius**2, rtol=1e-12)


def test_a_cylinder_primitive_keeps_its_axis_through_a_turned_origin():
    """A cylinder along z turned onto x by its origin: the two transverse terms agree (to the BEM's
    noise on the 64-sided section, 1 %), the axial one is smaller, and the volume is the polygon's."""
    radius, length = 0.05, 0.4
    body = geometry.estimate_link(
        box_link(f'<cylinder radius="{radius}" length="{length}"/>', rpy=f"0 {np.pi / 2} 0"), RHO, "test"
    ).body
    axial, sway, heave = np.diag(body.added_mass)[:3]
    assert sway == pytest.approx(heave, rel=0.01) and axial < 0.5 * sway
    sections = geometry.CYLINDER_SECTIONS
    polygon = 0.5 * sections * np.sin(2 * np.pi / sections) * radius**2 * length
    assert body.volume == pytest.approx(polygon, rel=1e-9)


def test_an_inside_out_mesh_is_turned_outward(tmp_path):
    inverted = trimesh.creation.box(extents=[0.3, 0.08, 0.06])
    inverted.invert()
    assert inverted.volume < 0
    inverted.export(tmp_path / "inverted.stl")
    path = description(tmp_path, arm_geometry='<mesh filename="inverted.stl"/>')
    found = estimate(path, links="arm_link", panels=192, progress=False)["arm_link"].body
    assert found.volume == pytest.approx(0.3 * 0.08 * 0.06, rel=1e-6)
    assert np.linalg.eigvalsh(found.added_mass).min() > 0


def hull(rng):
    """The convex hull of seeded points: a closed surface of large flat facets, as CAD hulls are."""
    return trimesh.convex.convex_hull(rng.normal(size=(300, 3)) * [0.1, 0.05, 0.04])


def test_a_coarse_mesh_is_refined_on_its_own_surface(rng):
    """Refinement only splits triangles: the volume and area stay the original's (to round-off),
    the surface stays closed, and the count comes within a few panels of the one asked for."""
    mesh = hull(rng)
    assert len(mesh.faces) < 300
    panelled = bem.panel_mesh(mesh, bem.DEFAULT_PANELS)
    assert 0.95 * bem.DEFAULT_PANELS <= len(panelled.faces) <= bem.DEFAULT_PANELS
    assert panelled.is_watertight
    assert panelled.volume == pytest.approx(mesh.volume, rel=1e-12)
    assert panelled.area == pytest.approx(mesh.area, rel=1e-12)


def test_a_fine_mesh_is_decimated_without_folding(rng):
    """A decimation that folds a hull's flat facets is not taken: the coarse mesh stays closed and
    within FAITHFUL_VOLUME_CHANGE of the volume, with at most twice the panels asked for."""
    mesh = hull(rng)
    coarse = bem.panel_mesh(mesh, 40)
    assert coarse.is_watertight and len(coarse.faces) <= len(mesh.faces)
    assert abs(coarse.volume / mesh.volume - 1.0) <= bem.FAITHFUL_VOLUME_CHANGE


def test_a_fine_flat_mesh_that_every_decimation_folds_is_taken_with_a_warning(rng):
    """A hull split uniformly three times in memory (3200 triangles, most of their vertices exactly in
    the plane of a facet): quadric decimation to 40-80 panels folds it (measured: 60-77 % of the volume
    kept; a single-precision STL of it decimates well). The least wrong one is taken, with a warning
    that names the mesh and the volume's change."""
    mesh = hull(rng)
    vertices, faces = mesh.vertices, mesh.faces
    for _ in range(3):
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
    flat = trimesh.Trimesh(vertices, faces)
    with pytest.warns(UserWarning, match=r"flat part: no decimation of its 3200 triangles to 40-80 panels .* by"):
        taken = bem.panel_mesh(flat, 40, name="flat part")
    assert len(taken.faces) <= 80


def test_the_licence_stated_is_the_one_capytaine_ships():
    """docs/hydrodynamics.md and bem.py say Apache-2.0: the installed wheel's classifiers and LICENSE must agree."""
    from importlib import metadata
    from pathlib import Path

    classifiers = metadata.metadata("capytaine").get_all("Classifier") or []
    assert "License :: OSI Approved :: Apache Software License" in classifiers
    licence = [f for f in metadata.files("capytaine") if f.name.upper().startswith("LICENSE")]
    assert licence and licence[0].read_text().lstrip().startswith("Apache License")
    docs = (Path(__file__).resolve().parents[1] / "docs" / "hydrodynamics.md").read_text()
    assert "capytaine's licence: the 3.0.0 wheel's metadata, its LICENSE file" in docs
    assert "Apache-2.0" in bem.__doc__ and "Apache-2.0" in docs


def test_bad_settings_are_refused():
    from uvms_pin.errors import ParameterError

    with pytest.raises(ParameterError, match="panels = 10: must be >= 40"):
        bem.added_mass(trimesh.creation.box(), RHO, panels=10)
    box = trimesh.creation.box()
    with pytest.raises(ParameterError, match="is not closed"):
        bem.added_mass(trimesh.Trimesh(box.vertices, box.faces[:-1]), RHO)


def test_the_six_problems_at_once_are_capytaines_solve():
    """``_solve`` (one matrix, one LU, six right-hand sides) against six ``BEMSolver.solve`` calls of
    capytaine's direct method on an off-centre ellipsoid: the same matrices and the same arithmetic up
    to the order of the sums, so equal to round-off (5e-16 of the largest entry measured; 1e-12
    allows a condition number of 1e3 on 320 panels)."""
    cpt = pytest.importorskip("capytaine")
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    mesh.apply_scale([0.3, 0.15, 0.1])
    mesh.apply_translation([0.4, -0.2, 0.6])
    centre = np.array([0.1, 0.0, 0.2])
    body = cpt.FloatingBody(
        mesh=cpt.Mesh(vertices=mesh.vertices, faces=mesh.faces), dofs=cpt.rigid_body_dofs(rotation_center=centre)
    )
    green = cpt.Delhommeau(tabulation_nr=0, tabulation_nz=0)
    solver = cpt.BEMSolver(engine=cpt.DefaultMatrixEngine(green_function=green), method="direct")
    problems = [
        cpt.RadiationProblem(body=body, radiating_dof=dof, free_surface=np.inf, water_depth=np.inf, omega=np.inf, rho=1)
        for dof in bem._DOFS
    ]
    results = [solver.solve(problem, keep_details=False) for problem in problems]
    expected = np.array([[result.added_mass[force] for result in results] for force in bem._DOFS])
    expected = 0.5 * (expected + expected.T)
    np.testing.assert_allclose(bem._solve(mesh, centre), expected, rtol=0, atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize("exponent", [1.0, 0.5, 2.0])
def test_the_convergence_study_bounds_the_error_of_a_known_series(exponent):
    """``M(N) = 1 + c N^-exponent`` at 150, 300, 600 panels: order 2, 1 and 4 in the panel size.

    At the formal order (``1/N``) Richardson is exact and the GCI is 1.25 times the last change;
    at first order it is still taken as converging, its GCI (1.25 e32 / (sqrt 2 - 1)) bounds the
    error of the two-mesh extrapolation; faster than formal (order 4), the extrapolation at the
    formal order over-corrects, by less than its own step, which the error then is.
    """
    panels = np.array([150, 300, 600])
    solutions = 1.0 + 0.3 * panels.astype(float) ** -exponent
    value, error = bem.convergence(solutions, panels)
    assert abs(value - 1.0) <= error
    if exponent == 1.0:
        assert value == pytest.approx(1.0, abs=1e-15)
        assert error == pytest.approx(1.25 * abs(solutions[2] - solutions[1]), rel=1e-9)
        # unequal ratios (a decimation or a split that missed its count): Celik's fixed point still
        # finds the order 2 of an exact 1/N series, and the GCI uses the finer pair's ratio
        uneven = np.array([150, 230, 600])
        series = 1.0 + 0.3 / uneven
        value, error = bem.convergence(series, uneven)
        assert value == pytest.approx(1.0, abs=1e-15)
        assert error == pytest.approx(1.25 * abs(series[2] - series[1]) / (600 / 230 - 1), rel=1e-9)


def test_the_convergence_study_falls_back_when_the_meshes_do_not_converge():
    """Oscillating (0.3, -0.2, 0.1 of a limit 0): Roache's three times the largest change over
    ``r32^2 - 1 = 1``; a slower order than the first (N^-0.25), and a diverging series, too.
    Two meshes of the same panels (a folded decimation): the two-mesh GCI of the other pair."""
    panels = np.array([150, 300, 600])
    value, error = bem.convergence(np.array([0.3, -0.2, 0.1]), panels)
    assert error == pytest.approx(3 * 0.5) and abs(value) <= error
    slow = 1.0 + 0.3 * panels.astype(float) ** -0.25
    value, error = bem.convergence(slow, panels)
    assert error == pytest.approx(3 * abs(slow[1] - slow[0]))  # the largest change, e21
    diverging = np.array([1.0, 1.01, 1.03])
    assert bem.convergence(diverging, panels)[1] == pytest.approx(3 * 0.02)
    value, error = bem.convergence(np.array([1.1, 1.1, 1.025]), np.array([150, 150, 600]))
    assert value == pytest.approx(1.0) and error == pytest.approx(3 * 0.075 / 3)


def sphere_hull():
    """The convex hull of 300 seeded random points on a sphere of radius 0.1 m (596 triangles)."""
    points = np.random.default_rng(0).normal(size=(300, 3))
    return trimesh.convex.convex_hull(0.1 * points / np.linalg.norm(points, axis=1)[:, None])


def bravo_link(name: str):
    pytest.importorskip("example_robot_data")
    from uvms_pin.assembly import arm_description

    text, source, package_dirs = arm_description("bravo7_no_ee")
    link = next(link for link in ET.fromstring(text.encode()).findall("link") if link.get("name") == name)
    return geometry.collision_surfaces(link, source, package_dirs)[0].mesh


def relative_errors(result, reference) -> tuple[float, float]:
    """The largest error of the translational and of the rotational diagonal terms, each as a
    fraction of the reference's term (rotations that are zeros, as term_errors leaves out, skipped)."""
    diagonal, expected = np.diag(result.matrix), np.diag(reference.matrix)
    errors = np.abs(diagonal - expected) / np.abs(expected)
    kept = reference.significant()[3:] & result.significant()[3:]
    return float(errors[:3].max()), float(errors[3:][kept].max()) if kept.any() else 0.0


@pytest.mark.parametrize("name", ["sphere hull", "link2"])
def test_the_estimate_bounds_the_error_against_a_fine_solution(name):
    """The default estimate against 2400 panels, a CAD-like random hull and the Bravo 7's link2.

    The references are their own convergence study at 600 / 1200 / 2400 panels: their estimated
    translational error is 0.3 % (hull) and 1.1 % (link2), and a 4800-panel solve moves them by 0.1 %
    and 0.4 % (measured); link2's rotations are estimated to 6 %, its largest group there. The
    default's errors (measured: 0.2 % and 2.7 %, 1.7 % and 15 %) are below its estimate (2.7 % and
    154 %, 21 % and 104 %). The former estimate (a third of the change from 150 to 600 panels) said
    0.1 % for the hull's translations where the former value was 1.4 % off: this test would fail on it.
    """
    mesh = sphere_hull() if name == "sphere hull" else bravo_link(name)
    result, reference = bem.added_mass(mesh, RHO), bem.added_mass(mesh, RHO, panels=2400)
    translational, rotational = relative_errors(result, reference)
    terms = result.term_errors()
    assert translational <= terms["translational"] and rotational <= terms["rotational"]
    assert reference.term_errors()["translational"] < terms["translational"]  # a finer reference
    if name == "sphere hull":
        fine, coarse = (bem._solve(bem.panel_mesh(mesh, n), mesh.center_mass) for n in (600, 150))
        former, former_error = fine + (fine - coarse) / 3, np.abs(fine - coarse) / 3
        former_true = np.abs(np.diag(former) - np.diag(reference.matrix) / RHO)[:3]
        assert np.any(np.diag(former_error)[:3] < former_true)


def test_a_coarse_estimate_warns_naming_the_link_the_terms_and_the_estimate():
    """A box at 192 panels (48 / 80 / 192 of its 12 triangles split): its sharp edges leave an
    estimated 9-10 % (measured), above the 5 % of COARSE_ESTIMATE; at the default 600 a sphere's
    tessellation (0.8 %) gives none. The comment states the two groups' estimates."""
    with pytest.warns(UserWarning, match=r"test: link 'l' box .* 192 panels has an estimated error of translational"):
        found = geometry.estimate_link(box_link('<box size="0.3 0.1 0.05"/>'), RHO, "test", panels=192)
    assert re.search(r"translational \d+\.\d%, rotational \d+\.\d%", found.sources["added_mass"])
    assert bem.added_mass(spheroid_mesh(0.2, 0.2), RHO).term_errors()["translational"] < geometry.COARSE_ESTIMATE


def test_a_face_of_no_area_is_cleaned_away_before_the_solve():
    """A box whose edge a-b carries a midpoint m: one side split at m, the other kept, and the gap
    closed by the zero-area triangle (a, b, m). The surface stays closed; capytaine's cleaning (run
    only for such a mesh) drops the triangle, so the solve equals the one without it, to round-off."""
    box = trimesh.creation.box(extents=[0.3, 0.1, 0.05])
    vertices, faces = np.asarray(box.vertices), np.asarray(box.faces)
    first = faces[0]
    a, b, c = first
    m = len(vertices)
    split = [[a, m, c], [m, b, c]]
    closed = trimesh.Trimesh(
        np.vstack([vertices, 0.5 * (vertices[a] + vertices[b])]),
        np.vstack([faces[1:], split, [[b, a, m]]]),
        process=False,
    )
    assert closed.is_watertight and closed.area_faces.min() == 0.0
    without = trimesh.Trimesh(closed.vertices, closed.faces[:-1], process=False)
    expected = bem._solve(without, np.zeros(3))
    np.testing.assert_allclose(bem._solve(closed, np.zeros(3)), expected, rtol=0, atol=1e-12 * np.abs(expected).max())
