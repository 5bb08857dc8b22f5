"""Bridges to other simulation and control tools.

* :mod:`antagonist.interop.control`: the plant as a python-control system
  (:func:`to_control`, :func:`linearize_control`);
* :mod:`antagonist.interop.opensim`: the lever, pulley and muscles as an OpenSim 4 model
  (``antagonist export SCENARIO --osim FILE``).

Importing this package imports none of those libraries; each is imported when one of
its functions is called, so ``import antagonist`` stays as fast as it was.
"""

from antagonist.interop.control import linearize_control, to_control

__all__ = ["linearize_control", "to_control"]
