"""Conventions a networkx or numpy user brings along: generators that mean
what networkx's of the same name mean, ``seed=None`` as fresh randomness
recorded where it can be repeated, scenario names found as the command
line finds them."""

import os

import numpy as np
import pytest

import satcons as sc

nx = pytest.importorskip("networkx")


def edge_set(g):
    return {(min(i, j), max(i, j)) for i, j, _ in g.edges()}


def nx_edge_set(G):
    return {(min(i, j), max(i, j)) for i, j in G.edges()}


# ----------------------------------------------------------- generators


@pytest.mark.parametrize("n, k", [(20, 2), (12, 4), (31, 6)])
def test_watts_strogatz_k_counts_both_sides_as_networkx(n, k):
    ours = sc.Graph.watts_strogatz(n, k, 0.0, seed=1)
    theirs = nx.watts_strogatz_graph(n, k, 0.0, seed=1)
    assert (ours.n, ours.num_edges) == (theirs.number_of_nodes(), theirs.number_of_edges())
    assert edge_set(ours) == nx_edge_set(theirs)
    # Rewired, the counts still agree (no edge is lost or doubled).
    assert sc.Graph.watts_strogatz(n, k, 0.3, seed=2).num_edges == nx.watts_strogatz_graph(n, k, 0.3).number_of_edges()


def test_watts_strogatz_refuses_an_odd_k_saying_what_networkx_does():
    with pytest.raises(sc.SatconsError, match=r"k = 3.*rounds it down to 2"):
        sc.Graph.watts_strogatz(20, 3, 0.1)
    with pytest.raises(sc.SatconsError, match="k = 20"):
        sc.Graph.watts_strogatz(20, 20, 0.1)


def test_watts_strogatz_takes_networkx_keyword_names():
    g = sc.Graph.watts_strogatz(n=20, k=4, p=0.1, seed=3)
    assert g == sc.Graph.watts_strogatz(20, 4, 0.1, 3)


def test_random_regular_takes_the_degree_first_as_networkx():
    ours = sc.Graph.random_regular(3, 10, seed=1)
    theirs = nx.random_regular_graph(3, 10, seed=1)
    assert ours.n == theirs.number_of_nodes() == 10
    assert set(ours.degrees()) == {3.0} == {float(d) for _, d in theirs.degree()}
    assert sc.Graph.random_regular(d=4, n=9, seed=0).n == 9


def test_random_regular_in_the_other_order_says_how_to_write_it():
    with pytest.raises(sc.SatconsError, match=r"write random_regular\(6, 100\)"):
        sc.Graph.random_regular(100, 6)


def test_star_has_n_leaves_as_networkx():
    ours, theirs = sc.Graph.star(6), nx.star_graph(6)
    assert ours.n == theirs.number_of_nodes() == 7
    assert edge_set(ours) == nx_edge_set(theirs)
    assert sc.Graph.star(0).n == 1


def test_a_scenario_file_counts_agents_in_n_and_k_as_the_api(tmp_path):
    head = 'model = "single"\nt_span = [0.0, 1.0]\n'
    body = '[saturation]\nkind = "symmetric"\nlevels = 1.0\n[initial]\nkind = "uniform"\nlo = -1.0\nhi = 1.0\n'
    star = tmp_path / "star.toml"
    star.write_text(head + '[graph]\nkind = "generator"\ngenerator = "star"\nn = 6\n' + body)
    assert sc.load_scenario(star).model.topology == sc.Graph.star(5)
    ws = tmp_path / "ws.toml"
    ws.write_text(head + '[graph]\nkind = "generator"\ngenerator = "watts_strogatz"\nn = 20\nk = 4\np = 0.2\nseed = 5\n'
                  + body)
    assert sc.load_scenario(ws).model.topology == sc.Graph.watts_strogatz(20, 4, 0.2, seed=5)
    rr = tmp_path / "rr.toml"
    rr.write_text(head + '[graph]\nkind = "generator"\ngenerator = "random_regular"\nn = 10\nd = 3\nseed = 2\n' + body)
    assert sc.load_scenario(rr).model.topology == sc.Graph.random_regular(3, 10, seed=2)


# ----------------------------------------------------------- adjacencies


