import pickle
import signal
import threading
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import satcons as sc


def test_shapes_and_counters(small_case):
    # Dormand-Prince's counters (under "auto" this case goes on with RKC).
    m, x0 = small_case
    res = sc.simulate(m, x0, (0, 50), method="dopri5")
    assert res.success and res.status == "finished"
    assert res.t.shape == (res.naccept + 1,) and res.y.shape == (50, res.naccept + 1)
    np.testing.assert_array_equal(res.x_final, res.y[:, -1])
    # Six evaluations an attempt: accepted, rejected, or shortened to land on
    # a saturation level (nkinks); two more for the first stage and hinit;
    # one more after each accepted step whose crossings were corrected.
    assert res.ncorrected > 0
    assert res.nfev == 6 * (res.naccept + res.nreject + res.nkinks) + 2 + res.ncorrected
    assert res.invariants["sum x"] < 1e-13
    assert res.invariants["storage increase"] < 1e-10
    assert res.invariants["order bounds"] < 1e-12
    assert not res.consensus()


def test_linear_consensus_is_the_matrix_exponential():
    g = sc.Graph.watts_strogatz(20, 4, 0.3, seed=2)
    x0 = np.linspace(-3, 4, 20)
    res = sc.simulate(sc.SingleIntegrator(g, sc.Identity()), x0, (0, 3), rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(res.x_final, expm(-3 * g.laplacian()) @ x0, atol=1e-9)


def test_against_scipy_tight_reference(small_case):
    m, x0 = small_case
    ref = solve_ivp(lambda t, x: m.rhs(t, x), (0, 20), x0, method="DOP853", rtol=1e-13, atol=1e-13)
    res = sc.simulate(m, x0, (0, 20), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(res.x_final, ref.y[:, -1], atol=1e-7)


def test_t_eval_and_dense_output(small_case):
    m, x0 = small_case
    te = np.linspace(0, 10, 101)
    res = sc.simulate(m, x0, (0, 10), t_eval=te, dense_output=True)
    np.testing.assert_array_equal(res.t, te)
    np.testing.assert_allclose(res.sol(te), res.y, atol=1e-12)
    assert res.sol(2.5).shape == (50,)
    plain = sc.simulate(m, x0, (0, 10))
    assert plain.nfev == res.nfev
    back = pickle.loads(pickle.dumps(res))
    np.testing.assert_array_equal(back.sol(te), res.sol(te))
    np.testing.assert_array_equal(back.y, res.y)


def test_schedule_boundaries_hit_exactly(paper_schedule):
    m = sc.SingleIntegrator(paper_schedule, sc.Saturation([1, 2, 3, 4]))
    res = sc.simulate(m, [5.3, -1.6, 3.8, -2.5], (0, 400), rtol=1e-9, atol=1e-11)
    assert set(m.breakpoints(0, 400)) <= set(res.t)
    assert res.nbreakpoints == 119
    np.testing.assert_allclose(res.x_final, [2, 1, 1, 1], atol=1e-4)


def test_failed_run_keeps_its_trajectory(small_case):
    m, x0 = small_case
    res = sc.simulate(m, x0, (0, 50), max_steps=20)
    assert not res.success and res.status == "max_steps"
    assert "max_steps" in res.message and res.t_final < 50
    assert res.t.size == res.naccept + 1 and np.isfinite(res.y).all()


def test_steady_state(small_case):
    m, x0 = small_case
    res = sc.simulate(m, x0, (0, 1e5), steady_tol=1e-5)
    assert res.status == "steady_state" and res.t_final < 1e3


def test_strict_invariants(small_case):
    m, x0 = small_case
    res = sc.simulate(m, x0, (0, 5), strict_invariants=1e-300)
    assert res.status == "invariant_violated" and not res.success


def test_simulate_releases_the_gil():
    """While a simulation runs in one thread, Python code runs in another.

    This checks the behaviour, not the clock: the main thread stamps the time
    every millisecond while a worker runs simulations, and some stamps must
    fall strictly inside one simulation call. Were the GIL held during the
    call, the main thread could run at most once inside it (if the worker
    were switched out between its first stamp and entering Rust), however
    fast or loaded the machine.
    """
    g = sc.Graph.ring(20000)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = np.random.default_rng(0).uniform(-5, 5, g.n)
    calls, stamps, done = [], [], threading.Event()

    def worker():
        for _ in range(20):
            t0 = time.perf_counter()
            sc.simulate(m, x0, (0, 2), t_eval=[2.0], method="dopri5")
            calls.append((t0, time.perf_counter()))
            if any(sum(a < s < b for s in stamps) >= 3 for a, b in calls):
                break
        done.set()

    th = threading.Thread(target=worker)
    th.start()
    while not done.is_set():
        stamps.append(time.perf_counter())
        time.sleep(0.001)
    th.join()
    inside = max(sum(a < s < b for s in stamps) for a, b in calls)
    assert inside >= 3, f"{len(calls)} calls of {min(b - a for a, b in calls):.3f} s or more, at most {inside} stamps inside one"


def test_bitwise_deterministic_across_runs_and_pickling(small_case, paper_schedule):
    m, x0 = small_case
    cases = [(m, x0), (sc.SingleIntegrator(paper_schedule, sc.Saturation([1, 2, 3, 4])), np.array([5.3, -1.6, 3.8, -2.5])),
             (sc.DoubleIntegrator(sc.Graph.path(5), sc.Saturation(1.0)), np.linspace(-2, 2, 10))]
    for model, x in cases:
        a = sc.simulate(model, x, (0, 30), dense_output=True)
        b = sc.simulate(pickle.loads(pickle.dumps(model)), x, (0, 30), dense_output=True)
        c = pickle.loads(pickle.dumps(a))
        for r in (b, c):
            np.testing.assert_array_equal(r.t, a.t)
            np.testing.assert_array_equal(r.y, a.y)
            assert r.nfev == a.nfev and r.invariants == a.invariants
        np.testing.assert_array_equal(c.sol(np.linspace(0, 30, 7)), a.sol(np.linspace(0, 30, 7)))


def test_dense_evaluation_is_held_to_the_budget(small_case):
    m, x0 = small_case
    res = sc.simulate(m, x0, (0, 5), dense_output=True)
    sc.set_memory_budget(1 << 20)
    try:
        # 50 agents at 10**5 times: 40 MB of output, refused before it is made.
        with pytest.raises(sc.SatconsError, match="'t'"):
            res.sol(np.linspace(0, 5, 10**5))
        assert res.sol(np.linspace(0, 5, 100)).shape == (50, 100)
    finally:
        sc.set_memory_budget(None)
    with pytest.raises(sc.SatconsError, match="t must be"):
        res.sol(np.array([1.0 + 2j]))
    with pytest.raises(sc.SatconsError, match="dense output covers"):
        res.sol(np.array([6.0]))


def test_unpickled_dense_output_is_validated():
    from satcons._satcons import _dense_from_parts

    ok = _dense_from_parts(1, np.array([0.0, 1.0]), np.zeros(5))
    assert ok.span == (0.0, 1.0)
    for dim, t, c, name in [
        (-1, [0.0, 1.0], np.zeros(5), "dim"),
        (2**62, [0.0, 1.0], np.zeros(5), "coefficients"),
        (1, [1.0, 0.0], np.zeros(5), "decrease"),
        (1, [], np.zeros(0), "coefficients"),
        ("1", [0.0, 1.0], np.zeros(5), "dim"),
    ]:
        with pytest.raises(sc.SatconsError, match=name):
            _dense_from_parts(dim, np.array(t, dtype=float), c)


def test_dense_evaluation_stops_on_ctrl_c():
    # Two agents at 10**7 times: 160 MB and about a second of work, or more.
    m = sc.SingleIntegrator(sc.Graph.path(2), sc.Saturation(1.0))
    res = sc.simulate(m, [1.0, -1.0], (0, 1), dense_output=True)
    ts = np.linspace(0, 1, 10**7)
    timer = threading.Timer(0.1, lambda: signal.raise_signal(signal.SIGINT))
    done = False
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            res.sol(ts)
            done = True
            time.sleep(5)
    finally:
        timer.cancel()
    assert not done, "the evaluation ran to its end before the signal was seen"
    assert time.perf_counter() - start < 20.0  # "done" shows the behaviour; this catches a lost signal


def test_schedules_at_huge_times_are_refused_not_hung(paper_schedule):
    m = sc.SingleIntegrator(paper_schedule, sc.Saturation(1.0))
    with pytest.raises(sc.SatconsError, match="t_span.*time resolution"):
        sc.simulate(m, [1.0, 2.0, 3.0, 4.0], (1e17, 1e17 + 100))


def test_nanosecond_schedules_run_within_max_steps():
    on = sc.Segment(5e-10, [(0, 1, 1.0)])
    off = sc.Segment(5e-10, [])
    m = sc.SingleIntegrator(sc.Schedule(2, [on, off], periodic=True), sc.Saturation(1.0))
    res = sc.simulate(m, [1.0, -1.0], (0, 1e3), max_steps=1000)
    assert res.status == "max_steps" and res.nbreakpoints >= 990


def test_huge_velocities_are_integrated():
    m = sc.DoubleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
    res = sc.simulate(m, [0.0, 1.0, -1.0, 1e150, -2e150, 1e150], (0, 1))
    assert res.success, res.message
    assert np.isfinite(res.x_final).all()
