"""``antagonist export``: write a scenario's plant as a model file for another tool (OpenSim)."""

from __future__ import annotations

from antagonist.cli.common import PRESET_NAMES, print_json, stdout_to_stderr
from antagonist.errors import ValidationError

#: The one-line error when the optional dependency is missing (exit status 2).
MISSING_OPENSIM = 'export --osim needs the optional dependency: pip install "antagonist[opensim]"'


def add_parser(subparsers):
    p = subparsers.add_parser(
        "export",
        help="write a scenario's lever and muscles as an OpenSim model (.osim)",
        description="Write the plant of a scenario (a TOML file, or a shipped scenario by name) as an "
        "OpenSim 4 model: the lever on a PinJoint 'alpha', its tip mass, the pulley as a WrapCylinder and "
        "the two muscles as DeGrooteFregly2016Muscles with rigid tendons. Loads, activations and the "
        "controller are not exported. The mapping and its differences from this model are printed and "
        "written as a comment at the top of the file. Needs the optional dependency opensim "
        '(pip install "antagonist[opensim]").',
    )
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario TOML file, or the name of a shipped one")
    p.add_argument("--osim", required=True, metavar="FILE", help="the OpenSim model file to write (.osim)")
    p.add_argument(
        "--params", default=None, choices=list(PRESET_NAMES), help="parameter preset replacing the file's params.preset"
    )
    p.add_argument(
        "--fit",
        default="range",
        choices=["range", "curvature"],
        help="optimal fibre lengths: best fit of the force-length curves over the working range, or "
        "equal curvature at the optimum (default: %(default)s)",
    )
    p.add_argument("--json", action="store_true", help="print the file and the mapping as JSON")
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    from pathlib import Path

    from antagonist.interop.opensim import import_opensim, osim_mapping, to_osim
    from antagonist.scenario.bundled import resolve_file
    from antagonist.scenario.core import load_scenario

    scenario = load_scenario(resolve_file(args.scenario, "scenario"), params=args.params)
    mapping = osim_mapping(scenario, fit=args.fit)  # validates before anything is imported or written
    with stdout_to_stderr(args.json):  # OpenSim logs to stdout
        try:
            import_opensim()
        except ImportError:
            raise ValidationError("", MISSING_OPENSIM) from None
        path = Path(args.osim)
        path.parent.mkdir(parents=True, exist_ok=True)
        to_osim(mapping, path)
    if args.json:
        muscles = {m.name: mapping.properties(m) for m in mapping.muscles}
        print_json(
            {"file": str(path), "muscles": muscles, "exact_range": mapping.exact_range, "notes": mapping.notes()}
        )
    else:
        print(f"wrote {path} (OpenSim model '{mapping.name}')")
        print(mapping.summary())
    return 0
