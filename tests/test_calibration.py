"""The calibration behind the 'calibrated' preset, re-run with other targets."""

import pytest

import antagonist as ag


def test_viscosity_scales_inversely_with_v_max(paper):
    # At omega = 0 every F_V slope is proportional to 1/V_max, so B_max is too: a target of
    # 2 Nms/rad must give twice the V_max of the 4 Nms/rad target.
    free = [("extensor.v_max", "flexor.v_max")]
    fit4 = ag.calibrate(paper, {"max_viscosity": 4.0}, free)
    fit2 = ag.calibrate(paper, {"max_viscosity": 2.0}, free)
    assert fit4.success
    assert fit2.success
    assert fit2.values["extensor.v_max"] == pytest.approx(2 * fit4.values["extensor.v_max"], rel=1e-6)
    assert fit4.values["extensor.v_max"] == pytest.approx(150 * ag.max_viscosity(paper)[0] / 4.0, rel=1e-6)


def test_stiffness_and_viscosity_together(paper):
    fit = ag.calibrate(
        paper, {"max_stiffness": 35.0, "max_viscosity": 4.0}, free=["flexor.f_max", ("extensor.v_max", "flexor.v_max")]
    )
    assert fit.success
    assert ag.max_stiffness(fit.plant)[0] == pytest.approx(35.0, rel=1e-6)
    assert ag.max_viscosity(fit.plant)[0] == pytest.approx(4.0, rel=1e-6)
    assert fit.plant.flexor.f_max > paper.flexor.f_max


def test_bad_calibration_requests(paper):
    with pytest.raises(ag.ValidationError, match=r"targets\.max_damping: unknown metric"):
        ag.calibrate(paper, {"max_damping": 1.0}, ["extensor.v_max"])
    with pytest.raises(ag.ValidationError, match=r"extensor\.speed: unknown parameter"):
        ag.calibrate(paper, {"max_viscosity": 1.0}, ["extensor.speed"])
