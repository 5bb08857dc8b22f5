"""``antagonist curves``: joint stiffness against co-activation for each muscle curve family."""

from __future__ import annotations

from antagonist.cli.common import ANGLE, DEFAULT_PRESET, PRESET_NAMES, print_json, stdout_to_stderr


def add_parser(subparsers):
    p = subparsers.add_parser(
        "curves",
        help="joint stiffness against co-activation for each muscle curve family (a figure and its CSV)",
        description="Joint stiffness K (9) at rest against co-activation a1 = a2 in [0, 1] at one angle, and at "
        "full co-activation over the working range, for each muscle curve family (paper, gaussian, millard2012, "
        "degroote2016, degroote2016_opensim; docs/model.md): writes curve-families-stiffness.png and .csv into "
        "DIR (created if missing; each file written atomically) and prints the numbers.",
    )
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: %(default)s)")
    p.add_argument(
        "--params",
        default=DEFAULT_PRESET,
        choices=list(PRESET_NAMES),
        help="plant parameter set (default: %(default)s)",
    )
    p.add_argument("--alpha", type=ANGLE, default=0.0, help="joint angle of panel (a) [rad] (default 0)")
    p.add_argument("--json", action="store_true", help="print the files and numbers as one JSON object")
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    from antagonist.outputs import check_folder

    check_folder(args.out)  # before importing the experiments (numba, matplotlib)
    from antagonist.experiments.curve_families import curve_families_figure

    with stdout_to_stderr(args.json):
        result = curve_families_figure(args.out, args.params, args.alpha)
    if args.json:
        print_json({"files": [str(p) for p in result.files], "alpha": result.alpha, "params": result.params,
                    "families": result.numbers, "units": {"l0": "m", "k": "Nm/rad", "alpha": "rad"}})  # fmt: skip
        return 0
    print(f"Joint stiffness at rest [Nm/rad] ({args.params} parameters; a1 = a2 = c at alpha = {args.alpha:g} rad)")
    width = max(len(f) for f in result.numbers)
    print(f"  {'curves':<{width}}  {'K(c=0)':>8}  {'K(c=1)':>8}  {'max K(c=1)':>10}  at alpha")
    for family, n in result.numbers.items():
        print(f"  {family:<{width}}  {n['k_relaxed']:8.3f}  {n['k_full']:8.3f}  {n['k_full_max']:10.3f}  "
              f"{n['alpha_at_k_full_max']:.3f}")  # fmt: skip
    for path in result.files:
        print(f"wrote {path}")
    return 0
