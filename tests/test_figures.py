"""The paper's figures: drawn from library functions, labelled, not blank."""

import matplotlib.image as mpimg
import numpy as np
import pytest

import antagonist as ag
from antagonist.experiments import paper_figures as figures
from antagonist.viz.plotting import save_figure


def check_png(path):
    img = mpimg.imread(path)
    assert img.shape[0] > 300
    assert img.shape[1] > 300
    # Not blank: plenty of pixels differ from the background.
    assert np.mean(np.any(np.abs(img[..., :3] - img[0, 0, :3]) > 0.1, axis=-1)) > 0.02


def labels(fig):
    return [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes]


def test_figure_2a(tmp_path, paper):
    fig, data = figures.figure_2a(paper)
    assert ("joint angle α [rad]", "normalised muscle force F / F_max [-]") in labels(fig)
    # Full activation at alpha = 0: M1 at its optimum (1.0), M2 at 1 - (0.035/0.06)^2.
    i = np.argmin(np.abs(data["alpha"]))
    assert data["force_extensor_normalised"][i] == pytest.approx(1.0, abs=1e-5)
    assert data["force_flexor_normalised"][i] == pytest.approx(1 - (0.035 / 0.06) ** 2, abs=1e-4)
    (path,) = save_figure(fig, tmp_path / "fig2a")
    check_png(path)


def test_figure_2b_shows_the_discontinuity(tmp_path, paper):
    fig, data = figures.figure_2b(paper)
    assert ("joint angle α [rad]", "joint stiffness K [Nm/rad]") in labels(fig)
    assert data["alpha"].max() > 0.84
    k = data["stiffness_a1"]
    jump = np.abs(np.diff(k)).max()
    assert jump > 5.0  # the M2 edge near 0.833 rad
    path, _ = save_figure(fig, tmp_path / "fig2b", formats=("png", "svg"))
    check_png(path)
    assert (tmp_path / "fig2b.svg").stat().st_size > 1000


def test_figure_3(tmp_path):
    fig, data = figures.figure_3("high")
    got = labels(fig)
    assert ("time t [s]", "joint angle α [rad]") in got
    assert ("", "joint stiffness K [Nm/rad]") in got
    assert ("joint angle α [rad]", "angular velocity ω [rad/s]") in got
    assert data["alpha"][0] == 0.5
    (path,) = save_figure(fig, tmp_path / "fig3c")
    check_png(path)


def test_phase_portrait_field_matches_dynamics(paper):
    pp = ag.analysis.phase.phase_portrait(paper, 0.5, 0.6, load_torque=-5.25, load_mass=3.0, n=(5, 4))
    assert pp.d_omega.shape == (4, 5)
    j, i = 2, 3
    expected = ag.angular_acceleration(paper, pp.alpha[i], pp.omega[j], 0.5, 0.6, -5.25, 3.0)
    assert pp.d_omega[j, i] == expected
    assert pp.d_alpha[j, i] == pp.omega[j]
