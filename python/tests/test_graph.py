import pickle

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp

import satcons as sc


def test_edges_and_properties():
    g = sc.Graph.from_edges(3, [(0, 1), (1, 2, 0.5)])
    assert (g.n, g.num_edges, g.directed) == (3, 2, False)
    assert g.is_connected() and g.is_strongly_connected()
    np.testing.assert_array_equal(g.degrees(), [1.0, 1.5, 0.5])
    L = g.laplacian()
    np.testing.assert_array_equal(L, [[1, -1, 0], [-1, 1.5, -0.5], [0, -0.5, 0.5]])
    assert sorted(g.edges()) == [(0, 1, 1.0), (1, 2, 0.5)]


def test_spectrum_matches_numpy():
    g = sc.Graph.watts_strogatz(30, 2, 0.3, seed=5)
    ev = np.linalg.eigvalsh(g.laplacian())
    assert g.algebraic_connectivity() == pytest.approx(ev[1], abs=1e-10)
    assert g.lambda_max() == pytest.approx(ev[-1], abs=1e-10)


def test_paper_left_null_vector(paper_directed):
    p = paper_directed.left_null_vector()
    np.testing.assert_allclose(p, [0.0678, 0.0339, 0.2373, 0.1186, 0.2712, 0.2712], atol=5e-5)
    np.testing.assert_allclose(p @ paper_directed.laplacian(), 0, atol=1e-14)
    np.testing.assert_array_equal(paper_directed.laplacian()[0], [4, -1, -3, 0, 0, 0])


def test_generators_are_seeded():
    assert sc.Graph.erdos_renyi(40, 0.1, seed=3) == sc.Graph.erdos_renyi(40, 0.1, seed=3)
    assert sc.Graph.erdos_renyi(40, 0.1, seed=3) != sc.Graph.erdos_renyi(40, 0.1, seed=4)
    r = sc.Graph.random_regular(100, 6, seed=1)
    assert set(r.degrees()) == {6.0}
    assert sc.Graph.ring(10, k=2).num_edges == 20
    assert sc.Graph.star(5).lambda_max() == pytest.approx(5.0)
    assert sc.Graph.complete(6).num_edges == 15
    assert sc.Graph.path(4).num_edges == 3


def test_networkx_round_trip(paper_directed):
    for g in (sc.Graph.watts_strogatz(12, 2, 0.2, seed=1), paper_directed):
        G = g.to_networkx()
        assert G.is_directed() == g.directed
        assert sc.Graph.from_networkx(G) == g
    G = nx.karate_club_graph()
    g = sc.Graph.from_networkx(G, weight=None)
    assert g.num_edges == G.number_of_edges()
    np.testing.assert_allclose(g.laplacian(), nx.laplacian_matrix(G, weight=None).toarray())


def test_scipy_round_trip(paper_directed):
    A = paper_directed.adjacency()
    assert sp.issparse(A) and A.shape == (6, 6)
    assert sc.Graph.from_adjacency(A) == paper_directed          # not symmetric: directed
    g = sc.Graph.ring(8)
    assert sc.Graph.from_adjacency(g.adjacency()) == g             # symmetric: undirected
    assert sc.Graph.from_adjacency(g.adjacency().toarray()) == g
    assert sc.Graph.from_adjacency(sp.coo_matrix(g.adjacency())) == g
    d = sc.Graph.from_adjacency(g.adjacency().toarray(), directed=True)
    assert d.directed and d.num_edges == 16


def test_pickle(paper_directed, paper_schedule):
    for obj in (paper_directed, paper_schedule, sc.Sine(1.0, 0.5, omega=2.0), sc.Const(3.0),
                paper_schedule.segments[1]):
        assert pickle.loads(pickle.dumps(obj)) == obj
