"""Agents in R^d: ``sc.SingleIntegrator(graph, sat, dim=d)`` and
``sc.RadialSaturation``, checked against scalar runs, closed forms (scipy's
``expm``) and the conserved mean."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import satcons as sc
from satcons import cli

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "plane" / "radial_ring.toml"


def _graph() -> sc.Graph:
    return sc.Graph.from_edges(6, [(0, 1, 1.0), (1, 2, 2.0), (2, 3, 0.5), (3, 4, 1.0), (4, 5, 1.5),
                                   (5, 0, 1.0), (0, 3, 0.7)])


def _x0(n: int, d: int, scale: float = 3.0) -> np.ndarray:
    return scale * np.sin(np.arange(n * d) * 1.7 + 0.3).reshape(n, d)


def test_dim_one_is_the_scalar_model():
    g = _graph()
    a = sc.SingleIntegrator(g, sc.Saturation(1.0))
    b = sc.SingleIntegrator(g, sc.Saturation(1.0), dim=1)
    assert a == b and b.agent_dim == 1 and b.dim == 6
    x0 = _x0(6, 1).ravel()
    ra, rb = sc.simulate(a, x0, (0, 10)), sc.simulate(b, x0, (0, 10))
    assert np.array_equal(ra.y, rb.y) and ra.x.shape == (len(ra.t), 6)


def test_componentwise_run_equals_two_scalar_runs():
    g = _graph()
    sat = sc.Saturation([1.0, 0.6, 2.0, 1.4, 0.9, 1.1])
    m = sc.SingleIntegrator(g, sat, dim=2)
    assert (m.n, m.agent_dim, m.dim) == (6, 2, 12) and m.saturation == sat
    x0 = _x0(6, 2)
    te = np.linspace(0, 20, 41)
    opts = dict(rtol=1e-11, atol=1e-13)
    res = sc.simulate(m, x0, (0, 20), t_eval=te, **opts)
    assert res.x.shape == (41, 6, 2)
    scalar = sc.SingleIntegrator(g, sat)
    for k in range(2):
        one = sc.simulate(scalar, x0[:, k], (0, 20), t_eval=te, **opts)
        assert np.max(np.abs(res.x[:, :, k] - one.y.T)) < 1e-8
        # The prediction per component is the scalar prediction.
        p, q = sc.predict(m, x0).components[k], sc.predict(scalar, x0[:, k])
        assert (p.theorem, p.consensus, p.decision_value) == (q.theorem, q.consensus, q.decision_value)
        assert np.array_equal(p.limit, q.limit, equal_nan=True)
    # The flat agent-major state is the same run.
    flat = sc.simulate(m, x0.ravel(), (0, 20), t_eval=te, **opts)
    assert np.array_equal(flat.y, res.y)


def test_the_prediction_is_per_component():
    m = sc.SingleIntegrator(sc.Graph.path(4), sc.Saturation(1.0), dim=2)
    x0 = np.array([[2.0, -1.0], [4.0, 3.0], [0.0, 1.0], [1.0, 0.0]])   # means 1.75 and 0.75
    p = sc.predict(m, x0)
    assert p.theorem == "3.1" and p.consensus is False and p.decision_value is None
    assert p.decision_values.tolist() == [1.75, 0.75]
    assert [c.consensus for c in p.components] == [False, True]
    assert "per component" in p.reason and p.limit.shape == (4, 2)
    res = sc.simulate(m, x0)
    assert res.decision_values().tolist() == pytest.approx([1.75, 0.75], abs=1e-12)
    assert not res.consensus()
    x = res.x[-1]
    assert np.ptp(x[:, 1]) < 1e-4 and np.ptp(x[:, 0]) > 0.5
    # Both means inside [-1, 1]: consensus on their point, as predicted.
    x0 = x0 - np.array([1.5, 0.5])
    p = sc.predict(m, x0)
    assert p.consensus is True
    res = sc.simulate(m, x0)
    assert res.consensus() and np.allclose(res.x[-1], p.decision_values, atol=1e-5)


def test_radial_inside_the_ball_is_the_matrix_exponential():
    g = _graph()
    m = sc.SingleIntegrator(g, sc.RadialSaturation(1.0), dim=3)
    x0 = _x0(6, 3, 0.5)
    assert np.all(np.linalg.norm(x0, axis=1) < 1)
    te = np.array([0.0, 0.5, 2.0, 7.0, 30.0])
    lap = g.laplacian()
    lap = lap.toarray() if hasattr(lap, "toarray") else np.asarray(lap)
    big = np.kron(lap, np.eye(3))
    for method in ("dopri5", "auto"):
        res = sc.simulate(m, x0, (0, 30), t_eval=te, rtol=1e-11, atol=1e-13, method=method)
        for k, t in enumerate(te):
            want = scipy.linalg.expm(-big * t) @ x0.ravel()
            assert np.max(np.abs(res.y[:, k] - want)) < 1e-9, (method, t)
    assert res.linear_from == 0.0


def test_radial_runs_conserve_the_mean_and_no_theorem_applies():
    g = _graph()
    m = sc.SingleIntegrator(g, sc.RadialSaturation(0.7), dim=2)
    x0 = _x0(6, 2, 5.0)
    p = sc.predict(m, x0)
    assert p.theorem is None and p.consensus is None and p.components is None
    assert "no theorem applies" in p.reason and "radial" in p.reason
    res = sc.simulate(m, x0, (0, 60), rtol=1e-10, atol=1e-12)
    assert np.allclose(res.x[-1].mean(axis=0), x0.mean(axis=0), rtol=0, atol=1e-10)
    assert res.decision_values() == pytest.approx(x0.mean(axis=0), abs=1e-12)
    assert res.invariants["storage increase"] <= 1e-9
    # The outputs are the projection onto the disk.
    y = sc.RadialSaturation(1.0)([3.0, 4.0])
    assert y.tolist() == pytest.approx([0.6, 0.8])
    assert sc.RadialSaturation([1.0, 2.0])([0.3, 0.4], agent=1).tolist() == pytest.approx([0.3, 0.4])
    with pytest.raises(sc.SatconsError, match="real numbers"):
        sc.RadialSaturation(1.0)(["a", "b"])
    with pytest.raises(sc.SaturationError, match="agent 5"):
        sc.RadialSaturation([1.0, 2.0])([0.3, 0.4], agent=5)


def test_bad_combinations_are_refused_with_their_names():
    g = _graph()
    with pytest.raises(sc.SatconsError, match="dim = 0"):
        sc.SingleIntegrator(g, sc.Saturation(1.0), dim=0)
    with pytest.raises(sc.SatconsError, match="RadialSaturation needs dim >= 2"):
        sc.SingleIntegrator(g, sc.RadialSaturation(1.0))
    with pytest.raises(sc.SatconsError, match="memory budget|not supported"):
        sc.SingleIntegrator(g, sc.Saturation(1.0), dim=10**15)
    with pytest.raises(sc.SatconsError, match="schedules are not supported"):
        sc.SingleIntegrator(sc.Schedule.paper_section_6_2(), sc.Saturation(1.0), dim=2)
    with pytest.raises(sc.SatconsError, match="dim = 2: double integrators are scalar"):
        sc.DoubleIntegrator(g, sc.Saturation(1.0), dim=2)
    assert sc.DoubleIntegrator(g, sc.Saturation(1.0), dim=1) == sc.DoubleIntegrator(g, sc.Saturation(1.0))
    with pytest.raises(sc.SatconsError, match="not for double integrators"):
        sc.DoubleIntegrator(g, sc.RadialSaturation(1.0))
    with pytest.raises(sc.SatconsError, match="dim"):
        sc.SingleIntegrator(g, sc.Saturation(1.0), dim=2.0)
    with pytest.raises(sc.SaturationError):
        sc.RadialSaturation(-1.0)
    with pytest.raises(sc.SatconsError, match="saturation levels"):
        sc.SingleIntegrator(g, sc.RadialSaturation([1.0, 2.0]), dim=2)
    m = sc.SingleIntegrator(g, sc.RadialSaturation(1.0), dim=2)
    for bad in (np.zeros((6, 3)), np.zeros(11), np.zeros((2, 6, 2)), np.zeros((2, 6))):
        with pytest.raises(sc.StateError, match=r"shape \(6, 2\)"):
            sc.simulate(m, bad, (0, 1))
    with pytest.raises(sc.StateError):
        sc.predict(m, np.zeros((6, 3)))


def test_pickles_and_saved_results_round_trip(tmp_path):
    g = _graph()
    for sat in (sc.RadialSaturation([1.0, 2.0, 0.5, 1.0, 1.0, 3.0]), sc.SmoothSaturation(0.8)):
        m = sc.SingleIntegrator(g, sat, dim=2)
        back = pickle.loads(pickle.dumps(m))
        assert back == m and back.agent_dim == 2 and back.saturation == sat
        res = sc.simulate(m, _x0(6, 2), (0, 5))
        res.save(tmp_path / "r.npz")
        loaded = sc.load_result(tmp_path / "r.npz")
        assert loaded.model == m and np.array_equal(loaded.x, res.x)
    r = sc.RadialSaturation(2.0)
    assert pickle.loads(pickle.dumps(r)) == r and repr(r) == "RadialSaturation(2)"


def test_sweeps_and_the_domain_of_attraction_in_the_plane(tmp_path):
    m = sc.SingleIntegrator(sc.Graph.complete(4), sc.Saturation(1.0), dim=2)
    x0s = np.stack([_x0(4, 2, 0.8), _x0(4, 2, 0.8) + [2.5, 0.0]])
    r = sc.sweep(m, x0s, progress=False)
    assert r.verdict.tolist() == ["consensus", "no consensus"]
    assert r.predicted.tolist() == [1, 0]
    flat = sc.sweep(m, x0s.reshape(2, -1), progress=False)
    assert np.array_equal(flat.x_final, r.x_final)
    with pytest.raises(sc.StateError):
        sc.sweep(m, np.zeros((2, 4, 3)), progress=False)
    d = sc.domain_of_attraction(m, 60, box=(-3, 3), seed=1, progress=False)
    assert d.decision_value.shape == (60, 2) and d.bounds == (-1.0, 1.0)
    x0 = d.sweep.x0.reshape(60, 4, 2)
    assert np.allclose(d.decision_value, x0.mean(axis=1), atol=1e-12)
    # The theorem per component: consensus iff both means are in [-1, 1].
    assert d.agreement(margin=0.05)["disagree"] == 0
    d.save(tmp_path / "d.npz")
    back = sc.load_result(tmp_path / "d.npz")
    assert np.array_equal(back.decision_value, d.decision_value) and back.model == m
    radial = sc.SingleIntegrator(sc.Graph.complete(4), sc.RadialSaturation(1.0), dim=2)
    d = sc.domain_of_attraction(radial, 30, box=(-3, 3), seed=2, progress=False)
    assert d.theorem is None and d.decision_value.shape == (30, 2)


def test_plots_in_the_plane(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import satcons.plot as sp

    for sat in (sc.Saturation(1.0), sc.RadialSaturation(1.0)):
        m = sc.SingleIntegrator(sc.Graph.ring(6), sat, dim=2)
        res = sc.simulate(m, _x0(6, 2), (0, 20), t_eval=np.linspace(0, 20, 201))
        ax = sp.trajectories(res)
        assert len(ax.patches) >= 1  # the box or the disk
        assert len(ax.lines) == 6
        ax.figure.savefig(tmp_path / "plane.png")
        d = sc.domain_of_attraction(m, 40, box=(-3, 3), progress=False)
        ax = sp.domain_of_attraction(d)
        ax.figure.savefig(tmp_path / "domain.png")
        matplotlib.pyplot.close("all")
    m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0), dim=3)
    with pytest.raises(sc.SatconsError, match="R\\^2"):
        sp.trajectories(sc.simulate(m, np.zeros((4, 3)), (0, 1)))


def test_the_example_scenario_runs_from_the_command_line(tmp_path, capsys):
    code = cli.main(["run", str(EXAMPLE), "--out", str(tmp_path), "--no-plot"])
    out, _ = capsys.readouterr()
    assert code == 0, out
    assert "none applies" in out and "radial" in out
    header = (tmp_path / "radial_ring.csv").read_text().splitlines()[0]
    assert header.startswith("t,x0_0,x0_1,x1_0")
    s = sc.load_scenario(EXAMPLE)
    assert s.model.agent_dim == 2 and s.x0.shape == (16,)
    assert np.allclose(s.x0.reshape(8, 2).mean(axis=0), 0.4)
    code = cli.main(["predict", str(EXAMPLE), "--json"])
    assert code == 0


def _suffix_max(v: np.ndarray) -> np.ndarray:
    return np.maximum.accumulate(v[::-1])[::-1]


@pytest.mark.parametrize("radial", [False, True])
def test_convergence_reports_of_vector_runs(radial):
    """The report measures the largest spread of one component; its
    numbers are recomputed here from the samples with numpy."""
    g = _graph()
    levels = np.array([1.0, 0.6, 2.0, 1.4, 0.9, 1.1])
    sat = sc.RadialSaturation(levels) if radial else sc.Saturation(levels)
    m = sc.SingleIntegrator(g, sat, dim=2)
    x0 = _x0(6, 2)
    res = sc.simulate(m, x0, (0, 30), t_eval=np.linspace(0, 30, 301), rtol=1e-10, atol=1e-12)
    r = res.convergence()
    assert repr(sc.convergence(res)) == repr(r)
    spread = np.ptp(res.x, axis=1).max(axis=1)  # (K,): the largest per-component spread
    assert r.initial_spread == spread[0] and r.final_spread == spread[-1]
    env = _suffix_max(spread)
    assert len(r.eps_times) >= 3
    for e in r.eps_times:
        assert e.sample == int(np.argmax(env <= e.eps)) and e.t == res.t[e.sample]
    if radial:
        inside = (np.linalg.norm(res.x, axis=2) <= levels).all(axis=1)
    else:
        inside = (np.abs(res.x) <= levels[:, None]).all(axis=(1, 2))
    first = len(inside) - int(np.argmin(inside[::-1])) if not inside.all() else 0
    assert inside[first:].all() and not inside[first - 1]
    assert r.linear == "reached" and r.t_lin_sample == first
    # Once linear, each component decays at the graph's lambda_2.
    l2 = g.algebraic_connectivity()
    assert r.reference_rate == pytest.approx(l2, rel=1e-12)
    assert r.rate == pytest.approx(l2, rel=0.02)
    assert "components" in r.table()


def test_rhs_takes_the_shapes_states_take():
    m = sc.SingleIntegrator(sc.Graph.path(3), sc.RadialSaturation(1.0), dim=2)
    x = np.array([[3.0, 4.0], [0.0, 0.5], [-1.0, 0.0]])
    dx = m.rhs(0.0, x)
    # Outputs (0.6, 0.8), (0, 0.5), (-1, 0) on the path 0 - 1 - 2.
    y = np.array([[0.6, 0.8], [0.0, 0.5], [-1.0, 0.0]])
    want = np.array([y[1] - y[0], y[0] - 2 * y[1] + y[2], y[1] - y[2]])
    assert dx.shape == (3, 2) and np.allclose(dx, want, atol=1e-15)
    flat = m.rhs(0.0, x.ravel())
    assert flat.shape == (6,) and np.array_equal(flat, dx.ravel())
    assert np.array_equal(m.rhs(0.0, x.tolist()), dx)   # any array-like of numbers
    assert np.array_equal(m.rhs(0.0, np.asfortranarray(x)), dx)
    for bad in (np.zeros((2, 3)), np.zeros(5), np.zeros((3, 2, 1)), np.zeros((6, 1))):
        with pytest.raises(sc.StateError, match=r"expected shape \(3, 2\) .* or flat \(6,\)"):
            m.rhs(0.0, bad)
    with pytest.raises(sc.StateError, match="real numbers"):
        m.rhs(0.0, np.array(["a"] * 6))
    scalar = sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
    assert scalar.rhs(0.0, [2, 0, 0]).tolist() == [-1.0, 1.0, 0.0]
    with pytest.raises(sc.StateError, match=r"has shape \(3, 1\); expected shape \(3,\)"):
        scalar.rhs(0.0, np.zeros((3, 1)))


@pytest.mark.parametrize("dim", [-1, 0])
def test_dim_below_one_is_not_positive(dim):
    for sat in (sc.Saturation(1.0), sc.RadialSaturation(1.0)):
        with pytest.raises(sc.SatconsError, match=f"dim = {dim} must be a positive integer") as e:
            sc.SingleIntegrator(_graph(), sat, dim=dim)
        assert "non-negative" not in str(e.value)
    with pytest.raises(sc.SatconsError, match="positive integer"):
        sc.DoubleIntegrator(_graph(), sc.Saturation(1.0), dim=dim)


def test_scenario_dim_and_levels_problems_name_their_key(tmp_path):
    text = EXAMPLE.read_text()
    for bad in ("-1", "0"):
        p = tmp_path / f"d{bad}.toml"
        p.write_text(text.replace("dim = 2", f"dim = {bad}"))
        with pytest.raises(sc.ScenarioError) as e:
            sc.load_scenario(p)
        msg = str(e.value)
        assert "key 'dim'" in msg and "positive integer" in msg and msg.count("key '") == 1, msg
    p = tmp_path / "levels.toml"
    p.write_text(text.replace("levels = 1.0", "levels = [1.0, 2.0]"))
    with pytest.raises(sc.ScenarioError, match="key 'saturation.levels'.*length 2, expected 8") as e:
        sc.load_scenario(p)
    assert "key 'dim'" not in str(e.value)


def test_the_prediction_repr_is_per_component():
    m = sc.SingleIntegrator(sc.Graph.path(4), sc.Saturation(1.0), dim=2)
    x0 = np.array([[2.0, -1.0], [4.0, 3.0], [0.0, 1.0], [1.0, 0.0]])   # means 1.75 and 0.75
    p = sc.predict(m, x0)
    text = repr(p)
    assert "per component=[False, True]" in text and "decision_values=[1.75, 0.75]" in text, text
    # Component 0 (mean 1.75 above s = 1): agents starting at or below 1 tend
    # to 1, the other two are open; component 1 agrees at its mean 0.75.
    np.testing.assert_array_equal(p.limit, [[np.nan, 0.75], [np.nan, 0.75], [1.0, 0.75], [1.0, 0.75]])
    assert "limit=4 agents x 2 components: [0] in [1, 1] (2 open); [1] in [0.75, 0.75], reason=" in text, text
    assert "8 values" not in text and "consensus per component" in p._repr_html_()
    radial = sc.predict(sc.SingleIntegrator(sc.Graph.path(4), sc.RadialSaturation(1.0), dim=2), x0)
    assert "limit=None" in repr(radial) and "decision_value=None" in repr(radial)


def test_the_domain_command_claims_no_theorem_for_radial_models(tmp_path, capsys):
    """Radial saturation: no theorem, so no bounds are claimed; the same
    ring with the componentwise clamp names Theorem 3.1 and its bounds."""
    code = cli.main(["domain", str(EXAMPLE), "--samples", "6", "--out", str(tmp_path)])
    out, _ = capsys.readouterr()
    assert code == 0, out
    assert "bounds (-1.0, 1.0) (where" not in out and "Theorem" not in out, out
    assert "no theorem applies to this model" in out and "for reference only" in out, out
    comp = tmp_path / "comp.toml"
    comp.write_text(EXAMPLE.read_text().replace('kind = "radial"', 'kind = "symmetric"'))
    code = cli.main(["domain", str(comp), "--samples", "6", "--out", str(tmp_path)])
    out, _ = capsys.readouterr()
    assert code == 0, out
    assert "farther than 0.05 from Theorem 3.1's bounds (-1.0, 1.0)" in out, out
    assert "no theorem applies" not in out, out
