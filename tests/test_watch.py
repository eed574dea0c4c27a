"""What a run does around its integration (uvms_pin.simulation.watch): progress, a stiff run's hint, Ctrl-C,
the memory a run asks for."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import warnings

import numpy as np
import pytest
from conftest import REPO

import uvms_pin
from uvms_pin import errors, simulation
from uvms_pin.report import summary
from uvms_pin.scenario import load_scenario
from uvms_pin.simulation import SimulationInterrupted, sample_bytes

#: The paper's square run with an arm damping K_vM = 1e3: stiff for an explicit method
#: (119,000 right-hand sides per simulated second with DOP853, 540 with Radau).
STIFF = {"controller.damping": [35.0, 1000.0]}


def test_progress_goes_out_as_lines_without_a_terminal(odin, capsys, monkeypatch):
    monkeypatch.setattr(simulation.watch, "PROGRESS_INTERVAL", 0.0)  # a line at every look at the clock
    # stderr is not a terminal under pytest; the Python path looks at the clock at each right-hand side (the
    # native engine every CHECK_EVERY steps, which this short free run does not reach)
    uvms_pin.simulate(odin, None, None, None, 2.0, engine="python")
    lines = capsys.readouterr().err.splitlines()
    assert lines and all(line.startswith("simulate: ") and " of 2 s simulated (" in line for line in lines)
    assert "%) in " in lines[-1]


def test_no_progress_when_asked(odin, capsys, monkeypatch):
    monkeypatch.setattr(simulation.watch, "PROGRESS_INTERVAL", 0.0)
    uvms_pin.simulate(odin, None, None, None, 2.0, progress=False)
    assert capsys.readouterr().err == ""


def test_a_stiff_run_is_told_once_to_use_an_implicit_method(monkeypatch):
    monkeypatch.setattr(simulation.watch, "_STIFF_MIN_CALLS", 2000)  # a short run: the rate is reached within 0.1 s
    scenario = load_scenario("paper_square", STIFF)
    with pytest.warns(
        UserWarning,
        match=r"simulate: \d+ right-hand-side evaluations per simulated second with DOP853: the run looks stiff",
    ) as caught:
        result = scenario.run(duration=0.1, progress=False)
    assert len(caught) == 1 and caught[0].filename == __file__  # once, and at the user's own line
    assert result.metadata["stiff"] > simulation.STIFF_RHS_RATE
    assert "stiff: " in summary(result) and "method = 'Radau'" in summary(result)
    # the advice holds: Radau takes a fraction of the right-hand sides, and is not told anything
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        implicit = load_scenario("paper_square", {**STIFF, "simulation.method": "Radau"}).run(
            duration=0.1, progress=False
        )
    assert implicit.n_rhs < result.n_rhs / 5 and "stiff" not in implicit.metadata


def test_the_bundled_scenarios_are_not_stiff():
    # well below the threshold, measured: 121 right-hand sides per simulated second for the square run
    result = load_scenario("paper_square").run(duration=30.0, progress=False)
    assert result.n_rhs / 30.0 < simulation.STIFF_RHS_RATE / 10 and "stiff" not in result.metadata


def _interrupt_at_the_stiffness_hint(message, *args, **kwargs):
    """A ``warnings.showwarning`` that answers the stiffness hint with Ctrl-C (SIGINT to this process)."""
    if "looks stiff" in str(message):
        os.kill(os.getpid(), signal.SIGINT)


def test_ctrl_c_stops_a_run_and_keeps_what_it_simulated(tmp_path):
    """Ctrl-C comes when the run warns that it looks stiff: under way for certain, and far from its end."""
    scenario = load_scenario("paper_square", STIFF)
    with warnings.catch_warnings():
        warnings.simplefilter("always", UserWarning)
        warnings.showwarning = _interrupt_at_the_stiffness_hint  # restored by catch_warnings
        with pytest.raises(SimulationInterrupted) as caught:
            scenario.run(duration=600.0, progress=False)
    result = caught.value.result
    assert result.info.engine == "native"  # the native run's check of Python's signal handlers
    assert isinstance(caught.value, KeyboardInterrupt)  # a script stops as it always did
    stopped = result.metadata["interrupted_at"]
    assert result.partial and 0 < stopped < 600.0 and result.t[-1] == stopped
    assert np.all(np.diff(result.t) > 0) and np.all(np.isfinite(result.q)) and result.q.shape == (result.t.size, 9)
    assert result.metadata["scenario"] == "paper_square"  # the scenario still describes it
    assert "PARTIAL: interrupted (Ctrl-C) at t = " in summary(result)
    loaded = uvms_pin.SimulationResult.load(result.save(tmp_path / "partial.npz"))
    assert loaded.partial and loaded.metadata["interrupted_at"] == stopped
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # Python's own handler is back


def test_a_second_ctrl_c_interrupts_at_once():
    interrupt = simulation.watch.Interrupt()
    interrupt._handle(signal.SIGINT, None)  # the first: a flag, the run stops at the end of its step
    assert interrupt.requested
    with pytest.raises(KeyboardInterrupt):
        interrupt._handle(signal.SIGINT, None)
    event = interrupt.event()
    assert event(2.0, None) == 0.0 and event(1.5, None) == 0.5  # zero at the step's end, positive before


def test_ctrl_c_at_the_command_line_saves_a_partial_result(tmp_path):
    scenario = tmp_path / "stiff.toml"
    scenario.write_text(
        (REPO / "scenarios" / "paper_square.toml")
        .read_text()
        .replace("damping = [35.0, 0.1]", "damping = [35.0, 1000.0]")
    )
    out = tmp_path / "out"
    command = [sys.executable, "-m", "uvms_pin.cli", "run", str(scenario), "--out", str(out), "--no-figures"]
    process = subprocess.Popen(
        command,
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    first = process.stderr.readline()  # the stiffness hint, once the run is under way
    process.send_signal(signal.SIGINT)
    _, rest = process.communicate(timeout=60)
    assert first.startswith("uvms-pin: warning: simulate: ") and "looks stiff" in first
    assert process.returncode == 130
    assert (
        rest.splitlines()[-1].startswith("uvms-pin: interrupted at t = ")
        and f"the partial result is in {out / 'result.npz'}" in rest
    )
    result = uvms_pin.SimulationResult.load(out / "result.npz")
    assert result.partial and "PARTIAL" in (out / "summary.txt").read_text()


def test_the_memory_estimate_covers_what_a_result_holds(odin):
    scenario = load_scenario("paper_circle")
    result = scenario.run(duration=20.0, progress=False)
    held = sum(getattr(result, name).nbytes for name in ("t", "q", "eta", "p_e", "zeta", "tau", "V"))
    held += sum(values.nbytes for values in result.monitors.values()) + sum(r.distance.nbytes for r in result.regions)
    estimate = sample_bytes(
        odin, 20.0, result.metadata["sample_rate"], monitors=len(result.monitors), regions=len(result.regions)
    )
    assert held < estimate < 20 * held  # above what it keeps, and not absurdly so


def test_a_run_too_long_for_memory_is_refused_before_anything_is_allocated(odin):
    """Refused up front, before the integration asks the controller for anything."""

    class Counting:
        calls = 0

        def torque(self, terms):
            Counting.calls += 1
            return np.zeros(odin.nv)

    with pytest.raises(
        errors.SimulationError,
        match=r"sample_rate = 10.0: asks for 1e\+13 samples .* about [\d.e+]+ TiB to keep them, more than the",
    ):
        uvms_pin.simulate(odin, Counting(), None, None, 1e12, sample_rate=10.0)
    assert Counting.calls == 0  # a run that started would have asked for a torque at t = 0
