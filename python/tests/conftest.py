import math

import numpy as np
import pytest

import satcons as sc
from satcons.paper import scenario_dir


@pytest.fixture
def paper_directed():
    """The directed graph of the paper's Fig. 9."""
    return sc.Graph.from_edges(
        6, [(0, 1, 1), (0, 2, 3), (1, 4, 2), (2, 3, 2), (3, 4, 4), (4, 0, 1), (4, 5, 1), (5, 2, 1)], directed=True
    )


@pytest.fixture
def paper_schedule():
    return sc.Schedule(4, [
        sc.Segment(3.0, [(0, 1, sc.Sine(3.0, 1.0))]),
        sc.Segment(3.0, [(0, 2, sc.Sine(2.0, -1.0, phase=math.pi / 2))]),
        sc.Segment(4.0, [(1, 3, sc.Sine(1.5, -1.0))]),
    ], periodic=True)


@pytest.fixture
def small_case():
    """The 50-agent benchmark case: the named problem ``fig2b`` of
    satcons-core's ``problems`` module (``problems::small_case``), which the
    Rust benches and tests and ``benches/compare.py`` use too: the paper's
    Section 6.1 graph ER(50, 0.08, seed 1135), s = 1, x0 uniform on [-10, 10]
    (seed 2024) shifted to mean 1.306. The scenario file ``fig2b.toml``
    builds the identical problem (a Rust test holds the two together)."""
    scn = sc.load_scenario(scenario_dir() / "fig2b.toml")
    assert scn.model.topology.edges() == sc.Graph.erdos_renyi(50, 0.08, seed=1135).edges()
    return scn.model, np.array(scn.x0)
