"""res.convergence(), convergence_study and `satcons rates`: the fitted rate
of linear runs against lambda_2 (closed forms, numpy's eigenvalues), the
saturated phase, honest refusals, and the study's figures."""

import math
import subprocess
import sys

import numpy as np
import pytest

import satcons as sc


def _x0(n, mean, amp, seed):
    u = np.random.default_rng(seed).uniform(-1, 1, n)
    return mean + 0.5 * amp * (u - u.mean())


def _rate(model, x0, exact, decades=24.0, samples=1500):
    t_end = decades / exact
    res = sc.simulate(model, x0, t_span=(0, t_end), t_eval=np.linspace(0, t_end, samples), rtol=1e-10, atol=1e-14)
    rep = res.convergence()
    assert rep.linear == "reached" and rep.t_lin == 0.0, rep
    assert rep.fit is not None, rep.fit_note
    return rep


@pytest.mark.parametrize("name, graph, exact", [
    ("ring", sc.Graph.ring(30), 2 * (1 - np.cos(2 * np.pi / 30))),
    ("path", sc.Graph.path(25), 2 * (1 - np.cos(np.pi / 25))),
    ("grid", sc.Graph.grid([7, 11]), 2 * (1 - np.cos(np.pi / 11))),
    ("random_regular", sc.Graph.random_regular(4, 60, seed=5), None),
])
@pytest.mark.parametrize("sat", ["identity", "inside the clamp"])
def test_the_fitted_rate_of_a_linear_run_is_lambda_2(name, graph, exact, sat):
    if exact is None:
        exact = np.sort(np.linalg.eigvalsh(np.asarray(graph.laplacian(), dtype=float)))[1]
    if sat == "identity":
        m, x0 = sc.SingleIntegrator(graph, sc.Identity()), _x0(graph.n, 0.0, 2.0, 1)
    else:
        m, x0 = sc.SingleIntegrator(graph, sc.Saturation(1.0)), _x0(graph.n, 0.3, 1.0, 2)
    rep = _rate(m, x0, exact)
    assert abs(rep.rate / exact - 1) < 0.02, (rep.rate, exact)
    assert rep.reference["name"] == "lambda_2"
    assert rep.reference_rate == pytest.approx(exact, rel=1e-8)


def test_the_fitted_rate_on_a_directed_graph_is_re_lambda_2():
    # Agents on a path listening forwards with weight 1, backwards 2.5:
    # a real spectrum; numpy's nonsymmetric eigenvalues are the reference.
    n = 20
    edges = [(i, i + 1, 1.0) for i in range(n - 1)] + [(i + 1, i, 2.5) for i in range(n - 1)]
    g = sc.Graph.from_edges(n, edges, directed=True)
    ev = np.linalg.eigvals(np.asarray(g.laplacian(), dtype=float))
    ev = ev[np.argsort(np.abs(ev))][1:]
    exact = ev.real.min()
    assert np.abs(ev.imag).max() < 1e-8
    rep = _rate(sc.SingleIntegrator(g, sc.Saturation(1.0)), _x0(n, 0.2, 1.0, 7), exact)
    assert abs(rep.rate / exact - 1) < 0.02, (rep.rate, exact)
    assert rep.reference["name"] == "Re lambda_2"
    assert rep.reference_rate == pytest.approx(exact, rel=1e-6)


def test_a_saturated_run_has_its_phase_and_the_auto_bound():
    n = 16
    m = sc.SingleIntegrator(sc.Graph.ring(n), sc.Saturation(1.0))
    exact = 2 * (1 - np.cos(2 * np.pi / n))
    t_end = 60 + 24 / exact
    res = sc.simulate(m, _x0(n, 0.5, 8.0, 8), t_span=(0, t_end), t_eval=np.linspace(0, t_end, 3000),
                      rtol=1e-10, atol=1e-14)
    rep = res.convergence()
    assert rep.t_lin > 0 and rep.saturated_duration == rep.t_lin
    assert res.linear_from is not None and rep.linear_from == res.linear_from
    # The hand-over is proven: every agent is linear from then on.
    assert rep.t_lin <= res.linear_from + rep.t_lin_resolution
    assert abs(rep.rate / exact - 1) < 0.02
    ts = [e.t for e in rep.eps_times]
    assert [e.eps for e in rep.eps_times] == [1e-1, 1e-2, 1e-3, 1e-4, 1e-6]
    assert ts == sorted(ts)
    # The first sample at or below each eps, from the samples themselves.
    spread = res.y.max(axis=0) - res.y.min(axis=0)
    for e in rep.eps_times:
        assert spread[e.sample] <= e.eps and spread[e.sample - 1] > e.eps
    assert "T_lin" in rep.table() and "fitted rate" in repr(rep)


