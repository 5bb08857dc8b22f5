"""The presets: 'paper' as printed, 'calibrated' as the stored result of a fit that is re-run here."""

import pytest

import antagonist as ag
from antagonist.model.paper import TABLE_2
from antagonist.model.presets import CALIBRATED_V_MAX, CALIBRATION


def test_paper_preset_is_table_2(paper):
    assert paper.extensor.f_max == TABLE_2["M1"]["f_max"]
    assert paper.flexor.v_max == TABLE_2["M2"]["v_max"]
    assert paper.activation_dynamics.model == "none"


def test_stored_calibration_is_what_the_fit_gives(paper, calibrated):
    # The stored V_max must be the fit's own result: re-running the fit lands on it to the
    # optimiser's tolerance, and the stored value meets the B_max target of Table 1.
    fit = ag.calibrate(paper, **CALIBRATION)
    assert fit.success
    assert fit.values["extensor.v_max"] == pytest.approx(CALIBRATED_V_MAX, rel=1e-9)
    assert ag.max_viscosity(calibrated)[0] == pytest.approx(CALIBRATION["targets"]["max_viscosity"], rel=1e-9)
    assert calibrated.extensor.v_max == calibrated.flexor.v_max == CALIBRATED_V_MAX
    assert calibrated.replace({"extensor.v_max": paper.extensor.v_max, "flexor.v_max": paper.flexor.v_max}) == paper


def test_tip_mass_of_the_plant_equals_a_load_mass(calibrated):
    # The tip mass is part of the plant; a scenario's `load_mass` load adds to it. Both
    # spellings give the same run, bit for bit.
    as_load = ag.load_scenario("scenarios/fig3-high.toml")
    loads = tuple(ld for ld in as_load.loads if not isinstance(ld, ag.LoadMass))
    in_plant = as_load.replace(plant=as_load.plant.replace({"tip_mass": 3.0}), loads=loads)
    assert in_plant.load_mass == as_load.load_mass == 3.0
    assert (ag.simulate(in_plant).alpha == ag.simulate(as_load).alpha).all()
    heavy = calibrated.replace({"tip_mass": 3.0})
    assert ag.gravity_torque(heavy, 0.0) == ag.gravity_torque(calibrated, 0.0, load_mass=3.0)
    with pytest.raises(ag.ValidationError, match=r"^tip_mass: must be >= 0 \[kg\], got -1$"):
        calibrated.replace({"tip_mass": -1.0})
