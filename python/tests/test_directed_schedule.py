"""Directed schedules and double integrators on schedules, from Python: the
fixed directed graph bit for bit, scipy's matrix exponentials, the balanced
average, predictions, sweeps and domains, pickles and bad input."""

import math
import pickle

import numpy as np
import pytest
from scipy.linalg import expm

import satcons as sc

DIGRAPH = [(3, 0, 1.5), (0, 1, 2.0), (2, 3, 0.5), (1, 2, 1.0), (0, 2, 1.0), (4, 3, 0.75), (3, 4, 3.0)]


def ring(n, w=1.0, back=False):
    return [((k + 1) % n, k, w) if back else (k, (k + 1) % n, w) for k in range(n)]


def balanced():
    """A one-way 6-ring, then the other way with a sinusoid, then two 3-cycles."""
    wave = sc.Sine(1.5, 1.0, omega=2.0, phase=0.3)
    return sc.Schedule(6, [
        sc.Segment(1.0, ring(6, 2.0)),
        sc.Segment(1.5, [(i, j, wave) for i, j, _ in ring(6, back=True)]),
        sc.Segment(0.5, [(0, 2, 1.0), (2, 4, 1.0), (4, 0, 1.0), (1, 3, 0.5), (3, 5, 0.5), (5, 1, 0.5)]),
    ], periodic=True, directed=True)


def unbalanced():
    return sc.Schedule(3, [sc.Segment(1.0, [(0, 1, 1.0), (1, 2, 1.0)]),
                           sc.Segment(1.0, [(2, 0, sc.Sine(1.0, 0.5))])], periodic=True, directed=True)


def laplacian(n, edges):
    lap = np.zeros((n, n))
    for i, j, w in edges:
        lap[i, j] -= w
        lap[i, i] += w
    return lap


def test_the_flag_its_property_and_its_pickle():
    s = balanced()
    assert s.directed and s.is_balanced()
    assert not sc.Schedule.paper_section_6_2().directed and sc.Schedule.paper_section_6_2().is_balanced()
    assert not unbalanced().is_balanced()
    assert "directed=True" in repr(s) and "directed" not in repr(sc.Schedule.paper_section_6_2())
    back = pickle.loads(pickle.dumps(s))
    assert back == s and back.directed
    # Edges are kept sorted by (i, j), the order of the fixed graph's rows.
    assert [e[:2] for e in s.segments[0].edges] == sorted((i, j) for i, j, _ in ring(6))


def test_a_constant_segment_is_the_fixed_directed_graph_bit_for_bit():
    g = sc.Graph.from_edges(5, DIGRAPH, directed=True)
    s = sc.Schedule(5, [sc.Segment(7.0, DIGRAPH)], directed=True)
    x0 = np.array([2.5, -1.0, 0.3, 1.7, -2.2])
    for sat in (sc.Saturation(1.0), sc.Saturation([0.5, 1.0, 1.5, 2.0, 0.8])):
        a = sc.simulate(sc.SingleIntegrator(g, sat), x0, (0.0, 30.0))
        b = sc.simulate(sc.SingleIntegrator(s, sat), x0, (0.0, 30.0))
        assert len(a.t) > 20
        assert np.array_equal(a.t, b.t) and np.array_equal(a.y, b.y)
    x0 = np.concatenate([x0, [0.4, -0.9, 1.2, 0.0, 0.6]])
    a = sc.simulate(sc.DoubleIntegrator(g, sc.Saturation(0.6)), x0, (0.0, 30.0))
    b = sc.simulate(sc.DoubleIntegrator(s, sc.Saturation(0.6)), x0, (0.0, 30.0))
    assert np.array_equal(a.t, b.t) and np.array_equal(a.y, b.y)


