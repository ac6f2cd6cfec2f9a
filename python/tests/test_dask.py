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
