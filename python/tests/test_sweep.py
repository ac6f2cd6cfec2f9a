import multiprocessing as mp
import pickle
import sys

import numpy as np
import pytest

import satcons as sc


@pytest.fixture
def case():
    g = sc.Graph.erdos_renyi(20, 0.25, seed=4)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0s = np.random.default_rng(1).uniform(-3, 3, size=(40, 20))
    return m, x0s


def test_sweep_equals_single_runs(case):
    m, x0s = case
    r = sc.sweep(m, x0s, (0, 40), progress=False)
    for k in (0, 7, 39):
        s = sc.simulate(m, x0s[k], (0, 40))
        np.testing.assert_array_equal(r.final[k], s.x_final)
        assert r.nfev[k] == s.nfev and r.consensus[k] == s.consensus()
    a = r.agreement()
    assert a["agree"] + a["disagree"] + a["no_prediction"] + a["not_finished"] == len(r)


def test_bitwise_identical_across_threads(case):
    m, x0s = case
    one = sc.sweep(m, x0s, (0, 40), threads=1, progress=False)
    two = sc.sweep(m, x0s, (0, 40), threads=2, progress=False)
    assert one == two
    np.testing.assert_array_equal(one.final, two.final)
    assert pickle.loads(pickle.dumps(one)) == one


def test_time_to_consensus(case):
    m, x0s = case
    r = sc.sweep(m, x0s, (0, 40), consensus_tol=1e-3, progress=False)
    assert np.all(np.isnan(r.time_to_consensus[~r.consensus]))
    assert np.all(r.time_to_consensus[r.consensus] > 0)


@pytest.mark.parametrize("n", [3, 20])
def test_domain_of_attraction_agrees_away_from_the_boundary(n):
    g = sc.Graph.complete(3) if n == 3 else sc.Graph.erdos_renyi(20, 0.3, seed=2)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 200, box=(-4, 4), seed=1, t_span=(0, 200), consensus_tol=1e-3,
                                progress=False)
    assert d.theorem == "3.1" and d.bounds == (-1.0, 1.0)
    a = d.agreement(margin=0.05)
    assert a["disagree"] == 0 and a["agree"] > 150, a


def test_progress_bar_silent_when_not_a_terminal(case, capsys):
    m, x0s = case
    sc.sweep(m, x0s, (0, 5), progress=True)
    out, err = capsys.readouterr()
    assert out == "" and err == ""


def _child(payload):
    m, x0s = pickle.loads(payload)
    return sc.sweep(m, x0s, (0, 10), progress=False).final.sum()


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_process_pools(case, method):
    """Models pickle into worker processes; a forked child after a sweep does not hang."""
    m, x0s = case
    local = sc.sweep(m, x0s, (0, 10), progress=False).final.sum()
    ctx = mp.get_context(method)
    with ctx.Pool(2) as pool:
        got = pool.map(_child, [pickle.dumps((m, x0s))] * 2)
    assert got == [local, local]


def test_dask_matches_local(case):
    distributed = pytest.importorskip("distributed")
    m, x0s = case
    local = sc.sweep(m, x0s, (0, 20), progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = sc.sweep(m, x0s, (0, 20), client=client, chunk_size=7)
    assert remote == local


INTERRUPT = """
import numpy as np, satcons as sc, sys
g = sc.Graph.erdos_renyi(50, 0.08, seed=1135)
m = sc.SingleIntegrator(g, sc.Saturation(1.0))
x0s = np.random.default_rng(0).uniform(-10, 10, size=(200000, 50))
print("start", flush=True)
r = sc.sweep(m, x0s, (0, 50), threads=1, progress=False)
print(r.interrupted, int((r.status == "finished").sum()), int((r.status == "cancelled").sum()), flush=True)
"""


def test_ctrl_c_stops_cleanly_and_returns_what_finished():
    import signal
    import subprocess
    import time

    p = subprocess.Popen([sys.executable, "-c", INTERRUPT], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    interrupted, finished, cancelled = out.split()
    assert interrupted == "True" and int(finished) > 0 and int(cancelled) > 0
    assert int(finished) + int(cancelled) == 200000
    assert "sweep interrupted" in err and "Traceback" not in err
