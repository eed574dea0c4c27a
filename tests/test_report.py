"""The run report (uvms_pin.report): what it refuses."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import refused

from uvms_pin import errors
from uvms_pin.report import INSIDE_TOLERANCE, describe_current, keep_out_verdict, region_verdict, summary, trend
from uvms_pin.result import RegionRecord
from uvms_pin.scenario import load_scenario

PART_CASES = {
    "summary_of_a_dict": (lambda r: summary({"t": [0.0]}), errors.ResultError, "result = 'dict'"),
}


@pytest.mark.parametrize("call,error,field", PART_CASES.values(), ids=PART_CASES.keys())
def test_bad_part(odin, call, error, field):
    with refused(error, field):
        call(odin)


def test_region_verdicts_in_plain_words():
    from uvms_pin.report import region_verdict
    from uvms_pin.result import RegionRecord

    def record(*distances):
        return RegionRecord("vehicle", "square", False, False, (), np.array(distances))

    nan = float("nan")
    assert region_verdict(record(0.5, 0.0), 3.0, at_rest=True) == "inside at the end"
    assert (
        region_verdict(record(0.5, 0.0, 0.0308), 3.0, at_rest=True)
        == "entered, then left: 3.08 cm outside, moving away at 3.08 cm/s"
    )
    assert (
        region_verdict(record(0.5, 0.001, 0.001), nan, at_rest=True)
        == "not entered: converged 0.1 cm outside its boundary (at rest, no longer approaching)"
    )
    assert region_verdict(record(0.5, 0.2, 0.2), nan, at_rest=False) == "not entered: 0.2 m outside, still moving"
    # a run stopped by Ctrl-C has converged to nothing: it says where the point was when it stopped
    assert (
        region_verdict(record(0.5, 0.2), nan, at_rest=True, stopped=True)
        == "not entered; 0.2 m outside when the run was stopped"
    )
    assert (
        region_verdict(record(0.5, 0.0), 1.0, at_rest=False, stopped=True) == "entered; inside when the run was stopped"
    )


NAN = float("nan")


def _record(distances, repulsive=False):
    return RegionRecord("vehicle", "square", repulsive, False, (), np.asarray(distances, dtype=float))


def test_round_off_outside_reads_as_inside():
    # "entered, then left: ends 1.9e-09 m outside" was round-off: below the stated tolerance it is inside
    assert 1.9e-9 < INSIDE_TOLERANCE
    assert region_verdict(_record([0.5, 0.0, 1.9e-9]), 3.0, at_rest=True) == "inside at the end"
    assert region_verdict(_record([0.5, 0.0, 3e-6]), 3.0, at_rest=False).startswith("entered, then left: ")


def test_keep_out_region_never_entered_says_so():
    # was "never inside for 0.0 s, deepest 0.0000 m"
    assert keep_out_verdict(_record(np.zeros(50), repulsive=True), 600.0) == "never entered: clear throughout"
    entered = keep_out_verdict(_record([0.0, 0.3, 0.1, 0.0], repulsive=True), 4.0)
    assert entered == "inside for 2 s, deepest 0.3 m, clear at the end"


def test_a_point_held_off_by_a_current_is_not_converged():
    # was "converged to within 1.04 m" when a current holds the point off
    verdict = region_verdict(_record([3.0, 1.04, 1.04, 1.04]), NAN, at_rest=True, held="the current")
    assert verdict == "not entered: held 1.04 m outside at rest by the current"
    assert "converged" not in verdict


@pytest.mark.parametrize(
    ("mean", "words"),
    [
        ([-0.2, 0.0, 0.0], "uniform, 0.2 m/s south"),
        ([0.0, -0.3, 0.0], "uniform, 0.3 m/s west"),
        ([0.1, 0.2, -0.05], "uniform, 0.1 m/s north, 0.2 m/s east, 0.05 m/s up"),
    ],
)
def test_current_named_by_its_direction_not_a_negative_speed(mean, words):
    assert describe_current({"type": "uniform"}, np.tile(mean, (5, 1))) == words


def test_slow_fall_is_still_approaching_with_its_rate():
    # the 1 mm squares at 600 s: "converged to within 0.133 m" while the distance still fell (5.57 cm at 3600 s)
    t = np.linspace(0.0, 600.0, 601)
    distance = 0.0557 + 0.5 * np.exp(-t / 400.0)
    verdict = region_verdict(_record(distance), NAN, at_rest=True, t=t)
    assert verdict.startswith("not entered: 0.167 m outside, still approaching at ")
    # the rate it gives is the fall over the last tenth of the run, per second
    assert trend(t, distance) == pytest.approx((distance[540] - distance[-1]) / 60.0, rel=1e-12)


def test_weak_gains_never_read_as_converged():
    """Region gains of 1e-6: V barely moves and the run never comes to rest from motion; the point creeps."""
    scenario = load_scenario("paper_square", {"vehicle.0.gain": 1e-6, "end_effector.0.gain": 1e-6})
    result = scenario.run(duration=60.0, progress=False)
    text = summary(result)
    assert "converged" not in text
    assert text.count("still approaching at") == 2, text


def test_converged_only_at_rest_and_no_longer_falling():
    flat = _record([0.5, 0.02, 0.02, 0.02])
    assert region_verdict(flat, NAN, at_rest=True) == (
        "not entered: converged 2 cm outside its boundary (at rest, no longer approaching)"
    )
    assert region_verdict(flat, NAN, at_rest=False) == "not entered: 2 cm outside, still moving"
    assert region_verdict(_record([0.5, 0.01, 0.02]), NAN, at_rest=True) == (
        "not entered: 2 cm outside, moving away at 1 cm/s"
    )


def test_wall_time_of_the_whole_run_with_integration_and_recording_apart():
    result = load_scenario("paper_circle").run(duration=2.0, progress=False)
    meta = result.metadata
    assert 0 < result.wall_time < meta["run_time"] and 0 < meta["recording_time"] < meta["run_time"]
    assert result.wall_time + meta["recording_time"] <= meta["run_time"]
    line = summary(result).splitlines()[1]
    assert f"in {meta['run_time']:.3g} s of wall time (integration {result.wall_time:.3g} s, recording " in line


def test_a_run_slower_than_real_time_says_how_much_slower():
    # was "(0x real time)"
    result = load_scenario("paper_circle").run(duration=0.2, progress=False)
    result.metadata["run_time"] = 20.0  # as a slow machine would have taken it
    assert "100x slower than real time" in summary(result)
    result.metadata["run_time"] = 0.1
    assert "2x real time" in summary(result)
