"""What the figures show, read from their matplotlib objects (axes, lines, legends, texts), not from pixels."""

import numpy as np
import pytest

from antagonist.experiments import paper_figures
from antagonist.experiments.ambiguities import ambiguity_effects
from antagonist.experiments.runs import FIG3_CASES, Runs
from antagonist.viz.ambiguity_figures import AMBIGUITY_FIGURES
from antagonist.viz.plotting import SAVE_STYLE, pyplot, save_figure


@pytest.fixture(scope="module")
def runs():
    return Runs(("calibrated",))


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    pyplot().close("all")


def lines_by_label(fig):
    return {ln.get_label(): ln for ax in fig.axes for ln in ax.get_lines()}


def legend_labels(ax):
    legend = ax.get_legend()
    return [] if legend is None else [t.get_text() for t in legend.get_texts()]


def fig3_panels(fig):
    """The α axis and its K twin of a Fig. 3, and the phase portrait."""
    by_label = {ax.get_ylabel(): ax for ax in fig.axes}
    alpha_axes = [ax for ax in fig.axes if ax.get_ylabel() == "joint angle α [rad]"]
    return alpha_axes[0], by_label["joint stiffness K [Nm/rad]"], by_label["angular velocity ω [rad/s]"]


def test_fig3_panels_share_their_alpha_and_stiffness_ranges(runs):
    panels = [
        fig3_panels(paper_figures.figure_3(case, "calibrated", result=runs.fig3(case, "calibrated"))[0])
        for case in FIG3_CASES.values()
    ]
    alpha_limits = {ax_a.get_ylim() for ax_a, _, _ in panels}
    k_limits = {ax_k.get_ylim() for _, ax_k, _ in panels}
    assert len(alpha_limits) == 1
    assert len(k_limits) == 1
    # The shared ranges cover every run.
    (lo, hi), (klo, khi) = alpha_limits.pop(), k_limits.pop()
    for case in FIG3_CASES.values():
        res = runs.fig3(case, "calibrated")
        assert lo < res.alpha.min()
        assert res.alpha.max() < hi
        assert klo < res.stiffness.min()
        assert res.stiffness.max() < khi


def test_fig3_limits_are_computed_from_the_runs_when_not_given(runs):
    # Without limits (and without the other runs), figure_3 simulates the two other cases.
    shared = paper_figures.fig3_limits([runs.fig3(c, "calibrated") for c in FIG3_CASES.values()])
    fig, _ = paper_figures.figure_3("medium", "calibrated", result=runs.fig3("medium", "calibrated"))
    ax_a, ax_k, _ = fig3_panels(fig)
    assert ax_a.get_ylim() == pytest.approx(shared["alpha"], rel=0, abs=0)
    assert ax_k.get_ylim() == pytest.approx(shared["k"], rel=0, abs=0)


def test_fig3_marks_the_equilibrium(runs):
    fig, _ = paper_figures.figure_3("high", "calibrated", result=runs.fig3("high", "calibrated"))
    ax_a, _, ax_p = fig3_panels(fig)
    alpha_star = runs.fig3("high", "calibrated").scenario.alpha_star
    star = [ln for ln in ax_a.get_lines() if ln.get_label().startswith("α* =")]
    assert len(star) == 1
    assert star[0].get_linestyle() == "--"
    assert np.all(np.asarray(star[0].get_ydata()) == alpha_star)
    assert "(equilibrium)" in star[0].get_label()
    assert "α*" in [t.get_text() for t in ax_a.texts]  # labelled on the line itself too
    assert any(lb.startswith("α* =") for lb in legend_labels(ax_p))


def test_phase_portrait_has_a_legend_with_start_end_stops_and_working_range(runs):
    fig, _ = paper_figures.figure_3("low", "calibrated", result=runs.fig3("low", "calibrated"))
    _, _, ax_p = fig3_panels(fig)
    labels = legend_labels(ax_p)
    for entry in ("start", "end", "hard stops", "working range"):
        assert entry in labels


def test_fig2a_legend_leaves_the_markers_at_the_working_range_free(paper):
    fig, _ = paper_figures.figure_2a(paper, "paper")
    ax = fig.axes[0]
    fig.canvas.draw()
    box = ax.get_legend().get_window_extent()
    markers = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert len(markers) == 6
    for ln in markers:
        x, y = ax.transData.transform((ln.get_xdata()[0], ln.get_ydata()[0]))
        assert not box.contains(x, y), (ln.get_xdata(), ln.get_ydata())


