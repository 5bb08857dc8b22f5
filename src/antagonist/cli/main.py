"""The ``antagonist`` command line.

Every quantity is in SI units: angles in rad, angular velocities in rad/s, torques in Nm,
forces in N, masses in kg, stiffness in Nm/rad, viscosity in Nms/rad, activations in
[0, 1]. Invalid arguments print one line naming the argument and its allowed range and
exit with status 2; ``--json`` prints one JSON object whose keys name the quantities (its
``units`` entry gives the unit of each).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable, Sequence

import numpy as np

from antagonist.errors import AntagonistError, ValidationError
from antagonist.validation import UNIT_INTERVAL, Bounds, check_number

__all__ = ["main"]

UNITS_HELP = (
    "All quantities in SI units: angles in rad, angular velocities in rad/s, torques in "
    "Nm, forces in N, masses in kg, stiffness in Nm/rad, viscosity in Nms/rad; "
    "activations in [0, 1]."
)
EXIT_USAGE = 2
EXIT_FAILURE = 1


class _Parser(argparse.ArgumentParser):
    """argparse, but errors are one line without the usage block."""

    def error(self, message: str):
        message = message.removeprefix("argument ")
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def _number(bounds: Bounds | None = None, unit: str = "") -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        try:
            return check_number("", value, bounds, unit)
        except ValidationError as err:
            raise argparse.ArgumentTypeError(err.message) from None

    return parse


_ANGLE = _number(Bounds(), "rad")
_ACTIVATION = _number(UNIT_INTERVAL)


def _add_params(p: argparse.ArgumentParser):
    from antagonist.model.presets import PRESETS

    p.add_argument(
        "--params",
        default="paper",
        choices=list(PRESETS),
        help="plant parameter set (default: %(default)s; see docs/model.md)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="antagonist",
        description="Simulate, analyse and control a joint driven by two antagonistic Hill-type muscles.",
        epilog=UNITS_HELP,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser(
        "stiffness",
        help="net torque, stiffness (9) and viscosity at one state",
        description="Net muscle torque [Nm], joint stiffness K (9) [Nm/rad] and "
        "viscosity B [Nms/rad] at one state. At omega = 0, B jumps: both one-sided "
        "values are given (viscosity_flexing: omega -> 0+, viscosity_extending: "
        "omega -> 0-) and 'viscosity' is null.",
    )
    p.add_argument("--alpha", type=_ANGLE, required=True, help="joint angle [rad], 0 = horizontal")
    p.add_argument("--omega", type=_number(Bounds(), "rad/s"), default=0.0, help="angular velocity [rad/s] (default 0)")
    p.add_argument("--a1", type=_ACTIVATION, required=True, help="extensor (M1) activation in [0, 1]")
    p.add_argument("--a2", type=_ACTIVATION, required=True, help="flexor (M2) activation in [0, 1]")
    _add_params(p)
    p.set_defaults(run=_cmd_stiffness)

    p = sub.add_parser(
        "equilibrium",
        help="equilibrium activations (11) and linear stability",
        description="Solve the equilibrium (11) at --alpha under a tip load for a2 "
        "(given --a1), a1 (given --a2), or both (given --stiffness), then linearise "
        "the dynamics (7) there. A solution outside [0, 1] is reported infeasible, "
        "not clipped.",
    )
    p.add_argument("--alpha", type=_ANGLE, required=True, help="equilibrium angle [rad]")
    given = p.add_mutually_exclusive_group(required=True)
    given.add_argument("--a1", type=_ACTIVATION, help="extensor activation in [0, 1]; solve a2")
    given.add_argument("--a2", type=_ACTIVATION, help="flexor activation in [0, 1]; solve a1")
    given.add_argument(
        "--stiffness", type=_number(Bounds(), "Nm/rad"), help="wanted joint stiffness [Nm/rad]; solve a1 and a2"
    )
    p.add_argument(
        "--load-force",
        type=_number(Bounds(), "N"),
        default=0.0,
        help="tip force F_L [N], positive pushes the lever down (default 0)",
    )
    p.add_argument(
        "--load-mass",
        type=_number(Bounds(ge=0.0), "kg"),
        default=0.0,
        help="point mass at the lever tip [kg], >= 0 (default 0)",
    )
    _add_params(p)
    p.set_defaults(run=_cmd_equilibrium)

    p = sub.add_parser(
        "run",
        help="simulate a scenario file; write CSV, JSON and a figure",
        description="Simulate the scenario in a TOML file (format: docs/scenarios.md) or a "
        "shipped scenario by name (e.g. fig3-high). Writes DIR/NAME.csv (every signal, SI "
        "units), DIR/NAME.json (units, solver info, summary) and DIR/NAME.png (alpha(t) and "
        "K(t)), then prints a summary.",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario TOML file, or the name of a shipped one")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: %(default)s)")
    p.add_argument(
        "--params",
        default=None,
        metavar="PRESET",
        help="parameter preset replacing the file's params.preset (paper or calibrated)",
    )
    p.add_argument(
        "--gains",
        default=None,
        metavar="PRESET",
        help="controller gain preset replacing the file's controller.gains (paper or sample-sum)",
    )
    p.add_argument("--no-figure", action="store_true", help="do not draw the PNG")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(run=_cmd_run)

    p = sub.add_parser(
        "reproduce",
        help="regenerate every figure and table of the paper, with a report",
        description="Regenerate Figs. 2a, 2b, 3a-c, 7a, 7b and 8 (PNG, SVG and the numbers as CSV) and Tables 1 "
        "and 3, set every number and claim of the paper beside ours in REPORT.md and a self-contained "
        "report.html, and show the effect of each of the paper's ambiguities in a figure.",
    )
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: %(default)s)")
    p.add_argument(
        "--params",
        default="both",
        choices=["both", "paper", "calibrated"],
        help="parameter sets (default: %(default)s)",
    )
    p.add_argument(
        "--no-reference-check", action="store_true", help="skip running the reference engine beside the fixed-step one"
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--json", action="store_true", help="print the files and verdicts as JSON")
    p.set_defaults(run=_cmd_reproduce)

    p = sub.add_parser(
        "sweep",
        help="run a parameter sweep (local processes or a Dask cluster); NetCDF, CSV and a figure",
        description="Run the sweep in a TOML file (format: docs/sweeps.md) or a shipped one by name "
        "(adaptive-frequency, damping-coactivation, stiffness-range, fig7-grid-10000). Writes DIR/NAME.nc "
        "(an xarray Dataset: axes as coordinates, metrics with units), DIR/NAME.csv and DIR/NAME.png, "
        "checkpointing every finished task in DIR/NAME.checkpoints so that --resume continues an "
        "interrupted run (--restart discards it; the checkpoints are deleted once the outputs are written).",
    )
    p.add_argument("sweep", metavar="SWEEP", help="a sweep TOML file, or the name of a shipped one")
    p.add_argument("--out", default="results", metavar="DIR", help="output directory (default: %(default)s)")
    p.add_argument(
        "--workers", type=_integer(1), default=None, metavar="N", help="local worker processes (default: one per core)"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the Dask distributed scheduler at ADDRESS (tcp://host:port)",
    )
    p.add_argument("--resume", action="store_true", help="continue an interrupted run from its checkpoints")
    p.add_argument("--restart", action="store_true", help="discard the checkpoints of an interrupted run, start over")
    p.add_argument("--no-figure", action="store_true", help="do not draw the PNG")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=_cmd_sweep)
    return parser


def _version() -> str:
    from antagonist import __version__

    return __version__


# ------------------------------------------------------------------------------ output


def _clean(value):
    """JSON-ready: numpy scalars to Python, non-finite floats to None, complex to {real, imag}."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_clean(v) for v in value]
    if isinstance(value, complex | np.complexfloating):
        return {"real": _clean(value.real), "imag": _clean(value.imag)}
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def _emit(args, record: dict, units: dict, title: str):
    if args.json:
        print(json.dumps(_clean({**record, "units": units}), indent=2))
        return
    print(title)
    width = max(len(k) for k in record)
    for key, value in record.items():
        text = ", ".join(map(_fmt, value)) if isinstance(value, np.ndarray | list) else _fmt(value)
        unit = units.get(key, "")
        print(f"  {key:<{width}}  {text}" + (f" [{unit}]" if unit else ""))


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool | np.bool_ | str):
        return str(v)
    if isinstance(v, complex | np.complexfloating):
        return f"{v.real:.6g}{v.imag:+.6g}j"
    return f"{v:.6g}"


