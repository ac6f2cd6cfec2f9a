"""Agent labels: from networkx and back, through pickles, models, saved
results, to_xarray and plots; how networkx edges are read."""

import pickle

import numpy as np
import pytest

import satcons as sc

nx = pytest.importorskip("networkx")


def test_from_networkx_keeps_names():
    G = nx.les_miserables_graph()
    g = sc.Graph.from_networkx(G)
    assert g.labels == list(G.nodes)
    back = g.to_networkx()
    assert list(back.nodes) == list(G.nodes)
    assert {frozenset(e) for e in back.edges} == {frozenset(e) for e in G.edges}
    assert all(back[u][v]["weight"] == G[u][v]["weight"] for u, v in G.edges)


def test_default_names_are_none():
    assert sc.Graph.from_networkx(nx.path_graph(4)).labels is None
    assert sc.Graph.ring(4).labels is None
    # Integers out of order are names.
    G = nx.Graph([(2, 0), (0, 1)])
    assert sc.Graph.from_networkx(G).labels == [2, 0, 1]
    assert sc.Graph.path(3).with_labels([0, 1, 2]).labels is None


def test_tuple_names_round_trip():
    G = nx.grid_2d_graph(3, 2)
    g = sc.Graph.from_networkx(G)
    assert g.labels == list(G.nodes) and all(isinstance(v, tuple) for v in g.labels)
    back = g.to_networkx()
    assert list(back.nodes) == list(G.nodes)
    assert {frozenset(e) for e in back.edges} == {frozenset(e) for e in G.edges}


def test_with_labels_checks():
    g = sc.Graph.path(3)
    for bad, msg in [(["a", "b"], "2 entries"), (["a", "b", "c", "d"], "more than 3"), (["a", "a", "b"], "repeats"),
                     ([["x"], "b", "c"], "not hashable"), ("abc", "sequence"), (5, "sequence")]:
        with pytest.raises(sc.SatconsError, match=msg):
            g.with_labels(bad)
    assert g.with_labels(["a", "b", "c"]).with_labels(None).labels is None


def test_equality_and_pickle():
    g = sc.Graph.path(3)
    a, b = g.with_labels(["x", "y", "z"]), g.with_labels(["x", "y", "w"])
    assert a == g.with_labels(["x", "y", "z"]) and a != b and a != g
    for obj in (a, sc.SingleIntegrator(a, sc.Saturation(1.0)), sc.DoubleIntegrator(a, sc.Saturation(2.0))):
        back = pickle.loads(pickle.dumps(obj))
        assert back == obj and back.labels == ["x", "y", "z"]
    # Unlabelled objects pickle as before (by kind and JSON).
    assert pickle.loads(pickle.dumps(g)) == g and g.__reduce__()[1][0] == "Graph"


def test_models_carry_labels():
    g = sc.Graph.from_networkx(nx.path_graph(["a", "b", "c"]))
    for m in (sc.SingleIntegrator(g, sc.Saturation(1.0)), sc.DoubleIntegrator(g, sc.Saturation(1.0))):
        assert m.labels == ["a", "b", "c"] and m.topology.labels == ["a", "b", "c"]
        assert m.with_labels(None).labels is None and m.with_labels(None) != m
        with pytest.raises(sc.SatconsError, match="2 entries"):
            m.with_labels(["p", "q"])
    s = sc.SingleIntegrator(sc.Schedule.paper_section_6_2(), sc.Saturation(1.0)).with_labels(["w", "x", "y", "z"])
    assert s.labels == ["w", "x", "y", "z"] and pickle.loads(pickle.dumps(s)) == s
    # The numerics never see the names.
    x0 = [2.0, -1.0, 0.5]
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    assert sc.simulate(m, x0).y.tobytes() == sc.simulate(m.with_labels(None), x0).y.tobytes()


def test_saved_result_and_xarray_keep_labels(tmp_path):
    G = nx.Graph([("u", "v"), ("v", "w"), ("w", "u", {"weight": 2.0})])
    m = sc.SingleIntegrator(sc.Graph.from_networkx(G), sc.Saturation(1.0))
    res = sc.simulate(m, [1.0, -0.5, 0.2])
    res.save(tmp_path / "r.npz")
    back = sc.load_result(tmp_path / "r.npz")
    assert back.model == m and back.model.labels == ["u", "v", "w"]
    mt = sc.SingleIntegrator(sc.Graph.from_networkx(nx.grid_2d_graph(2, 2)), sc.Saturation(1.0))
    rt = sc.simulate(mt, [1.0, 0.0, -1.0, 0.5])
    rt.save(tmp_path / "t.npz")
    assert sc.load_result(tmp_path / "t.npz").model.labels == [(0, 0), (0, 1), (1, 0), (1, 1)]
    xr = pytest.importorskip("xarray")
    ds = res.to_xarray()
    assert isinstance(ds, xr.Dataset) and ds["agent"].values.tolist() == ["u", "v", "w"]
    assert float(ds["x"].sel(agent="v").isel(time=0)) == -0.5
    # Tuples as their text, so that the dataset can be written to netCDF.
    assert rt.to_xarray()["agent"].values.tolist() == ["(0, 0)", "(0, 1)", "(1, 0)", "(1, 1)"]


