"""The one exception hierarchy of uvms-pin.

Every error the toolkit raises on bad input derives from :class:`UvmsPinError`
and names where the bad value came from (``source``: a file path or an object
such as ``"controller"``), which field it was in (``field``) and the value
itself (``value``), so that a message reads like::

    urdf/odin_arm/odin_arm.urdf: link 'arm_link_1' <volume> = -0.001: must be >= 0 m^3

The concrete classes also derive from the matching built-in exception
(``FileNotFoundError``, ``ValueError``, ``LookupError``, ``RuntimeError``), so
code that already catches those keeps working.
"""

from __future__ import annotations

__all__ = [
    "AllocationError",
    "DescriptionError",
    "GainError",
    "ModelFileNotFoundError",
    "ParameterError",
    "RegionError",
    "ResultError",
    "ScenarioError",
    "SimulationError",
    "StateError",
    "StudyError",
    "UnknownLinkError",
    "UnknownModelError",
    "UnknownTagError",
    "UnreachableRegionError",
    "UsageError",
    "UvmsPinError",
]


class UvmsPinError(Exception):
    """Base class of every uvms-pin error.

    Args:
        reason: What is wrong, in words ("must be >= 0 m^3").
        source: Where the value came from: a file path, or an object name.
        field: The field, tag or argument that holds the value.
        value: The offending value itself.
    """

    def __init__(self, reason: str, *, source=None, field=None, value=None):
        self.reason = reason
        self.source = None if source is None else str(source)
        self.field = field
        self.value = value
        where = f"{self.source}: " if self.source else ""
        if field is None:
            what = ""
        elif value is None:
            what = f"{field}: "
        else:
            what = f"{field} = {_short_repr(value)}: "
        super().__init__(f"{where}{what}{reason}")


def _short_repr(value) -> str:
    text = " ".join(repr(value).split())
    return text if len(text) <= 120 else text[:117] + "..."


class ModelFileNotFoundError(UvmsPinError, FileNotFoundError):
    """A model, scenario or result file does not exist."""


class DescriptionError(UvmsPinError, ValueError):
    """A robot description (URDF, hydrodynamic block) is malformed."""


class UnknownLinkError(DescriptionError, LookupError):
    """A description names a link or frame the model does not have."""


class UnknownModelError(DescriptionError, LookupError):
    """An arm or model name that no known source provides."""


class UnknownTagError(DescriptionError):
    """A hydrodynamic block holds a tag that uvms-pin does not understand."""


class ParameterError(DescriptionError):
    """A physical parameter has an impossible value or the wrong shape."""


class StateError(UvmsPinError, ValueError):
    """A state or input vector has the wrong length or non-finite entries."""


class RegionError(UvmsPinError, ValueError):
    """A region objective is ill-defined (bad size, gradient, axis)."""


class UnreachableRegionError(RegionError):
    """A set of region objectives has no point that satisfies all of them."""


class GainError(UvmsPinError, ValueError):
    """A controller gain is not positive, or has the wrong shape."""


class ScenarioError(UvmsPinError, ValueError):
    """A scenario file has an unknown key or a value of the wrong kind."""


class SimulationError(UvmsPinError, RuntimeError):
    """A closed-loop run produced NaN or diverged."""


class AllocationError(UvmsPinError, RuntimeError):
    """A thrust allocation's solver stopped without a solution."""


class StudyError(UvmsPinError, ValueError):
    """A sweep spec has an unknown key or a bad distribution, or a sweep's arguments are malformed."""


class ResultError(UvmsPinError, ValueError):
    """A result file is damaged or is not one :meth:`SimulationResult.save
    <uvms_pin.result.SimulationResult.save>` wrote (not a zip archive, a key
    missing, shapes that disagree, bad JSON), or a result does not fit the
    robot it is drawn with."""


class UsageError(UvmsPinError, ValueError):
    """A command-line argument or an output path that cannot be used (a duration that is not
    > 0, an output directory that is a file): found before any work starts."""
