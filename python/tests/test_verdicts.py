"""Three-way verdicts, the default tolerance, unsettled runs and readable reprs."""

from pathlib import Path

import numpy as np
import pytest

import satcons as sc

RING = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))
X0 = [3, -2, 0.5, 1, -1.5, 0.2]  # mean 0.2: consensus


def _decided_disagreements(d: sc.DomainResult, margin: float = 1e-3) -> dict:
    a = d.agreement(margin=margin)
    assert a["not_finished"] == 0, a
    return a


def test_the_section_6_1_graph_has_no_disagreement_among_decided_runs():
    # Section 6.1's graph, every default (no t_span, default tolerances).
    m = sc.SingleIntegrator(sc.Graph.erdos_renyi(50, 0.08, seed=1135), sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 200, progress=False)
    a = _decided_disagreements(d)
    assert a["disagree"] == 0, a
    assert a["undecided"] <= 5, a
    assert a["agree"] + a["undecided"] >= 190


@pytest.mark.parametrize("graph, box", [(sc.Graph.ring(30), (-4, 4)),
                                        (sc.Graph.random_regular(3, 100, seed=2), (-12, 12))])
def test_agreement_over_a_few_hundred_states(graph, box):
    # Boxes chosen so that both outcomes occur (|mean x0| beyond 1 is rarer
    # the more agents there are).
    m = sc.SingleIntegrator(graph, sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 150, seed=7, box=box, progress=False)
    a = _decided_disagreements(d)
    assert a["disagree"] == 0, a
    verdicts = set(d.sweep.verdict.tolist())
    assert verdicts <= {"consensus", "no consensus", "undecided"}
    assert {"consensus", "no consensus"} <= verdicts


def test_consensus_is_a_verdict():
    res = sc.simulate(RING, X0)
    v = res.consensus()
    assert v is sc.Verdict.CONSENSUS and bool(v) and v == "consensus"
    assert repr(v) == "Verdict.CONSENSUS" and str(v) == "consensus"
    assert not sc.Verdict.NO_CONSENSUS and not sc.Verdict.UNDECIDED
    j = res.verdict()
    assert isinstance(j, sc.Judgement) and j.verdict is v
    assert j.spread <= j.tol and j.noise < j.tol and j.time_needed is None and "tolerance" in j.reason
    # Equilibrium from the start (every agent saturated): no consensus.
    far = sc.simulate(RING, [3.0, 3.5, 2.5, 3.0, 2.8, 3.2])
    assert far.consensus() is sc.Verdict.NO_CONSENSUS


def test_a_tolerance_inside_the_noise_band_is_undecided():
    res = sc.simulate(RING, X0, (0, 300))
    j = res.verdict()
    assert j.verdict is sc.Verdict.CONSENSUS
    inside = j.noise / 10
    u = res.verdict(inside)
    assert u.verdict is sc.Verdict.UNDECIDED and "noise band" in u.reason
    sw = sc.sweep(RING, np.array([X0, X0]), (0, 300), consensus_tol=inside, progress=False)
    assert sw.verdict.tolist() == ["undecided", "undecided"] and not sw.consensus.any()
    assert sw.agreement()["undecided"] == 2 and sw.agreement()["disagree"] == 0


def test_a_spread_inside_the_noise_band_is_undecided():
    # Loose tolerances put the final spread inside the band, above a tight tol.
    res = sc.simulate(RING, X0, (0, 300), rtol=1e-3, atol=1e-3)
    j = res.verdict()
    assert j.verdict is sc.Verdict.CONSENSUS
    k = res.verdict(j.spread * 0.5) if j.spread > 0 else None
    if k is not None:
        assert k.verdict is sc.Verdict.UNDECIDED


def test_an_unsettled_run_warns_and_a_settled_one_does_not():
    short = sc.simulate(RING, X0, (0, 1))
    assert short.success and not short.settled
    assert short.consensus() is sc.Verdict.UNDECIDED
    [w] = [w for w in short.warnings if "unsettled" in w]
    assert "still shrinking" in w and "rate" in w and "more time units" in w
    j = short.verdict()
    assert j.rate > 0 and j.time_needed > 0
    long = sc.simulate(RING, X0, (0, 300))
    assert long.settled and not any("unsettled" in w for w in long.warnings)
    auto = sc.simulate(RING, X0)
    assert auto.settled and not any("unsettled" in w for w in auto.warnings)
    assert auto.t_span[0] == 0 and auto.t_span[1] > 10


def test_no_span_on_a_disconnected_graph_asks_for_one():
    g = sc.Graph.from_edges(4, [(0, 1), (2, 3)])
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    with pytest.raises(sc.SatconsError, match="t_span"):
        sc.simulate(m, [0, 1, 2, 3])
    with pytest.raises(sc.SatconsError, match="t_span"):
        sc.sweep(m, np.zeros((2, 4)), progress=False)
    assert sc.simulate(m, [0, 1, 2, 3], (0, 5)).success


@pytest.mark.parametrize("bad", [-1.0, 0.0, float("nan"), float("inf"), "1e-4", True])
def test_bad_consensus_tol_is_an_option_error(bad):
    with pytest.raises(sc.OptionError, match="consensus_tol"):
        sc.sweep(RING, np.array([X0]), (0, 1), consensus_tol=bad, progress=False)
    with pytest.raises(sc.OptionError, match="tol"):
        sc.simulate(RING, X0, (0, 1)).consensus(bad)