def test_unsavable_labels_warn(tmp_path):
    class Node:
        def __str__(self):
            return "node"

    nodes = [Node(), Node()]
    m = sc.SingleIntegrator(sc.Graph.path(2).with_labels(nodes), sc.Saturation(1.0))
    res = sc.simulate(m, [1.0, 0.0])
    with pytest.warns(UserWarning, match="str"):
        res.save(tmp_path / "n.npz")
    with pytest.raises(sc.SatconsError, match="repeats"):
        sc.load_result(tmp_path / "n.npz")


def test_directed_convention():
    # u -> v: u listens to v (a_uv = w); the Laplacian is networkx's out-degree one.
    D = nx.DiGraph()
    D.add_weighted_edges_from([("a", "b", 2.0), ("b", "c", 1.0), ("c", "a", 0.5)])
    g = sc.Graph.from_networkx(D)
    assert g.directed and g.edges() == [(0, 1, 2.0), (1, 2, 1.0), (2, 0, 0.5)]
    assert np.array_equal(g.laplacian(), nx.laplacian_matrix(D).toarray())
    m = sc.SingleIntegrator(g, sc.Identity())
    # Agent a moves towards b: x_a' = 2 (x_b - x_a).
    assert m.rhs(0.0, np.array([0.0, 1.0, 0.0]))[0] == 2.0


def test_multigraph_and_zero_weights():
    M = nx.MultiGraph()
    M.add_edge("a", "b", weight=1.0)
    M.add_edge("b", "a", weight=2.5)
    M.add_edge("b", "c")
    with pytest.raises(sc.SatconsError, match="multiedges='sum'.*nx.Graph"):
        sc.Graph.from_networkx(M)
    g = sc.Graph.from_networkx(M, multiedges="sum")
    assert g.edges() == [(0, 1, 3.5), (1, 2, 1.0)] and g.labels == ["a", "b", "c"]
    MD = nx.MultiDiGraph([(0, 1), (1, 0), (0, 1)])
    assert sc.Graph.from_networkx(MD, multiedges="sum").edges() == [(0, 1, 2.0), (1, 0, 1.0)]
    with pytest.raises(sc.SatconsError, match="multiedges must be"):
        sc.Graph.from_networkx(M, multiedges="max")
    Z = nx.Graph()
    Z.add_edge("a", "b", weight=0.0)
    Z.add_edge("b", "c", weight=1.0)
    with pytest.raises(sc.GraphError, match=r"edge \(a, b\) of g has weight 0.*drop_zero_weights=True"):
        sc.Graph.from_networkx(Z)
    kept = sc.Graph.from_networkx(Z, drop_zero_weights=True)
    assert kept.edges() == [(1, 2, 1.0)] and kept.labels == ["a", "b", "c"]
    with pytest.raises(sc.SatconsError, match="drop_zero_weights must be True or False"):
        sc.Graph.from_networkx(Z, drop_zero_weights="yes")
    N = nx.Graph()
    N.add_edge("a", "b", weight=-1.0)
    with pytest.raises(sc.GraphError, match=r"edge \(a, b\) of g has weight -1"):
        sc.Graph.from_networkx(N)
    L = nx.Graph([("a", "a"), ("a", "b")])
    with pytest.raises(sc.GraphError, match="self-loop on node a.*selfloop_edges"):
        sc.Graph.from_networkx(L)


def test_plot_legends_use_labels():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import satcons.plot as sp

    g = sc.Graph.path(3).with_labels(["left", "mid", "right"])
    for m, x0 in ((sc.SingleIntegrator(g, sc.Saturation(1.0)), [1.0, 0.0, -1.0]),
                  (sc.DoubleIntegrator(g, sc.Saturation(1.0)), [1.0, 0.0, -1.0, 0.5, 0.0, 0.2])):
        out = sp.trajectories(sc.simulate(m, x0, (0, 5), t_eval=np.linspace(0, 5, 11)))
        first = out[0] if isinstance(out, list) else out
        assert [t.get_text() for t in first.get_legend().get_texts()][:3] == ["left", "mid", "right"]
        out.figure.canvas.draw()
    ax = sp.graph(g)
    assert {t.get_text() for t in ax.texts} >= {"left", "mid", "right"}
