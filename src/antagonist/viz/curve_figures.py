"""The curve families' figure: joint stiffness against co-activation, one line per family.

Draws what :mod:`antagonist.experiments.curve_families` computed; it solves nothing.
"""

from __future__ import annotations

from antagonist.viz.plotting import ALPHA_LABEL, K_LABEL, add_caption, pyplot

__all__ = ["draw_curve_families"]


def draw_curve_families(coactivation, stiffness, alpha, full_stiffness, *, alpha0: float, footer: str | None = None):
    """(a) K (9) against co-activation a1 = a2 at α = ``alpha0``, ω = 0; (b) K at a1 = a2 = 1 over α.

    ``stiffness`` and ``full_stiffness`` map each family's name to its K [Nm/rad] over
    ``coactivation`` [-] and ``alpha`` [rad].
    """
    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(10.0, 4.0), constrained_layout=True)
    for name, k in stiffness.items():
        left.plot(coactivation, k, label=name, lw=1.4)
        right.plot(alpha, full_stiffness[name], label=name, lw=1.4)
    left.set_xlabel("co-activation a1 = a2 [-]")
    left.set_ylabel(K_LABEL)
    left.set_title(f"(a) K against co-activation at α = {alpha0:g} rad, ω = 0", fontsize=9)
    right.axvline(alpha0, color="0.6", lw=0.8, ls=":")
    right.set_xlabel(ALPHA_LABEL)
    right.set_ylabel(K_LABEL)
    right.set_title("(b) K at full co-activation over the working range, ω = 0", fontsize=9)
    for ax in (left, right):
        ax.axhline(0.0, color="k", lw=0.6)
        ax.grid(alpha=0.3)
    left.legend(fontsize=7, title="curves", title_fontsize=7)
    if footer:
        add_caption(fig, footer)
    return fig
