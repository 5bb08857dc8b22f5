import numpy as np
import pytest

import antagonist as ag
from antagonist.cli import main


@pytest.fixture(scope="session")
def paper():
    return ag.preset("paper")


@pytest.fixture(scope="session")
def calibrated():
    return ag.preset("calibrated")


@pytest.fixture
def rng():
    # Fixed seed: every test run draws the same points.
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def reproduction_dir(tmp_path_factory):
    """One `antagonist reproduce` run, shared by test_reproduce and test_regression (it takes
    most of a minute); tests only read it."""
    out = tmp_path_factory.mktemp("reproduction")
    assert main(["reproduce", "--out", str(out)]) == 0
    return out
