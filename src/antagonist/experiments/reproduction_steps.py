"""The steps of ``antagonist reproduce``: what each computes and writes, and what it costs.

A :class:`Step` is data (a kind and its arguments), so that it can be sent to a worker
process; :func:`run_step` runs it against a :class:`~antagonist.experiments.runs.Runs`
cache, writes its files under a base folder (``figures/`` in it) and returns a
:class:`StepOutput`: the files it wrote, relative to that folder, and what the report
needs from it (a figure's caption, the verdicts, a clause of the engines' sentence). The
steps are independent of one another: each takes the runs it needs from the cache,
simulating those it does not find there, and every run is deterministic, so a step gives
the same numbers and the same files in any process and in any order.

:data:`COSTS` is each kind's wall time, measured, by which the worker processes take the
longest steps first (:mod:`~antagonist.experiments.step_pool`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from antagonist.engine.results import write_columns
from antagonist.experiments import paper_figures
from antagonist.experiments.ambiguities import EFFECTS, ambiguity_effect
from antagonist.experiments.beyond import SECTIONS, Section, beyond_section
from antagonist.experiments.claims import paper_claims
from antagonist.experiments.runs import FIG3_CASES, REFERENCE_CHECKS, SHIPPED_GAINS, Runs, reference_engine_gap
from antagonist.model.presets import preset
from antagonist.viz.ambiguity_figures import AMBIGUITY_FIGURES
from antagonist.viz.plotting import save_figure

__all__ = ["COSTS", "FIGURES", "Step", "StepOutput", "reproduction_steps", "run_step", "step_cost", "write_columns"]

#: The folder of the figures, in the output folder.
FIGURES = "figures"

#: Wall time of each kind of step [s], by kind, or by ``"kind:argument"`` where a kind's
#: steps differ: the mean of two warm ``antagonist reproduce --jobs 1`` runs on a 2-core
#: machine that other work kept busy (the run took 52 s; 23 s on a quieter machine).
#: Only their order matters: the workers take the longest steps first. The reference
#: check of Fig. 7 runs solve_ivp between every pair of controller samples.
COSTS = {
    "fig2a": 0.7,
    "fig2b": 0.8,
    "fig3": 1.9,
    "fig7a": 1.5,
    "fig7b": 1.2,
    "fig8": 3.2,
    "claims": 0.2,
    "ambiguity": 0.9,
    "ambiguity:ambiguity-appendix-b": 1.9,
    "ambiguity:ambiguity-adaptation-gain": 1.3,
    "ambiguity:ambiguity-collision": 1.3,
    "ambiguity:ambiguity-algebraic-loop": 0.7,
    "reference": 6.6,
    "reference:Fig. 3c": 0.9,
    "beyond": 2.0,
    "beyond:delay-map": 20.0,
    "beyond:delay-agreement": 5.8,
    "beyond:delay-tolerance": 4.9,
    "beyond:arm": 18.0,
}


@dataclass(frozen=True)
class Step:
    """One step of the reproduction: ``kind`` (a key of :data:`COSTS`) with ``args``; ``label`` its progress line."""

    label: str
    kind: str
    args: tuple = ()

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"kind must be one of {', '.join(_KINDS)}, got {self.kind!r}")


@dataclass
class StepOutput:
    """What a step wrote and what the report takes from it.

    ``files``: the files written, relative to the base folder, in the order written.
    ``figure``: a paper figure's PNG (relative) and caption. ``ambiguity``: an ambiguity
    figure's stem and caption. ``claims``: the verdict rows. ``engine``: a clause of the
    engines' sentence. ``section``: a subsection beyond the paper. ``seconds``: the step's wall time.
    """

    files: list[Path] = field(default_factory=list)
    figure: tuple[Path, str] | None = None
    ambiguity: tuple[str, str] | None = None
    claims: list[dict] | None = None
    engine: str | None = None
    section: Section | None = None
    seconds: float = 0.0


def step_cost(step: Step) -> float:
    """The step's expected wall time [s] (:data:`COSTS`)."""
    return COSTS.get(f"{step.kind}:{step.args[0]}" if step.args else step.kind, COSTS[step.kind])


def reproduction_steps(params: tuple[str, ...], check_reference: bool = True, beyond: bool = True) -> list[Step]:
    """The steps, in the report's order: each parameter set's figures, the claims, the ambiguities, the engines,
    and (with ``beyond``) the sections beyond the paper."""
    steps = []
    for p in params:
        steps += [Step(f"Fig. 2a ({p})", "fig2a", (p,)), Step(f"Fig. 2b ({p})", "fig2b", (p,))]
        steps += [Step(f"Fig. 3{letter} ({p})", "fig3", (p, letter)) for letter in FIG3_CASES]
        steps += [Step(f"Fig. 7a ({p})", "fig7a", (p,)), Step(f"Fig. 7b ({p})", "fig7b", (p,))]
        steps += [Step(f"Fig. 8 ({p}, gains {g})", "fig8", (p, g)) for g in (SHIPPED_GAINS, "paper")]
    steps.append(Step("the paper's numbers and claims", "claims"))
    steps += [Step(f"ambiguity {stem.removeprefix('ambiguity-')}", "ambiguity", (stem,)) for stem in EFFECTS]
    if check_reference:
        steps += [Step(f"reference engine check ({label})", "reference", (label,)) for label in REFERENCE_CHECKS]
    if beyond:
        steps += [Step(label, "beyond", (name,)) for name, (label, _) in SECTIONS.items()]
    return steps


