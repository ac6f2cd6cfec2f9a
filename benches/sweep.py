#!/usr/bin/env python3
"""Sweep throughput: M runs of the 50-agent paper graph (Section 6.1's
G(50, 0.08), s = 1, t in [0, 50], rtol 1e-6) with satcons on 1 and 2
threads, against the best a Python user can do without satcons: scipy's
solve_ivp (RK45, sparse RHS) in a multiprocessing.Pool of 2, timed in the
same run (on fewer runs: it is slow) and reported as runs per second.

    python benches/sweep.py [--runs 10000] [--scipy-runs 200]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import satcons as sc  # noqa: E402

T = 50.0
_A = _d = None


def _init(indptr, indices, data, n):
    global _A, _d
    _A = sp.csr_matrix((data, indices, indptr), shape=(n, n))
    _d = np.asarray(_A.sum(axis=1)).ravel()


def _scipy_run(x0):
    def f(t, x):
        y = np.clip(x, -1.0, 1.0)
        return _A @ y - _d * y

    r = solve_ivp(f, (0, T), x0, method="RK45", rtol=1e-6, atol=1e-9, t_eval=[T])
    return float(np.ptp(r.y[:, -1]))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=10_000)
    p.add_argument("--scipy-runs", type=int, default=200)
    args = p.parse_args()
    g = sc.Graph.erdos_renyi(50, 0.08, seed=1135)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0s = np.random.default_rng(0).uniform(-10, 10, size=(args.runs, 50))
    rows = []
    res = {}
    for threads in (1, 2):
        t = time.perf_counter()
        res[threads] = sc.sweep(m, x0s, (0, T), threads=threads, consensus_tol=1e-3, progress=False)
        dt = time.perf_counter() - t
        rows.append((f"satcons sweep, {threads} thread{'s' if threads > 1 else ''}", args.runs, dt))
    assert res[1] == res[2], "results differ between thread counts"
    A = sp.csr_matrix(g.adjacency())
    with mp.get_context("spawn").Pool(2, initializer=_init, initargs=(A.indptr, A.indices, A.data, 50)) as pool:
        pool.map(_scipy_run, x0s[:4])
        t = time.perf_counter()
        pool.map(_scipy_run, x0s[: args.scipy_runs], chunksize=8)
        dt = time.perf_counter() - t
    rows.append(("scipy solve_ivp RK45, multiprocessing.Pool(2)", args.scipy_runs, dt))
    base = rows[0][1] / rows[0][2]
    print("| contender | runs | seconds | runs per second | vs satcons 1 thread |")
    print("|---|---|---|---|---|")
    for name, n, dt in rows:
        print(f"| {name} | {n} | {dt:.2f} | {n / dt:.0f} | {n / dt / base:.2f}x |")
    a = res[2].agreement()
    print(f"\nagreement with Theorem 3.1: {a['agree']} agree, {a['disagree']} disagree "
          f"(spread <= 1e-3 at t = {T:g}; runs with |mean x0| near 1 converge slowly and may not have settled), "
          f"{a['not_finished']} not finished")


if __name__ == "__main__":
    main()