def test_reprs_are_short_summaries():
    res = sc.simulate(RING, X0)
    r = repr(res)
    assert r.startswith("SimulationResult(") and "consensus" in r and "nfev=" in r and len(r) < 300, r
    x0s = np.random.default_rng(0).uniform(-0.5, 0.5, size=(10_000, 6))
    sw = sc.sweep(RING, x0s, (0, 2), progress=False)
    r = repr(sw)
    assert len(r) < 600 and "10000 runs" in r and "undecided" in r and "[" not in r, r
    d = sc.domain_of_attraction(RING, 20, box=(-3, 3), progress=False)
    r = repr(d)
    assert len(r) < 600 and "Theorem 3.1" in r and "-1 <= mean x0 <= 1" in r and "agree" in r, r


def _cli(*args):
    import subprocess
    import sys
    return subprocess.run([sys.executable, "-m", "satcons.cli", *args], capture_output=True, text=True)


@pytest.mark.parametrize("t1, warns", [(1.0, True), (150.0, False)])
def test_satcons_run_prints_the_unsettled_warning_on_stderr(tmp_path, t1, warns):
    from satcons import paper
    text = (paper.scenario_dir() / "fig2a.toml").read_text().replace("t_span = [0.0, 150.0]", f"t_span = [0.0, {t1}]")
    scen = tmp_path / "short.toml"
    scen.write_text(text)
    r = _cli("run", str(scen), "--out", str(tmp_path), "--format", "csv")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if "unsettled" in ln]
    assert len(lines) == (1 if warns else 0), r.stderr
    assert ("undecided" if warns else "consensus") in r.stdout, r.stdout
    if warns:
        assert lines[0].startswith("warning: ") and "more time units" in lines[0]


def test_a_large_spread_drifting_under_saturation_is_not_settled():
    # Saturated agents close a spread of 2000 at a speed of about 2: a run of
    # 1 sees a ten-thousandth of it go, and consensus comes about 1000 later.
    m = sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
    x0 = [1000.0, -1000.0, 0.0]
    short = sc.simulate(m, x0, (0, 1))
    assert short.consensus() == sc.Verdict.UNDECIDED and not short.settled
    assert any("still shrinking" in w or "still moves" in w for w in short.warnings)
    assert sc.predict(m, x0).consensus
    assert sc.simulate(m, x0).consensus() == sc.Verdict.CONSENSUS


@pytest.mark.parametrize(
    "graph, x0, words",
    [
        (sc.Graph.from_edges(1, []), [0.5], "single agent"),
        (sc.Graph.path(3), [1e308, -1e308, 0.0], "spread of inf"),
    ],
)
def test_no_default_horizon_says_why_without_blaming_t_span(graph, x0, words):
    m = sc.SingleIntegrator(graph, sc.Saturation(1.0))
    with pytest.raises(sc.SatconsError, match=words) as e:
        sc.simulate(m, x0)
    assert "t_span = (" not in str(e.value)


def _double_reproducer(v_mean):
    m = sc.DoubleIntegrator(sc.Graph.erdos_renyi(12, 0.4, seed=2), sc.Saturation(1.0))
    x0 = np.random.default_rng(0).uniform(-5, 5, 24)
    x0[12:] += v_mean - x0[12:].mean()
    return m, x0


@pytest.mark.parametrize("v_mean", [1.01, 0.99])
def test_double_integrators_are_judged_from_the_velocities_on_both_sides_of_the_level(v_mean):
    m, x0 = _double_reproducer(v_mean)
    res = sc.simulate(m, x0)
    j = res.verdict()
    assert sc.predict(m, x0).consensus is (v_mean <= 1.0)
    assert j.verdict is (sc.Verdict.CONSENSUS if v_mean <= 1.0 else sc.Verdict.NO_CONSENSUS), j.reason
    # The tolerance follows the velocities (about 1), not the positions
    # drifting as t * mean v0.
    assert j.tol < 1e-3
    if v_mean > 1.0:
        assert "periods of the slowest mode" in j.reason
    assert res.settled and "settled" in res.message


@pytest.mark.parametrize("case, want", [("fig7", sc.Verdict.CONSENSUS), ("fig8", sc.Verdict.NO_CONSENSUS)])
def test_the_papers_double_integrator_runs_are_decided_by_the_verdict(case, want):
    s = sc.load_scenario(Path(sc.__file__).parent / "scenarios" / f"{case}.toml")
    res = s.simulate()
    assert res.verdict().verdict is want, res.verdict().reason
    assert sc.predict(s.model, s.x0).consensus is (want is sc.Verdict.CONSENSUS)


def test_settled_and_the_verdict_never_disagree_and_an_undecided_run_says_why():
    ring = sc.SingleIntegrator(sc.Graph.ring(50), sc.Saturation(1.0))
    x = np.linspace(-5, 5, 50)
    x += 0.3 - x.mean()
    for span in [(0, 1), (0, 5), None]:
        res = sc.simulate(ring, x, span) if span else sc.simulate(ring, x)
        j = res.verdict()
        assert res.settled is (j.verdict is not sc.Verdict.UNDECIDED), (span, j.reason)
        if not res.settled:
            [w] = [w for w in res.warnings if "unsettled" in w]
            assert "run longer" in w or "more time units" in w, w


def test_a_run_without_a_span_ends_soon_after_it_settles_and_t_eval_sets_the_span():
    res = sc.simulate(RING, X0)
    assert res.settled and res.t_final < 40, res.t_final
    assert "settled" in res.message and "end of the time span" not in res.message
    te = np.linspace(0, 500, 101)
    res = sc.simulate(RING, X0, t_eval=te)
    assert res.t_span == (0.0, 500.0) and np.array_equal(res.t, te)