# ----------------------------------------------------------------------------- commands


def _cmd_stiffness(args) -> int:
    from antagonist.model.joint import joint_stiffness, joint_viscosity, muscle_forces, net_torque
    from antagonist.model.presets import preset

    plant = preset(args.params)
    state = (args.alpha, args.omega, args.a1, args.a2)
    f1, f2 = muscle_forces(plant, *state)
    b_plus = joint_viscosity(plant, *state, side=1.0)
    b_minus = joint_viscosity(plant, *state, side=-1.0)
    record = {
        "params": args.params,
        "alpha": args.alpha,
        "omega": args.omega,
        "a1": args.a1,
        "a2": args.a2,
        "torque": net_torque(plant, *state),
        "force_extensor": f1,
        "force_flexor": f2,
        "stiffness": joint_stiffness(plant, *state),
        "viscosity": b_plus if args.omega != 0 else None,
        "viscosity_flexing": b_plus,
        "viscosity_extending": b_minus,
    }
    units = {
        "alpha": "rad",
        "omega": "rad/s",
        "torque": "Nm",
        "force_extensor": "N",
        "force_flexor": "N",
        "stiffness": "Nm/rad",
        "viscosity": "Nms/rad",
        "viscosity_flexing": "Nms/rad",
        "viscosity_extending": "Nms/rad",
    }
    _emit(args, record, units, f"Joint state ({args.params} parameters)")
    return 0


