"""The error classes (uvms_pin.errors) share one base."""

from __future__ import annotations

from uvms_pin import errors


def test_all_errors_share_one_base():
    for name in errors.__all__:
        assert issubclass(getattr(errors, name), errors.UvmsPinError)
