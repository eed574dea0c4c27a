"""Shared fixtures: the bundled models, seeded random states, URDF variants."""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
import warnings
import xml.etree.ElementTree as ET
import zipfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

REPO = Path(__file__).resolve().parents[1]


def key_numba_cache_on_kernels():
    """Point numba's cache (``NUMBA_CACHE_DIR``) at a directory named after the kernels' sources.

    numba checks a cached function against its own file only: a kernel that
    inlines another module's function (``dynamics.forward`` inlines
    ``fluid.py``) kept its stale machine code when that module changed, and a
    sign flip in ``fluid.py`` passed the Fossen closed-form tests. Keyed on a
    hash of every ``uvms_pin/kernels/*.py``, any edit there starts an empty
    cache (recompiling every kernel costs about 27 s of CPU, measured on
    ``tests/test_kernels.py``: 2 s warm); unchanged sources reuse it. The
    directory is ``$NUMBA_CACHE_DIR/<hash>`` when the caller set one (the
    Makefile's bounds-checked run), else ``.pytest_cache/numba/<hash>``, where
    other keys are removed. Subprocesses (the CLI, notebook kernels, Dask
    workers) inherit the variable. Must run before ``uvms_pin`` is imported:
    numba binds a kernel to its cache when the module decorates it.
    """
    digest = hashlib.sha256()
    for source in sorted((REPO / "uvms_pin" / "kernels").glob("*.py")):
        digest.update(source.name.encode() + b"\0" + source.read_bytes())
    key = digest.hexdigest()[:16]
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given and Path(given).name == key:
        return
    base = Path(given) if given else REPO / ".pytest_cache" / "numba"
    for stale in () if given else base.glob("*"):
        if stale.name != key:
            shutil.rmtree(stale, ignore_errors=True)
    os.environ["NUMBA_CACHE_DIR"] = str(base / key)
    assert "uvms_pin.kernels" not in sys.modules, "uvms_pin was imported before its numba cache was keyed"


key_numba_cache_on_kernels()

import uvms_pin  # after the cache is keyed: the kernels bind to it at import
from uvms_pin.regions import Box
from uvms_pin.scenario import load_scenario

ODIN_URDF = REPO / "urdf" / "odin_arm" / "odin_arm.urdf"
WORKCLASS_URDF = REPO / "urdf" / "workclass_rov" / "workclass_rov.urdf"
#: The Bravo 7 on the work-class ROV, as scenarios/workclass_bravo.toml mounts it.
BRAVO_MOUNT = pin.SE3(pin.rpy.rpyToMatrix(0.0, -np.pi / 2, 0.0), np.array([1.3, 0.0, -0.6]))


@pytest.fixture(scope="session")
def odin():
    return uvms_pin.load()


@pytest.fixture
def small_disk(tmp_path):
    """A 1 MB tmpfs mounted at ``tmp_path/disk`` (root only), unmounted after the test: a disk to fill,
    or to remount read-only (root writes into read-only folders, not into a read-only file system)."""
    disk = tmp_path / "disk"
    disk.mkdir()
    mount = ["mount", "-t", "tmpfs", "-o", "size=1M", "tmpfs", str(disk)]
    if shutil.which("mount") is None or subprocess.run(mount, capture_output=True, check=False).returncode:
        pytest.skip("mounting a tmpfs is not permitted here (it needs root): no disk to fill")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=True)


def fill(disk: Path):
    """Write into ``disk`` until it is full (``disk/filler``: remove it to make room again)."""
    with open(disk / "filler", "wb", buffering=0) as filler:
        try:
            while True:
                filler.write(b"\0" * 4096)
        except OSError:
            pass


def _rx_pi() -> pin.SE3:
    return pin.SE3(np.diag([1.0, -1.0, -1.0]), np.zeros(3))


def _origin(element) -> pin.SE3:
    origin = element.find("origin")
    xyz = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
    rpy = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
    return pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)


def _set_origin(element, pose: pin.SE3):
    origin = element.find("origin")
    if origin is None:
        origin = ET.SubElement(element, "origin")
    origin.set("xyz", " ".join(f"{v:.17g}" for v in pose.translation))
    origin.set("rpy", " ".join(f"{v:.17g}" for v in pin.rpy.matrixToRpy(pose.rotation)))


