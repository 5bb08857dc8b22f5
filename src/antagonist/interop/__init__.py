"""Bridges to other simulation and control libraries.

* :mod:`antagonist.interop.control`: the plant as a python-control system
  (:func:`to_control`, :func:`linearize_control`).

Importing this package imports none of those libraries; each is imported when one of
its functions is called, so ``import antagonist`` stays as fast as it was.
"""

from antagonist.interop.control import linearize_control, to_control

__all__ = ["linearize_control", "to_control"]
