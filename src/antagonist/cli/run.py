"""``antagonist run``: simulate a scenario file; write CSV, JSON and a figure."""

from __future__ import annotations

import contextlib

from antagonist.cli.common import print_json, stdout_to_stderr
from antagonist.errors import ValidationError


def add_parser(subparsers):
    p = subparsers.add_parser(
        "run",
        help="simulate a scenario file; write CSV, JSON and a figure",
        description="Simulate the scenario in a TOML file (format: docs/scenarios.md) or a "
        "shipped scenario by name (e.g. fig3-high). Writes DIR/NAME.csv (every signal, SI "
        "units), DIR/NAME.json (units, solver info, summary) and DIR/NAME.png (alpha(t) and "
        "K(t)), then prints a summary. A file with an [arm] table is a two-joint arm scenario (docs/scenarios.md, "
        "Arm scenarios): its CSV holds the joints, the hand, the six activations and the stiffness, its PNG the "
        "hand path, q(t) and the activations. DIR is checked before the run; each file is written atomically "
        "(a failed run leaves complete files only, and no DIR if it made DIR and wrote nothing).",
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
    p.add_argument(
        "--json",
        action="store_true",
        help="print the summary and the files written as one JSON object; its 'units' entry gives the unit of "
        "each summary and phase field, 'signal_units' that of each CSV column",
    )
    p.set_defaults(run=command)
    return p


def command(args) -> int:
    from antagonist.viz.figure_worker import FigureWorker

    # Started before numba is imported: it imports matplotlib while this process simulates.
    worker = None if args.no_figure else FigureWorker.start()
    try:
        return _command(args, worker)
    finally:
        if worker is not None:
            worker.close()


def _command(args, worker) -> int:
    from antagonist.control.controller import GAIN_PRESETS
    from antagonist.engine.results import SUMMARY_UNITS
    from antagonist.engine.simulate import simulate
    from antagonist.model.presets import PRESETS
    from antagonist.outputs import check_folder, output_folder, staged_files
    from antagonist.scenario.bundled import resolve_file
    from antagonist.scenario.core import load_scenario

    if not args.scenario.strip():
        raise ValidationError("SCENARIO", f"must name a scenario file or a shipped scenario, got {args.scenario!r}")
    check_folder(args.out)
    if args.params is not None and args.params not in PRESETS:
        raise ValidationError("--params", f"unknown preset {args.params!r}; choose one of: {', '.join(PRESETS)}")
    if args.gains is not None and args.gains not in GAIN_PRESETS:
        raise ValidationError(
            "--gains", f"unknown gain preset {args.gains!r}; choose one of: {', '.join(GAIN_PRESETS)}"
        )
    file = resolve_file(args.scenario, "scenario")
    from antagonist.scenario.toml import read_scenario_file

    data = read_scenario_file(file)
    if "arm" in data:  # scenario.arm.is_arm_scenario, without importing the arm's model for a one-joint run
        from antagonist.scenario.arm import is_arm_scenario

        if is_arm_scenario(data):
            return _run_arm(args, data, worker)
    scenario = load_scenario(file, params=args.params, gains=args.gains)
    # The folder is made and checked writable before the run, and removed again if the
    # run fails before writing into it; each file is written atomically.
    # The run's files are written into a staging folder beside them and moved into place
    # only once all of them are complete, so a failure (a full disk, Ctrl-C) leaves the
    # folder exactly as it was. The worker is stopped before the staging folder is removed.
    with output_folder(args.out) as out, stdout_to_stderr(args.json), staged_files(out) as stage, _stopped(worker):
        result = simulate(scenario)
        if not args.no_figure:
            from antagonist.viz.plotting import time_series_data

            figure = ("time_series", time_series_data(result, title=f"{scenario.name} ({scenario.params_label})"))
            _submit(worker, figure, stage / f"{scenario.name}.png")
        staged = [result.to_csv(stage / f"{scenario.name}.csv"), result.write_metadata(stage / f"{scenario.name}.json")]
        if not args.no_figure:
            staged += _figure(worker, figure, stage / f"{scenario.name}.png")
    written = [out / p.name for p in staged]
    summary = result.summary()
    if args.json:
        print_json(
            {
                **summary.as_dict(),
                "files": [str(p) for p in written],
                "units": SUMMARY_UNITS,
                "signal_units": {name: result.unit(name) for name in result.names},
            }
        )
    else:
        print(summary.text())
        print("  wrote           " + ", ".join(str(p) for p in written))
    return 0


def _stopped(worker):
    """A block after which ``worker`` (if any) is stopped: no file of its is written once it is left."""
    return contextlib.nullcontext() if worker is None else worker


def _submit(worker, figure, path) -> None:
    if worker is not None:
        worker.submit(*figure, path)


def _figure(worker, figure, path) -> list:
    """The figure's files: the worker's, or drawn here if there is none or it did not write them."""
    from antagonist.viz.figure_worker import draw_and_save

    files = None if worker is None else worker.draw_or_none()
    return files if files is not None else draw_and_save(*figure, path)


def _run_arm(args, data, worker=None) -> int:
    """``antagonist run`` on an arm scenario (a top-level ``[arm]`` table): the same files, the arm's signals."""
    from antagonist.engine.arm_results import ARM_SUMMARY_UNITS, ArmScenarioResult
    from antagonist.outputs import output_folder, staged_files
    from antagonist.scenario.arm import arm_scenario_from_dict

    for option in ("params", "gains"):
        if getattr(args, option) is not None:
            raise ValidationError(f"--{option}", "applies to one-joint scenarios; an arm scenario sets its own "
                                  "([arm.params], [arm.controller] gains)")  # fmt: skip
    scenario = arm_scenario_from_dict(data)
    with output_folder(args.out) as out, stdout_to_stderr(args.json), staged_files(out) as stage, _stopped(worker):
        result = ArmScenarioResult.of(scenario)
        name = scenario.name
        if not args.no_figure:
            kwargs = {"target": scenario.target_hand(), "title": f"{name} (two-joint arm)"}
            figure = ("arm_run", {"signals": result.signals(), **kwargs})
            _submit(worker, figure, stage / f"{name}.png")
        staged = [result.to_csv(stage / f"{name}.csv"), result.write_metadata(stage / f"{name}.json")]
        if not args.no_figure:
            staged += _figure(worker, figure, stage / f"{name}.png")
    written = [out / p.name for p in staged]
    if args.json:
        print_json({**result.summary(), "files": [str(p) for p in written], "units": ARM_SUMMARY_UNITS,
                    "signal_units": result.signal_units()})  # fmt: skip
    else:
        print(result.summary_text())
        print("  wrote           " + ", ".join(str(p) for p in written))
    return 0
