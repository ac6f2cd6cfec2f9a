"""The implicit method ``method="rodas"`` from Python: agreement with
Dormand–Prince, its work counters, and what it refuses."""

import numpy as np
import pytest

import satcons as sc


def grid_case(side=15, mean=1.3):
    g = sc.Graph.grid((side, side))
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = np.random.default_rng(0).uniform(-5, 5, g.n)
    return m, x0 + mean - x0.mean()


def test_rodas_agrees_with_dopri5_at_tight_tolerance():
    m, x0 = grid_case()
    span = (0.0, 200.0)
    ref = sc.simulate(m, x0, span, method="dopri5", rtol=1e-12, atol=1e-14)
    res = sc.simulate(m, x0, span, method="rodas", rtol=1e-9, atol=1e-11)
    assert res.success and res.method == "rodas" and res.options["method"] == "rodas"
    assert np.max(np.abs(res.x_final - ref.x_final)) < 1e-6
    assert res.njev > 0 and res.nlu > 0
    # The factors are reused between kinks.
    assert res.nlu < res.nstep
    # The explicit methods factor nothing.
    assert ref.njev == 0 and ref.nlu == 0
    assert abs(res.invariants["sum x"]) < 1e-9


def test_rodas_on_a_directed_graph_and_a_double_integrator():
    edges = [(i, (i + 1) % 12, 1.0 + 0.5 * (i % 3)) for i in range(12)] + [(i, (i + 5) % 12, 0.3) for i in range(12)]
    g = sc.Graph.from_edges(12, edges, directed=True)
    x0 = np.linspace(-4.0, 4.0, 12) + 1.0
    for m, x in [(sc.SingleIntegrator(g, sc.Saturation(1.0)), x0),
                 (sc.DoubleIntegrator(sc.Graph.grid((3, 4)), sc.Saturation(1.0)), np.concatenate([x0, -x0 / 2]))]:
        ref = sc.simulate(m, x, (0.0, 30.0), method="dopri5", rtol=1e-12, atol=1e-14)
        res = sc.simulate(m, x, (0.0, 30.0), method="rodas", rtol=1e-9, atol=1e-11)
        assert res.success
        assert np.max(np.abs(res.x_final - ref.x_final)) < 1e-6


def test_a_factor_beyond_the_memory_budget_is_refused_by_name():
    m, x0 = grid_case(30)
    with pytest.raises(sc.SatconsError, match="jacobian"):
        sc.simulate(m, x0, (0.0, 10.0), method="rodas", memory_budget=300_000)
    # The explicit method runs within the same budget.
    res = sc.simulate(m, x0, (0.0, 10.0), method="dopri5", memory_budget=300_000, t_eval=[10.0])
    assert res.success


def test_an_unknown_method_is_refused():
    m, x0 = grid_case(4)
    with pytest.raises(sc.SatconsError, match="rodas"):
        sc.simulate(m, x0, (0.0, 1.0), method="rosenbrock")