def _cmd_equilibrium(args) -> int:
    from antagonist.analysis.stability import linearize
    from antagonist.model.equilibrium import solve_coactivation, solve_equilibrium
    from antagonist.model.presets import preset

    plant = preset(args.params)
    load = {"load_force": args.load_force, "load_mass": args.load_mass}
    if args.stiffness is not None:
        eq = solve_coactivation(plant, args.alpha, args.stiffness, **load)
    else:
        eq = solve_equilibrium(plant, args.alpha, a1=args.a1, a2=args.a2, **load)
    record = {
        "params": args.params,
        "alpha": eq.alpha,
        "a1": eq.a1,
        "a2": eq.a2,
        "feasible": eq.feasible,
        "reason": eq.reason,
        "load_force": eq.load_force,
        "load_mass": eq.load_mass,
        "load_torque": eq.load_torque,
        "gravity_torque": eq.gravity_torque,
        "muscle_torque": eq.muscle_torque,
        "stiffness": eq.stiffness,
    }
    stability_keys = [
        "effective_stiffness",
        "viscosity",
        "viscosity_flexing",
        "viscosity_extending",
        "eigenvalues",
        "eigenvalues_flexing",
        "eigenvalues_extending",
        "natural_frequency",
        "damping_ratio",
        "stable",
    ]
    if eq.feasible:
        lin = linearize(plant, eq.alpha, eq.a1, eq.a2, **load)
        record.update({k: getattr(lin, k) for k in stability_keys})
    else:
        record.update(dict.fromkeys(stability_keys))
    units = {
        "alpha": "rad",
        "load_force": "N",
        "load_mass": "kg",
        "load_torque": "Nm",
        "gravity_torque": "Nm",
        "muscle_torque": "Nm",
        "stiffness": "Nm/rad",
        "effective_stiffness": "Nm/rad",
        "viscosity": "Nms/rad",
        "viscosity_flexing": "Nms/rad",
        "viscosity_extending": "Nms/rad",
        "eigenvalues": "1/s",
        "eigenvalues_flexing": "1/s",
        "eigenvalues_extending": "1/s",
        "natural_frequency": "rad/s",
        "damping_ratio": "",
    }
    _emit(args, record, units, f"Equilibrium ({args.params} parameters)")
    return 0