def flu_description(frd_text: str) -> str:
    """A native (FRD) URDF rewritten as a ROS description with forward-left-up link frames.

    Each link frame turns by pi about x: joint origins become ``Rx T Rx``,
    joint axes and centres of buoyancy ``Rx a``, and inertial, visual and
    collision origins ``Rx T``. The hydrodynamic matrices stay as they are,
    because UUV Simulator applies them in each link's FRD twin, which is the
    native frame. The ``<uvms_pin>`` marker goes, so the result reads as FLU.
    """
    root = ET.fromstring(frd_text)
    flip = _rx_pi()
    for marker in root.findall("uvms_pin"):
        root.remove(marker)
    for joint in root.findall("joint"):
        _set_origin(joint, flip * _origin(joint) * flip)
        axis = joint.find("axis")
        if axis is not None:
            axis.set("xyz", " ".join(f"{v:.17g}" for v in flip.rotation @ [float(v) for v in axis.get("xyz").split()]))
    for link in root.findall("link"):
        for part in [*link.findall("inertial"), *link.findall("visual"), *link.findall("collision")]:
            _set_origin(part, flip * _origin(part))
    for entry in root.iter("center_of_buoyancy"):
        entry.text = " ".join(f"{v:.17g}" for v in flip.rotation @ [float(v) for v in entry.text.split()])
    return ET.tostring(root, encoding="unicode")


def load_model(name: str):
    """A bundled model by test name: the four every property test runs on."""
    if name == "odin":
        return uvms_pin.load()
    if name == "odin_flu":
        return uvms_pin.load_string(flu_description(ODIN_URDF.read_text()), source="odin_arm as FLU")
    if name == "workclass":
        return uvms_pin.load("workclass_rov")
    if name == "workclass_bravo":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # the collision defaults, listed in robot.notes
            return uvms_pin.assemble(
                "workclass_rov", "bravo7_no_ee", mount=BRAVO_MOUNT, prefix="bravo_", end_effector="contact_point"
            )
    raise KeyError(name)


#: Every bundled model, the FLU reading of a native one, and an example-robot-data arm assembled on a vehicle.
MODELS = ("odin", "odin_flu", "workclass", "workclass_bravo")
_LOADED: dict = {}


@pytest.fixture(scope="session", params=MODELS)
def model(request):
    if request.param not in _LOADED:
        _LOADED[request.param] = load_model(request.param)
    return _LOADED[request.param]


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@contextmanager
def refused(error, field: str):
    """The block raises ``error`` (a class of uvms_pin.errors) whose message holds ``field``: the field and
    value a refusal must name."""
    with pytest.raises(error) as caught:
        yield
    assert field in str(caught.value)


def random_state(robot, rng, speed=1.0):
    """A random (q, zeta) with attitude away from the Euler singularity (|theta| < 1)."""
    eta = np.r_[rng.uniform(-3, 3, 3), rng.uniform(-1.0, 1.0, 3)]
    q = robot.configuration(eta, rng.uniform(-1.5, 1.5, robot.n_joints))
    return q, speed * rng.normal(size=robot.nv)


def odin_text() -> str:
    return ODIN_URDF.read_text()


#: The paper's square scenario, the base of the scenario variants.
SQUARE_SCENARIO = REPO / "scenarios" / "paper_square.toml"


def scenario_variant(tmp_path, old: str, new: str) -> Path:
    """``bad.toml`` in ``tmp_path``: the square scenario with ``old``, which it must hold, replaced by ``new`` once."""
    text = SQUARE_SCENARIO.read_text()
    assert old in text, old
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    return path


