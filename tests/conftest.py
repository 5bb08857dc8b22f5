import numpy as np
import pytest

import antagonist as ag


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
