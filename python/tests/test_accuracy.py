"""With every default, the largest error over a trajectory stays within 10 x
(rtol * max|x| + atol) on saturated networks: single and double
integrators, fixed, directed and switching graphs. Each case is checked
against a reference at rtol 1e-12 (and one against scipy's DOP853 on a
right-hand side written here); the large cases are in benches/accuracy.py."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import satcons as sc

RTOLS = [1e-4, 1e-6, 1e-8]


def _uniform(n, lo=-3.0, hi=3.0, mean=0.3, seed=0):
    x0 = np.random.default_rng(seed).uniform(lo, hi, n)
    return x0 + mean - x0.mean()


def _directed_ring_with_chords(n=20):
    edges = [(i, (i + 1) % n) for i in range(n)] + [(i, (i + 7) % n, 0.5) for i in range(0, n, 3)]
    return sc.Graph.from_edges(n, edges, directed=True)


def _double_on_path():
    m = sc.DoubleIntegrator(sc.Graph.path(10), sc.Saturation(1.0))
    x0 = np.r_[_uniform(10, seed=1), _uniform(10, -2, 2, 0.4, seed=2)]
    return m, x0, (0.0, 40.0)


def _scenario(name):
    s = sc.load_scenario(name)
    return s.model, np.asarray(s.x0, dtype=float), tuple(s.t_span)


CASES = {
    "ring of 50": lambda: (sc.SingleIntegrator(sc.Graph.ring(50), sc.Saturation(1.0)), _uniform(50), (0.0, 60.0)),
    "10x10 grid": lambda: (sc.SingleIntegrator(sc.Graph.grid((10, 10)), sc.Saturation(1.0)), _uniform(100), (0.0, 40.0)),
    "fig2a": lambda: _scenario("fig2a"),
    "fig7 (double integrator)": lambda: _scenario("fig7"),
    "double integrator on a path": _double_on_path,
    "directed ring with chords": lambda: (
        sc.SingleIntegrator(_directed_ring_with_chords(), sc.Saturation(1.0)), _uniform(20), (0.0, 40.0)),
    "Section 6.2 schedule (fig5a)": lambda: _scenario("fig5a"),
}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    model, x0, span = CASES[request.param]()
    te = np.linspace(span[0], span[1], 201)
    ref = sc.simulate(model, x0, span, te, method="dopri5", rtol=1e-12, atol=1e-14, max_steps=10**7)
    return request.param, model, x0, span, te, ref


@pytest.mark.parametrize("rtol", RTOLS)
def test_the_error_follows_the_tolerance(case, rtol):
    name, model, x0, span, te, ref = case
    res = sc.simulate(model, x0, span, te, rtol=rtol, dense_output=True)
    scale = np.abs(ref.y).max()
    bound = 10 * (rtol * scale + res.options["atol"])
    err = np.abs(res.y - ref.y).max()
    assert err <= bound, f"{name} at rtol {rtol:g}: error {err:.2e} > {bound:.2e} ({res.method})"
    # Between the output times too: the dense output at the midpoints.
    mid = 0.5 * (te[1:] + te[:-1])
    dense_err = np.abs(res.sol(mid) - ref_at(model, x0, span, mid)).max()
    assert dense_err <= bound, f"{name} at rtol {rtol:g}: dense output error {dense_err:.2e}"


def ref_at(model, x0, span, t):
    return sc.simulate(model, x0, span, t, method="dopri5", rtol=1e-12, atol=1e-14, max_steps=10**7).y


def test_the_reference_agrees_with_scipy_on_a_hand_written_right_hand_side():
    # -L clip(x) on a ring, written here: the reference does not check itself.
    n = 50
    model, x0, span = CASES["ring of 50"]()
    te = np.linspace(*span, 201)
    ref = sc.simulate(model, x0, span, te, method="dopri5", rtol=1e-12, atol=1e-14)

    def rhs(t, x):
        s = np.clip(x, -1.0, 1.0)
        return np.roll(s, 1) + np.roll(s, -1) - 2 * s

    check = solve_ivp(rhs, span, x0, "DOP853", te, rtol=1e-12, atol=1e-14)
    assert np.abs(check.y - ref.y).max() < 1e-9 * np.abs(x0).max() * 10


def test_hairers_control_is_the_one_that_misses_the_tolerance():
    # The same ring with dopri5.f's control errs far past it: the test above
    # would fail without the crossing estimate and the max norm.
    model, x0, span = CASES["ring of 50"]()
    te = np.linspace(*span, 201)
    ref = sc.simulate(model, x0, span, te, method="dopri5", rtol=1e-12, atol=1e-14)
    rtol = 1e-8
    plain = sc.simulate(model, x0, span, te, rtol=rtol, method="dopri5", locate_kinks=False, error_norm="rms")
    assert np.abs(plain.y - ref.y).max() > 10 * rtol * np.abs(x0).max()