def _cmd_reproduce(args) -> int:
    from antagonist.experiments.reproduction import reproduce

    result = reproduce(
        args.out, args.params, progress=None if args.quiet else print, check_reference=not args.no_reference_check
    )
    if args.json:
        print(
            json.dumps(
                _clean(
                    {
                        "out": str(result.out),
                        "files": [str(p) for p in result.files],
                        "wall_time": result.wall_time,
                        "claims": result.claims,
                    }
                ),
                indent=2,
            )
        )
    else:
        agree = sum(v == "agrees" for c in result.claims for v in c["verdict"].values())
        total = sum(len(c["verdict"]) for c in result.claims)
        print(f"{agree} of {total} verdicts agree with the paper; report: {result.out / 'REPORT.md'}")
        print(f"total time {result.wall_time:.1f} s")
    return 0


def _cmd_sweep(args) -> int:
    from antagonist.experiments.sweep import load_sweep, run_sweep
    from antagonist.scenario.bundled import resolve_file

    spec = load_sweep(resolve_file(args.sweep, "sweep"))
    points = len(spec.points())
    print(
        f"sweep '{spec.name}': {points} points in {len(spec.tasks())} tasks"
        + (f" on {args.scheduler}" if args.scheduler else f", {args.workers or os.cpu_count()} worker process(es)"),
        flush=True,
    )
    try:
        outcome = run_sweep(
            spec,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            restart=args.restart,
            progress=not args.quiet,
            figure=not args.no_figure,
        )
    except KeyboardInterrupt:
        print(f"interrupted; finished tasks are kept: continue with --resume (--out {args.out})", file=sys.stderr)
        return 130
    if outcome.resumed_tasks:
        print(f"resumed: {outcome.resumed_tasks} task(s) from checkpoints, {outcome.ran_tasks} run now")
    print(f"{points} points in {outcome.wall_time:.1f} s; {outcome.failed_points} failed (see the 'error' variable)")
    print("wrote " + ", ".join(str(p) for p in outcome.files))
    return 0


def _integer(low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {value}")
        return value

    return parse


def _cmd_run(args) -> int:
    from pathlib import Path

    from antagonist.control.controller import GAIN_PRESETS
    from antagonist.engine.simulate import simulate
    from antagonist.model.presets import PRESETS
    from antagonist.scenario.bundled import resolve_file
    from antagonist.scenario.core import load_scenario
    from antagonist.viz.plotting import plot_time_series, save_figure

    if args.params is not None and args.params not in PRESETS:
        raise ValidationError("--params", f"unknown preset {args.params!r}; choose one of: {', '.join(PRESETS)}")
    if args.gains is not None and args.gains not in GAIN_PRESETS:
        raise ValidationError(
            "--gains", f"unknown gain preset {args.gains!r}; choose one of: {', '.join(GAIN_PRESETS)}"
        )
    scenario = load_scenario(resolve_file(args.scenario, "scenario"), params=args.params, gains=args.gains)
    result = simulate(scenario)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ValidationError("--out", f"cannot create the output directory ({err})") from None
    written = [result.to_csv(out / f"{scenario.name}.csv"), result.write_metadata(out / f"{scenario.name}.json")]
    if not args.no_figure:
        title = f"{scenario.name} ({scenario.params_label})"
        axes = plot_time_series(result, title=title)
        written += save_figure(axes[0].figure, out / f"{scenario.name}.png")
    summary = result.summary()
    if args.json:
        print(json.dumps(_clean({**summary.as_dict(), "files": [str(p) for p in written]}), indent=2))
    else:
        print(summary.text())
        print("  wrote           " + ", ".join(str(p) for p in written))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = _build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the flush at exit
        return EXIT_FAILURE
    except ValidationError as err:
        print(f"{parser.prog} {args.command}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except AntagonistError as err:
        print(f"{parser.prog} {args.command}: error: {err}", file=sys.stderr)
        return EXIT_FAILURE
    except OSError as err:  # a full disk, a vanished directory, no permission
        print(f"{parser.prog} {args.command}: error: cannot write the output ({err})", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
