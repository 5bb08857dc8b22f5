"""Scenarios: what one run is, how it is written down, and how it becomes runnable.

Layers, each importing only those above it:

* :mod:`~antagonist.scenario.keypaths`: the key-path language (``loads[1].amplitude``);
* :mod:`~antagonist.scenario.model`: the frozen, validated dataclasses
  (:class:`~antagonist.scenario.model.Scenario`, ...);
* :mod:`~antagonist.scenario.resolve`: :func:`~antagonist.scenario.resolve.resolve_scenario`,
  the explicit step that solves what a scenario leaves open (``"equilibrium"`` activations);
* :mod:`~antagonist.scenario.toml`: reading TOML files (validation only), and
  :func:`~antagonist.scenario.toml.load_scenario` (read, then resolve);
* :mod:`~antagonist.scenario.bundled`: the files shipped with the package.

:mod:`~antagonist.scenario.core` re-exports the names it used to define. This package
imports nothing itself, so :mod:`~antagonist.scenario.keypaths` can be imported from
anywhere (it needs only :mod:`antagonist.errors`).
"""
