import math

import numpy as np
import pytest

import satcons as sc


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
    ], period=True)


@pytest.fixture
def small_case():
    """A 50-agent case: Section 6.1's graph, s = 1, mean x0 = 1.306."""
    g = sc.Graph.erdos_renyi(50, 0.08, seed=1135)
    x0 = np.random.default_rng(2024).uniform(-10, 10, 50)
    x0 += 1.306 - x0.mean()
    return sc.SingleIntegrator(g, sc.Saturation(1.0)), x0
