"""Every bad input raises a typed error that names the file, the field and the value."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import odin_text, replace_block, write_urdf

import uvms_pin
from uvms_pin import errors

HULL_ADDED_MASS = """62.39 0 0 0 0 0
            0 62.39 0 0 0 0
            0 0 62.39 0 0 0
            0 0 0 0 0 0
            0 0 0 0 0 0
            0 0 0 0 0 0"""


def load_variant(tmp_path, old, new):
    text = odin_text()
    assert old in text
    return uvms_pin.load(write_urdf(tmp_path, text.replace(old, new, 1)))


def test_all_errors_share_one_base():
    for name in errors.__all__:
        assert issubclass(getattr(errors, name), errors.UvmsPinError)


def test_missing_file(tmp_path):
    missing = tmp_path / "nowhere.urdf"
    with pytest.raises(errors.ModelFileNotFoundError, match="nowhere.urdf") as caught:
        uvms_pin.load(missing)
    assert isinstance(caught.value, FileNotFoundError)
    assert caught.value.source == str(missing)


def test_malformed_xml(tmp_path):
    path = write_urdf(tmp_path, odin_text()[:-40])
    with pytest.raises(errors.DescriptionError, match="model.urdf.*not a valid URDF"):
        uvms_pin.load(path)


def test_hydrodynamic_block_for_a_link_that_does_not_exist(tmp_path):
    with pytest.raises(errors.UnknownLinkError) as caught:
        load_variant(tmp_path, '<link name="load">\n        <center', '<link name="lod">\n        <center')
    message = str(caught.value)
    assert "model.urdf" in message and "<link name>" in message and "'lod'" in message and "arm_link_1" in message


#: One bad value each: (what the file says, what the variant says instead, error, message).
DAMPING = "<linear_damping>-20 -20 -20 -5 -5 -5</linear_damping>"
BAD_VALUES = {
    "unknown_tag_in_link": (
        "<volume>0.12479</volume>",
        "<volumen>0.12479</volumen>",
        errors.UnknownTagError,
        r"model.urdf: link 'base_link' tag = '<volumen>'",
    ),
    "unknown_tag_in_hydrodynamic_model": (
        "<type>fossen</type>",
        "<type>fossen</type><scaling_addedmass>1.0</scaling_addedmass>",
        errors.UnknownTagError,
        r"link 'base_link' <hydrodynamic_model type=fossen> tag = '<scaling_addedmass>'",
    ),
    "unknown_model_type": (
        "<type>fossen</type>",
        "<type>box</type>",
        errors.ParameterError,
        r"<type> = 'box': must be one of fossen, sphere, cylinder, spheroid",
    ),
    "negative_volume": (
        "<volume>0.12479</volume>",
        "<volume>-0.12479</volume>",
        errors.ParameterError,
        r"model.urdf: link 'base_link' <volume> = -0.12479: must be >= 0 m\^3",
    ),
    "negative_mass": (
        '<mass value="0.45"/>',
        '<mass value="-0.45"/>',
        errors.ParameterError,
        r"model.urdf: link 'arm_link_2' <inertial><mass> = -0.45: must be a finite mass >= 0 kg",
    ),
    "wrong_number_of_values": (
        DAMPING,
        "<linear_damping>-20 -20 -20 -5 -5</linear_damping>",
        errors.ParameterError,
        r"<linear_damping> = '-20 -20 -20 -5 -5': has 5 values, expected 6 or 36",
    ),
    "not_a_number": (
        "<volume>0.12479</volume>",
        "<volume>0.12q</volume>",
        errors.ParameterError,
        r"link 'base_link' <volume> = '0.12q': is not a list of numbers",
    ),
    "positive_damping_is_a_sign_error": (
        DAMPING,
        "<linear_damping>20 -20 -20 -5 -5 -5</linear_damping>",
        errors.ParameterError,
        r"<linear_damping> = '20 -20 -20 -5 -5 -5': has a positive diagonal entry",
    ),
    "shape_without_radius": (
        "<radius>0.02</radius>\n          <length>0.35</length>",
        "<length>0.35</length>",
        errors.ParameterError,
        r"link 'arm_link_1' <hydrodynamic_model> <radius>: is required",
    ),
}


@pytest.mark.parametrize("old,new,error,message", BAD_VALUES.values(), ids=BAD_VALUES.keys())
def test_bad_value(tmp_path, old, new, error, message):
    with pytest.raises(error, match=message):
        load_variant(tmp_path, old, new)


def test_added_mass_not_positive_semi_definite(tmp_path):
    indefinite = HULL_ADDED_MASS.replace("0 0 62.39 0 0 0", "0 0 -62.39 0 0 0")
    with pytest.raises(
        errors.ParameterError,
        match=r"link 'base_link' <added_mass> = .*not positive semi-definite \(smallest eigenvalue -62.39\)",
    ):
        load_variant(tmp_path, HULL_ADDED_MASS, indefinite)


def test_added_mass_not_symmetric(tmp_path):
    asymmetric = HULL_ADDED_MASS.replace("62.39 0 0 0 0 0", "62.39 5 0 0 0 0", 1)
    with pytest.raises(errors.ParameterError, match=r"<added_mass> = .*not symmetric"):
        load_variant(tmp_path, HULL_ADDED_MASS, asymmetric)


def test_quadratic_damping_off_diagonal_is_dropped_as_upstream_drops_it(tmp_path):
    """HydrodynamicModel.cc (lines 479-485) applies only the diagonal of a 36-value quadratic damping."""
    full = np.full((6, 6), -1.0)
    full[np.diag_indices(6)] = [-75.48, -75.48, -75.48, -1, -1, -1]
    text = " ".join(f"{value:g}" for value in full.ravel())
    with pytest.warns(UserWarning, match=r"<quadratic_damping>: only the diagonal acts.*\(1,2\) = -1"):
        robot = load_variant(
            tmp_path,
            "<quadratic_damping>-75.48 -75.48 -75.48 -1 -1 -1</quadratic_damping>",
            f"<quadratic_damping>{text}</quadratic_damping>",
        )
    hull = robot.hydrodynamics.bodies[0]
    np.testing.assert_array_equal(hull.quadratic_damping, [75.48, 75.48, 75.48, 1, 1, 1])
    assert sum("off-diagonal entries dropped" in note for note in robot.notes) == 1


def test_duplicate_link_entry(tmp_path):
    text = odin_text()
    entry = text[text.index('<link name="load">\n        <center') : text.index("</plugin>")]
    with pytest.raises(errors.DescriptionError, match="appears in two <link> entries"):
        uvms_pin.load(write_urdf(tmp_path, text.replace("</plugin>", entry + "</plugin>", 1)))


def test_unknown_end_effector(tmp_path):
    with pytest.raises(errors.UnknownLinkError, match=r"end_effector = 'gripper': is not a link or frame"):
        uvms_pin.load(end_effector="gripper")


@pytest.mark.parametrize(
    "call",
    [
        lambda r, q, z: r.forward_dynamics(q, z[:5], z),
        lambda r, q, z: r.forward_dynamics(q[:8], z, z),
        lambda r, q, z: r.mass_matrix(np.r_[q, 0.0]),
    ],
)
def test_wrong_state_length(odin, call):
    q, zeta = odin.configuration(np.zeros(6)), np.zeros(odin.nv)
    with pytest.raises(errors.StateError, match=r"Robot\.\w+: \w+ = .*has \d+ values, expected \d+"):
        call(odin, q, zeta)


@pytest.mark.parametrize("index,field", [(0, "q"), (8, "q"), (None, "zeta"), (-1, "tau")])
def test_nan_in_state(odin, index, field):
    q, zeta, tau = odin.configuration(np.zeros(6)), np.zeros(odin.nv), np.zeros(odin.nv)
    target = {"q": q, "zeta": zeta, "tau": tau}[field]
    target[3 if index is None else index] = np.nan
    with pytest.raises(
        errors.StateError, match=rf"Robot.forward_dynamics: {field} = .*nan.*: has a NaN or infinite entry"
    ):
        odin.forward_dynamics(q, zeta, tau)


def test_non_unit_quaternion(odin):
    q = odin.configuration(np.zeros(6))
    q[6] = 0.9
    with pytest.raises(errors.StateError, match="quaternion q\\[3:7\\] has norm 0.9"):
        odin.mass_matrix(q)


def test_neutral_buoyancy_override_is_reported(tmp_path):
    with pytest.warns(
        UserWarning,
        match=r"link 'base_link' <volume> 0.12479 m\^3 is overridden by <neutrally_buoyant>: V = m / rho = 0.125 m\^3",
    ):
        robot = load_variant(
            tmp_path, "<neutrally_buoyant>0</neutrally_buoyant>", "<neutrally_buoyant>1</neutrally_buoyant>"
        )
    assert robot.hydrodynamics.bodies[0].volume == pytest.approx(0.125)


def test_currents_are_reported_as_unused(tmp_path):
    density = "<fluid_density>1000.0</fluid_density>"
    with pytest.warns(
        UserWarning,
        match=r"<plugin> <flow_velocity_topic> is not read: "
        r"uvms-pin takes the current from simulate\(..., current=...\)",
    ):
        load_variant(
            tmp_path, density, density + "<flow_velocity_topic>hydrodynamics/current_velocity</flow_velocity_topic>"
        )


def test_replace_block_helper_targets_the_plugin_entry():
    text = replace_block(odin_text(), "load", '<link name="load"><volume>0</volume></link>')
    assert text.count('<link name="load">') == 2