def run_step(step: Step, runs: Runs, base: Path) -> StepOutput:
    """Run ``step`` with the runs of ``runs``, writing its files under ``base`` (into ``base/figures``)."""
    started = time.perf_counter()
    output = _KINDS[step.kind](runs, Path(base), *step.args)
    output.seconds = time.perf_counter() - started
    return output


def _figure(base: Path, name: str, fig, columns: dict) -> list[Path]:
    """``fig`` as PNG and SVG and ``columns`` as CSV, named ``name`` in ``base/figures``; the paths relative to base."""
    folder = base / FIGURES
    paths = [*save_figure(fig, folder / name, formats=("png", "svg")), write_columns(folder / f"{name}.csv", columns)]
    return [p.relative_to(base) for p in paths]


def _paper_figure(base: Path, name: str, made, caption: str) -> StepOutput:
    fig, columns = made
    return StepOutput(files=_figure(base, name, fig, columns), figure=(Path(FIGURES, f"{name}.png"), caption))


def _fig2a(runs: Runs, base: Path, p: str) -> StepOutput:
    caption = f"Fig. 2a ({p}): normalised muscle forces over α at full activation."
    return _paper_figure(base, f"fig2a-{p}", paper_figures.figure_2a(preset(p), p), caption)


def _fig2b(runs: Runs, base: Path, p: str) -> StepOutput:
    caption = f"Fig. 2b ({p}): joint stiffness over α for co-activation 0.2 to 1."
    return _paper_figure(base, f"fig2b-{p}", paper_figures.figure_2b(preset(p), p), caption)


def _fig3(runs: Runs, base: Path, p: str, letter: str) -> StepOutput:
    case = FIG3_CASES[letter]
    limits = paper_figures.fig3_limits([runs.fig3(c, p) for c in FIG3_CASES.values()])
    made = paper_figures.figure_3(case, p, result=runs.fig3(case, p), limits=limits)
    caption = f"Fig. 3{letter} ({p}): {case} co-activation; α(t), K(t) and the phase portrait."
    return _paper_figure(base, f"fig3{letter}-{p}", made, caption)


def _fig7a(runs: Runs, base: Path, p: str) -> StepOutput:
    made = paper_figures.figure_7a(p, SHIPPED_GAINS, runs.closed("fig7", p))
    caption = f"Fig. 7a ({p}): position and stiffness under a 4 rad/s load; K* doubles at 3 s."
    return _paper_figure(base, f"fig7a-{p}", made, caption)


def _fig7b(runs: Runs, base: Path, p: str) -> StepOutput:
    made = paper_figures.figure_7b(p, SHIPPED_GAINS, runs.closed("fig7", p))
    return _paper_figure(base, f"fig7b-{p}", made, f"Fig. 7b ({p}): the activations of Fig. 7a.")


def _fig8(runs: Runs, base: Path, p: str, gains: str) -> StepOutput:
    made = paper_figures.figure_8(p, gains, runs.closed("fig8", p, gains))
    tag = "" if gains == SHIPPED_GAINS else "-literal-gain"
    caption = f"Fig. 8 ({p}, gains '{gains}'): compliance adaptation under different perturbations."
    return _paper_figure(base, f"fig8-{p}{tag}", made, caption)


def _claims(runs: Runs, base: Path) -> StepOutput:
    return StepOutput(claims=paper_claims(runs))


def _ambiguity(runs: Runs, base: Path, stem: str) -> StepOutput:
    effect = ambiguity_effect(stem, runs)
    files = _figure(base, stem, AMBIGUITY_FIGURES[stem](**effect.drawing), effect.columns)
    return StepOutput(files=files, ambiguity=(stem, effect.caption))


def _reference(runs: Runs, base: Path, label: str) -> StepOutput:
    return StepOutput(engine=reference_engine_gap(label))


def _beyond(runs: Runs, base: Path, name: str) -> StepOutput:
    section = beyond_section(name, base, base / FIGURES)
    return StepOutput(files=section.files, section=section)


_KINDS = {
    "fig2a": _fig2a,
    "fig2b": _fig2b,
    "fig3": _fig3,
    "fig7a": _fig7a,
    "fig7b": _fig7b,
    "fig8": _fig8,
    "claims": _claims,
    "ambiguity": _ambiguity,
    "reference": _reference,
    "beyond": _beyond,
}
