"""One name per concept (docs/names.md): the names work, and the earlier
ones (never released) are gone."""

from __future__ import annotations

import numpy as np
import pytest

import satcons as sc


def _model():
    return sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))


X0 = np.array([1.5, -0.5, 0.25, 0.0])


def test_schedule_periodic():
    segs = [sc.Segment(1.0, [(0, 1, sc.Const(1.0))])]
    s = sc.Schedule(2, segs, periodic=True)
    assert s.periodic and s.length == 1.0 and "periodic=True" in repr(s)
    with pytest.raises(TypeError, match="period"):
        sc.Schedule(2, segs, period=True)
    with pytest.raises(sc.SatconsError, match="periodic"):
        sc.Schedule(2, segs, periodic="yes")


def test_x_final_and_decision_value_on_a_run():
    res = sc.simulate(_model(), X0, (0.0, 5.0))
    np.testing.assert_array_equal(res.x_final, res.y[:, -1])
    assert res.decision_value() == pytest.approx(X0.mean(), abs=1e-12)
    assert not hasattr(res, "final") and not hasattr(res, "decision_quantity")


def test_x_final_and_decision_value_on_sweeps():
    m = _model()
    r = sc.sweep(m, np.vstack([X0, -X0]), (0.0, 5.0), progress=False)
    assert r.x_final.shape == (2, 4) and not hasattr(r, "final")
    d = sc.domain_of_attraction(m, 4, t_span=(0.0, 5.0), progress=False)
    assert d.decision_name == "mean x0"
    assert not hasattr(d, "coordinate") and not hasattr(d, "coordinate_name")
