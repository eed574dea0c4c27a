"""Xacro input, through the ``xacro`` package (the ``xacro`` extra), without ROS.

A xacro file is a program: expanding it runs the Python of its ``${...}``
expressions, whose sandbox can be escaped. Expand only files you trust as
you would a script (docs/architecture.md, "Trust").

``$(find package)`` is resolved from a map the caller gives, instead of a ROS
installation: xacro's one lookup function is swapped for the map while the
file is expanded, and put back afterwards.
"""

from __future__ import annotations

from collections.abc import Mapping
from contextlib import contextmanager
from pathlib import Path

from .errors import DescriptionError

__all__ = ["expand"]


def _xacro():
    try:
        import xacro
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("xacro input needs the xacro package: pip install 'uvms-pin[xacro]'") from exc
    return xacro


@contextmanager
def _packages_from(packages: Mapping[str, str], source: Path):
    from xacro import substitution_args

    def find(package: str) -> str:
        if package not in packages:
            known = ", ".join(sorted(packages)) or "none given"
            raise DescriptionError(
                f"$(find {package}) names a package with no directory; pass packages={{'{package}': path}} "
                f"(known: {known})",
                source=source,
                field="packages",
                value=package,
            )
        return str(Path(packages[package]).expanduser().resolve())

    original = substitution_args._eval_find
    substitution_args._eval_find = find
    try:
        yield
    finally:
        substitution_args._eval_find = original


def expand(path: Path, packages: Mapping[str, str], arguments: Mapping[str, str]) -> str:
    """The URDF text of a xacro file.

    Args:
        path: the ``.xacro`` file.
        packages: ``{package: directory}`` for ``$(find package)``.
        arguments: ``{name: value}`` for ``$(arg name)``.

    Raises:
        DescriptionError: an argument left unset, an include that is not
            there (the message names the file it looked for), or any other
            xacro failure.
    """
    xacro = _xacro()
    try:
        with _packages_from(packages, path):
            document = xacro.process_file(str(path), mappings={str(k): str(v) for k, v in arguments.items()})
    except DescriptionError:
        raise
    except xacro.XacroException as exc:
        inner = getattr(exc, "exc", None)
        if isinstance(inner, DescriptionError):  # ours, from $(find ...): xacro wraps it and repeats its text
            raise inner from None
        if inner is not None and type(inner).__name__ == "ArgException":
            name = inner.args[0]
            raise DescriptionError(
                f"is used but not set; pass xacro_args={{'{name}': ...}}",
                source=path,
                field=f"xacro argument '{name}'",
                value=None,
            ) from None
        raise DescriptionError(str(exc), source=path, field="xacro", value=None) from None
    except Exception as exc:  # noqa: BLE001 - xacro raises plain errors for malformed files
        raise DescriptionError(f"{type(exc).__name__}: {exc}", source=path, field="xacro", value=None) from None
    return document.toprettyxml(indent="  ")
