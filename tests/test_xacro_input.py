"""Xacro input (uvms_pin.xacro_input): what it says of a model it cannot expand."""

from __future__ import annotations

import pytest

import uvms_pin
from uvms_pin import errors


def test_a_xacro_package_without_a_directory_is_said_once(tmp_path):
    pytest.importorskip("xacro")
    path = tmp_path / "find.xacro"
    path.write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="x"><link name="$(find nopkg)/a"/></robot>'
    )
    with pytest.raises(errors.DescriptionError) as caught:
        uvms_pin.load(path)
    message = str(caught.value)
    assert (
        message.startswith(f"{path}: packages = 'nopkg': $(find nopkg) names a package")
        and message.count("names a package") == 1
        and "<class" not in message
    )
