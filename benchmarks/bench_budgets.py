"""Wall-clock budgets, kept out of the tests: on a shared machine a timing assertion fails at random.

* Each notebook runs headless in under a minute (``tests/test_notebooks.py``
  checks that it runs, not how fast).
* A run too long for memory is refused at once, before its integration
  (``tests/test_run_control.py`` checks that no right-hand side is evaluated).

Usage: python benchmarks/bench_budgets.py [--skip-notebooks]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import uvms_pin
from uvms_pin.errors import SimulationError

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
#: Budgets (s): a notebook, and the refusal of a run too long for memory.
NOTEBOOK_BUDGET, REFUSAL_BUDGET = 60.0, 5.0


def notebook_seconds(path: Path) -> float:
    """Wall time of one headless run of a notebook (s), as ``tests/test_notebooks.py`` runs it."""
    import nbclient
    import nbformat

    notebook = nbformat.read(path, as_version=4)
    started = time.perf_counter()
    client = nbclient.NotebookClient(
        notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.execute()
    return time.perf_counter() - started


def refusal_seconds() -> float:
    """Wall time of ``simulate`` refusing 1e12 s at 10 samples a second (s), the model loaded beforehand."""
    robot = uvms_pin.load()
    started = time.perf_counter()
    try:
        uvms_pin.simulate(robot, None, None, None, 1e12, sample_rate=10.0)
    except SimulationError:
        return time.perf_counter() - started
    raise AssertionError("the run was not refused")


def verdict(seconds: float, budget: float) -> str:
    return f"{seconds:.2f} s (budget {budget:g} s: {'met' if seconds <= budget else 'NOT met'})"


def main(argv=None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-notebooks", action="store_true", help="time the refusal only")
    args = parser.parse_args(argv)
    figures = {"refusal": refusal_seconds()}
    print(f"a run too long for memory refused in {verdict(figures['refusal'], REFUSAL_BUDGET)}")
    if not args.skip_notebooks:
        os.environ.update(UVMS_PIN_HEADLESS="1", MPLBACKEND="Agg")  # the kernels inherit them
        for path in NOTEBOOKS:
            figures[path.stem] = notebook_seconds(path)
            print(f"notebook {path.stem}: {verdict(figures[path.stem], NOTEBOOK_BUDGET)}")
    return figures


if __name__ == "__main__":
    main()
