import numpy as np
import pytest

import flexarm

# The paper's beam (AK96 section 3): aluminium bar 15.24 cm x 0.952 cm, 12 ft.
PAPER_BEAM = dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65)


@pytest.fixture
def paper_model():
    return flexarm.Model(**PAPER_BEAM, variant="paper")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
