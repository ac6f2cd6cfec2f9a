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
    (lambda: sc.Graph.ring(0), "n = 0: a ring needs at least 3 agents"),
    (lambda: sc.simulate(M, X, (0, 1), max_steps=2**64), "max_steps: the integer 18446744073709551616 is beyond the signed 64-bit range"),
    (lambda: sc.simulate(M, X, (0, 1), atol=np.ones((2, 2))), "atol: expected a number"),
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
    # Agent indices and saturation arguments.
    (lambda: sc.Saturation([1.0, 2.0, 3.0]).bounds(5), "agent = 5: this saturation has agents 0..3"),
    (lambda: sc.Saturation([1.0, 2.0, 3.0]).kinks(3), "agents 0..3"),
    (lambda: sc.Saturation([1.0, 2.0, 3.0]).linear_region(2**70), "agent = 1180591620717411303424"),
    (lambda: sc.AsymmetricSaturation([-1.0, 0.0], 1.0).bounds(2), "agents 0..2"),
    (lambda: sc.SmoothSaturation([1.0, 2.0])(1.0, agent=2), "agents 0..2"),
    (lambda: sc.Saturation([1.0, 2.0]).antiderivative(1.0, agent=7), "agents 0..2"),
    (lambda: sc.Saturation(1.0).bounds(-1), "agent = -1 must be a non-negative integer"),
    (lambda: sc.Saturation(1.0).kinks(1.5), "agent must be an integer, got float"),
    (lambda: sc.Saturation(1.0).bounds("0"), "agent must be an integer, got str"),
    (lambda: sc.Saturation("1.0"), "levels must be a number or a 1-D sequence"),
    (lambda: sc.Saturation(2 + 1j), "levels must be a real number, got complex"),
    (lambda: sc.Saturation(True), "levels must be a real number, got bool"),
    (lambda: sc.Saturation(None), "got NoneType"),
    (lambda: sc.Saturation([1.0, [2.0]]), "levels[1] must be a real number, got list"),
    (lambda: sc.Saturation([1.0, "2"]), "levels[1] must be a real number, got str"),
    (lambda: sc.Saturation([1.0, 2.0, 3j]), "levels[2] must be a real number, got complex"),
    (lambda: sc.Saturation(np.array([1.0, 2.0], dtype=complex)), "dtype complex128"),
    (lambda: sc.Saturation(np.ones((2, 2))), "2-D array"),
    (lambda: sc.Saturation([]), "levels = []"),
    (lambda: sc.Saturation(10**400), "not representable as a float"),
    (lambda: sc.Saturation(b"12"), "got bytes"),
    (lambda: sc.Saturation({1.0, 2.0}), "got set"),
    (lambda: sc.Saturation(np.array([1.0, "a"], dtype=object)), "dtype object"),
    (lambda: sc.SmoothSaturation(np.array([])), "levels = []"),
    (lambda: sc.AsymmetricSaturation([], 1.0), "lo = []"),
    (lambda: sc.AsymmetricSaturation(-1.0, ["a"]), "hi[0] must be a real number"),
    (lambda: sc.AsymmetricSaturation([0.0, 2.0], [1.0, 1.0]), "agent 1 needs lo < hi"),
    (lambda: sc.Saturation(1.0)(1j), "x must be a real number"),
    (lambda: sc.Saturation(1.0)("a"), "x must be a real number"),
    (lambda: sc.Saturation(1.0)(np.array([1j, 2.0])), "x must be a real number"),
    (lambda: sc.Saturation([1.0, 2.0])([1.0, 2.0], agent=1), "agent applies to a single number"),
]


@pytest.mark.parametrize("make, words", CASES, ids=[w for _, w in CASES])
def test_bad_input_is_a_clear_satcons_error(make, words):
    with pytest.raises(sc.SatconsError) as e:
        make()
    assert isinstance(e.value, ValueError)
    assert words.lower() in str(e.value).lower(), str(e.value)


def _unpickle_edited(sat, **fields):
    """Rebuilds ``sat`` from its pickle with some JSON fields replaced."""
    import json

    from satcons import _satcons

    _, (kind, text) = sat.__reduce__()
    data = json.loads(text)
    data.update(fields)
    return _satcons._unpickle(kind, json.dumps(data))


