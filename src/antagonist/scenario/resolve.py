"""Placeholder until the scenario layer resolves activations (replaced in the same series)."""


def resolve_scenario(scenario):
    return scenario
