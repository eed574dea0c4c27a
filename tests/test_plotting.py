"""Figures of a result (uvms_pin.plotting): a one-sample result still draws, bad arguments are refused."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import _array_bytes, _npy, _rewritten

import uvms_pin
from uvms_pin import errors


def test_a_one_sample_result_makes_its_figures(saved, tmp_path):
    pytest.importorskip("matplotlib")
    from uvms_pin.plotting import save_figures

    _, path = saved
    first = lambda values: values[:1]
    members = ("t", "q", "eta", "p_e", "zeta", "tau", "V")
    target = _rewritten(
        path,
        tmp_path / "one.npz",
        lambda m: {
            k: (_array_bytes(first(np.load(_npy(v)))) if k.endswith(".npy") and (k[:-4] in members or ":" in k) else v)
            for k, v in m.items()
        },
    )
    one = uvms_pin.SimulationResult.load(target)
    assert one.t.size == 1
    assert all(path.is_file() for path in save_figures(one, tmp_path / "figures"))


# -- figures ----------------------------------------------------------------------------------------
FIGURE_CASES = {
    "a_plane_with_no_such_axis": (
        lambda result, tmp: ("paths", result, None, ("x", "q")),
        errors.UsageError,
        "plane = 'q'",
    ),
    "a_plane_of_one_axis": (
        lambda result, tmp: ("paths", result, None, ("x", "x")),
        errors.UsageError,
        "plane = ('x', 'x')",
    ),
    "a_missing_folder": (lambda result, tmp: ("positions", result, tmp / "no" / "a.png"), errors.UsageError, "path = "),
    "a_text_file": (
        lambda result, tmp: ("lyapunov", result, tmp / "a.txt"),
        errors.UsageError,
        "must end in a figure format",
    ),
    "not_a_result": (
        lambda result, tmp: ("positions", {"t": [0]}, None),
        errors.UsageError,
        "plot_positions: result = 'dict'",
    ),
}


@pytest.mark.parametrize("call,error,field", FIGURE_CASES.values(), ids=FIGURE_CASES.keys())
def test_bad_figure_argument(saved, tmp_path, call, error, field):
    pytest.importorskip("matplotlib")
    from uvms_pin import plotting

    name, *arguments = call(saved[0], tmp_path)
    with pytest.raises(error) as caught:
        getattr(plotting, f"plot_{name}")(*arguments)
    assert field in str(caught.value)
