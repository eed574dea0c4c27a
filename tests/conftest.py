"""Shared fixtures: the bundled ODIN, seeded random states, URDF variants."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import uvms_pin

REPO = Path(__file__).resolve().parents[1]
ODIN_URDF = REPO / "urdf" / "odin_arm.urdf"


@pytest.fixture(scope="session")
def odin():
    return uvms_pin.load()


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def random_state(robot, rng, speed=1.0):
    """A random (q, zeta) with attitude away from the Euler singularity (|theta| < 1)."""
    eta = np.r_[rng.uniform(-3, 3, 3), rng.uniform(-1.0, 1.0, 3)]
    q = robot.configuration(eta, rng.uniform(-1.5, 1.5, robot.n_joints))
    return q, speed * rng.normal(size=robot.nv)


def odin_text() -> str:
    return ODIN_URDF.read_text()


def write_urdf(tmp_path, text, name="model.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def replace_block(text: str, link: str, new_block: str) -> str:
    """Replace the hydrodynamic <link name=...> entry of ``link`` in a URDF text."""
    pattern = re.compile(rf'<link name="{link}">\s*<(volume|center_of_buoyancy).*?</link>', re.S)
    assert pattern.search(text), link
    return pattern.sub(new_block, text, count=1)


def strip_hydrodynamics(text: str) -> str:
    return re.sub(r"<gazebo>.*?</gazebo>", "", text, flags=re.S)
