"""The run report (uvms_pin.report): what it refuses."""

from __future__ import annotations

import pytest

from uvms_pin import errors
from uvms_pin.report import summary

PART_CASES = {
    "summary_of_a_dict": (lambda r: summary({"t": [0.0]}), errors.ResultError, "result = 'dict'"),
}


@pytest.mark.parametrize("call,error,field", PART_CASES.values(), ids=PART_CASES.keys())
def test_bad_part(odin, call, error, field):
    with pytest.raises(error) as caught:
        call(odin)
    assert field in str(caught.value)