def test_from_adjacency_is_undirected_unless_asked_as_networkx():
    a = np.array([[0, 1, 3], [0, 0, 1], [0, 1, 0]], dtype=float)
    with pytest.raises(sc.GraphError, match="not symmetric"):
        sc.Graph.from_adjacency(a)
    g = sc.Graph.from_adjacency(a, directed=True)
    assert g.directed and g.num_edges == 4
    G = nx.from_numpy_array(a + a.T)
    assert not sc.Graph.from_adjacency(a + a.T).directed and not G.is_directed()


@pytest.mark.parametrize("sparse", [False, True])
def test_an_adjacency_symmetric_up_to_round_off_is_taken_and_said(sparse):
    sps = pytest.importorskip("scipy.sparse")
    a = sc.Graph.erdos_renyi(30, 0.3, seed=1).adjacency().toarray()
    i, j = np.argwhere(a > 0)[0]
    a[i, j] *= 1 + 1e-15
    with pytest.warns(UserWarning, match="symmetric only up to round-off.*directed=True"):
        g = sc.Graph.from_adjacency(sps.csr_matrix(a) if sparse else a)
    assert not g.directed
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    assert sc.predict(m, np.linspace(-0.5, 0.6, 30)).theorem == "3.1"
    # A real asymmetry is not round-off.
    a[i, j] *= 1 + 1e-6
    with pytest.raises(sc.GraphError, match="not symmetric"):
        sc.Graph.from_adjacency(sps.csr_matrix(a) if sparse else a)


def test_a_stored_sparse_zero_is_no_edge_and_keeps_the_graph_undirected():
    sps = pytest.importorskip("scipy.sparse")
    # Row 0 stores a zero at (0, 2), in one triangle only.
    a = sps.csr_matrix((np.array([1.0, 0.0, 1.0, 2.0, 2.0]), np.array([1, 2, 0, 2, 1]), np.array([0, 2, 4, 5])),
                       shape=(3, 3))
    assert a.nnz == 5 and a[0, 2] == 0
    g = sc.Graph.from_adjacency(a)
    assert not g.directed and g.num_edges == 2


# ----------------------------------------------------------- seeds


RANDOM = [
    (lambda seed: sc.Graph.erdos_renyi(60, 0.2, seed=seed)),
    (lambda seed: sc.Graph.random_regular(4, 60, seed=seed)),
    (lambda seed: sc.Graph.watts_strogatz(60, 4, 0.5, seed=seed)),
]


@pytest.mark.parametrize("make", RANDOM, ids=["erdos_renyi", "random_regular", "watts_strogatz"])
def test_seed_none_is_fresh_and_recorded(make):
    a, b = make(None), make(None)
    assert a != b, "seed=None drew the same graph twice"
    assert isinstance(a.seed, int) and a.seed != b.seed
    assert make(a.seed) == a
    assert make(7).seed == 7
    assert a.with_labels([f"v{i}" for i in range(a.n)]).seed == a.seed


def test_graphs_not_drawn_at_random_have_no_seed():
    assert sc.Graph.ring(6).seed is None
    assert sc.Graph.from_edges(3, [(0, 1), (1, 2)]).seed is None


def test_domain_of_attraction_seed_none_is_fresh_and_recorded():
    m = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))
    a = sc.domain_of_attraction(m, 8, box=(-3, 3), progress=False)
    b = sc.domain_of_attraction(m, 8, box=(-3, 3), progress=False)
    assert isinstance(a.seed, int) and 0 <= a.seed < 2**63
    assert not np.array_equal(a.sweep.x0, b.sweep.x0)
    again = sc.domain_of_attraction(m, 8, box=(-3, 3), seed=a.seed, progress=False)
    np.testing.assert_array_equal(again.sweep.x0, a.sweep.x0)
    assert sc.domain_of_attraction(m, 4, box=(-3, 3), seed=11, progress=False).seed == 11


def test_the_domain_seed_survives_save_and_load(tmp_path):
    m = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 4, box=(-3, 3), seed=2**62 + 5, progress=False)
    d.save(tmp_path / "d.npz")
    assert sc.load_result(tmp_path / "d.npz").seed == 2**62 + 5


# ----------------------------------------------------------- scenario names


def test_load_scenario_takes_the_shipped_names():
    a = sc.load_scenario("fig6b")
    assert a.name and a.model.n == 4
    assert sc.load_scenario("fig6b.toml").x0.tolist() == a.x0.tolist()
    assert sc.validate_scenario("fig2a") == []


