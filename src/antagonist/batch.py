"""Earlier home of the batch runner: ``from antagonist.batch import simulate_batch`` keeps working.

The runner lives in :mod:`antagonist.engine.batch`; ``antagonist.simulate_batch`` is the
same function.
"""

from antagonist.engine.batch import BATCH_SIGNALS, BatchResult, run_variants, simulate_batch

__all__ = ["BATCH_SIGNALS", "BatchResult", "run_variants", "simulate_batch"]
