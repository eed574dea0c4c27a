"""Where the bundled models and scenarios live.

``urdf/`` holds one folder per model (Menagerie's layout): ``urdf/<name>/<name>.urdf``
beside its README (parameters and sources) and, for third-party data, its
licence. ``scenarios/`` holds TOML files.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["bundled", "bundled_model", "bundled_models", "bundled_scenarios"]

_PACKAGE = Path(__file__).resolve().parent


def _roots() -> tuple[Path, ...]:
    # wheels carry the files in uvms_pin/_bundled; a source checkout (an editable
    # install) has them at the top of the repository
    return (_PACKAGE / "_bundled", _PACKAGE.parent)


def bundled(kind: str, name: str) -> Path:
    """Path of a bundled file, e.g. ``bundled("scenarios", "paper_square.toml")``
    (the path where it would be, if there is none)."""
    for root in _roots():
        candidate = root / kind / name
        if candidate.exists():
            return candidate
    return _PACKAGE.parent / kind / name


def bundled_model(name: str) -> Path:
    """The URDF of a bundled model, by name: ``"odin_arm"`` or ``"odin_arm.urdf"``."""
    stem = Path(name).stem if Path(name).suffix == ".urdf" else Path(name).name
    return bundled("urdf", f"{stem}/{stem}.urdf")


def _names(kind: str, pattern: str) -> list[str]:
    return sorted(
        {
            path.stem if kind == "scenarios" else path.parent.name
            for root in _roots()
            for path in (root / kind).glob(pattern)
        }
    )


def bundled_models() -> list[str]:
    """Names of the bundled models."""
    return _names("urdf", "*/*.urdf")


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios."""
    return _names("scenarios", "*.toml")
