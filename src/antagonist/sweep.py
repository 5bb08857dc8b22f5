"""Earlier home of the sweeps: ``antagonist.sweep.run_sweep(antagonist.sweep.load_sweep(...))`` keeps working.

Sweeps live in :mod:`antagonist.experiments.sweep`.
"""

from antagonist.experiments.sweep import load_sweep, run_sweep, sweep_from_dict

__all__ = ["load_sweep", "run_sweep", "sweep_from_dict"]
