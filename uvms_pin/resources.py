"""Where the bundled models and scenarios live."""

from __future__ import annotations

from pathlib import Path

__all__ = ["bundled"]

_PACKAGE = Path(__file__).resolve().parent


def bundled(kind: str, name: str) -> Path:
    """Path of a bundled file, e.g. ``bundled("urdf", "odin_arm.urdf")``.

    Wheels carry the files in ``uvms_pin/_bundled/<kind>``; a source checkout
    (an editable install) has them at the top of the repository.
    """
    for root in (_PACKAGE / "_bundled", _PACKAGE.parent):
        candidate = root / kind / name
        if candidate.exists():
            return candidate
    return _PACKAGE.parent / kind / name
