"""Reprs are one short line and _repr_html_ a small table, whatever the size."""

import html.parser

import numpy as np
import pytest

import satcons as sc

BIG = 100_000


class _Table(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.rows = [], 0

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.rows += tag == "tr"


def _check_html(obj, max_rows=40):
    text = obj._repr_html_()
    p = _Table()
    p.feed(text)
    assert "table" in p.tags and 0 < p.rows <= max_rows and len(text) < 6000, text[:200]
    return text


@pytest.fixture(scope="module")
def big():
    g = sc.Graph.ring(BIG).with_labels([f"n{i}" for i in range(BIG)])
    m = sc.SingleIntegrator(g, sc.Saturation(np.linspace(1, 2, BIG)))
    x0 = np.linspace(-1, 3, BIG)
    return g, m, x0


def test_big_graph_and_model(big):
    g, m, x0 = big
    for obj in (g, m, sc.DoubleIntegrator(g, sc.Saturation(1.0)), sc.predict(m, x0)):
        r = repr(obj)
        assert "\n" not in r and len(r) < 400, r
        _check_html(obj)
    assert repr(g).startswith(f"Graph(n={BIG}, num_edges={BIG}, directed=False") and "... (100000)" in repr(g)
    assert "levels 1..2 for 100000 agents" in repr(m)


def test_big_results(big):
    _, m, x0 = big
    res = sc.simulate(m, x0, (0, 0.01))
    assert len(repr(res)) < 400 and "\n" not in repr(res)
    _check_html(res)
    small = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))
    d = sc.domain_of_attraction(small, 2000, box=(-3, 3), progress=False)
    for obj in (d, d.sweep):
        assert len(repr(obj)) < 600 and "\n" not in repr(obj)
        _check_html(obj)


def test_schedule_and_small_objects():
    s = sc.Schedule.paper_section_6_2()
    assert repr(s) == "Schedule(n=4, 3 segments, length=10, periodic=True)"
    _check_html(s)
    m = sc.SingleIntegrator(s, sc.Saturation([1.0, 2.0, 3.0, 4.0]))
    assert repr(m) == ("SingleIntegrator(Schedule(n=4, 3 segments, length=10, periodic=True), "
                       "Saturation(levels 1..4 for 4 agents))")
    g = sc.Graph.from_edges(3, [(0, 1, 2.0), (1, 2)], directed=True)
    assert repr(g) == "Graph(n=3, num_edges=2, directed=True, weights 1..2)"
    assert repr(sc.DoubleIntegrator(sc.Graph.ring(4), sc.AsymmetricSaturation(-1.0, 2.0))) == \
        "DoubleIntegrator(Graph(n=4, num_edges=4, directed=False), AsymmetricSaturation(lo -1, hi 2))"
    p = sc.predict(sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation([1.0, 2.0, 3.0])), [3.0, 2.0, 1.0])
    assert repr(p).startswith("Prediction(theorem='3.1', consensus=False, decision_value=2, "
                              "limit=3 values in [1, 4]")


def test_html_is_escaped():
    g = sc.Graph.path(2).with_labels(["<script>", "&"])
    text = _check_html(g)
    assert "<script>" not in text and "&lt;script&gt;" in text
