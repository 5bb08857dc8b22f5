"""The command line reference, read from ``antagonist.cli.app.build_parser()``."""

from __future__ import annotations

import argparse

from docs_tables import GENERATED_NOTE, code, md, table

__all__ = ["cli_reference"]


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _argument_rows(parser: argparse.ArgumentParser) -> list[dict]:
    formatter = parser._get_formatter()
    groups = {}
    for group in parser._mutually_exclusive_groups:
        names = " \\| ".join(a.option_strings[0] for a in group._group_actions)
        for a in group._group_actions:
            groups[a.dest] = ("one of " if group.required else "at most one of ") + names
    rows = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if action.option_strings:
            name = ", ".join(action.option_strings)
            if action.nargs != 0:
                name += " " + (action.metavar or action.dest.upper())
        else:
            name = action.metavar or action.dest
        if isinstance(action, argparse._VersionAction):
            default = ""
        elif action.nargs == 0:
            default = "off"
        elif action.required or not action.option_strings:
            default = "required"
        elif action.default is None:
            default = "none"
        else:
            default = code(action.default)
        values = ", ".join(code(c) for c in action.choices) if action.choices else ""
        if action.dest in groups:
            values = (values + "; " if values else "") + groups[action.dest]
        rows.append(
            {
                "argument": code(name),
                "default": default,
                "values": values,
                "help": md(formatter._expand_help(action) if action.help else ""),
            }
        )
    return rows


def cli_reference() -> str:
    """The command line reference, read from ``antagonist.cli.app.build_parser()``."""
    import os

    from antagonist.cli.app import build_parser

    columns_before = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"  # argparse wraps its usage lines to the terminal's width
    try:
        return _cli_reference(build_parser())
    finally:
        if columns_before is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = columns_before


def _cli_reference(parser: argparse.ArgumentParser) -> str:
    columns = ("argument", "default", "values", "help")
    out = [
        "# Command line reference\n",
        GENERATED_NOTE.format(what="the argument parser, `antagonist.cli.app.build_parser()`") + "\n",
        f"{md(parser.description)} {md(parser.epilog)}\n",
        "Invalid arguments or files print one line naming the argument or key path and its "
        "allowed range, exit with status 2, and write nothing. `python -m antagonist` is the "
        "same program.\n",
        "```text\n" + parser.format_usage().strip() + "\n```\n",
        table(_argument_rows(parser), columns),
    ]
    subs = _subcommands(parser)
    helps = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
    out += [
        "| command | what it does |\n|---|---|\n"
        + "".join(f"| [`{n}`](#{n}) | {md(helps.get(n, ''))} |\n" for n in subs)
    ]
    for name, sub in subs.items():
        usage = sub.format_usage().strip()
        out += [
            f"## {name}\n",
            md(sub.description or helps.get(name, "")) + "\n",
            "```text\n" + usage + "\n```\n",
            table(_argument_rows(sub), columns),
        ]
    return "\n".join(out)