def test_constant_segments_compose_scipys_matrix_exponentials():
    e0 = [(0, 1, 1.0), (1, 2, 0.5), (3, 2, 2.0)]
    e1 = [(2, 0, 1.5), (1, 3, 1.0), (0, 3, 0.25)]
    s = sc.Schedule(4, [sc.Segment(1.25, e0), sc.Segment(0.75, e1)], periodic=True, directed=True)
    m = sc.SingleIntegrator(s, sc.Identity())
    x0 = np.array([1.0, -2.0, 0.5, 3.0])
    r = sc.simulate(m, x0, (0.0, 5.0), rtol=1e-11, atol=1e-13)
    step = expm(-laplacian(4, e1) * 0.75) @ expm(-laplacian(4, e0) * 1.25)
    x = expm(-laplacian(4, e0) * 1.0) @ step @ step @ x0
    assert np.max(np.abs(r.x_final - x)) < 1e-9
    # No average is conserved, and none is reported.
    assert abs(r.x_final.sum() - x0.sum()) > 0.1
    assert not any(k in r.invariants for k in ("sum x", "p . x"))
    assert r.decision_value() is None


def test_a_balanced_schedule_conserves_the_mean_and_the_monitors_report_it():
    m = sc.SingleIntegrator(balanced(), sc.Saturation(1.0))
    assert np.array_equal(m.invariant_weights(), np.ones(6))
    x0 = np.array([3.0, -2.0, 0.5, 1.0, -1.5, 0.2])
    r = sc.simulate(m, x0, (0.0, 60.0))
    assert r.invariants["sum x"] < 1e-14
    assert abs(r.x_final.mean() - x0.mean()) < 1e-14
    assert r.invariants["storage increase"] < 1e-9
    assert r.invariants["order bounds"] < 1e-12
    p = sc.predict(m, x0)
    assert p.theorem is None and p.consensus is None
    assert p.decision_value == pytest.approx(x0.mean(), abs=1e-16)
    assert "plain average is invariant" in p.reason and "no theorem is proven" in p.reason
    # What it does (measured, not a theorem): consensus on the mean.
    assert np.max(np.abs(r.x_final - x0.mean())) < 1e-5
    assert r.decision_value() == pytest.approx(x0.mean(), abs=1e-15)


def test_an_unbalanced_schedule_has_no_invariant_and_no_theorem():
    m = sc.SingleIntegrator(unbalanced(), sc.Saturation(1.0))
    assert m.invariant_weights() is None
    r = sc.simulate(m, [3.0, 0.0, -1.0], (0.0, 20.0))
    assert set(r.invariants) == {"order bounds"}
    p = sc.predict(m, [3.0, 0.0, -1.0])
    assert (p.theorem, p.consensus, p.decision_value) == (None, None, None)
    assert "the weighted average is not invariant on a time-varying directed graph" in p.reason


def test_double_integrators_on_schedules():
    s = sc.Schedule.paper_section_6_2()
    d = sc.DoubleIntegrator(s, sc.Saturation(1.0))
    assert d.topology == s and d.dim == 8
    assert list(d.breakpoints(0, 12)) == [3.0, 6.0, 10.0]
    assert pickle.loads(pickle.dumps(d)) == d
    x0 = np.array([1.0, -1.0, 0.5, 2.0, 0.8, -0.4, 0.1, 0.3])
    r = sc.simulate(d, x0, (0.0, 25.0))
    assert r.invariants["sum v"] < 1e-13 and r.invariants["sum x - t sum v"] < 1e-13
    assert abs(r.x_final[4:].mean() - x0[4:].mean()) < 1e-14
    # The right-hand side by hand in segment 1: edge (0, 2) with 2 - cos t.
    x = np.array([0.2, -0.7, 1.4, 0.0, 1.5, -0.3, 0.6, -2.0])
    z = x[:4] + np.clip(x[4:], -1, 1)
    w = 2 - math.cos(4.0)
    dx = d.rhs(4.0, x)
    assert np.array_equal(dx[:4], x[4:])
    assert dx[4:] == pytest.approx([w * (z[2] - z[0]), 0.0, -w * (z[2] - z[0]), 0.0], abs=1e-14)
    p = sc.predict(d, x0)
    assert p.theorem is None and p.consensus is None
    assert "Theorem 5.1 covers double integrators on a fixed graph" in p.reason
    assert p.decision_value == pytest.approx(0.2, abs=1e-15)
    # Directed and unbalanced: no conserved mean velocity either.
    u = sc.DoubleIntegrator(unbalanced(), sc.Saturation(1.0))
    assert sc.predict(u, np.zeros(6) + [0, 1, 2, 0, 1, 0]).decision_value is None
    assert "sum v" not in sc.simulate(u, [0, 1, 2, 0, 1, 0], (0, 5)).invariants


