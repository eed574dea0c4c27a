"""Load a UVMS from a URDF: the vehicle, any serial arm, and its hydrodynamics."""

from __future__ import annotations

import io
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import yourdfpy

from .conventions import gravity_in_earth
from .errors import DescriptionError, ModelFileNotFoundError, ParameterError, UnknownLinkError
from .hydrodynamics.model import HydrodynamicModel
from .hydrodynamics.uuv_plugin import read_uuv_plugin
from .resources import bundled

__all__ = ["load", "load_string", "DEFAULT_MODEL"]

#: The bundled model that ``load()`` returns.
DEFAULT_MODEL = "odin_arm.urdf"


def load(path=None, end_effector: str | None = None):
    """Load a UVMS from a URDF file.

    The free-flyer root joint (the vehicle's 6 DoF) is added here, not in the
    file. Hydrodynamics come from the file's UUV Simulator block
    (:mod:`uvms_pin.hydrodynamics.uuv_plugin`).

    Args:
        path: URDF file; the bundled ODIN with its arm when omitted.
        end_effector: name of the end-effector link or frame. By default a
            frame called ``end_effector``, else the tip link of a serial
            chain, else the vehicle's base link (a vehicle alone).

    Returns:
        A :class:`uvms_pin.robot.Robot`.

    Raises:
        ModelFileNotFoundError: the file does not exist.
        DescriptionError: the URDF or its hydrodynamic block is malformed.
    """
    path = bundled("urdf", DEFAULT_MODEL) if path is None else Path(path)
    if not path.is_file():
        raise ModelFileNotFoundError("no such file", source=path, field="path", value=str(path))
    return load_string(path.read_text(), source=str(path), end_effector=end_effector)


def load_string(urdf: str, source: str = "<string>", end_effector: str | None = None):
    """Load a UVMS from URDF text (see :func:`load`); ``source`` names it in errors."""
    from .robot import Robot

    try:
        robot_element = ET.fromstring(urdf.encode())
        description = yourdfpy.URDF.load(io.BytesIO(urdf.encode()), build_scene_graph=False, load_meshes=False)
    except Exception as exc:  # noqa: BLE001 - any parser failure is a malformed file
        raise DescriptionError(f"is not a valid URDF ({exc})", source=source, field="<robot>", value=None) from None
    link_masses = _link_masses(description, source)
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    model.gravity = gravity_in_earth()
    block = read_uuv_plugin(robot_element, source, link_masses)
    if block is None:
        warnings.warn(f"{source}: no UUV hydrodynamic block: the model has no added mass, damping or buoyancy", stacklevel=2)
        bodies, density = (), 1000.0
    else:
        bodies, density = block.bodies, block.fluid_density
    frame = _end_effector_frame(model, description, end_effector, source)
    return Robot(
        model, HydrodynamicModel(model, bodies, density), frame, name=description.robot.name, source=source, urdf=urdf
    )


def _link_masses(description: yourdfpy.URDF, source: str) -> dict[str, float]:
    masses = {}
    for link in description.robot.links:
        mass = 0.0 if link.inertial is None else float(link.inertial.mass)
        if not np.isfinite(mass) or mass < 0:
            raise ParameterError("must be a finite mass >= 0 kg", source=source, field=f"link '{link.name}' <inertial><mass>", value=mass)
        masses[link.name] = mass
    return masses


def _end_effector_frame(model: pin.Model, description: yourdfpy.URDF, name: str | None, source: str) -> int:
    if name is None:
        name = _default_end_effector(description, source)
    if not model.existFrame(name):
        names = sorted({frame.name for frame in model.frames if frame.type == pin.BODY})
        raise UnknownLinkError(f"is not a link or frame of this model (links: {', '.join(names)})", source=source, field="end_effector", value=name)
    return model.getFrameId(name)


def _default_end_effector(description: yourdfpy.URDF, source: str) -> str:
    links = {link.name for link in description.robot.links}
    if "end_effector" in links:
        return "end_effector"
    if len(links) == 1:
        return next(iter(links))  # a vehicle alone
    tips = sorted(links - {joint.parent for joint in description.robot.joints})
    if len(tips) != 1:
        raise DescriptionError(
            "the tree has several tips; pass end_effector= one of them", source=source, field="end_effector", value=tips
        )
    return tips[0]
