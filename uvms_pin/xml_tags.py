"""Typed values from the child tags of an XML element, with errors that say where.

The readers of UUV Simulator's blocks (the hydrodynamic block,
:mod:`uvms_pin.hydrodynamics.uuv_plugin`; the thruster and fin plugins,
:mod:`uvms_pin.actuation.uuv_thruster_plugin`, :mod:`uvms_pin.actuation.uuv_fin_plugin`) read numbers, lists and flags
from child tags. Every failure is a :class:`~uvms_pin.errors.ParameterError`
naming the file (``source``), the place in it (``where``), the tag and the
text found; a tag that is not part of a block's schema is an
:class:`~uvms_pin.errors.UnknownTagError`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from .errors import DescriptionError, ParameterError, UnknownTagError
from .urdf_checks import PLAIN_NUMBER

__all__ = ["TagReader", "check_tags"]


def check_tags(element: ET.Element, allowed, source: str, where: str, repeatable=()):
    """Refuse any child of ``element`` whose tag is not in ``allowed``, and a second child
    with the same tag unless the tag is ``repeatable`` (only one of two values would be read).

    Raises:
        UnknownTagError: naming the file, the place and the tag.
        DescriptionError: a tag given twice, naming it.
    """
    seen = set()
    for child in element:
        if child.tag not in allowed:
            raise UnknownTagError(
                f"is not a tag uvms-pin reads here (allowed: {', '.join(sorted(allowed))})",
                source=source,
                field=f"{where} tag",
                value=f"<{child.tag}>",
            )
        if child.tag in seen and child.tag not in repeatable:
            raise DescriptionError(
                "is given twice: a tag here holds one value",
                source=source,
                field=f"{where} tag",
                value=f"<{child.tag}>",
            )
        seen.add(child.tag)


class TagReader:
    """Reads typed values from child tags of the elements of one place in a file.

    Args:
        source: the file, for messages.
        where: the place in it (``"link 'base_link'"``), for messages.
    """

    def __init__(self, source: str, where: str):
        self.source = source
        self.where = where

    def error(self, tag: str, value, reason: str) -> ParameterError:
        """The error for a bad value of ``tag``."""
        return ParameterError(reason, source=self.source, field=f"{self.where} <{tag}>", value=value)

    def text(self, element: ET.Element, tag: str) -> str | None:
        """The stripped text of the child ``tag``, or None if there is none."""
        child = element.find(tag)
        return None if child is None else (child.text or "").strip()

    def values(self, element: ET.Element, tag: str, sizes: tuple[int, ...] | None = None) -> np.ndarray | None:
        """The whitespace-separated numbers of ``tag`` (None if absent), of one of ``sizes`` if given."""
        text = self.text(element, tag)
        if text is None:
            return None
        tokens = text.split()
        try:
            array = np.array([float(token) for token in tokens])
        except ValueError:
            raise self.error(tag, text, "is not a list of numbers") from None
        odd = next(
            (token for token, value in zip(tokens, array) if np.isfinite(value) and not PLAIN_NUMBER.fullmatch(token)),
            None,
        )
        if odd is not None:  # Python reads "0_45" as 45 and takes non-ASCII digits; a C++ reader would not
            raise self.error(
                tag, text, f"is not a list of numbers as C++ writes them ({odd!r}: ASCII digits, '.', an exponent)"
            )
        if sizes is not None and array.size not in sizes:
            raise self.error(tag, text, f"has {array.size} values, expected {' or '.join(map(str, sizes))}")
        if not np.all(np.isfinite(array)):
            raise self.error(tag, text, "has a NaN or infinite value")
        return array

    def scalar(self, element: ET.Element, tag: str, default: float | None = None) -> float:
        """One number; ``default`` if the tag is absent (required when ``default`` is None)."""
        array = self.values(element, tag, (1,))
        if array is None:
            if default is None:
                raise self.error(tag, None, "is required")
            return default
        return float(array[0])

    def integer(self, element: ET.Element, tag: str) -> int:
        """A required integer."""
        text = self.text(element, tag)
        if text is None:
            raise self.error(tag, None, "is required")
        try:
            return int(text)
        except ValueError:
            raise self.error(tag, text, "must be an integer") from None

    def name(self, element: ET.Element, tag: str) -> str:
        """A required, non-empty name."""
        text = self.text(element, tag)
        if not text:
            raise self.error(tag, text, "is required")
        return text

    def boolean(self, element: ET.Element, tag: str) -> bool:
        """0, 1, true or false; False if absent."""
        text = self.text(element, tag)
        if text is None:
            return False
        if text.lower() not in {"0", "1", "true", "false"}:
            raise self.error(tag, text, "must be 0, 1, true or false")
        return text.lower() in {"1", "true"}