def test_sweeps_and_domains_run_on_directed_schedules():
    m = sc.SingleIntegrator(balanced(), sc.Saturation(1.0))
    rng = np.random.default_rng(4)
    x0s = rng.uniform(-3, 3, size=(6, 6))
    res = sc.sweep(m, x0s, progress=False, threads=1)
    assert len(res) == 6 and set(res.status) <= {"finished", "steady_state"}
    assert np.allclose(res.decision_value, x0s.mean(axis=1), rtol=0, atol=1e-15)
    # Each run is the run simulate makes, and keeps the mean.
    assert np.allclose(res.x_final.mean(axis=1), x0s.mean(axis=1), rtol=0, atol=1e-13)
    assert (res.predicted == -1).all()
    dom = sc.domain_of_attraction(m, 8, box=(-2, 2), progress=False, threads=1)
    assert dom.theorem is None and len(dom.sweep) == 8
    assert "no region is predicted" in repr(dom)
    a = dom.agreement()
    assert a["no_prediction"] + a["not_finished"] == 8 - sum(dom.sweep.status == "cancelled")
    # Unbalanced single and double integrators on schedules, with a span.
    for model in (sc.SingleIntegrator(unbalanced(), sc.Saturation(1.0)),
                  sc.DoubleIntegrator(unbalanced(), sc.Saturation(1.0)),
                  sc.DoubleIntegrator(sc.Schedule.paper_section_6_2(), sc.Saturation(1.0))):
        dom = sc.domain_of_attraction(model, 4, box=(-1, 1), t_span=(0.0, 10.0), progress=False, threads=1)
        assert len(dom.sweep) == 4 and dom.theorem is None
        single = sc.simulate(model, dom.sweep.x0[0], (0.0, 10.0))
        assert np.array_equal(dom.sweep.x_final[0], single.x_final)


def test_bad_combinations_are_refused_by_name():
    cases = [
        (lambda: sc.Schedule(3, [sc.Segment(1.0, [(0, 1, 1.0), (0, 1, 2.0)])], directed=True), "more than once"),
        (lambda: sc.Schedule(3, [sc.Segment(1.0, [(0, 1, 1.0)])], directed="yes"), "directed"),
        (lambda: sc.Schedule(3, [sc.Segment(1.0, [(1, 1, 1.0)])], directed=True), "self-loop"),
        (lambda: sc.DoubleIntegrator(balanced(), sc.Saturation([1.0, 2.0])), "saturation"),
        (lambda: sc.DoubleIntegrator("ring", sc.Saturation(1.0)), "sc.Graph or sc.Schedule"),
        (lambda: sc.simulate(sc.DoubleIntegrator(balanced(), sc.Saturation(1.0)), np.zeros(12)), "t_span"),
    ]
    for make, word in cases:
        with pytest.raises(sc.SatconsError, match=f"(?i){word}"):
            make()
    # (i, j) and (j, i) are two directed edges, one undirected edge twice.
    assert sc.Schedule(2, [sc.Segment(1.0, [(0, 1, 1.0), (1, 0, 1.0)])], directed=True).is_balanced()
    with pytest.raises(sc.SatconsError, match="more than once"):
        sc.Schedule(2, [sc.Segment(1.0, [(0, 1, 1.0), (1, 0, 1.0)])])


def test_scenario_files_take_directed_schedules(tmp_path):
    src = """
model = "single"
t_span = [0.0, 10.0]
[schedule]
n = 3
periodic = true
directed = true
[[schedule.segments]]
duration = 1.0
edges = [[0, 1, { law = "const", a = 1.0 }], [1, 2, { law = "const", a = 1.0 }], [2, 0, { law = "const", a = 1.0 }]]
[saturation]
kind = "symmetric"
levels = 1.0
[initial]
kind = "explicit"
values = [3.0, -1.0, 0.5]
"""
    path = tmp_path / "directed.toml"
    path.write_text(src)
    s = sc.load_scenario(path)
    assert s.model.topology.directed and s.model.topology.is_balanced()
    path.write_text(src.replace('model = "single"', 'model = "double"').replace(
        "values = [3.0, -1.0, 0.5]", "values = [3.0, -1.0, 0.5, 0.1, 0.2, 0.3]"))
    d = sc.load_scenario(path)
    assert isinstance(d.model, sc.DoubleIntegrator) and d.model.topology.directed


