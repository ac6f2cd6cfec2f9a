import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import satcons as sc


def test_theorem_3_1_and_limits():
    g = sc.Graph.complete(4)
    p = sc.predict(sc.SingleIntegrator(g, sc.Saturation(1.0)), [0.5, -0.2, 0.3, 1.0])
    assert (p.theorem, p.consensus) == ("3.1", True) and p.decision_value == pytest.approx(0.4)
    # Boundary counts as consensus.
    assert sc.predict(sc.SingleIntegrator(g, sc.Saturation(1.0)), [2.0, 0.0, 1.0, 1.0]).consensus
    p = sc.predict(sc.SingleIntegrator(g, sc.Saturation([1, 2, 3, 4])), [6.0, 2.0, 0.0, 0.0])
    assert p.consensus is False
    np.testing.assert_allclose(p.limit, [5.0, 1.0, 1.0, 1.0])   # N*mean - (N-1)*s_min = 8 - 3
    p = sc.predict(sc.SingleIntegrator(g, sc.Saturation(1.0)), [6.0, 2.0, 0.5, -0.5])
    assert np.isnan(p.limit[[0, 1]]).all() and (p.limit[[2, 3]] == 1.0).all()


def test_theorems_4_1_and_4_2(paper_schedule):
    x = [5.3, -1.6, 3.8, -2.5]
    assert sc.predict(sc.SingleIntegrator(paper_schedule, sc.Saturation(1.0)), x).theorem == "4.1"
    p = sc.predict(sc.SingleIntegrator(paper_schedule, sc.Saturation([1, 2, 3, 4])), x)
    assert p.theorem == "4.2" and p.consensus is False
    np.testing.assert_allclose(p.limit, [2, 1, 1, 1])
    touching = sc.Schedule(2, [sc.Segment(1.0, [(0, 1, sc.Sine(1.0, 1.0))])], periodic=True)
    p = sc.predict(sc.SingleIntegrator(touching, sc.Saturation([1.0, 2.0])), [3.0, 0.0])
    assert p.theorem is None and "Assumption 4.2" in p.reason


def test_theorems_5_1_and_5_2(paper_directed):
    d = sc.DoubleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
    p = sc.predict(d, [0, 1, 2, 0.5, 1.0, -0.3])
    assert (p.theorem, p.consensus) == ("5.1", True) and p.decision_value == pytest.approx(0.4)
    m = sc.SingleIntegrator(paper_directed, sc.Saturation(1.0))
    x = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 0.2])
    p = sc.predict(m, x)
    assert p.theorem == "5.2" and p.decision_value == pytest.approx(paper_directed.left_null_vector() @ x)


def test_asymmetric_and_no_theorem():
    g = sc.Graph.path(3)
    p = sc.predict(sc.SingleIntegrator(g, sc.AsymmetricSaturation([-1, -2, -1], [2, 3, 0.5])), [0.1, 0.2, 0.3])
    assert (p.theorem, p.consensus) == ("3.1-asym", True)
    split = sc.Graph.from_edges(4, [(0, 1), (2, 3)])
    p = sc.predict(sc.SingleIntegrator(split, sc.Saturation(1.0)), [1, 2, 3, 4])
    assert p.theorem is None and p.consensus is None and "not connected" in p.reason
    p = sc.predict(sc.DoubleIntegrator(g, sc.Saturation([1, 2, 3])), [0] * 6)
    assert p.theorem is None


def test_paper_section_6_4(paper_directed):
    """p . x0 = 0.3455 predicts consensus on 0.3455; -1.8450 predicts none."""
    m = sc.SingleIntegrator(paper_directed, sc.Saturation(1.0))
    p = paper_directed.left_null_vector()
    base = np.array([3.0, -4.0, 1.0, 2.0, -2.5, 0.5])
    for target, ok in ((0.3455, sc.Verdict.CONSENSUS), (-1.8450, sc.Verdict.NO_CONSENSUS)):
        x0 = base + (target - p @ base)
        pred = sc.predict(m, x0)
        assert pred.consensus is bool(ok) and pred.decision_value == pytest.approx(target)
        res = sc.simulate(m, x0, (0, 60), rtol=1e-9, atol=1e-11)
        assert res.consensus(1e-4) is ok
        assert res.decision_value() == pytest.approx(target, abs=1e-12)


def test_huge_states_give_one_verdict_for_every_order():
    import itertools

    m = sc.SingleIntegrator(sc.Graph.path(4), sc.Saturation(1.0))
    seen = set()
    for x0 in set(itertools.permutations([1.7e308, 1.7e308, -1.7e308, -1.7e308])):
        p = sc.predict(m, list(x0))
        seen.add((p.consensus, p.decision_value))
    assert seen == {(True, 0.0)}
    # Double integrators: the velocities' mean, likewise.
    d = sc.DoubleIntegrator(sc.Graph.path(4), sc.Saturation(1.0))
    for v in ([1.7e308, 1.7e308, -1.7e308, -1.7e308], [1.7e308, -1.7e308, -1.7e308, 1.7e308]):
        p = sc.predict(d, [0.0, 1.0, 2.0, 3.0] + v)
        assert (p.consensus, p.decision_value) == (True, 0.0), p.reason


def test_a_limit_beyond_the_doubles_is_said_not_inf():
    m = sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation([1.0, 2.0, 3.0]))
    p = sc.predict(m, [1.7e308, 1.6e308, 1.5e308])
    assert p.consensus is False and p.decision_value == 1.6e308
    assert np.isnan(p.limit[0]) and not np.isinf(p.limit).any()
    assert "beyond the range of doubles" in p.reason


def test_the_verdict_is_exact_at_the_level():
    # The mean 1 + eps/3 rounds to 1.0 = s but exceeds it.
    m = sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
    p = sc.predict(m, [1.0, 1.0, 1.0 + np.finfo(float).eps])
    assert p.decision_value == 1.0 and p.consensus is False


_finite = st.one_of(
    st.floats(-1.7e308, 1.7e308, allow_nan=False, allow_infinity=False),
    st.floats(-3.0, 3.0),
    st.sampled_from([1.7e308, -1.7e308, 5e-324, 0.0]),
)


@settings(max_examples=150, deadline=None)
@given(x0=st.lists(_finite, min_size=2, max_size=9), data=st.data())
def test_predictions_do_not_depend_on_the_order_of_x0(x0, data):
    order = data.draw(st.permutations(range(len(x0))))
    y0 = [x0[i] for i in order]
    n = len(x0)
    for model in (
        sc.SingleIntegrator(sc.Graph.complete(n), sc.Saturation(1.0)),
        sc.SingleIntegrator(sc.Graph.complete(n), sc.AsymmetricSaturation(-1.0, 2.0)),
        sc.DoubleIntegrator(sc.Graph.complete(n), sc.Saturation(1.0)),
    ):
        double = model.dim == 2 * n
        a = sc.predict(model, x0 + x0 if double else x0)
        b = sc.predict(model, x0 + y0 if double else y0)
        assert (a.consensus, a.decision_value) == (b.consensus, b.decision_value)
        assert a.decision_value is not None and math.isfinite(a.decision_value)
