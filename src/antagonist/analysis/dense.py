"""Dense eigenvalues on one BLAS thread.

A delayed loop's matrix has a few hundred states (one per delayed sample). LAPACK's
``geev`` through a multithreaded BLAS is slower at these sizes (about 0.09 s on one
thread against 0.4-1 s on two busy cores, for 326 states) and its last bits depend on the
number of threads; on one thread every machine gets the same eigenvalues.
"""

from __future__ import annotations

import numpy as np

__all__ = ["eigenvalues"]

_controller = None


def eigenvalues(matrix: np.ndarray) -> np.ndarray:
    """``numpy.linalg.eigvals(matrix)``, with the BLAS library limited to one thread meanwhile."""
    global _controller
    from threadpoolctl import ThreadpoolController

    if _controller is None:
        _controller = ThreadpoolController()
    with _controller.limit(limits=1, user_api="blas"):
        return np.linalg.eigvals(matrix)
