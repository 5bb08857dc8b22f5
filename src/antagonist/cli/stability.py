"""``antagonist stability``: the delayed closed loop's stability at rest, predicted from its linearisation."""

from __future__ import annotations

import argparse

from antagonist.cli.common import emit, number
from antagonist.errors import ValidationError

_PATHS = ("spindle", "load", "stiffness", "efferent")
_K_COMP = ("command", "muscles", "delayed")
UNITS = {
    "alpha": "rad",
    "alpha_star": "rad",
    "k_star": "Nm/rad",
    "error": "rad",
    "u": "",
    "sample_period": "s",
    "delay_spindle": "s",
    "delay_load": "s",
    "delay_stiffness": "s",
    "delay_efferent": "s",
    "spectral_radius": "",
    "dominant_eigenvalue": "",
    "growth_rate": "1/s",
    "frequency": "Hz",
    "margin": "s",
    "critical": "s",
    "critical_frequency": "Hz",
}


def _paths(text: str) -> tuple[str, ...]:
    names = tuple(p.strip() for p in text.split(",") if p.strip())
    bad = [p for p in names if p not in _PATHS]
    if not names or bad:
        raise argparse.ArgumentTypeError(f"must be a comma-separated list of {', '.join(_PATHS)}, got {text!r}")
    return names


def add_parser(subparsers):
    p = subparsers.add_parser(
        "stability",
        help="stability of the delayed closed loop at rest, from its linearisation",
        description="Linearise the sampled closed loop of a scenario (a file or a shipped name, with a "
        "[controller]) at rest at its equilibrium with the loads off, its reflex-loop delays as extra "
        "states, and print the spectral radius (below 1: stable), the dominant mode's growth rate and "
        "frequency. --delay sets the delay of the --paths (default: every path) first; --margin scans "
        "the delay of the --paths in whole controller samples for the largest stable one. See "
        "docs/controller.md, 'Reflex-loop delays'.",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario TOML file, or the name of a shipped one")
    p.add_argument(
        "--delay",
        type=number("s", ge=0.0, le=0.1),
        default=None,
        help="delay of each of the --paths [s], in [0, 0.1], a whole number of controller samples "
        "(default: the scenario's own delays)",
    )
    p.add_argument(
        "--paths",
        type=_paths,
        default=_PATHS,
        metavar="LIST",
        help=f"the paths --delay and --margin act on, comma-separated: {', '.join(_PATHS)} (default: all)",
    )
    p.add_argument("--k-comp", choices=_K_COMP, default=None, help="the activations K_comp uses (default: the file's)")
    p.add_argument("--margin", action="store_true", help="also scan the delay of the --paths for the margin")
    p.add_argument(
        "--max-delay",
        type=number("s", ge=0.0, le=0.1),
        default=0.1,
        help="the longest delay --margin scans [s] (default: %(default)s)",
    )
    p.add_argument(
        "--at",
        type=number("s", ge=0.0),
        default=None,
        help="the time whose references the loop rests at [s] (default: the end of the run)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    from antagonist.analysis.delay_stability import delay_margin, delay_stability, with_delays
    from antagonist.control.controller import ControllerSpec
    from antagonist.scenario.bundled import resolve_file
    from antagonist.scenario.core import load_scenario

    if not args.scenario.strip():
        raise ValidationError("SCENARIO", f"must name a scenario file or a shipped scenario, got {args.scenario!r}")
    scenario = load_scenario(resolve_file(args.scenario, "scenario"))
    if not isinstance(scenario.activation, ControllerSpec):
        raise ValidationError("SCENARIO", f"{scenario.name} has no [controller]: there is no closed loop to analyse")
    try:
        delays = {} if args.delay is None else dict.fromkeys(args.paths, args.delay)
        scenario = with_delays(scenario, delays, args.k_comp)
    except ValidationError as err:
        raise ValidationError("--delay", err.message) from None
    result = delay_stability(scenario, at=args.at)
    eq = result.equilibrium
    record = {
        "scenario": scenario.name,
        "k_comp_activations": result.k_comp_activations,
        "sample_period": result.sample_period,
        **{f"delay_{path}": value for path, value in result.delays.items()},
        "alpha": eq.alpha,
        "alpha_star": eq.alpha_star,
        "k_star": eq.k_star,
        "error": eq.error,
        "u": eq.u,
        "states": result.states,
        "spectral_radius": result.spectral_radius,
        "dominant_eigenvalue": result.dominant_eigenvalue,
        "growth_rate": result.growth_rate,
        "frequency": result.frequency,
        "stable": result.stable,
    }
    if args.margin:
        m = delay_margin(scenario, args.paths, max_delay=args.max_delay, at=args.at)
        record.update(
            paths=",".join(m.paths), margin=m.margin, critical=m.critical, critical_frequency=m.critical_frequency
        )
    emit(args, record, UNITS, f"Delayed closed loop at rest ({scenario.name})")
    return 0