def test_sparse_tails_and_smooth_saturations_are_said():
    m = sc.SingleIntegrator(sc.Graph.ring(12), sc.Saturation(1.0))
    rep = sc.simulate(m, _x0(12, 0.1, 1.0, 9), t_span=(0, 400)).convergence()
    assert rep.fit is None and "too few samples" in rep.fit_note
    ms = sc.SingleIntegrator(sc.Graph.ring(12), sc.SmoothSaturation(1.0))
    rep = sc.simulate(ms, _x0(12, 0.1, 1.0, 9), t_span=(0, 100), t_eval=np.linspace(0, 100, 400)).convergence()
    assert rep.linear == "no linear region" and rep.t_lin is None
    assert any("smooth" in note for note in rep.notes)


def test_switching_graphs_get_the_fitted_rate_alone():
    sched = sc.Schedule(3, [sc.Segment(1.0, [(0, 1, 1.0)]), sc.Segment(1.0, [(1, 2, 1.0)])], periodic=True)
    m = sc.SingleIntegrator(sched, sc.Saturation(1.0))
    res = sc.simulate(m, [0.5, -0.3, 0.1], t_span=(0, 60), t_eval=np.linspace(0, 60, 600))
    rep = res.convergence()
    assert rep.reference["value"] is None and "switching" in rep.reference["note"]
    assert rep.rate is not None and rep.rate > 0


def test_bad_input_is_named():
    m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
    res = sc.simulate(m, [0.5, -0.5, 0.2, 0.0], t_span=(0, 5))
    with pytest.raises(sc.SatconsError, match="eps"):
        res.convergence(eps=[1e-3, -1.0])
    with pytest.raises(sc.SatconsError, match="floor"):
        res.convergence(floor="low")
    with pytest.raises(sc.SatconsError, match="res must be"):
        sc.convergence("not a result")


def test_a_study_measures_and_slows_down_near_the_level():
    st = sc.convergence_study("ring", [10, 20], [0.0, 0.6, 0.9], widths=[2.0], progress=False)
    assert len(st) == 6 and (st.status == "finished").all()
    exact = 2 * (1 - np.cos(2 * np.pi / st.n))
    np.testing.assert_allclose(st.lambda_2, exact, rtol=1e-10)
    assert np.all(np.abs(st.rate / exact - 1) < 0.02), st.rate / exact
    for n in (10, 20):
        t = st.t_consensus[st.n == n]
        assert t[0] < t[1] < t[2]
    assert np.all(st.t_lin <= st.t_consensus)


def test_studies_refuse_bad_and_absurd_input():
    with pytest.raises(sc.SatconsError, match="family"):
        sc.convergence_study("hypercube", [4], [0.0], progress=False)
    with pytest.raises(sc.SatconsError, match="max_agent_steps"):
        sc.convergence_study("ring", [10], [0.0], max_agent_steps=100, progress=False)
    with pytest.raises(sc.SatconsError, match=r"sizes\[1\]"):
        sc.convergence_study("ring", [10, 1], [0.0], progress=False)
    with pytest.raises(sc.SatconsError, match="not connected"):
        sc.convergence_study("erdos_renyi", [30], [0.0], p=0.01, progress=False)
    with pytest.raises(sc.SatconsError, match="means"):
        sc.convergence_study("ring", [10], [], progress=False)


def test_the_figures_and_their_csv(tmp_path):
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from satcons._plot_rates import rates_figures

    st = sc.convergence_study("path", [6, 12], [0.0, 0.8], widths=[1.0, 3.0], progress=False)
    paths = rates_figures(st, tmp_path)
    assert len(paths) == 6
    for p in paths:
        assert p.exists() and p.stat().st_size > 100
    rows = (tmp_path / "rates_time_vs_lambda2.csv").read_text().splitlines()
    assert rows[0].startswith("n,lambda_2") and len(rows) == 1 + len(st)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "satcons.cli", *args], capture_output=True, text=True)


