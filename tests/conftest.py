import numpy as np
import pytest
from _support import elastic

from yieldgrasp import load_scenario, make_plan


@pytest.fixture(scope="session")
def paper():
    """The paper scenario on the elastic flex rod (the packaged one is plastic): the figures elastic tests pin down."""
    paper = elastic(load_scenario("paper"))
    assert not paper.plasticity.enabled and paper.simulation == load_scenario("paper-elastic").simulation
    return paper


@pytest.fixture(scope="session")
def paper_plastic():
    """The packaged paper (40 segments): the paper on the elasto-plastic fibre beam, loaded, unloaded, at rest."""
    return load_scenario("paper")


@pytest.fixture(scope="session")
def paper_plan(paper):
    return make_plan(paper)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
