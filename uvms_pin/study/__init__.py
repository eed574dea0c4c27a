"""Studies: gain sweeps and Monte Carlo robustness over many runs of one scenario, on Dask.

A sweep spec (:mod:`.spec`, TOML) names a scenario and the keys to vary: a
grid, zipped cases, random draws. :func:`sweep` makes the runs on a Dask
cluster (:mod:`.sweep`), one worker process per core by default, and keeps
one row per run (:mod:`.run`, :mod:`.store`) in ``DIR/runs.parquet``;
:func:`plot_sweep` draws a column against one or two keys (:mod:`.plot`).
Dask, pandas and pyarrow are the ``study`` extra (``pip install 'uvms-pin[study]'``),
imported only when a sweep runs. docs/studies.md has the whole story.
"""

from .plot import plot_sweep, save_sweep_plot
from .run import result_row, run_case, worker_stats
from .spec import Choice, Distribution, LogUniform, Normal, Run, SweepSpec, Uniform, read_spec
from .sweep import sweep

__all__ = [
    "Choice",
    "Distribution",
    "LogUniform",
    "Normal",
    "Run",
    "SweepSpec",
    "Uniform",
    "plot_sweep",
    "read_spec",
    "result_row",
    "run_case",
    "save_sweep_plot",
    "sweep",
    "worker_stats",
]
