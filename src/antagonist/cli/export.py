"""``antagonist export``: write a scenario's plant as a model file for another tool (OpenSim)."""

from __future__ import annotations

from pathlib import Path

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


def check_target(text: str) -> Path:
    """``--osim`` as the path of a file to write, refused (a :class:`ValidationError`
    naming ``--osim``) before any work if it cannot be one: empty, a folder, not a
    regular file, or under something that is not a folder. Creates nothing."""
    import os

    if not text.strip() or text.endswith(("/", os.sep)) or Path(text).name in ("", ".", ".."):
        raise ValidationError("--osim", f"must name a file, got {text!r}")
    path = Path(text)
    if path.is_dir():
        raise ValidationError("--osim", f"must name a file, got {text!r}, which is a folder")
    if path.exists() and not path.is_file():
        raise ValidationError("--osim", f"must name a regular file, got {text!r}")
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise ValidationError("--osim", f"cannot write {text!r}: {str(parent)!r} is a file, not a folder")
    return path


def command(args) -> int:
    from antagonist.interop.opensim import import_opensim, osim_mapping, to_osim
    from antagonist.outputs import output_folder
    from antagonist.scenario.bundled import resolve_file
    from antagonist.scenario.core import load_scenario

    path = check_target(args.osim)
    # The folder is made and checked writable before any work, and removed again if it was
    # made here and the export fails (a bad scenario included); the file is written atomically.
    with output_folder(path.parent, "--osim"), stdout_to_stderr(args.json):  # OpenSim logs to stdout
        scenario = load_scenario(resolve_file(args.scenario, "scenario"), params=args.params)
        mapping = osim_mapping(scenario, fit=args.fit)  # validates before OpenSim is imported
        try:
            import_opensim()
        except ImportError:
            raise ValidationError("", MISSING_OPENSIM) from None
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