@pytest.mark.parametrize(
    "sat, fields, words",
    [
        (sc.AsymmetricSaturation(-1.0, 2.0), {"lo": 3.0, "hi": 1.0}, "lo < hi"),
        (sc.AsymmetricSaturation([-1.0, 0.0], 2.0), {"lo": [-1.0, 0.0, 1.0], "hi": [2.0, 2.0]}, "length"),
        (sc.AsymmetricSaturation(-1.0, 2.0), {"lo": []}, "lo = []"),
        (sc.Saturation([1.0, 2.0]), {"levels": [1.0, -2.0]}, "s[1] = -2"),
        (sc.Saturation(1.0), {"levels": []}, "levels = []"),
        (sc.SmoothSaturation(1.0), {"levels": 0.0}, "s[0] = 0"),
        (sc.Saturation(1.0), {"levels": "a"}, "cannot unpickle"),
        (sc.Saturation(1.0), {"kind": "cubic"}, "cannot unpickle"),
    ],
)
def test_unpickled_saturations_are_validated(sat, fields, words):
    with pytest.raises(sc.SaturationError) as e:
        _unpickle_edited(sat, **fields)
    assert words in str(e.value), str(e.value)


def test_an_unpickled_valid_saturation_works():
    sat = _unpickle_edited(sc.AsymmetricSaturation(-1.0, 2.0), lo=-3.0)
    assert sat.bounds() == (-3.0, 2.0) and sat(5.0) == 2.0


def test_saturation_levels_count_against_the_memory_budget():
    sc.set_memory_budget(1000)
    try:
        for make in (
            lambda: sc.Saturation([1.0] * 1000),
            lambda: sc.SmoothSaturation(np.ones(1000)),
            lambda: sc.AsymmetricSaturation(np.zeros(1000), 1.0),
        ):
            with pytest.raises(sc.SatconsError, match="bytes"):
                make()
        assert sc.Saturation([1.0] * 10).n == 10
    finally:
        sc.set_memory_budget(None)


def test_numpy_scalars_and_ints_are_real_numbers():
    assert sc.Saturation(np.float32(2.0)).levels == 2.0
    assert sc.Saturation(3).bounds() == (-3.0, 3.0)
    assert list(sc.Saturation(np.array([1, 2])).levels) == [1.0, 2.0]
    assert sc.Saturation((1.0, np.int64(2))).bounds(np.int64(1)) == (-2.0, 2.0)
    assert sc.Saturation(range(1, 4)).n == 3


def test_weights_whose_degree_overflows_are_refused():
    with pytest.raises(sc.GraphError, match="agent 0 listens with sum to 1e308"):
        sc.Graph.from_edges(3, [(0, 1, 1e308), (1, 2, 1.0)])
    # Each agent's degree times 8 (the largest multiple the bounds take)
    # stays finite but agent 1's, which sums two weights.
    big = np.finfo(float).max
    with pytest.raises(sc.GraphError, match="agent 1"):
        sc.Graph.from_edges(3, [(1, 0, big / 16), (1, 2, big / 10)])
    assert sc.Graph.from_edges(2, [(0, 1, big / 16)]).lambda_max() < big


def test_a_huge_t_eval_is_refused_before_it_is_copied():
    m = sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
    old = sc.memory_budget()
    sc.set_memory_budget(10**8)
    try:
        # A broadcast view costs nothing until it is copied to float64.
        with pytest.raises(sc.SatconsError, match="t_eval has 100000000 entries"):
            sc.simulate(m, [1.0, 0.0, -1.0], (0, 1), t_eval=np.broadcast_to(0.5, 10**8))
        # A contiguous one: its output (a time and a state per point) cannot fit.
        with pytest.raises(sc.SatconsError, match="'t_eval' would need"):
            sc.simulate(m, [1.0, 0.0, -1.0], (0, 1), t_eval=np.linspace(0, 1, 4 * 10**6))
    finally:
        sc.set_memory_budget(old)


def test_byte_counts_in_messages_carry_a_unit():
    from satcons._repr import bytes_text

    assert bytes_text(512) == "512 bytes"
    assert bytes_text(160000800008) == "160000800008 bytes (149.0 GiB)"
    # The Rust core writes them the same way.
    with pytest.raises(sc.SatconsError, match=r"bytes \([0-9.]+ [KMGT]iB\)"):
        sc.simulate(M, X, (0, 1), t_eval=np.linspace(0, 1, 10**6), memory_budget=10**6)
