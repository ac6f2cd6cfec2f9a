"""One name per concept (docs/names.md): the new names work, and the earlier
ones still work with a DeprecationWarning."""

from __future__ import annotations

import numpy as np
import pytest

import satcons as sc


def _model():
    return sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))


X0 = np.array([1.5, -0.5, 0.25, 0.0])


def test_schedule_periodic_and_its_earlier_name():
    segs = [sc.Segment(1.0, [(0, 1, sc.Const(1.0))])]
    s = sc.Schedule(2, segs, periodic=True)
    assert s.periodic and s.length == 1.0 and "periodic=True" in repr(s)
    with pytest.warns(DeprecationWarning, match="periodic"):
        old = sc.Schedule(2, segs, period=True)
    assert old == s
    with pytest.raises(sc.SatconsError, match="periodic= only"):
        sc.Schedule(2, segs, periodic=True, period=True)
    with pytest.raises(sc.SatconsError, match="periodic"):
        sc.Schedule(2, segs, periodic="yes")


def test_x_final_and_decision_value_on_a_run():
    res = sc.simulate(_model(), X0, (0.0, 5.0))
    np.testing.assert_array_equal(res.x_final, res.y[:, -1])
    assert res.decision_value() == pytest.approx(X0.mean(), abs=1e-12)
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(res.final, res.x_final)
    with pytest.warns(DeprecationWarning):
        assert res.decision_quantity() == res.decision_value()


def test_x_final_and_decision_value_on_sweeps():
    m = _model()
    r = sc.sweep(m, np.vstack([X0, -X0]), (0.0, 5.0), progress=False)
    assert r.x_final.shape == (2, 4)
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(r.final, r.x_final)
    d = sc.domain_of_attraction(m, 4, t_span=(0.0, 5.0), progress=False)
    assert d.decision_name == "mean x0"
    with pytest.warns(DeprecationWarning):
        np.testing.assert_array_equal(d.coordinate, d.decision_value)
    with pytest.warns(DeprecationWarning):
        assert d.coordinate_name == d.decision_name