MINE = ('model = "single"\nt_span = [0.0, 1.0]\n[graph]\nkind = "generator"\ngenerator = "ring"\nn = 5\n'
        '[saturation]\nkind = "symmetric"\nlevels = 1.0\n[initial]\nkind = "explicit"\nvalues = [1, 0, 0, 0, 0]\n')


def test_load_scenario_finds_a_name_without_its_suffix(tmp_path, monkeypatch):
    (tmp_path / "mine.toml").write_text(MINE)
    monkeypatch.chdir(tmp_path)
    assert sc.load_scenario("mine").model.n == 5
    with pytest.raises(sc.SatconsError, match=r"nothere.*shipped: fig2a"):
        sc.load_scenario("nothere")


def test_satcons_run_finds_mine_toml(tmp_path, monkeypatch, capsys):
    from satcons.cli import main

    (tmp_path / "mine.toml").write_text(MINE)
    monkeypatch.chdir(tmp_path)
    assert main(["predict", "mine"]) == 0
    assert "3.1" in capsys.readouterr().out
    assert os.path.exists("mine.toml")


# ----------------------------------------------------------- the command line


def test_satcons_version_and_bare_satcons_prints_help(capsys):
    from importlib.metadata import version

    from satcons.cli import main

    with pytest.raises(SystemExit) as e:
        from satcons.cli import build_parser

        build_parser().parse_args(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"satcons {version('satcons')}"
    assert main(["--version"]) == 0
    capsys.readouterr()
    assert main([]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: satcons") and "paper" in out and "domain" in out


def test_the_progress_extra_brings_the_jupyter_widgets():
    import tomllib
    from pathlib import Path

    meta = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())
    extras = meta["project"]["optional-dependencies"]
    assert any(d.startswith("ipywidgets") for d in extras["progress"])
    assert any(d.startswith("ipywidgets") for d in extras["all"])


def test_satcons_domain_writes_the_format_asked_for(tmp_path, capsys):
    from satcons.cli import main

    assert main(["domain", "fig2a", "--samples", "4", "--seed", "1", "--out", str(tmp_path)]) == 0
    table = tmp_path / "fig2a_domain.csv"
    assert table.exists() and not list(tmp_path.glob("*_sweep*"))
    head, first = table.read_text().splitlines()[:2]
    assert head.startswith("decision_value,") and "x0_0" in head
    # Floats as the shortest text that reads back exactly (repr), as `run` writes them.
    cells = dict(zip(head.split(","), first.split(",")))
    assert cells["x0_0"] == repr(float(cells["x0_0"]))
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        assert main(["domain", "fig2a", "--samples", "4", "--out", str(tmp_path), "--format", "parquet"]) == 2
        assert "pyarrow" in capsys.readouterr().err


def test_satcons_run_writes_floats_as_their_shortest_repr(tmp_path):
    from satcons.cli import main

    assert main(["run", "fig10a", "--out", str(tmp_path), "--format", "csv"]) == 0
    rows = (tmp_path / "fig10a.csv").read_text().splitlines()
    t = [r.split(",")[0] for r in rows[1:]]
    assert all(c == repr(float(c)) for c in t)
    assert "0.20000000000000001" not in "".join(rows)


def test_the_laplacian_is_sparse_above_the_dense_limit():
    sps = pytest.importorskip("scipy.sparse")
    small = sc.Graph.ring(3000).laplacian()
    assert isinstance(small, np.ndarray)
    big = sc.Graph.ring(3001).laplacian()
    assert sps.issparse(big) and big.shape == (3001, 3001)
    np.testing.assert_array_equal(big.sum(axis=1), np.zeros(3001))
    assert big[0, 0] == 2.0 and big[0, 1] == -1.0 and big[0, 3000] == -1.0


# ----------------------------------------------------------- reprs


def test_reprs_show_python_calls():
    assert repr(sc.AsymmetricSaturation([-1.0, -2.0], [1.0, 2.0])) == "AsymmetricSaturation([-1.0, -2.0], [1.0, 2.0])"
    assert repr(sc.AsymmetricSaturation(-1.0, 2.0)) == "AsymmetricSaturation(-1, 2)"
    assert repr(sc.SmoothSaturation([1.0, 2.0])) == "SmoothSaturation([1.0, 2.0])"
    m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
    res = sc.simulate(m, [1.0, -1.0, 0.5, 0.0], (0, 2), dense_output=True)
    r = repr(res.sol)
    assert r.startswith("DenseSolution(dim=4, span=(0, 2), ") and r.endswith(" steps)")


def test_the_prediction_repr_counts_the_agents_with_a_limit():
    g = sc.Graph.erdos_renyi(50, 0.08, seed=1135)
    x0 = np.random.default_rng(0).uniform(-10, 10, 50)
    x0 += 1.306 - x0.mean()
    p = sc.predict(sc.SingleIntegrator(g, sc.Saturation(1.0)), x0)
    known = int(np.isfinite(p.limit).sum())
    assert f"limit={known} values in [1, 1], {50 - known} open" in repr(p)


# ----------------------------------------------------------- options


def _ring():
    return sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))


