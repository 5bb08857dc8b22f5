"""Parameter validation, presets and key paths."""

import math

import pytest

import antagonist as ag
from antagonist.model.paper import TABLE_2


def muscle(**changes):
    return ag.MuscleParams(**{**TABLE_2["M1"], **changes})


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("w_l0", -0.08, "MuscleParams.w_l0: must be > 0 [m], got -0.08"),
        ("f_max", math.nan, "MuscleParams.f_max: must be > 0 [N], got nan"),
        ("v_max", math.inf, "MuscleParams.v_max: must be > 0 [m/s], got inf"),
        ("n_n", 0.5, "MuscleParams.n_n: must be >= 1, got 0.5"),
        ("k_v", "5", "MuscleParams.k_v: must be > 0, got '5' (not a number)"),
        ("k_p", True, "MuscleParams.k_p: must be >= 0, got True (not a number)"),
    ],
)
def test_muscle_validation_names_field_and_range(field, value, message):
    with pytest.raises(ag.ValidationError) as err:
        muscle(**{field: value})
    assert str(err.value) == message


def test_joint_validation():
    with pytest.raises(ag.ValidationError, match=r"JointParams.mass: must be >= 0 \[kg\], got -1"):
        ag.JointParams(mass=-1.0)
    with pytest.raises(ag.ValidationError, match="alpha_max: must be > alpha_min"):
        ag.JointParams(alpha_min=0.5, alpha_max=0.1)
    with pytest.raises(ag.ValidationError, match="gravity: must be true or false"):
        ag.JointParams(gravity="yes")


def test_parameters_are_frozen_and_ints_become_floats(paper):
    m = muscle(f_max=800)
    assert isinstance(m.f_max, float)
    with pytest.raises(AttributeError):
        paper.joint.radius = 0.1


def test_presets(paper, calibrated):
    assert paper.extensor.v_max == 150.0
    assert calibrated.extensor.v_max == calibrated.flexor.v_max
    assert calibrated.extensor.v_max == pytest.approx(9.26, abs=0.01)
    # Nothing else differs.
    assert calibrated.replace({"extensor.v_max": 150.0, "flexor.v_max": 150.0}) == paper
    with pytest.raises(ag.ValidationError, match="params: unknown preset 'fast'; choose one of: paper, calibrated"):
        ag.preset("fast")


def test_key_paths(paper):
    p = ag.replace_path(paper, "joint.limits.stiffness", 1e4)
    assert p.joint.limits.stiffness == 1e4
    assert paper.joint.limits.stiffness != 1e4
    with pytest.raises(ag.ValidationError, match=r"extensor.vmax: unknown parameter; known here: l_off"):
        ag.replace_path(paper, "extensor.vmax", 1.0)
    with pytest.raises(ag.ValidationError, match=r"^flexor.f_max: must be > 0 \[N\], got -3"):
        ag.replace_path(paper, "flexor.f_max", -3)
    with pytest.raises(ag.ValidationError, match="names a group of parameters"):
        ag.replace_path(paper, "joint.limits", 3.0)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda p: ag.joint_stiffness(p, 0.0, 0.0, 1.5, 0.0), r"a1: must be in \[0, 1\], got 1.5"),
        (lambda p: ag.net_torque(p, 0.0, 0.0, 0.2, [0.1, -0.2]), r"a2: must be in \[0, 1\], got -0.2 at index \(1,\)"),
        (lambda p: ag.net_torque(p, math.nan, 0.0, 0.2, 0.2), r"alpha: must be finite \[rad\], got nan"),
        (lambda p: ag.solve_equilibrium(p, -0.4, a1=0.5, load_mass=-3), r"load_mass: must be >= 0 \[kg\], got -3"),
        (lambda p: ag.solve_equilibrium(p, -0.4, a1=0.5, a2=0.5), "give exactly one of a1 and a2"),
        (lambda p: ag.linearize(p, -0.4, 0.5, 1.01), r"a2: must be in \[0, 1\]"),
        (lambda p: ag.gravity_torque(p, 0.0, load_mass=-1.0), r"load_mass: must be >= 0 \[kg\]"),
        (lambda p: ag.solve_coactivation(p, 0.0, math.nan), r"stiffness: must be finite \[Nm/rad\]"),
    ],
)
def test_api_rejects_bad_inputs(paper, call, message):
    with pytest.raises(ag.ValidationError, match=message):
        call(paper)
