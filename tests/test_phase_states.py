"""Phase portraits of any two states of the declared system."""

import numpy as np
import pytest

import antagonist as ag
from antagonist.analysis.phase import scenario_phase_portrait
from antagonist.model.activation_dynamics import activation_rate_kernel

FIG3 = ("fig3-low", "fig3-medium", "fig3-high")


def _scenario(name="fig3-high", dynamics="none"):
    sc = ag.load_scenario(f"scenarios/{name}.toml")
    if dynamics != "none":
        sc = sc.replace(plant=sc.plant.replace({"activation_dynamics.model": dynamics}))
    return sc


@pytest.mark.parametrize("name", FIG3)
def test_alpha_omega_portrait_equals_phase_portrait(name):
    sc = _scenario(name)
    ranges = {"alpha_range": (-1.2, 1.4), "omega_range": (-8.0, 8.0), "n": (21, 17)}
    old = scenario_phase_portrait(sc, **ranges)
    new = ag.phase_portrait_states(sc, "alpha", "omega", ranges["alpha_range"], ranges["omega_range"], n=ranges["n"])
    np.testing.assert_array_equal(new.x, old.alpha)
    np.testing.assert_array_equal(new.y, old.omega)
    np.testing.assert_array_equal(new.dx, old.d_alpha)
    np.testing.assert_array_equal(new.dy, old.d_omega)
    assert new.dx.shape == (17, 21)
    assert new.units["alpha"] == "rad"


@pytest.mark.parametrize("model", ["first_order", "degroote2016"])
def test_activation_portrait_rates(model):
    sc = _scenario(dynamics=model)
    ac = sc.plant.activation_dynamics.constants()
    p = ag.phase_portrait_states(sc, "a1", "alpha", (0.0, 1.0), (-0.8, 0.6), n=(11, 9), at={"omega": 0.5})
    assert p.state_names == ("alpha", "omega", "a1", "a2")
    u1 = sc.activation.a1[0]
    expected = np.array([[activation_rate_kernel(u1, a, ac) for a in p.x] for _ in p.y])
    np.testing.assert_array_equal(p.dx, expected)
    np.testing.assert_array_equal(p.dy, 0.5)  # dα/dt = ω, held
    # dω/dt with the activations as states: a1 on the grid, a2 held at u2.
    aa, yy = np.meshgrid(p.x, p.y)
    acc = ag.angular_acceleration(sc.plant, yy, 0.5, aa, sc.activation.a2[0], -15.0 * 0.35, 3.0)
    np.testing.assert_allclose(p.rates[:, :, 1], acc, rtol=1e-13, atol=1e-12)


def test_portrait_arguments():
    sc = _scenario(dynamics="first_order")
    with pytest.raises(ag.ValidationError, match="x_name"):
        ag.phase_portrait_states(sc, "beta", "alpha", (0, 1), (0, 1))
    with pytest.raises(ag.ValidationError, match="differ"):
        ag.phase_portrait_states(sc, "alpha", "alpha", (0, 1), (0, 1))
    with pytest.raises(ag.ValidationError, match="increasing"):
        ag.phase_portrait_states(sc, "a1", "alpha", (1, 0), (0, 1))
    with pytest.raises(ag.ValidationError, match="at least 2"):
        ag.phase_portrait_states(sc, "a1", "alpha", (0, 1), (0, 1), n=(1, 5))
    with pytest.raises(ag.ValidationError, match="a1"):
        ag.phase_portrait_states(_scenario(), "a1", "alpha", (0, 1), (0, 1))