def test_an_unknown_option_gets_the_list_and_the_closest_name():
    with pytest.raises(sc.OptionError, match=r"unknown option 'rtool'; did you mean rtol\b.*the options: atol,"):
        sc.simulate(_ring(), [1.0, 0, 0, 0], (0, 1), rtool=1e-6)
    with pytest.raises(sc.OptionError, match="unknown option 'zzz' \\(the options"):
        sc.sweep(_ring(), np.zeros((2, 4)), (0, 1), progress=False, zzz=1)


def test_an_integral_float_count_says_which_integer_to_write():
    with pytest.raises(sc.OptionError, match=r"max_steps = 1000000.0 must be an integer: write max_steps=1_000_000"):
        sc.simulate(_ring(), [1.0, 0, 0, 0], (0, 1), max_steps=1e6)
    assert sc.simulate(_ring(), [1.0, 0, 0, 0], (0, 1), max_steps=1_000_000).success
    with pytest.raises(sc.OptionError, match="max_steps.*whole number"):
        sc.simulate(_ring(), [1.0, 0, 0, 0], (0, 1), max_steps=1.5)


# ----------------------------------------------------------- tables


def test_domain_and_study_results_give_dataframes_and_datasets():
    pd = pytest.importorskip("pandas")
    xr = pytest.importorskip("xarray")
    m = sc.DoubleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 6, box=(-1, 1), seed=3, progress=False)
    df = d.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 6
    assert list(df.columns[-8:]) == [f"x0_{i}" for i in range(4)] + [f"v0_{i}" for i in range(4)]
    np.testing.assert_array_equal(df[[f"v0_{i}" for i in range(4)]].to_numpy(), d.sweep.x0[:, 4:])
    ds = d.to_xarray()
    assert isinstance(ds, xr.Dataset) and ds.sizes["run"] == 6 and ds.attrs["seed"] == 3
    st = sc.convergence_study("ring", [6], [0.0, 0.5], progress=False)
    assert list(st.to_pandas()["mean"]) == [0.0, 0.5]
    assert st.to_xarray().attrs["family"] == "ring"


def test_satcons_domain_writes_the_domain_results_table(tmp_path):
    from satcons.cli import main

    assert main(["domain", "fig7", "--samples", "5", "--seed", "4", "--out", str(tmp_path)]) == 0
    lines = (tmp_path / "fig7_domain.csv").read_text().splitlines()
    m = sc.load_scenario("fig7")
    d = sc.domain_of_attraction(m.model, 5, box=(-10, 10), seed=4, t_span=m.t_span, progress=False,
                                **{k: v for k, v in m.options.items() if k != "t_eval"})
    assert lines[0].split(",") == list(d.table())
    assert len(lines) == 6


def test_tuple_labels_survive_to_xarray_to_netcdf(tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("scipy")
    g = sc.Graph.from_networkx(nx.grid_2d_graph(2, 3))
    assert g.labels[1] == (0, 1)
    res = sc.simulate(sc.SingleIntegrator(g, sc.Saturation(1.0)), np.linspace(-1, 1, 6), (0, 1))
    ds = res.to_xarray()
    assert list(ds.agent.values) == [str(v) for v in g.labels]
    ds.to_netcdf(tmp_path / "grid.nc", engine="scipy")
    back = xr.open_dataset(tmp_path / "grid.nc", engine="scipy")
    np.testing.assert_array_equal(back.x.values, ds.x.values)
    assert [str(v) for v in back.agent.values] == [str(v) for v in g.labels]
    back.close()
