#!/usr/bin/env python3
"""Times satcons's sparse lambda_2 (and lambda_max) against scipy's eigsh
(ARPACK) on the same graphs, in one run on one machine, and writes
benches/results/spectra.md.

    python benches/spectra.py            # the 300 x 300 grid, random 6-regular of 10^5, 3-D grid of 10^6
    python benches/spectra.py --quick    # small sizes, for a smoke run

scipy is given its best route for each graph: shift-invert about -1e-3 (a
sparse LU of L + 1e-3 I) where that LU stays sparse (the grid), and plain
Lanczos for the smallest values (which='SA') where it does not (the random
regular graph, whose LU fills in). Both are asked for the same accuracy:
satcons stops when the residual bound of its Ritz value is below 1e-11
relative (spectra::TOL), and ARPACK's tol has the same meaning, so scipy
gets tol=1e-11 (its default, machine precision, asks for far more). The
agreement column is |satcons - scipy| / scipy.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np
import scipy
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import satcons as sc

# satcons_core::spectra::TOL, the relative residual bound both stop at.
TOL = 1e-11


def laplacian(g):
    a = g.adjacency().tocsr()
    return (sp.diags(np.asarray(a.sum(axis=1)).ravel()) - a).tocsc()


def best_of(f, repeat):
    times, value = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        value = f()
        times.append(time.perf_counter() - t)
    return min(times), value


def scipy_lambda2(l, route):
    if route == "shift-invert":
        vals = sla.eigsh(l, k=2, sigma=-1e-3, which="LM", tol=TOL, return_eigenvectors=False)
    else:
        vals = sla.eigsh(l, k=2, which="SA", tol=TOL, return_eigenvectors=False)
    return float(np.sort(vals)[1])


def scipy_lambda_max(l):
    return float(sla.eigsh(l, k=1, which="LA", tol=TOL, return_eigenvectors=False)[0])


def rows(cases, repeat):
    out = []
    for name, g, route in cases:
        l = laplacian(g)
        t_sc, lam2 = best_of(g.algebraic_connectivity, repeat)
        t_sp, ref2 = best_of(lambda: scipy_lambda2(l, route), repeat)
        out.append((f"lambda_2, {name}", g.n, t_sc, t_sp, f"eigsh {route}", lam2, ref2))
        t_sc, top = best_of(g.lambda_max, repeat)
        t_sp, ref = best_of(lambda: scipy_lambda_max(l), repeat)
        out.append((f"lambda_max, {name}", g.n, t_sc, t_sp, "eigsh LA", top, ref))
    return out


def closed_form_rows(side, repeat):
    """A 3-D grid, beyond scipy's reach in reasonable time, against its
    closed forms: lambda_2 = 4 sin^2(pi / 2 side), lambda_max = 3 * 4
    sin^2(pi (side - 1) / 2 side)."""
    g = sc.Graph.grid((side, side, side))
    name = f"3-D grid {side}^3"
    s2 = lambda x: 4.0 * np.sin(x) ** 2
    out = []
    t, lam2 = best_of(g.algebraic_connectivity, repeat)
    out.append((f"lambda_2, {name}", g.n, t, lam2, s2(np.pi / (2 * side))))
    t, top = best_of(g.lambda_max, repeat)
    out.append((f"lambda_max, {name}", g.n, t, top, 3 * s2(np.pi * (side - 1) / (2 * side))))
    return out


def closed_form_table(out):
    lines = [
        "| quantity, graph | n | satcons (s) | value | closed form | rel. diff |",
        "| --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for what, n, t, v, exact in out:
        lines.append(f"| {what} | {n} | {t:.3f} | {v:.12g} | {exact:.12g} | {abs(v - exact) / exact:.1e} |")
    return "\n".join(lines)


def table(out):
    lines = [
        "| quantity, graph | n | satcons (s) | scipy (s) | scipy route | scipy / satcons | value | rel. diff |",
        "| --- | ---: | ---: | ---: | --- | ---: | ---: | ---: |",
    ]
    for what, n, t_sc, t_sp, route, v, ref in out:
        lines.append(
            f"| {what} | {n} | {t_sc:.3f} | {t_sp:.3f} | {route} | {t_sp / t_sc:.1f} | {v:.12g} | {abs(v - ref) / abs(ref):.1e} |"
        )
    return "\n".join(lines)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="small graphs, one repetition")
    p.add_argument("--out", default="benches/results", help="output folder")
    p.add_argument("--repeat", type=int, default=1, help="runs per timing (the best is kept)")
    args = p.parse_args()
    side, n, side3 = (60, 5000, 12) if args.quick else (300, 100_000, 100)
    cases = [
        (f"grid {side} x {side}", sc.Graph.grid((side, side)), "shift-invert"),
        (f"random 6-regular, seed 1", sc.Graph.random_regular(6, n, seed=1), "SA"),
    ]
    repeat = args.repeat
    text = "\n".join([
        "# Sparse spectra: satcons against scipy's eigsh",
        "",
        "Written by `benches/spectra.py`"
        + (" --quick" if args.quick else "")
        + f"; best of {repeat}, wall time through Python, one thread each;"
        + f" both stop at a relative residual bound of {TOL:g}.",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores; numpy {np.__version__}, scipy {scipy.__version__}, satcons {sc.__version__}.",
        "",
        table(rows(cases, repeat)),
        "",
        "scipy / satcons above 1 means satcons is faster.",
        "",
        f"A 3-D grid of {side3 ** 3} agents, satcons alone, against the closed forms:",
        "",
        closed_form_table(closed_form_rows(side3, repeat)),
        "",
    ])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "spectra.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
