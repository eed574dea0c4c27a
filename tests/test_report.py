"""The run report (uvms_pin.report): what it refuses."""

from __future__ import annotations

import numpy as np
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


def test_region_verdicts_in_plain_words():
    from uvms_pin.report import region_verdict
    from uvms_pin.result import RegionRecord

    def record(*distances):
        return RegionRecord("vehicle", "square", False, False, (), np.array(distances))

    nan = float("nan")
    assert region_verdict(record(0.5, 0.0), 3.0, at_rest=True) == "inside at the end"
    assert region_verdict(record(0.5, 0.0, 0.0308), 3.0, at_rest=True) == "entered, then left: ends 3.08 cm outside"
    assert (
        region_verdict(record(0.5, 0.001), nan, at_rest=True)
        == "not entered: converged to within 0.1 cm of its boundary"
    )
    assert region_verdict(record(0.5, 0.2), nan, at_rest=False) == "not entered: ends 0.2 m outside, still moving"
    # a run stopped by Ctrl-C has converged to nothing: it says where the point was when it stopped
    assert (
        region_verdict(record(0.5, 0.2), nan, at_rest=True, stopped=True)
        == "not entered; 0.2 m outside when the run was stopped"
    )
    assert (
        region_verdict(record(0.5, 0.0), 1.0, at_rest=False, stopped=True) == "entered; inside when the run was stopped"
    )
