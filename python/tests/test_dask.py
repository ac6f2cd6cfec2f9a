"""Sweeps on a Dask cluster: repeated calls on one client, each bitwise the
same as the local sweep."""

import numpy as np
import pytest

import satcons as sc

distributed = pytest.importorskip("distributed")


def test_twenty_back_to_back_sweeps_on_one_client():
    g = sc.Graph.erdos_renyi(20, 0.3, seed=1)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0s = np.random.default_rng(0).uniform(-3, 3, (64, 20))
    local = sc.sweep(m, x0s, (0, 20), progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        for k in range(20):
            remote = sc.sweep(m, x0s, (0, 20), client=client, progress=False)
            assert remote == local, f"sweep {k} differs from the local one"


class _Future:
    """A chunk already run here, as a finished Dask future says it is."""

    status = "finished"

    def __init__(self, model, x0s, t_span, kw):
        from satcons._batch import _run_chunk

        kw = {k: v for k, v in kw.items() if k != "stop"}
        self.value = _run_chunk(model, x0s, t_span, dict(kw, threads=1))

    def done(self):
        return True

    def result(self):
        return self.value


class _SlowClient:
    """A client whose scatter, or gather, times out as Dask's does."""

    status = "running"

    def __init__(self, fail):
        self.fail = fail

    def scheduler_info(self):
        return {"workers": {"tcp://w": {}}}

    def scatter(self, model, **kw):
        if self.fail == "scatter":
            raise TimeoutError("no reply in 30 s")
        return model

    def submit(self, fn, model, x0s, t_span, kw, pure=False):
        return _Future(model, x0s, t_span, kw)

    def gather(self, futures):
        raise TimeoutError("no reply in 30 s")

    def cancel(self, futures):
        pass


def _ring_sweep(client):
    m = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))
    return sc.sweep(m, np.random.default_rng(0).uniform(-2, 2, (8, 6)), (0, 5), client=client, chunk_size=2,
                    progress=False)


def test_a_timeout_sending_the_model_is_a_satcons_error_naming_client():
    with pytest.raises(sc.SatconsError, match="client timed out sending the model"):
        _ring_sweep(_SlowClient("scatter"))


def test_a_timeout_gathering_is_a_satcons_error_with_the_chunks_done():
    with pytest.raises(sc.SatconsError, match="client timed out gathering") as e:
        _ring_sweep(_SlowClient("gather"))
    part = e.value.partial_result
    assert len(part) == 8 and part.interrupted and part.n_finished == 8


def test_a_client_with_no_workers_is_refused_at_once():
    with distributed.Client(processes=False, n_workers=0, dashboard_address=None) as client:
        with pytest.raises(sc.SatconsError, match="client has no workers"):
            _ring_sweep(client)
