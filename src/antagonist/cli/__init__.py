"""The ``antagonist`` command line.

Every quantity is in SI units: angles in rad, angular velocities in rad/s, torques in Nm,
forces in N, masses in kg, stiffness in Nm/rad, viscosity in Nms/rad, activations in
[0, 1]. Invalid arguments print one line naming the argument and its allowed range and
exit with status 2 (``equilibrium`` exits with 3 when no feasible equilibrium exists);
``--json`` prints one JSON object whose keys name the quantities (its ``units`` entry gives
the unit of each) and nothing else: progress and log lines go to stderr.

:mod:`antagonist.cli.app` builds the parser and maps errors to exit statuses; each
command lives in its own module (``stiffness``, ``equilibrium``, ``run``, ``reproduce``,
``sweep``, ``export``, ``list``) with an ``add_parser(subparsers)`` and a ``command(args)``. Commands import
the simulation, numba and matplotlib only when they run, so building the parser (and
``--help``, ``--version``) stays cheap. :func:`console` is the ``antagonist`` command itself:
:func:`main` on ``sys.argv``, then a quick end of the process.
"""

from antagonist.cli.app import console, main

__all__ = ["console", "main"]