@pytest.mark.parametrize("name", ["fig7", "fig8"])
def test_stiffness_legend_and_adaptation_note_do_not_overlap(runs, name):
    res = runs.closed(name, "calibrated")
    fig, _ = (paper_figures.figure_7a if name == "fig7" else paper_figures.figure_8)("calibrated", result=res)
    ax_k = next(ax for ax in fig.axes if ax.get_ylabel() == "joint stiffness K [Nm/rad]")
    (note,) = [t for t in ax_k.texts if t.get_text().startswith("adaptation: max K*_S")]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    assert not note.get_window_extent(renderer).overlaps(ax_k.get_legend().get_window_extent(renderer))


def test_fig7b_separates_position_and_muscle_activations(runs):
    fig, _ = paper_figures.figure_7b("calibrated", result=runs.closed("fig7", "calibrated"))
    assert len(fig.axes) == 2
    top, bottom = fig.axes
    top_labels = {ln.get_label() for ln in top.get_lines()}
    bottom_labels = {ln.get_label() for ln in bottom.get_lines()}
    assert top_labels == {"a_α,1 (extensor)", "a_α,2 (flexor)"}
    assert {"a_K (co-activation, both)", "a1 = sat(a_α,1 + a_K), M1", "a2 = sat(a_α,2 + a_K), M2"} == bottom_labels
    assert set(legend_labels(top)) == top_labels
    assert set(legend_labels(bottom)) == bottom_labels


@pytest.fixture(scope="module")
def fig8_figures(runs):
    return {
        gains: paper_figures.figure_8("calibrated", gains, runs.closed("fig8", "calibrated", gains))[0]
        for gains in ("sample-sum", "paper")
    }


@pytest.mark.parametrize("gains", ["sample-sum", "paper"])
def test_fig8_draws_the_muscle_activations_in_0_1(fig8_figures, gains):
    lines = lines_by_label(fig8_figures[gains])
    a1 = lines["a1 = sat(a_α,1 + a_K), M1"]
    a2 = lines["a2 = sat(a_α,2 + a_K), M2"]
    for ln in (a1, a2):
        y = np.asarray(ln.get_ydata())
        assert y.min() >= 0.0
        assert y.max() <= 1.0
    assert a1.axes.get_ylabel() == "muscle activation a [-]"


def test_fig8_labels_a_k_as_the_unsaturated_controller_output(fig8_figures):
    lines = lines_by_label(fig8_figures["paper"])
    ax = lines["a_K (PI output, both muscles)"].axes
    assert " ".join(ax.get_ylabel().split()) == "controller output a_K [-] (before saturation)"
    assert np.asarray(lines["a_K (PI output, both muscles)"].get_ydata()).min() < 0  # it does leave [0, 1]


def test_fig8_obstacle_is_drawn_over_its_window_only(fig8_figures):
    obstacle = lines_by_label(fig8_figures["sample-sum"])["obstacle"]
    x = np.asarray(obstacle.get_xdata())
    assert (x.min(), x.max()) == (2.0, 4.0)
    assert np.all(np.asarray(obstacle.get_ydata()) == -0.1)


def test_fig8_titles_name_the_gains(fig8_figures):
    titles = {gains: fig._suptitle.get_text() for gains, fig in fig8_figures.items()}
    assert titles["sample-sum"] != titles["paper"]
    assert "gains 'paper'" in titles["paper"]
    assert "gains 'sample-sum'" in titles["sample-sum"]


def test_every_ambiguity_figure_has_a_parameters_footer(runs):
    effects = ambiguity_effects(runs)
    assert {e.stem for e in effects} == set(AMBIGUITY_FIGURES)
    for effect in effects:
        fig = AMBIGUITY_FIGURES[effect.stem](**effect.drawing)
        footers = [t.get_text() for t in fig.texts if t.get_text().startswith("Parameters: ")]
        assert len(footers) == 1, effect.stem
        assert "V_max" in footers[0]


def test_svgs_keep_their_text_editable(tmp_path, paper):
    assert SAVE_STYLE["svg.fonttype"] == "none"
    fig, _ = paper_figures.figure_2a(paper, "paper")
    (svg,) = save_figure(fig, tmp_path / "fig2a", formats=("svg",))
    text = svg.read_text(encoding="utf-8")
    assert "Fig. 2a: muscle forces at full activation" in text  # a <text> element, not glyph paths
    assert 'id="DejaVuSans' not in text
