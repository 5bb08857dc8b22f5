"""``antagonist list``: the shipped scenarios and sweeps, by name, with their descriptions."""

from __future__ import annotations

from antagonist.cli.common import print_json


def add_parser(subparsers):
    p = subparsers.add_parser(
        "list",
        help="list the shipped scenarios and sweeps",
        description="List the scenarios (for run, export) and sweeps (for sweep) shipped with the package: "
        "each name, which those commands take in place of a file, and its one-line description.",
    )
    p.add_argument("--json", action="store_true", help='print {"scenarios": [...], "sweeps": [...]} as JSON')
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    from antagonist.scenario.bundled import bundled_catalogue

    catalogue = bundled_catalogue()
    if args.json:
        print_json(catalogue)
        return 0
    for kind, rows in catalogue.items():
        print(f"{kind} (antagonist {'sweep' if kind == 'sweeps' else 'run'} NAME):")
        width = max((len(r["name"]) for r in rows), default=0)
        for row in rows:
            print(f"  {row['name']:<{width}}  {row['description']}".rstrip())
    return 0
