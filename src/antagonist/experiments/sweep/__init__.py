"""Parameter sweeps: a base scenario, axes over key paths, metrics per run; local or Dask.

A sweep file (TOML, ``docs/sweeps.md``) names a base scenario, the axes (lists, ranges or
seeded random samples over any key path of the scenario file: parameters, gains, loads,
references) and the metrics (:mod:`antagonist.analysis.metrics`). :func:`run_sweep` splits the
points into tasks, runs them in local processes (default) or on a Dask cluster, writes
each finished task to a checkpoint file at once, and assembles the results into an
xarray Dataset (axes as coordinates, metrics with units) saved as NetCDF and CSV.

Nothing is lost: an interrupted sweep (Ctrl-C, a killed worker or process) continues with
``resume=True`` and ends with exactly the dataset of an uninterrupted run, because every
point is simulated deterministically and the dataset is assembled from the checkpoints
in point order, whatever order they finished in. A point that fails (it diverged, or its
values are invalid) is recorded with its reason and NaN metrics; the sweep goes on.

The parts: :mod:`~antagonist.experiments.sweep.spec` (the file, validated),
:mod:`~antagonist.experiments.sweep.tasks` (one chunk of points run),
:mod:`~antagonist.experiments.sweep.checkpoints`, :mod:`~antagonist.experiments.sweep.executors`
(local processes, Dask), :mod:`~antagonist.experiments.sweep.dataset` (assembly and files) and
:mod:`~antagonist.experiments.sweep.runner` (:func:`run_sweep`), with
:mod:`~antagonist.experiments.sweep.values` (an axis's ``range`` and ``random`` values). A
sweep over an arm scenario (a base with ``[arm]``) is the same sweep with arm runs and the
arm metrics (:mod:`antagonist.analysis.arm_metrics`). The figures are drawn by
:mod:`antagonist.viz.sweep_figures`. The command line looks :func:`run_sweep` up here at
call time.
"""

from antagonist.experiments.sweep.dataset import assemble, write_outputs
from antagonist.experiments.sweep.runner import SweepOutcome, run_sweep
from antagonist.experiments.sweep.spec import Axis, MetricSpec, SweepSpec, load_sweep, sweep_from_dict
from antagonist.experiments.sweep.tasks import run_task
from antagonist.viz.sweep_figures import SWEEP_FIGURES, plot_sweep

__all__ = [
    "SWEEP_FIGURES",
    "Axis",
    "MetricSpec",
    "SweepOutcome",
    "SweepSpec",
    "assemble",
    "load_sweep",
    "plot_sweep",
    "run_sweep",
    "run_task",
    "sweep_from_dict",
    "write_outputs",
]
