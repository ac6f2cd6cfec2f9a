"""hypothesis: valid inputs give results that keep the invariants; invalid
ones raise SatconsError; nothing else is ever raised."""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import satcons as sc

floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5))
weights = st.one_of(st.floats(0.1, 5.0), floats)


@st.composite
def edge_lists(draw):
    n = draw(st.integers(0, 8))
    edges = draw(st.lists(st.tuples(st.integers(-1, 9), st.integers(-1, 9), weights), max_size=16))
    return n, edges, draw(st.booleans())


@st.composite
def levels(draw, n):
    kind = draw(st.sampled_from(["sym", "het", "asym", "smooth", "id", "bad"]))
    if kind == "sym":
        return sc.Saturation(draw(st.floats(0.2, 5.0)))
    if kind == "het":
        return sc.Saturation(draw(st.lists(st.floats(0.2, 5.0), min_size=n, max_size=n)))
    if kind == "asym":
        lo = draw(st.floats(-5.0, -0.1))
        return sc.AsymmetricSaturation(lo, lo + draw(st.floats(0.2, 6.0)))
    if kind == "smooth":
        return sc.SmoothSaturation(draw(st.floats(0.2, 5.0)))
    if kind == "id":
        return sc.Identity()
    return draw(st.sampled_from([0.0, -1.0, math.nan, [1.0, -2.0], "s"]))


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(edge_lists())
def test_graph_construction_only_raises_satcons_errors(case):
    n, edges, directed = case
    try:
        g = sc.Graph.from_edges(n, edges, directed=directed)
    except sc.SatconsError:
        return
    assert g.n == n and g.num_edges == len(edges)
    L = g.laplacian()
    np.testing.assert_allclose(L.sum(axis=1), 0, atol=1e-12)


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_simulate_and_predict_only_raise_satcons_errors(data):
    n = data.draw(st.integers(2, 7))
    g = sc.Graph.erdos_renyi(n, data.draw(st.floats(0.0, 1.0)), seed=data.draw(st.integers(0, 100)))
    try:
        sat = data.draw(levels(n))
        if not isinstance(sat, (sc.Saturation, sc.AsymmetricSaturation, sc.SmoothSaturation, sc.Identity)):
            sat = sc.Saturation(sat)
        m = sc.SingleIntegrator(g, sat)
    except sc.SatconsError:
        return
    x0 = data.draw(st.one_of(
        st.lists(st.floats(-10, 10), min_size=n, max_size=n),
        st.lists(floats, min_size=0, max_size=n + 1),
    ))
    t1 = data.draw(st.one_of(st.floats(0.1, 20.0), floats))
    rtol = data.draw(st.one_of(st.just(1e-6), st.floats(1e-10, 1e-2), floats))
    try:
        p = sc.predict(m, x0)
        res = sc.simulate(m, x0, (0.0, t1), rtol=rtol, atol=1e-9, max_steps=20000)
    except sc.SatconsError:
        return
    assert res.t_final <= t1
    if res.success:
        assert res.invariants["sum x"] < 1e-12
        # The storage function may rise by no more than the local error allows.
        with np.errstate(over="ignore"):
            scale = 1.0 + float(np.sum(np.square(np.asarray(x0, dtype=float))))
        assert res.invariants.get("storage increase", 0.0) <= 10 * rtol * scale
    if p.theorem is not None:
        assert abs(p.decision_value - float(np.mean(x0))) < 1e-12