def test_the_schedule_plot_gives_each_direction_its_own_row():
    import matplotlib

    matplotlib.use("Agg")
    import satcons.plot as splot

    segs = [sc.Segment(2.0, [(0, 1, 1.0), (1, 0, sc.Sine(1.0, 0.5)), (1, 2, 2.0)]),
            sc.Segment(1.0, [(2, 0, 1.0)])]
    ax = splot.schedule(sc.Schedule(3, segs, periodic=True, directed=True))
    rows = [t.get_text() for t in ax.get_yticklabels()]
    assert rows == ["0\u21901: 1", "1\u21900: 1 + 0.5 sin(t)", "1\u21902: 2", "2\u21900: 1"]
    # Undirected, (0, 1) and (1, 0) would be one edge: one row.
    und = splot.schedule(sc.Schedule(3, [sc.Segment(1.0, [(0, 1, 1.0), (2, 1, 2.0)])]))
    assert [t.get_text() for t in und.get_yticklabels()] == ["0-1: 1", "1-2: 2"]
    matplotlib.pyplot.close("all")


def test_the_domain_of_an_unbalanced_schedule_places_runs_at_their_plain_mean():
    import matplotlib

    matplotlib.use("Agg")
    import satcons.plot as splot

    segs = [sc.Segment(1.0, [(0, 1, 1.0), (1, 2, 1.0)]), sc.Segment(1.0, [(2, 0, sc.Sine(1.0, 0.5))])]
    s = sc.Schedule(3, segs, periodic=True, directed=True)
    assert not s.is_balanced()
    d = sc.domain_of_attraction(sc.SingleIntegrator(s, sc.Saturation(1.0)), 12, box=(-2, 2), t_span=(0, 30),
                                progress=False)
    assert d.theorem is None and d.decision_name == "mean x0 (not conserved)"
    assert np.allclose(d.decision_value, d.sweep.x0.mean(axis=1), rtol=0, atol=1e-15)
    ax = splot.domain_of_attraction(d)
    points = sum(len(c.get_offsets()) for c in ax.collections)
    assert points == 12
    assert "saturation levels (no theorem)" in [t.get_text() for t in ax.get_legend().get_texts()]
    matplotlib.pyplot.close("all")


def test_directed_integral_connectivity_is_a_rooted_union_graph():
    """Agent 1 listening to agents 0 and 2 is weakly connected, but 0 and 2
    hear no one: not integrally connected, and a linear run keeps them
    apart. 0 listening to 1 and 1 to 2 in alternate segments (neither
    rooted alone) is rooted at 2, and the run agrees."""
    x0 = [1.0, 0.3, -0.5]
    split = sc.Schedule(3, [sc.Segment(1.0, [(1, 0, 1.0)]), sc.Segment(1.0, [(1, 2, 1.0)])],
                        periodic=True, directed=True)
    union = sc.Graph.from_edges(3, [(1, 0), (1, 2)], directed=True)   # its integral graph
    assert union.is_connected() and not union.is_strongly_connected()  # weakly connected only
    assert not split.is_integrally_connected() and split.integral_root() is None
    res = sc.simulate(sc.SingleIntegrator(split, sc.Identity()), x0, (0, 40), rtol=1e-10, atol=1e-12)
    assert res.x_final[0] == pytest.approx(1.0, abs=1e-9) and res.x_final[2] == pytest.approx(-0.5, abs=1e-9)
    chain = sc.Schedule(3, [sc.Segment(1.0, [(0, 1, 1.0)]), sc.Segment(1.0, [(1, 2, 1.0)])],
                        periodic=True, directed=True)
    assert chain.is_integrally_connected() and chain.integral_root() == 2
    res = sc.simulate(sc.SingleIntegrator(chain, sc.Identity()), x0, (0, 40), rtol=1e-10, atol=1e-12)
    assert np.ptp(res.x_final) < 1e-6 and res.x_final[2] == pytest.approx(-0.5, abs=1e-9)
    assert "integrally connected (rooted)" in chain._repr_html_()
    s = sc.Schedule.paper_section_6_2()
    assert s.is_integrally_connected() and s.integral_root() is not None
