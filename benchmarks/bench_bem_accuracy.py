"""The BEM's estimated error against the true one: the table of docs/hydrodynamics.md ("How far to trust them").

For each body, the default estimate (``bem.added_mass`` at ``DEFAULT_PANELS``)
against a reference: the closed forms for a sphere and prolate spheroids
(Lamb 1932, art. 373), else the same study at ``--reference`` panels, whose
own estimate is printed beside. Per group of diagonal terms (translational,
rotational): the largest error as a fraction of the reference's term, and the
estimate (``AddedMass.term_errors``). The bodies: a sphere and 2:1 and 5:1
spheroids (5120 triangles), the convex hull of 300 seeded random points on a
sphere, and the collision meshes of the Bravo 7's links.

Usage: python benchmarks/bench_bem_accuracy.py [--reference 2400]
"""

from __future__ import annotations

import argparse
import warnings
import xml.etree.ElementTree as ET

import numpy as np


def lamb(aspect_ratio: float, b: float = 0.2) -> np.ndarray:
    """The (6,) diagonal per unit density of a prolate spheroid of semi-axes ``aspect_ratio b``, b, b."""
    a = aspect_ratio * b
    volume = 4.0 / 3.0 * np.pi * a * b**2
    if aspect_ratio == 1.0:
        return np.array([0.5, 0.5, 0.5, 0.0, 0.0, 0.0]) * volume
    e = np.sqrt(1.0 - 1.0 / aspect_ratio**2)
    alpha = 2.0 * (1.0 - e**2) / e**3 * (0.5 * np.log((1 + e) / (1 - e)) - e)
    beta = 1.0 / e**2 - (1.0 - e**2) / (2.0 * e**3) * np.log((1 + e) / (1 - e))
    k = e**4 * (beta - alpha) / ((2.0 - e**2) * (2.0 * e**2 - (2.0 - e**2) * (beta - alpha)))
    inertia = k * volume * (a**2 + b**2) / 5.0
    k1, k2 = alpha / (2.0 - alpha), beta / (2.0 - beta)
    return np.array([k1 * volume, k2 * volume, k2 * volume, 0.0, inertia, inertia])


def bodies() -> dict:
    """``{name: (mesh, closed form or None)}``."""
    import trimesh

    from uvms_pin.assembly import arm_description
    from uvms_pin.hydrodynamics import geometry

    found = {}
    for ratio in (1.0, 2.0, 5.0):
        mesh = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
        mesh.apply_scale([0.2 * ratio, 0.2, 0.2])
        found[f"spheroid {ratio:g}:1"] = mesh, lamb(ratio)
    points = np.random.default_rng(0).normal(size=(300, 3))
    found["random hull of a sphere"] = (
        trimesh.convex.convex_hull(0.1 * points / np.linalg.norm(points, axis=1)[:, None]),
        None,
    )
    text, source, package_dirs = arm_description("bravo7_no_ee")
    for link in ET.fromstring(text.encode()).findall("link"):
        surfaces = geometry.collision_surfaces(link, source, package_dirs)
        if surfaces:
            found[f"Bravo {link.get('name')}"] = surfaces[0].mesh, None
    return found


def groups(errors: np.ndarray, kept: np.ndarray) -> tuple[float, float]:
    """The largest translational and rotational value among the kept terms (NaN for none)."""
    rotations = errors[3:][kept[3:]]
    return float(errors[:3].max()), float(rotations.max()) if rotations.size else float("nan")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=int, default=2400, help="panels of the reference study")
    args = parser.parse_args(argv)
    from uvms_pin.hydrodynamics import bem

    warnings.simplefilter("ignore", UserWarning)  # the hulls' repairs and coarse estimates, reported below
    print(f"{'body':28} {'meshes':>16}  T error / estimate  R error / estimate  reference's T / R")
    for name, (mesh, closed) in bodies().items():
        result = bem.added_mass(mesh, 1.0)
        if closed is None:
            reference = bem.added_mass(mesh, 1.0, panels=args.reference)
            expected, own = np.diag(reference.matrix), reference.term_errors()
            kept = result.significant() & reference.significant()
        else:
            expected, own = closed, {"translational": 0.0, "rotational": 0.0}
            kept = np.r_[np.ones(3, bool), closed[3:] > 0]
        true = groups(np.abs(np.diag(result.matrix) - expected) / np.where(kept, np.abs(expected), 1.0), kept)
        estimate = result.term_errors()
        levels = "/".join(map(str, result.levels))
        print(
            f"{name:28} {levels:>16}  {true[0]:6.1%} / {estimate['translational']:6.1%}  "
            f"{true[1]:6.1%} / {estimate['rotational']:6.1%}  {own['translational']:6.1%} / {own['rotational']:6.1%}"
        )


if __name__ == "__main__":
    main()