def test_the_rates_command(tmp_path):
    pytest.importorskip("matplotlib")
    r = _cli("rates", "--family", "ring", "--sizes", "8,12", "--means", "0,0.8", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "rates_time_vs_mean.png").exists() and (tmp_path / "rates_tlin_vs_spread.csv").exists()
    r = _cli("rates", "--family", "ring", "--sizes", "8,x", "--means", "0")
    assert r.returncode == 2 and "--sizes" in r.stderr and "Traceback" not in r.stderr
    r = _cli("rates", "--family", "ring", "--sizes", "8", "--means", "0", "--max-agent-steps", "10")
    assert r.returncode == 2 and "max_agent_steps" in r.stderr


def test_run_prints_a_convergence_table(tmp_path):
    r = _cli("run", "fig2a", "--out", str(tmp_path), "--no-plot")
    assert r.returncode == 0, r.stderr
    assert "convergence (measured" in r.stdout and "T_lin" in r.stdout and "lambda_2" in r.stdout


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process is POSIX")
def test_ctrl_c_stops_a_study(tmp_path):
    import signal
    import time

    p = subprocess.Popen([sys.executable, "-m", "satcons.cli", "rates", "--family", "ring", "--sizes", "1000,1500",
                          "--means", "0.9,0.95", "--widths", "4", "--out", str(tmp_path)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(3)
    start = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, (out, err)
    assert "interrupted" in err and "nothing written" in err
    assert time.monotonic() - start < 20  # a lost signal runs far longer
    assert not list(tmp_path.glob("*.png"))


def test_the_rate_is_fitted_to_the_slowest_mode_when_lambda_3_is_close():
    g = sc.Graph.erdos_renyi(50, 0.08, seed=1135)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = np.random.default_rng(5).uniform(-0.95, 0.95, 50)
    res = sc.simulate(m, x0, (0, 40), t_eval=np.linspace(0, 40, 2001), rtol=1e-9)
    c = res.convergence()
    assert abs(c.fit.rate / g.algebraic_connectivity() - 1) < 0.02, c.fit
    assert any("Fiedler" in n for n in c.notes), c.notes


SCENARIO = """model = "single"
t_span = [0.0, 1.0]
[graph]
kind = "generator"
generator = "{family}"
n = 6
[saturation]
kind = "symmetric"
levels = 1.0
[initial]
kind = "uniform"
lo = -1
hi = 1
"""


def test_a_study_and_a_scenario_build_the_same_family_graphs(tmp_path):
    from satcons._convergence import FAMILIES, _family_graph

    assert list(FAMILIES) == ["ring", "path", "grid", "complete", "star", "random_regular", "erdos_renyi",
                              "watts_strogatz"]
    for family in FAMILIES:
        s = tmp_path / f"{family}.toml"
        s.write_text(SCENARIO.format(family=family))
        g = _family_graph(family, 6, None, None, None, 0)
        assert sc.load_scenario(s).model.topology == g, family
    # The defaults are the core's: ring k = 1, random_regular d = 4,
    # erdos_renyi p = min(1, 2 ln n / n), watts_strogatz k = 2, p = 0.2.
    assert _family_graph("ring", 9, None, None, None, 0) == sc.Graph.ring(9, 1)
    assert _family_graph("grid", 4, None, None, None, 0) == sc.Graph.grid([4, 4])
    assert _family_graph("star", 7, None, None, None, 0) == sc.Graph.star(6)
    assert _family_graph("random_regular", 10, None, None, None, 3) == sc.Graph.random_regular(4, 10, 3)
    p = min(1.0, 2 * math.log(40) / 40)
    assert _family_graph("erdos_renyi", 40, None, None, None, 2) == sc.Graph.erdos_renyi(40, p, 2)
    assert _family_graph("watts_strogatz", 20, None, None, None, 1) == sc.Graph.watts_strogatz(20, 2, 0.2, 1)
    # Parameters a family does not take are not used by a study.
    assert _family_graph("path", 5, 3, 2, 0.5, 7) == sc.Graph.path(5)


def test_the_generator_binding_names_what_is_wrong():
    with pytest.raises(sc.GraphError, match="ring: unknown field `p`"):
        sc._satcons._generate("ring", 5, p=0.3)
    with pytest.raises(sc.SatconsError, match="hypercube"):
        sc._satcons._generate("hypercube", 5)
    with pytest.raises(sc.SatconsError, match="memory budget"):
        sc._satcons._generate("complete", 10**9)
    with pytest.raises(sc.SatconsError, match="k = -1"):
        sc._satcons._generate("ring", 5, k=-1)
    assert sc._satcons._generate("erdos_renyi", 20, seed=2**64 - 1).seed == 2**64 - 1
