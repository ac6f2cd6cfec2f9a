"""Bad input raises SatconsError (a ValueError) whose message names the problem."""

import math

import numpy as np
import pytest

import satcons as sc

G = sc.Graph.path(4)
M = sc.SingleIntegrator(G, sc.Saturation(1.0))
X = [1.0, 2.0, 3.0, 4.0]

CASES = [
    (lambda: sc.Graph.from_edges(3, [(0, 3)]), "out of range"),
    (lambda: sc.Graph.from_edges(3, [(1, 1)]), "self-loop"),
    (lambda: sc.Graph.from_edges(3, [(0, 1), (1, 0)]), "more than once"),
    (lambda: sc.Graph.from_edges(3, [(0, 1, -2.0)]), "weight -2"),
    (lambda: sc.Graph.from_edges(3, [(0, 1, float("nan"))]), "weight NaN"),
    (lambda: sc.Graph.from_edges(0, []), "no agents"),
    (lambda: sc.Graph.from_edges(3, [(0, -1)]), "non-negative"),
    (lambda: sc.Graph.from_adjacency(np.array([[0, 1], [2, 0]]), directed=False), "not symmetric"),
    (lambda: sc.Graph.from_adjacency(np.ones((2, 3))), "square"),
    (lambda: sc.Graph.ring(4, k=2), "2k < n"),
    (lambda: sc.Saturation(0.0), "s[0] = 0"),
    (lambda: sc.Saturation([1.0, float("nan")]), "s[1]"),
    (lambda: sc.AsymmetricSaturation(1.0, 1.0), "lo < hi"),
    (lambda: sc.SingleIntegrator(G, sc.Saturation([1.0, 2.0])), "length 2, expected 4"),
    (lambda: sc.Schedule(2, [sc.Segment(1.0, [(0, 1, sc.Sine(1.0, 2.0))])]), "goes negative"),
    (lambda: sc.Schedule(2, [sc.Segment(-1.0, [(0, 1, 1.0)])]), "duration"),
    (lambda: sc.simulate(M, [1.0, 2.0, 3.0], (0, 1)), "x0 has length 3, expected 4"),
    (lambda: sc.simulate(M, [1.0, math.nan, 3.0, 4.0], (0, 1)), "x0[1] is not finite"),
    (lambda: sc.simulate(M, X, (1, 0)), "t_span"),
    (lambda: sc.simulate(M, X, (0, math.inf)), "finite"),
    (lambda: sc.simulate(M, X, (0, 1), rtol=-1), "rtol"),
    (lambda: sc.simulate(M, X, (0, 1), atol=math.nan), "atol"),
    (lambda: sc.simulate(M, X, (0, 1), max_steps=0), "max_steps"),
    (lambda: sc.simulate(M, X, (0, 1), t_eval=[0.5, 0.2]), "increasing"),
    (lambda: sc.simulate(M, X, (0, 1), t_eval=[2.0]), "span"),
    (lambda: sc.simulate(M, X, (0, 1), t_eval=np.linspace(0, 1, 10**6), memory_budget=10**6), "bytes"),
    (lambda: sc.simulate(M, [[1, 2], [3, 4]], (0, 1)), "1-D"),
    (lambda: sc.simulate(M, X, (0, 1), rtol="tight"), "rtol"),
    (lambda: sc.simulate("not a model", X, (0, 1)), "SingleIntegrator"),
    (lambda: sc.predict(M, [1.0] * 5), "length 5"),
    (lambda: sc.sweep(M, np.zeros((3, 5)), (0, 1), progress=False), "shape"),
    (lambda: sc.DoubleIntegrator(G, "strong"), "Saturation"),
]


@pytest.mark.parametrize("make, words", CASES, ids=[w for _, w in CASES])
def test_bad_input_is_a_clear_satcons_error(make, words):
    with pytest.raises(sc.SatconsError) as e:
        make()
    assert isinstance(e.value, ValueError)
    assert words.lower() in str(e.value).lower(), str(e.value)
