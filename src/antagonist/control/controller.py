"""The bio-inspired position/stiffness controller of section 5, in three modules.

* :mod:`antagonist.control.spec`: gains (Table 4), options, references and the
  :class:`ControllerSpec` a closed-loop scenario holds;
* :mod:`antagonist.control.kernels`: the compiled blocks (spindle, α-motor neurons,
  Ia inhibition, adaptation, stiffness PI, Renshaw cell) and one controller update;
* :mod:`antagonist.control.delays`: the reflex-loop delay lines and the controller's
  sample as the engines call it.

This module re-exports all three, so ``antagonist.control.controller.X`` names any.
"""

from antagonist.control.delays import *  # noqa: F403
from antagonist.control.delays import __all__ as _delays_all
from antagonist.control.kernels import *  # noqa: F403
from antagonist.control.kernels import __all__ as _kernels_all
from antagonist.control.spec import *  # noqa: F403
from antagonist.control.spec import __all__ as _spec_all

__all__ = sorted(set(_kernels_all) | set(_spec_all) | set(_delays_all))
