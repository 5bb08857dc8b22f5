"""The figure ``antagonist run`` draws for an arm scenario: hand path, joint angles, activations."""

from __future__ import annotations

import numpy as np

from antagonist.model.arm.parameters import MUSCLE_NAMES
from antagonist.viz.canvas import subplots

__all__ = ["draw_arm_run"]

_MM = 1e3


def draw_arm_run(signals: dict, *, target=None, title: str = ""):
    """Three panels from an arm run's ``signals`` (:meth:`~antagonist.engine.arm_results.ArmScenarioResult.signals`).

    Hand path [mm] relative to the start, with the straight path to ``target`` (the hand's
    end point [m], or None); q1(t), q2(t) [deg]; the six activations over time.
    """
    fig, (ax_h, ax_q, ax_a) = subplots(1, 3, figsize=(14, 4.4), constrained_layout=True)
    t = signals["time"]
    x0, y0 = signals["hand_x"][0], signals["hand_y"][0]
    ax_h.plot((signals["hand_x"] - x0) * _MM, (signals["hand_y"] - y0) * _MM, color="tab:blue", lw=1.2, label="hand")
    ax_h.plot([0.0], [0.0], "k+", ms=9, label="start")
    if target is not None:
        dx, dy = (target[0] - x0) * _MM, (target[1] - y0) * _MM
        ax_h.plot([0.0, dx], [0.0, dy], ":", color="0.4", lw=1.0, label="straight path")
        ax_h.plot([dx], [dy], "o", mfc="none", mec="k", ms=9, label="target")
    ax_h.set_aspect("equal", adjustable="datalim")
    ax_h.set_xlabel("hand x from start [mm]")
    ax_h.set_ylabel("hand y from start [mm]")
    ax_h.set_title("hand path", fontsize=10)
    ax_h.legend(loc="best", fontsize=7)
    ax_q.plot(t, np.degrees(signals["q1"]), color="tab:blue", label="shoulder q1")
    ax_q.plot(t, np.degrees(signals["q2"]), color="tab:orange", label="elbow q2")
    ax_q.set_xlabel("time [s]")
    ax_q.set_ylabel("joint angle [deg]")
    ax_q.set_title("joint angles", fontsize=10)
    ax_q.legend(loc="best", fontsize=7)
    for m in MUSCLE_NAMES:
        ax_a.plot(t, signals[f"a_{m}"], lw=1.0, label=m.replace("_", " "))
    ax_a.set_xlabel("time [s]")
    ax_a.set_ylabel("activation [0-1]")
    ax_a.set_title("muscle activations", fontsize=10)
    ax_a.legend(loc="best", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig
