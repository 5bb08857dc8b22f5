"""Benchmark: the command line as whole processes, this source tree beside another one.

Run from the project root, naming the ``src`` folder of another checkout (an older
version, a branch)::

    python benchmarks/startup.py --against ../antagonist-old/src
    python benchmarks/startup.py --against ../antagonist-old/src --runs 11 --commands version help

Each command is started as a fresh Python process, the way the ``antagonist`` console
script starts it: the function ``[project.scripts]`` names in the tree's
``pyproject.toml`` (beside its ``src``; ``antagonist.cli:main`` if there is none), with
``PYTHONPATH`` pointing at the tree. Both trees are run once per command first, untimed, so that the
compiled-kernel cache (``$NUMBA_CACHE_DIR``, or the user cache folder) is warm and the
bytecode of every module is compiled, as an installed package's is; the bytecode goes
to a scratch folder (``PYTHONPYCACHEPREFIX``, even if ``PYTHONDONTWRITEBYTECODE`` is set),
so neither tree is written to. Then the timed runs alternate between the trees (which one
goes first alternates too), so that a change in the machine's load hits both alike.

Printed per command: the median wall time and the median CPU time (user + system of the
process, POSIX only) of each tree, and old / new, the factor by which this tree is
faster. ``run`` writes into a fresh temporary folder each time.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

try:
    import resource
except ImportError:  # Windows: wall times only
    resource = None

HERE = Path(__file__).resolve().parents[1] / "src"

#: What a console script runs, for ``module:function``.
ENTRY = "import sys; from {module} import {function}; sys.argv[0] = 'antagonist'; sys.exit({function}())"

#: name -> arguments; ``{out}`` is replaced by a fresh folder.
COMMANDS = {
    "run": ["run", "fig8", "--out", "{out}"],
    "run-no-figure": ["run", "fig8", "--out", "{out}", "--no-figure"],
    "help": ["--help"],
    "version": ["--version"],
}


def _children_cpu() -> float:
    if resource is None:
        return float("nan")
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def entry_code(src: Path) -> str:
    """The Python code the tree's ``antagonist`` console script runs."""
    project = src.parent / "pyproject.toml"
    target = "antagonist.cli:main"
    if project.is_file():
        target = (
            tomllib.loads(project.read_text(encoding="utf-8"))
            .get("project", {})
            .get("scripts", {})
            .get("antagonist", target)
        )
    module, _, function = target.partition(":")
    return ENTRY.format(module=module, function=function)


def run_once(src: Path, args: list[str], scratch: Path) -> tuple[float, float]:
    """(wall [s], CPU [s]) of one process running the command line on ``src``."""
    out = Path(tempfile.mkdtemp(dir=scratch)) / "out"
    argv = [a.replace("{out}", str(out)) for a in args]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(PYTHONPATH=str(src), PYTHONPYCACHEPREFIX=str(scratch / "pycache"))
    cpu = _children_cpu()
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", entry_code(src), *argv], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    cpu = _children_cpu() - cpu
    shutil.rmtree(out.parent, ignore_errors=True)
    if done.returncode != 0:
        sys.exit(f"{src}: antagonist {' '.join(argv)} exited with {done.returncode}:\n{done.stderr}")
    return wall, cpu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--against", required=True, type=Path, help="the src folder of the other version ('old')")
    parser.add_argument("--src", default=HERE, type=Path, help="the src folder of this version ('new'; default: ours)")
    parser.add_argument("--runs", default=7, type=int, help="timed runs per command and tree (default: %(default)s)")
    parser.add_argument("--commands", nargs="+", default=list(COMMANDS), choices=list(COMMANDS))
    args = parser.parse_args(argv)
    trees = {"new": args.src.resolve(), "old": args.against.resolve()}
    for name, src in trees.items():
        if not (src / "antagonist" / "__init__.py").is_file():
            parser.error(f"{name}: {src} holds no antagonist package")
    print(f"python {sys.version.split()[0]}; NUMBA_CACHE_DIR={os.environ.get('NUMBA_CACHE_DIR', '(default)')}")
    for name, src in trees.items():
        print(f"{name}: {src} ({entry_code(src).split('; ')[1]})")
    print(f"{args.runs} runs each, medians\n")
    header = (
        f"{'command':<15} {'wall new':>9} {'wall old':>9} {'old/new':>8}   {'CPU new':>8} {'CPU old':>8} {'old/new':>8}"
    )
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory(prefix="startup-bench-") as scratch:
        for command in args.commands:
            cli = COMMANDS[command]
            for src in trees.values():
                run_once(src, cli, Path(scratch))  # warm-up: compiled-code cache, .pyc files
            times: dict[str, list[tuple[float, float]]] = {name: [] for name in trees}
            for i in range(args.runs):
                order = list(trees) if i % 2 == 0 else list(reversed(trees))
                for name in order:
                    times[name].append(run_once(trees[name], cli, Path(scratch)))
            wall = {n: statistics.median(t[0] for t in times[n]) for n in trees}
            cpu = {n: statistics.median(t[1] for t in times[n]) for n in trees}
            print(
                f"{command:<15} {wall['new']:>8.3f}s {wall['old']:>8.3f}s {wall['old'] / wall['new']:>7.2f}x"
                f"   {cpu['new']:>7.3f}s {cpu['old']:>7.3f}s {cpu['old'] / cpu['new']:>7.2f}x",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
