"""Sweeps on a Dask cluster: the batch is cut into chunks, each run on a
worker by the same Rust batch runner, and gathered in order, so the result is
bitwise the same as :func:`satcons.sweep` on one machine.

Example::

    from distributed import Client, LocalCluster
    import satcons as sc
    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        res = sc.sweep(model, x0s, (0, 50), client=client)

Needs the ``satcons[dask]`` extra.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Optional, Tuple

import numpy as np

from ._batch import SweepResult, _not_run, _run_chunk


def _chunk(model: Any, x0s: np.ndarray, t_span: Tuple[float, float], kw: dict) -> SweepResult:
    # One thread per task: Dask already runs tasks side by side.
    return _run_chunk(model, x0s, t_span, dict(kw, threads=kw["threads"] or 1))


def sweep_on(client: Any, model: Any, x0s: np.ndarray, t_span: Tuple[float, float], kw: dict,
             chunk_size: Optional[int] = None) -> SweepResult:
    """Runs the sweep on ``client`` (a ``distributed.Client``) in chunks.

    Ctrl-C while waiting cancels every chunk not yet done and raises
    ``KeyboardInterrupt`` with the chunks that were done as
    ``partial_result`` (the others' rows ``"cancelled"``).
    """
    m = len(x0s)
    if m == 0:
        return _chunk(model, x0s, t_span, kw)
    if chunk_size is None:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        chunk_size = max(1, -(-m // (4 * workers)))
    starts = range(0, m, chunk_size)
    # A fresh key per call (hash=False): with content-hashed keys a repeated
    # sweep of the same model scatters under the key the previous call is
    # releasing, and the scheduler drops the data its new tasks depend on
    # ("lost dependencies").
    model_f = client.scatter(model, broadcast=True, hash=False)
    futures = [client.submit(_chunk, model_f, x0s[a:a + chunk_size], t_span, kw, pure=False) for a in starts]
    try:
        return SweepResult.concat(client.gather(futures))
    except KeyboardInterrupt as e:
        done = [f.status == "finished" for f in futures]
        client.cancel([f for f, d in zip(futures, done) if not d])
        parts = [f.result() if d else _not_run(x0s[a:a + chunk_size]) for f, d, a in zip(futures, done, starts)]
        e.partial_result = dataclasses.replace(SweepResult.concat(parts), interrupted=True)
        raise
