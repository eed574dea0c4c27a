"""Controllers: the protocol (:class:`Controller`), duck-typed ones (:func:`as_controller`), and the
region reaching controller of the paper (:class:`RegionController`)."""

from .base import Controller, ZeroTorque, initial_state
from .duck import as_controller
from .region import RegionController, RestReport, is_stall

__all__ = ["Controller", "RegionController", "RestReport", "ZeroTorque", "as_controller", "initial_state", "is_stall"]
