import pickle
import re
import resource
import signal
import subprocess
import sys
import textwrap
import time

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
    g = sc.Graph.watts_strogatz(30, 4, 0.3, seed=5)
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
    r = sc.Graph.random_regular(6, 100, seed=1)
    assert set(r.degrees()) == {6.0}
    assert sc.Graph.ring(10, k=2).num_edges == 20
    assert sc.Graph.star(4).lambda_max() == pytest.approx(5.0)
    assert sc.Graph.complete(6).num_edges == 15
    assert sc.Graph.path(4).num_edges == 3


def test_networkx_round_trip(paper_directed):
    for g in (sc.Graph.watts_strogatz(12, 4, 0.2, seed=1), paper_directed):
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
    assert sc.Graph.from_adjacency(A, directed=True) == paper_directed
    with pytest.raises(sc.GraphError, match="not symmetric.*directed"):
        sc.Graph.from_adjacency(A)                                 # undirected unless asked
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


# ----- bounded input -------------------------------------------------------



def _run_child(code, limit_kb=4_000_000, timeout=60):
    """Runs `code` in a child under `ulimit -v`; returns (returncode, stdout, stderr)."""

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (limit_kb * 1024, limit_kb * 1024))

    p = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                       text=True, timeout=timeout, preexec_fn=limit)
    return p.returncode, p.stdout, p.stderr


@pytest.mark.parametrize("call, arg", [
    ("sc.Graph.path(10**9)", "n"),
    ("sc.Graph.complete(10**5)", "n"),
    ("sc.Graph.erdos_renyi(10**5, 1.0)", "n"),
    ("sc.Graph.random_regular(6, 10**7)", "n"),
    ("sc.Graph.ring(10**7, 4 * 10**6)", "n * k"),
    ("sc.Graph.watts_strogatz(10**8, 20, 0.1)", "n * k"),
    ("sc.Graph.from_edges(10**12, [])", "n"),
])
def test_sizes_beyond_memory_are_refused_not_aborted(call, arg):
    code, out, err = _run_child(f"""
        import satcons as sc
        try:
            {call}
            print("built")
        except sc.SatconsError as e:
            print("refused:", e)
    """)
    assert code == 0, err
    assert f"refused: '{arg}' would need" in out, out


@pytest.mark.parametrize("call, arg", [
    (lambda: sc.Graph.complete(-1), "n"),
    (lambda: sc.Graph.ring(-1), "n"),
    (lambda: sc.Graph.ring(5, -1), "k"),
    (lambda: sc.Graph.ring(3, 2**63), "k"),
    (lambda: sc.Graph.ring(3, 2**200), "k"),
    (lambda: sc.Graph.erdos_renyi(5, .5, seed=-1), "seed"),
    (lambda: sc.Graph.erdos_renyi(5, "a"), "p"),
    (lambda: sc.Graph.erdos_renyi(5, 0.5 + 1j), "p"),
    (lambda: sc.Graph.erdos_renyi(5, 1.5), "p"),
    (lambda: sc.Graph.path(2.5), "n"),
    (lambda: sc.Graph.path(True), "n"),
    (lambda: sc.Graph.star("3"), "n"),
    (lambda: sc.Graph.random_regular(2**31 + 1, 2**33), "d"),
    (lambda: sc.Graph.random_regular(3, 5), "d"),
    (lambda: sc.Graph.watts_strogatz(10, 2, True), "p"),
    (lambda: sc.Graph.watts_strogatz(10, 2, 0.5, seed=2**64), "seed"),
    (lambda: sc.Graph.from_edges(3, [(0, -1)]), "edges[0][1]"),
    (lambda: sc.Graph.from_edges(3, [(0, 1, "x")]), "edges[0][2]"),
    (lambda: sc.Graph.from_edges(3, [(0, 1)], directed="no"), "directed"),
    (lambda: sc.Graph.from_edges(3, 5), "edges"),
    (lambda: sc.Graph.from_adjacency(np.eye(2), directed="yes"), "directed"),
])
def test_bad_arguments_are_satcons_errors_naming_them(call, arg):
    with pytest.raises(sc.SatconsError, match=arg.replace("[", r"\[").replace("]", r"\]")):
        call()


def test_signatures_keep_their_defaults():
    assert sc.Graph.ring(7).num_edges == 7
    assert sc.Graph.from_edges(3, [(0, 1)], directed=True).directed
    assert sc.Graph.erdos_renyi(np.int64(20), np.float64(0.3), seed=np.uint64(1)).n == 20


def test_the_papers_graph_is_unchanged():
    g = sc.Graph.erdos_renyi(50, 0.08, seed=1135)
    ev = g.laplacian_spectrum()
    assert g.num_edges == 98
    assert round(ev[1], 4) == 0.5331 and round(ev[-1], 4) == 12.3237


def test_large_sparse_erdos_renyi_is_fast_and_has_the_right_size():
    start = time.perf_counter()
    g = sc.Graph.erdos_renyi(10**6, 1e-6, seed=3)
    assert time.perf_counter() - start < 20
    mean = 1e-6 * 10**6 * (10**6 - 1) / 2
    assert abs(g.num_edges - mean) < 6 * mean**0.5


@pytest.mark.parametrize("n, d", [(1000, 998), (40, 38), (200, 190), (41, 40), (1, 0)])
def test_random_regular_takes_every_feasible_degree(n, d):
    start = time.perf_counter()
    g = sc.Graph.random_regular(d, n, seed=0)
    assert set(g.degrees()) <= {float(d)} and g.num_edges == n * d // 2
    assert time.perf_counter() - start < 20


