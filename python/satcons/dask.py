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
import time
import uuid
from typing import Any, Optional, Tuple

import numpy as np

from ._batch import SweepResult, _not_run, _run_chunk
from ._satcons import SatconsError

#: Seconds between two looks at the chunks while waiting for them: Ctrl-C
#: is seen within this (a blocking gather waits inside Dask's event loop).
POLL = 0.05


def _wait(futures: list) -> None:
    """Returns once every future is done (finished, failed or cancelled),
    sleeping in short steps in this thread, where Python sees a signal."""
    pending = list(futures)
    while pending:
        pending = [f for f in pending if not f.done()]
        if pending:
            time.sleep(POLL)


#: Seconds between two looks, from a running chunk, at whether the sweep
#: was stopped (each look is a round trip to the scheduler).
STOP_POLL = 0.25


class _Stopped(Exception):
    """Raised in a chunk's progress check once the sweep's stop event is set."""


def _chunk(model: Any, x0s: np.ndarray, t_span: Tuple[float, float], kw: dict) -> SweepResult:
    # One thread per task: Dask already runs tasks side by side. ``stop``
    # names the sweep's stop event.
    kw = dict(kw, threads=kw["threads"] or 1)
    stop = kw.pop("stop", None)
    if stop is None:
        return _run_chunk(model, x0s, t_span, kw)
    # Dask cannot stop a task that runs: the chunk looks at the sweep's stop
    # event from the batch's progress check and stops its runs itself.
    from distributed import Event

    event = Event(stop)
    last = [time.monotonic()]

    def check(done: int) -> None:
        now = time.monotonic()
        if now - last[0] >= STOP_POLL:
            last[0] = now
            if event.is_set():
                raise _Stopped()

    try:
        return _run_chunk(model, x0s, t_span, kw, check)
    except _Stopped as e:
        return dataclasses.replace(e.partial_result, interrupted=True)  # type: ignore[attr-defined]


def sweep_on(client: Any, model: Any, x0s: np.ndarray, t_span: Tuple[float, float], kw: dict,
             chunk_size: Optional[int] = None) -> SweepResult:
    """Runs the sweep on ``client`` (a ``distributed.Client``) in chunks.

    Ctrl-C while waiting (seen within :data:`POLL` seconds) cancels every
    chunk not yet done, tells the running ones to stop their runs (they look
    every :data:`STOP_POLL` seconds, so workers are free soon after), and
    raises ``KeyboardInterrupt`` with the chunks that were done as
    ``partial_result`` (the others' rows ``"cancelled"``).

    A client with no workers is refused before anything is sent, and a
    Dask timeout (sending the model, gathering the chunks) is a
    ``SatconsError`` naming ``client``; one while gathering carries the
    chunks that were done as ``partial_result``.
    """
    m = len(x0s)
    status = getattr(client, "status", "running")
    if status not in ("running", "connecting", "newly-created"):
        raise SatconsError(f"client is {status}, not running: open a new distributed.Client")
    if m == 0:
        return _chunk(model, x0s, t_span, kw)
    workers = _workers(client)
    if chunk_size is None:
        chunk_size = max(1, -(-m // (4 * workers)))
    starts = range(0, m, chunk_size)
    # A fresh key per call (hash=False): with content-hashed keys a repeated
    # sweep of the same model scatters under the key the previous call is
    # releasing, and the scheduler drops the data its new tasks depend on
    # ("lost dependencies").
    try:
        model_f = client.scatter(model, broadcast=True, hash=False)
    except TimeoutError as e:
        raise SatconsError(f"client timed out sending the model to its workers ({e or 'no reply'})") from None
    stop = f"satcons-sweep-stop-{uuid.uuid4().hex}"
    futures = [client.submit(_chunk, model_f, x0s[a:a + chunk_size], t_span, dict(kw, stop=stop),
                             pure=False) for a in starts]
    try:
        _wait(futures)
        return SweepResult.concat(client.gather(futures))
    except KeyboardInterrupt as e:
        e.partial_result = _stop(client, futures, starts, x0s, chunk_size, stop)  # type: ignore[attr-defined]
        raise
    except TimeoutError as e:
        err = SatconsError(f"client timed out gathering the chunks ({e or 'no reply'}); the chunks that were done "
                           "are in .partial_result")
        err.partial_result = _stop(client, futures, starts, x0s, chunk_size, stop)  # type: ignore[attr-defined]
        raise err from None


def _workers(client: Any) -> int:
    """How many workers ``client``'s scheduler has; none is a SatconsError
    (scattering to no worker waits for one, then times out)."""
    try:
        workers = len(client.scheduler_info().get("workers", {}))
    except Exception as e:  # noqa: BLE001 - a client that lost its scheduler
        raise SatconsError(f"client cannot reach its scheduler ({type(e).__name__}: {e})") from None
    if workers == 0:
        raise SatconsError("client has no workers: start some (LocalCluster(n_workers=...), dask worker), "
                           "or keep an adaptive cluster's minimum at 1 or more")
    return workers


def _stop(client: Any, futures: list, starts: range, x0s: np.ndarray, chunk_size: int, stop: str) -> SweepResult:
    """Stops a sweep part way: cancels the chunks not done, tells the
    running ones to stop their runs (they look every :data:`STOP_POLL`
    seconds, so workers are free soon after), and returns the chunks that
    were done, the others' rows ``"cancelled"``."""
    done = [f.status == "finished" for f in futures]
    try:
        from distributed import Event

        Event(stop, client=client).set()
    except Exception:  # noqa: BLE001 - a scheduler gone; the cancel below still frees what it can
        pass
    client.cancel([f for f, d in zip(futures, done) if not d])
    parts = [f.result() if d else _not_run(x0s[a:a + chunk_size]) for f, d, a in zip(futures, done, starts)]
    return dataclasses.replace(SweepResult.concat(parts), interrupted=True)
