"""A whole description's hydrodynamics from its geometry: ``estimate`` and ``uvms-pin hydro``.

:func:`estimate` gives every chosen link its parameters from its collision
geometry (:mod:`.geometry`); :func:`write_description` writes a copy of the
description in which those links have a UUV Simulator ``fossen`` block
(docs/hydrodynamics.md), each number preceded by an XML comment saying how it
was obtained. The block is the one UUV Simulator's plugin reads, in its
conventions: matrices in the link frame about the link origin (for a ROS
FLU file, in the link's FRD twin, as the plugin applies them), damping with
Fossen's negative signs.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ..conventions import FLU_TO_FRD
from ..errors import UnknownLinkError
from ..validation import output_file
from . import bem
from .geometry import LinkEstimate, estimate_link
from .uuv_plugin import UUV_DEFAULT_FLUID_DENSITY, fluid_density, uuv_plugins

__all__ = ["estimate", "write_description"]

_PLUGIN = {"name": "uuv_plugin", "filename": "libuuv_underwater_object_ros_plugin.so"}


def _description(model, packages=None, xacro_args=None) -> tuple[ET.Element, str, tuple[str, ...]]:
    from ..loader import model_path, parse_urdf, read_description

    path = model_path(model)
    return parse_urdf(read_description(path, packages, xacro_args), str(path)), str(path), (str(path.parent),)


def _covered(root: ET.Element) -> set[str]:
    return {entry.get("name") for plugin in uuv_plugins(root) for entry in plugin.findall("link")}


def _chosen(root: ET.Element, links, replace: bool, source: str) -> list[ET.Element]:
    """The ``<link>`` elements to estimate: ``links`` (all by default), less those with a block unless ``replace``."""
    elements = {link.get("name"): link for link in root.findall("link")}
    if links is None:
        names = list(elements)
    else:
        names = [links] if isinstance(links, str) else list(links)
        unknown = [name for name in names if name not in elements]
        if unknown:
            raise UnknownLinkError(
                f"are not links of the description (links: {', '.join(sorted(elements))})",
                source=source,
                field="links",
                value=unknown,
            )
    covered = set() if replace else _covered(root)
    return [elements[name] for name in names if name not in covered]


def _density(root: ET.Element, source: str, density) -> float:
    if density is not None:
        return float(density)
    plugins = uuv_plugins(root)
    return fluid_density(plugins[0], source) if plugins else UUV_DEFAULT_FLUID_DENSITY


def _estimates(root, source, package_dirs, links, replace, density, panels, cache, progress):
    from tqdm.auto import tqdm

    chosen = _chosen(root, links, replace, source)
    rho = _density(root, source, density)
    found = {}
    for link in tqdm(chosen, desc="hydrodynamics from geometry", unit="link", disable=not progress):
        estimate_ = estimate_link(link, rho, source, package_dirs, panels=panels, cache=cache)
        if estimate_ is not None:
            found[link.get("name")] = estimate_
    return found, rho


def estimate(
    model,
    links: str | Iterable[str] | None = None,
    *,
    replace: bool = False,
    density: float | None = None,
    panels: int = bem.DEFAULT_PANELS,
    package_dirs: Iterable[str] = (),
    cache: bool = True,
    progress: bool = True,
    packages=None,
    xacro_args=None,
) -> dict[str, LinkEstimate]:
    """Hydrodynamic parameters from the collision geometry of a description's links.

    Args:
        model: a URDF or xacro file (or a bundled model's name).
        links: the links to estimate (a name or names); by default all that have collision geometry.
        replace: also estimate links that already have an entry in the UUV block.
        density: fluid density (kg/m^3); by default the block's ``<fluid_density>``, else 1028.
        panels: the BEM's resolution (:func:`.bem.added_mass`).
        package_dirs: where ``package://`` mesh paths resolve, besides the file's own directory.
        cache: use the BEM's disk cache (:func:`.bem.cache_directory`).
        progress: show a progress bar over the links (tqdm).
        packages, xacro_args: for a xacro file.

    Returns:
        ``{link name: LinkEstimate}``, each in the link frame about the link origin.

    Raises:
        UnknownLinkError: a name in ``links`` that the description does not have.
        ModelFileNotFoundError, DescriptionError, ParameterError: a missing or bad mesh, a bad size.
        ImportError: without the ``bem`` extra.
    """
    root, source, own = _description(model, packages, xacro_args)
    found, _ = _estimates(root, source, own + tuple(package_dirs), links, replace, density, panels, cache, progress)
    return found


def _numbers(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.ravel(values))


def _tag(parent: ET.Element, tag: str, text: str, comment: str) -> ET.Element:
    """``<tag>text</tag>`` under ``parent``, after a comment saying where its numbers come from."""
    parent.append(ET.Comment(f" {tag}: {comment} "))
    element = ET.SubElement(parent, tag)
    element.text = text
    return element


def _block(estimate_: LinkEstimate, convention: str) -> ET.Element:
    """The ``<link>`` entry of one estimate, with a comment before each number."""
    body, sources = estimate_.body, estimate_.sources
    twin = FLU_TO_FRD.inverse() if convention == "flu" else None
    added_mass = body.added_mass if twin is None else body.transported(twin)[0]
    frame = "the link's FRD twin (FLU file), about the link origin" if twin is not None else "link frame, link origin"
    entry = ET.Element("link", name=body.link)
    entry.append(ET.Comment(" estimated by uvms-pin hydro from the link's collision geometry "))
    _tag(entry, "volume", f"{body.volume:.9g}", sources["volume"])
    _tag(entry, "center_of_buoyancy", _numbers(body.center_of_buoyancy), sources["center_of_buoyancy"])
    _tag(entry, "neutrally_buoyant", "0", "the volume above gives the buoyancy")
    model = ET.SubElement(entry, "hydrodynamic_model")
    ET.SubElement(model, "type").text = "fossen"
    _tag(model, "added_mass", _numbers(added_mass), f"{sources['added_mass']}; {frame}, row-major")
    _tag(model, "linear_damping", _numbers(np.zeros(6)), sources["linear_damping"])
    _tag(
        model,
        "quadratic_damping",
        _numbers(-body.quadratic_damping),
        f"{sources['quadratic_damping']}; Fossen's signs (<= 0)",
    )
    return entry


def write_description(
    model,
    out,
    *,
    replace: bool = False,
    links=None,
    density: float | None = None,
    panels: int = bem.DEFAULT_PANELS,
    package_dirs: Iterable[str] = (),
    cache: bool = True,
    progress: bool = True,
) -> tuple[Path, dict[str, LinkEstimate]]:
    """Write a copy of ``model`` whose links without hydrodynamics (all chosen ones with ``replace``) get a block.

    The copy keeps the description as its XML reads (comments and xacro
    macros of the original are not kept: a xacro file is written expanded).
    Mesh paths are copied as they are: a relative one resolves from the
    written file's directory, so write the copy beside the original (or use
    ``package://`` paths).
    A description without a UUV block gets one, with ``<fluid_density>``
    1028 (UUV Simulator's default) or ``density``.

    Returns:
        The written path and the estimates.

    Raises:
        UsageError: ``out`` not writable; and as :func:`estimate`.
    """
    from ..loader import frame_convention_of

    target = output_file(out, field="--out", source="uvms-pin hydro")
    root, source, own = _description(model)
    found, rho = _estimates(root, source, own + tuple(package_dirs), links, replace, density, panels, cache, progress)
    convention = frame_convention_of(root, "auto", source)
    plugins = uuv_plugins(root)
    if plugins:
        plugin = plugins[0]
    else:
        plugin = ET.SubElement(ET.SubElement(root, "gazebo"), "plugin", _PLUGIN)
        ET.SubElement(plugin, "fluid_density").text = f"{rho:g}"
    for entry in plugin.findall("link"):
        if entry.get("name") in found:
            plugin.remove(entry)
    for name in found:
        plugin.append(_block(found[name], convention))
    ET.indent(root, space="  ")
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text('<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n")
    return target, found