def test_ctrl_c_stops_a_generator():
    child = subprocess.Popen([sys.executable, "-c", textwrap.dedent("""
        import sys, satcons as sc
        print("ready", flush=True)
        try:
            sc.Graph.erdos_renyi(2 * 10**7, 2e-7, seed=1)
            sc.Graph.erdos_renyi(2 * 10**7, 2e-7, seed=2)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
    """)], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(0.3)
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=30)
    finally:
        child.kill()
    assert out.strip() == "interrupted"
    assert time.perf_counter() - sent < 20  # a lost signal shows as "finished"


@pytest.mark.parametrize("indptr, indices, what", [
    ([0, 2, 1, 3], [1, 2, 0], "indptr decreases"),
    ([0, 1, 2], [1, 0], "indptr has length"),
    ([1, 2, 3, 3], [1, 2, 0], "indptr\\[0\\]"),
    ([0, 1, 2, 9], [1, 2, 0], "ends at 9"),
    ([0, 1, 2, 3], [1, 7, 0], "indices\\[1\\] = 7"),
    ([0, 1, 2, 3], [1, -1, 0], "indices\\[1\\] = -1"),
])
def test_inconsistent_csr_is_refused_before_scipy_reads_it(indptr, indices, what):
    # In a child: scipy corrupts the heap when it reads a non-monotone indptr.
    code, out, err = _run_child(f"""
        import numpy as np, scipy.sparse as sp, satcons as sc
        m = sp.csr_array((np.ones(1), np.zeros(1, dtype=np.int32), np.array([0, 1, 1, 1])), shape=(3, 3))
        m.indptr = np.array({indptr}, dtype=np.int32)
        m.indices = np.array({indices}, dtype=np.int32)
        m.data = np.ones(len({indices}))
        for _ in range(5):
            try:
                sc.Graph.from_adjacency(m)
                print("built")
            except sc.SatconsError as e:
                print("refused:", e)
    """)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 5 and all(l.startswith("refused:") for l in lines), out
    assert re.search(what, lines[0]), lines[0]


def test_sparse_formats_and_dtypes():
    g = sc.Graph.ring(6)
    A = g.adjacency()
    for fmt in ("csr", "csc", "coo", "lil", "dok", "bsr", "dia"):
        assert sc.Graph.from_adjacency(A.asformat(fmt)) == g, fmt
    assert sc.Graph.from_adjacency(A.astype(np.int8)) == g
    assert sc.Graph.from_adjacency(A.toarray().astype(bool)) == g
    bad_coo = sp.coo_array(A)
    bad_coo.col = bad_coo.col.copy()
    bad_coo.col[0] = 99
    with pytest.raises(sc.SatconsError, match="outside"):
        sc.Graph.from_adjacency(bad_coo)
    with pytest.raises(sc.SatconsError, match="complex"):
        sc.Graph.from_adjacency(A.astype(complex))
    with pytest.raises(sc.SatconsError, match="complex"):
        sc.Graph.from_adjacency(np.array([[0, 1j], [1j, 0]]))
    with pytest.raises(sc.SatconsError, match="dtype"):
        sc.Graph.from_adjacency(np.array([["0", "1"], ["1", "0"]]))
    with pytest.raises(sc.SatconsError, match="dtype"):
        sc.Graph.from_adjacency(np.array([[0, None], [None, 0]], dtype=object))
    with pytest.raises(sc.SatconsError, match="2-D"):
        sc.Graph.from_adjacency(np.zeros(3))
    with pytest.raises(sc.SatconsError, match="square"):
        sc.Graph.from_adjacency(sp.csr_array((2, 3)))
    huge = sp.coo_array(([1.0], ([0], [1])), shape=(10**12, 10**12))
    with pytest.raises(sc.SatconsError, match="'a' would need"):
        sc.Graph.from_adjacency(huge)


def test_networkx_errors_name_the_edge():
    G = nx.Graph()
    G.add_edge("a", "b", weight="heavy")
    with pytest.raises(sc.SatconsError, match=r"edge \(a, b\)"):
        sc.Graph.from_networkx(G)
    G["a"]["b"]["weight"] = None
    with pytest.raises(sc.SatconsError, match=r"edge \(a, b\)"):
        sc.Graph.from_networkx(G)
    M = nx.MultiGraph([(0, 1), (0, 1)])
    with pytest.raises(sc.SatconsError, match="merge its parallel edges"):
        sc.Graph.from_networkx(M)
    assert sc.Graph.from_networkx(nx.Graph(M)).num_edges == 1
    with pytest.raises(sc.SatconsError, match="networkx"):
        sc.Graph.from_networkx([(0, 1)])
    with pytest.raises(sc.SatconsError, match="weight"):
        sc.Graph.from_networkx(nx.path_graph(3), weight=5)
    assert sc.Graph.from_networkx(nx.path_graph(3), weight=None).num_edges == 2


def test_unpickled_graphs_are_checked():
    from satcons import _satcons
    with pytest.raises(sc.SatconsError, match="'n' would need"):
        _satcons._unpickle("Graph", '{"n": 1000000000000000000, "directed": false, "edges": []}')
    with pytest.raises(sc.SatconsError, match="out of range"):
        _satcons._unpickle("Graph", '{"n": 3, "directed": false, "edges": [[0, 7, 1.0]]}')
    with pytest.raises(sc.SatconsError, match="self-loop"):
        _satcons._unpickle("Graph", '{"n": 3, "directed": false, "edges": [[1, 1, 1.0]]}')


def test_a_random_graph_keeps_its_seed_through_pickling():
    for g in [sc.Graph.erdos_renyi(30, 0.2), sc.Graph.watts_strogatz(20, 4, 0.1, seed=7)]:
        back = pickle.loads(pickle.dumps(g))
        assert back == g and back.seed == g.seed is not None
    plain = pickle.loads(pickle.dumps(sc.Graph.ring(5)))
    assert plain.seed is None
