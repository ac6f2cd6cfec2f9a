"""hypothesis: valid inputs give results that keep the invariants; invalid
ones raise SatconsError; nothing else is ever raised."""

import math

import numpy as np
import pytest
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
        # The storage function may rise by no more than the local error allows
        # (and round-off, which is all there is at rtol = 0).
        with np.errstate(over="ignore"):
            scale = 1.0 + float(np.sum(np.square(np.asarray(x0, dtype=float))))
        allowed = 10 * (rtol + 1e-14) * scale
        assert res.invariants.get("storage increase", 0.0) <= allowed
    if p.theorem is not None:
        assert abs(p.decision_value - float(np.mean(x0))) < 1e-12


# Values of every kind a careless caller passes: wrong types, numbers that
# look right but are not (bools, strings of numbers, 2.7 steps), containers,
# arrays of the wrong dtype.
junk = st.one_of(
    st.none(), st.booleans(), st.just(np.bool_(True)), st.text(max_size=4), st.binary(max_size=4),
    st.sampled_from(["no", "yes", "1e-6", "3", "", "nan"]),
    st.integers(-2**70, 2**70), st.floats(), st.complex_numbers(max_magnitude=10),
    st.just(2.7), st.just(np.float64(np.nan)), st.just(np.int64(-3)), st.just(object()),
    st.lists(st.one_of(st.floats(-5, 5), st.text(max_size=2), st.booleans(), st.none()), max_size=5),
    st.just({"a": 1}), st.just([[1.0, 2.0], [3.0]]), st.just(np.ones(3, dtype=complex)),
    st.just(np.array(["1", "2", "3"])), st.just(np.ones((2, 3))), st.just(np.ones(3, dtype=bool)),
    st.just(np.array([1, 2, 3], dtype="datetime64[s]")), st.just(sc.Graph.path(3)),
)

M3 = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))
D3 = sc.DoubleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
SIMULATE = dict(model=M3, x0=[0.5, -0.2, 0.1], t_span=(0.0, 1.0), rtol=1e-6, atol=1e-9, t_eval=None,
                dense_output=False, max_steps=1000, steady_tol=None, locate_kinks=None, first_step=None,
                max_step=None, strict_invariants=None, energy_balance=False, memory_budget=None)
SWEEP = dict(model=M3, x0s=np.array([[0.5, -0.2, 0.1], [2.0, 1.0, 3.0]]), t_span=(0.0, 1.0), rtol=1e-6,
             atol=1e-9, max_steps=1000, locate_kinks=None, consensus_tol=1e-6, threads=None, progress=False,
             client=None, chunk_size=None)


def _only_satcons_errors(f, kwargs):
    try:
        f(**kwargs)
    except sc.SatconsError:
        pass


@settings(max_examples=400, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(sorted(SIMULATE)), junk)
def test_simulate_with_a_wrong_argument_raises_only_satcons_errors(name, value):
    # One argument wrong at a time, the others valid and the run short.
    kwargs = dict(SIMULATE, **{name: value})
    _only_satcons_errors(sc.simulate, kwargs)
    _only_satcons_errors(sc.predict, {"model": kwargs["model"], "x0": kwargs["x0"]})


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(sorted(SWEEP)), junk)
def test_sweep_with_a_wrong_argument_raises_only_satcons_errors(name, value):
    _only_satcons_errors(sc.sweep, dict(SWEEP, **{name: value}))


@settings(max_examples=200, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(junk, junk)
def test_predict_and_state_helpers_with_wrong_arguments_raise_only_satcons_errors(model, x):
    for m in (model, M3, D3):
        _only_satcons_errors(sc.predict, {"model": m, "x0": x})
    for f in (sc._satcons._predict, sc._satcons._spread, sc._satcons._decision_value):
        for m in (model, M3):
            _only_satcons_errors(f, {"model": m, ("x0" if f is sc._satcons._predict else "x"): x})


@pytest.mark.parametrize("kw, name", [
    (dict(dense_output="no"), "dense_output"), (dict(dense_output=1), "dense_output"),
    (dict(max_steps=2.7), "max_steps"), (dict(max_steps=True), "max_steps"), (dict(max_steps="10"), "max_steps"),
    (dict(max_steps=2**70), "max_steps"), (dict(energy_balance="yes"), "energy_balance"),
    (dict(locate_kinks="no"), "locate_kinks"), (dict(locate_kinks=0), "locate_kinks"),
    (dict(rtol="1e-6"), "rtol"), (dict(rtol=True), "rtol"), (dict(atol=np.bool_(False)), "atol"),
    (dict(first_step="0.1"), "first_step"), (dict(max_step=[1.0]), "max_step"),
    (dict(steady_tol=True), "steady_tol"), (dict(strict_invariants="1e-9"), "strict_invariants"),
    (dict(memory_budget=1.5e9), "memory_budget"), (dict(memory_budget=-1), "memory_budget"),
    (dict(t_span=("0", "1")), "t_span"), (dict(t_span=(True, 2)), "t_span"), (dict(t_span="01"), "t_span"),
    (dict(x0=[True, False, True]), "x0"), (dict(x0=["1", "2", "3"]), "x0"), (dict(x0=[1j, 2, 3]), "x0"),
    (dict(x0=[1, None, 3]), "x0"), (dict(t_eval=[True]), "t_eval"), (dict(t_eval=["0.5"]), "t_eval"),
    (dict(model=sc.Graph.path(3)), "model"),
])
def test_simulate_refuses_silent_coercions_naming_the_argument(kw, name):
    with pytest.raises(sc.SatconsError, match=name):
        sc.simulate(**dict(SIMULATE, **kw))


@pytest.mark.parametrize("model, x, name", [
    ("m", [1.0, 2.0, 3.0], "model"), (sc.Graph.path(3), [1.0, 2.0, 3.0], "model"),
    (M3, [True, False, True], "x0"), (M3, "abc", "x0"), (M3, [[1.0, 2.0, 3.0]], "x0"), (M3, None, "x0"),
    (M3, [1.0, 2.0], "x0"),
])
def test_predict_refuses_wrong_models_and_states(model, x, name):
    with pytest.raises(sc.SatconsError, match=name):
        sc.predict(model, x)


@pytest.mark.parametrize("f", ["_spread", "_decision_value"])
def test_state_helpers_name_their_arguments(f):
    g = getattr(sc._satcons, f)
    with pytest.raises(sc.SatconsError, match="model"):
        g("m", np.zeros(3))
    with pytest.raises(sc.StateError, match="x has dtype"):
        g(M3, ["1.0", "2.0", "3.0"])
    with pytest.raises(sc.StateError, match="x has length 4, expected 3"):
        g(M3, np.zeros(4))