def write_urdf(tmp_path, text, name="model.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def replace_block(text: str, link: str, new_block: str) -> str:
    """Replace the hydrodynamic <link name=...> entry of ``link`` in a URDF text."""
    pattern = re.compile(rf'<link name="{link}">\s*<(volume|center_of_buoyancy).*?</link>', re.DOTALL)
    assert pattern.search(text), link
    return pattern.sub(new_block, text, count=1)


def strip_hydrodynamics(text: str) -> str:
    """The description without its UUV hydrodynamic block (its thruster plugins stay)."""
    return re.sub(r"<gazebo>\s*<plugin name=\"uuv_plugin\".*?</gazebo>", "", text, count=1, flags=re.DOTALL)


# -- descriptions fetched from their repositories (tests/data/*/README.md) ------------------
DATA = REPO / "tests" / "data"
#: ``$(find package)`` for every ROS package kept under tests/data.
PACKAGES = {
    **{
        name: DATA / "uuv_simulator" / name
        for name in ("uuv_descriptions", "uuv_sensor_ros_plugins", "uuv_gazebo_ros_plugins", "oberon7_description")
    },
    "eca_a9_description": DATA / "eca_a9" / "eca_a9_description",
    "lauv_description": DATA / "lauv_gazebo" / "lauv_description",
}
ECA_A9_XACRO = DATA / "eca_a9" / "eca_a9_description" / "robots" / "eca_a9_default.urdf.xacro"
LAUV_XACRO = DATA / "lauv_gazebo" / "lauv_description" / "robots" / "default.xacro"


def load_fetched(path: Path):
    """A fetched description loaded as it is, its warnings (each tested where it is made) silenced."""
    pytest.importorskip("xacro")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return uvms_pin.load(path, packages=PACKAGES)


@pytest.fixture(scope="session")
def eca_a9():
    """UUV Simulator's ECA A9, as fetched (tests/data/eca_a9), loaded once."""
    return load_fetched(ECA_A9_XACRO)


@pytest.fixture(scope="session")
def lauv():
    """UUV Simulator's LAUV, as fetched (tests/data/lauv_gazebo), loaded once."""
    return load_fetched(LAUV_XACRO)


def newton_euler_inverse_dynamics(robot, q, zeta, zeta_dot) -> np.ndarray:
    """``tau`` of eq. (6) in still water by Newton-Euler: Pinocchio's RNEA with the fluid as external forces.

    An independent route to the model's: each hydrodynamic body's twist ``u``
    and spatial acceleration ``a`` in its frame ``h`` come from Pinocchio's
    frame kinematics, the fluid's wrench on it is Kirchhoff's
    ``-(M_A a + u x* (M_A u))`` (Fossen 2011, eq. 6.43, body form) with the
    damping ``-(D_L u + d_Q o |u| o u)`` (eq. 6.70), and the buoyancy
    ``-rho V g`` acts at the URDF's centre of buoyancy; RNEA carries them
    down the tree, with the dry weight.
    """
    model, data, hydro = robot.model, robot.model.createData(), robot.hydrodynamics
    pin.forwardKinematics(model, data, q, zeta, zeta_dot)
    pin.updateFramePlacements(model, data)
    external = pin.StdVec_Force()
    for _ in range(model.njoints):
        external.append(pin.Force.Zero())
    for body in hydro.bodies:
        index = model.getFrameId(body.link, pin.BODY)
        frame = model.frames[index]
        u = body.placement.actInv(pin.getFrameVelocity(model, data, index, pin.LOCAL)).vector
        a = body.placement.actInv(pin.getFrameAcceleration(model, data, index, pin.LOCAL)).vector
        M_A = body.added_mass
        kirchhoff = M_A @ a + pin.Motion(u).cross(pin.Force(M_A @ u)).vector
        drag = body.linear_damping @ u + body.quadratic_damping * np.abs(u) * u
        lift = data.oMf[index].rotation.T @ (-hydro.fluid_density * body.volume * model.gravity.linear)
        buoyancy = pin.Force(lift, np.cross(body.center_of_buoyancy, lift))  # in the link frame
        on_body = (frame.placement * body.placement).act(pin.Force(-(kirchhoff + drag)))
        external[frame.parentJoint] += on_body + frame.placement.act(buoyancy)
    return pin.rnea(model, data, q, zeta, zeta_dot, external)


# -- ODIN's description, edited ----------------------------------------------------------------------


ODIN = odin_text()


def odin_variant(old: str, new: str, count: int = 1, *, text: str = ODIN) -> str:
    """``text`` (ODIN's description by default) with ``old``, which it must hold, replaced by ``new``."""
    assert old in text, old
    return text.replace(old, new, count)


# -- a saved result, and its archive's members -------------------------------------------------------
@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    result = load_scenario("paper_circle").run(duration=1.0, progress=False)
    return result, result.save(tmp_path_factory.mktemp("result") / "result.npz")


def _members(path) -> dict:
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def _rewritten(path, target, change):
    """A copy of the archive at ``path`` with its members passed through ``change(members)``."""
    members = change(_members(path))
    with zipfile.ZipFile(target, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return target


def _npy(data: bytes):
    return io.BytesIO(data)


def _array_bytes(array) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()


def _info_of(members) -> dict:
    return json.loads(str(np.load(_npy(members["info.npy"]))))


def box_b(gain: float = 1.0) -> Box:
    """A 0.2 m square box named "b", in the x-z plane around (5.5, 5.3) m: far from ODIN's start."""
    return Box([5.5, 5.3], [0.1, 0.1], ("x", "z"), gain, "b")
