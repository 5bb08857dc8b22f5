"""Muscle curve families: the paper's curves and three families from the literature.

============================  ===========================================================
``curves``                    source
============================  ===========================================================
``"paper"`` (default)         the paper, eqs. (3)-(5) (:mod:`~antagonist.model.muscle`)
``"gaussian"``                Thelen (2003)'s Gaussian active curve; the paper's passive
                              and force-velocity curves (:mod:`.gaussian`)
``"millard2012"``             Millard et al. (2013): OpenSim 4.6's default quintic Bézier
                              curves (:mod:`.millard2012`, :mod:`.bezier`)
``"degroote2016"``            De Groote et al. (2016), the paper's constants, as
                              ``sympy.physics.biomechanics`` has them (:mod:`.degroote2016`)
``"degroote2016_opensim"``    the same curves renormalised by OpenSim 4.6's
                              ``DeGrooteFregly2016Muscle``
============================  ===========================================================

Every curve comes with its analytic derivative, so the joint stiffness (9) and viscosity
stay closed form for every family. :mod:`.families` maps the normalised curves onto the
paper's variables and dispatches the muscle kernels to a family at compile time. The
tendon force-length curves (Millard's and both De Groote variants) are here for a
compliant tendon; the muscles of this package still have rigid tendons.
"""

from antagonist.model.curves.families import FAMILIES, CurveFamily, muscle_record, optimal_fiber_length

__all__ = ["FAMILIES", "CurveFamily", "muscle_record", "optimal_fiber_length"]
