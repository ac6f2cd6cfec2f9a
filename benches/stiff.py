#!/usr/bin/env python3
"""Long horizons on large networks: satcons's methods against scipy's BDF with
a sparse Jacobian and SUNDIALS CVODE, on the same machine, in one run.
Writes benches/results/stiff.md and the scaling figure docs/stiff.png (or
prints the tables with --quick).

    python benches/stiff.py            # full run (half an hour on a loaded 2-core machine)
    python benches/stiff.py --quick    # tiny sizes, for CI
    python benches/compare.py --only stiff   # the same tables

Every contender runs on one thread (OPENBLAS_NUM_THREADS and OMP_NUM_THREADS
are set to 1 before numpy loads; satcons's simulate is single-threaded).

CVODE (scikit-sundae, the `bench` extra; without it the CVODE rows are
skipped with a note) is BDF of variable order up to 5 at the same rtol and
atol, output at T only, in its two best forms here:

- GMRES: Newton-Krylov without a matrix, SUNDIALS's difference-quotient
  Jacobian-vector products, no preconditioner, krylov_dim 20. On the 100x100
  grid at mean 0.3, krylov_dim 5, 10, 20 and 40 took 1.24, 1.32, 1.36 and
  1.41 s with errors 2.2e-6, 1.2e-6, 4.0e-8 and 1.3e-8: 20 costs 10% more
  than the default 5 and is 50 times more accurate. The exact product
  -L diag(sigma'(x)) v through `jactimes` was slower (1.52 s at 5, 1.73 s
  at 20), with as many products;
- sparse direct: the exact sparse Jacobian -L diag(sigma'(x)) through
  `jacfn` (its values in the CSC order of L's pattern) and SuperLU_MT on one
  thread (`nthreads=1`).

Cases (x0 uniform on [-5, 5], seed 0 of numpy's default_rng, shifted to the
mean; s = 1; rtol 1e-6, atol 1e-9):

- a 100x100 grid, mean 0.3, t in [0, 15000]: consensus, every agent inside
  its level after t ~ 50;
- the same grid, mean 1.3: no consensus, some agents stay saturated;
- a ring of 10^4 agents, mean 0.3, to t = 4.2e7 (lambda_2 = 3.9e-7: spread
  below 1e-6);
- a random 6-regular graph of 10^5 agents, mean 0.3, t in [0, 30] (not stiff);
- a 3-D grid of 10^6 agents, mean 0.3, t in [0, 1000] (dopri5 over [0, 10]
  and reported per unit of simulated time);
- a 40x40 grid, mean 1.3, t in [0, 3000], with rodas too;
- a 60x60 grid with the smooth saturation tanh, mean 0.3, t in [0, 3000]:
  no linear region, so no exact tail, and dopri5 is held at its stability
  limit to the end; auto goes on with rkc where dopri5 finds it stiff;
- a directed 40x40 grid (each agent follows its right and lower
  neighbours with weight 1, its left and upper ones with weight 0.5), mean
  1.3, t in [0, 3000]: complex spectrum, agents that stay saturated, never
  linear; rodas, dopri5 and scipy's BDF;
- the same directed grid at 100x100, mean 0.3, t in [0, 15000]: consensus,
  and the auto method's directed linear tail (shift-and-invert Arnoldi);
- a directed ring of 10^4 agents, mean 0.3, run until the spread is below
  1e-6 (Re lambda_2 = 2e-7): advection, whose slow modes oscillate;
- scaling: 2-D grids of 10^2, 10^3, 10^4 and 10^5 agents (side 10, 32, 100,
  316), mean 0.3, t in [0, 15000], with satcons auto, CVODE GMRES, CVODE
  sparse and scipy BDF; a contender is skipped at a size where its time at
  the size before, scaled by n, passes 60 s. The figure plots seconds
  against n.

Errors are max |x(T) - x_ref(T)| against dopri5 at rtol 1e-10, atol 1e-12.
The rings have no such reference: CVODE's x(T) there is compared with
auto's, and each CVODE run on them is held to 60 s. CVODE does not run on
the 6-regular graph (not stiff) nor on the 10^6-agent grid.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# scikit-sundae's SuperLU_MT is built with OpenMP: with more than one OpenMP
# thread its workers spin at barriers, and a run on 144 agents took 37 times longer.
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import satcons as sc  # noqa: E402

try:
    from sksundae.cvode import CVODE
    CVODE_MISSING = ""
except ImportError as exc:  # the `bench` extra is not installed
    CVODE = None
    CVODE_MISSING = f"CVODE rows skipped: scikit-sundae cannot be imported ({exc})."

RTOL, ATOL = 1e-6, 1e-9
# GMRES's Krylov dimension (SUNDIALS's default is 5), chosen on the 100x100
# grid at mean 0.3: see the module docstring.
KRYLOV_DIM = 20


def state(n, mean):
    x = np.random.default_rng(0).uniform(-5, 5, n)
    return x + mean - x.mean()


def laplacian(g, directed=False):
    """L = D - A as a scipy CSR matrix, from satcons's edge list (an edge
    (i, j, w) of a directed graph: agent i follows agent j with weight w)."""
    e = np.array(g.edges(), dtype=float).reshape(-1, 3)
    i, j, w = e[:, 0].astype(np.int64), e[:, 1].astype(np.int64), e[:, 2]
    if directed:
        a = sp.csr_matrix((w, (i, j)), shape=(g.n, g.n))
    else:
        a = sp.csr_matrix((np.concatenate([w, w]), (np.concatenate([i, j]), np.concatenate([j, i]))),
                          shape=(g.n, g.n))
    return (sp.diags(np.asarray(a.sum(axis=1)).ravel()) - a).tocsr()


def run(m, x0, T, method, rtol=RTOL, atol=ATOL):
    t = time.perf_counter()
    r = sc.simulate(m, x0, (0.0, T), t_eval=[T], method=method, rtol=rtol, atol=atol)
    return time.perf_counter() - t, r


def bdf(g, x0, T, directed=False, smooth=False):
    """scipy's BDF with the exact sparse Jacobian -L diag(sigma'(x)), for the
    clamp at 1 or (smooth) tanh."""
    L = laplacian(g, directed)

    def f(t, x):
        return -(L @ (np.tanh(x) if smooth else np.clip(x, -1.0, 1.0)))

    def jac(t, x):
        slope = 1.0 - np.tanh(x) ** 2 if smooth else (np.abs(x) < 1.0).astype(float)
        return (-L @ sp.diags(slope)).tocsc()

    t = time.perf_counter()
    r = solve_ivp(f, (0.0, T), x0, method="BDF", jac=jac, rtol=RTOL, atol=ATOL, t_eval=[T])
    return time.perf_counter() - t, r


def _sat(smooth):
    """sigma and sigma' for the clamp at 1 or (smooth) tanh."""
    if smooth:
        return np.tanh, lambda x: 1.0 - np.tanh(x) ** 2
    return (lambda x: np.clip(x, -1.0, 1.0)), (lambda x: (np.abs(x) < 1.0).astype(float))


def cvode(g, x0, T, linsolver, directed=False, smooth=False, krylov_dim=None, budget=None):
    """SUNDIALS CVODE (scikit-sundae), BDF of variable order up to 5, to T and
    only there. linsolver "gmres": Newton-Krylov without a matrix, Jacobian-
    vector products by SUNDIALS's difference quotient (one RHS each; the exact
    product -L diag(sigma'(x)) v was slower: it is frozen between Jacobian
    updates, and Newton then needed more iterations); "sparse": the exact
    sparse Jacobian -L diag(sigma'(x)) in L's CSC pattern and SuperLU_MT on
    one thread. With a budget (seconds) it steps one step at a time and
    stops once the budget is spent. Returns (seconds, result, RHS calls,
    Jacobian calls); the seconds include the solver's setup."""
    L = laplacian(g, directed)
    sat, slope = _sat(smooth)
    calls = {"rhs": 0, "jac": 0}

    def rhs(t, y, yp):
        calls["rhs"] += 1
        yp[:] = -(L @ sat(y))

    opts = {"method": "BDF", "rtol": RTOL, "atol": ATOL, "max_num_steps": 10**8}
    if linsolver == "gmres":
        opts.update(linsolver="gmres", krylov_dim=krylov_dim or KRYLOV_DIM)
    else:
        Lc = L.tocsc()
        Lc.sort_indices()
        cols = np.repeat(np.arange(g.n), np.diff(Lc.indptr))
        neg = -Lc.data

        def jac(t, y, yp, JJ):
            # JJ holds the CSC values of the pattern: column j of -L diag(s) is -L[:, j] s_j.
            calls["jac"] += 1
            JJ[:] = neg * slope(y)[cols]

        opts.update(linsolver="sparse", sparsity=Lc, jacfn=jac, nthreads=1)
    t = time.perf_counter()
    with warnings.catch_warnings():
        # scikit-sundae warns that its own sparse difference Jacobian is not used, as asked.
        warnings.simplefilter("ignore")
        solver = CVODE(rhs, **opts)
    solver.init_step(0.0, np.array(x0, dtype=float))
    if budget is None:
        r = solver.step(T, "normal", T)
    else:  # step by step, to stop at the budget
        r = solver.step(T, "onestep", T)
        while r.success and r.t < T and time.perf_counter() - t < budget:
            r = solver.step(T, "onestep", T)
    return time.perf_counter() - t, r, calls["rhs"], calls["jac"]


CVODE_ROWS = (("gmres", "CVODE BDF, GMRES (matrix-free, difference-quotient J v, krylov_dim {k})"),
              ("sparse", "CVODE BDF, sparse direct (exact sparse Jacobian, SuperLU_MT, 1 thread)"))


def cvode_rows(g, x0, T, xr, times, directed=False, smooth=False, skip=()):
    """The two CVODE rows of a table, checked against the reference xr;
    their times go into times as "cvode-gmres" and "cvode-sparse"."""
    if CVODE is None:
        return []
    lines = []
    for linsolver, name in CVODE_ROWS:
        name = name.format(k=KRYLOV_DIM)
        if linsolver in skip:
            lines.append(f"| {name} | | | | {skip[linsolver]} |")
            continue
        secs, r, nrhs, njac = cvode(g, x0, T, linsolver, directed, smooth)
        times[f"cvode-{linsolver}"] = secs
        lines.append(row(name, secs, cvode_work(r, nrhs, njac), np.max(np.abs(r.y - xr)), cvode_note(r, T)))
    return lines


def cvode_work(r, nrhs, njac):
    if nrhs > r.nfev:  # the difference quotients' evaluations are not in CVODE's nfev
        return f"{nrhs} RHS ({nrhs - r.nfev} of them in J v products)"
    return f"{nrhs} RHS, {njac} Jacobians"


def cvode_note(r, T):
    if r.success and r.t == T:
        return ""
    return f"stopped at t = {r.t:.4g}: " + (r.message if not r.success else "the time budget was spent")


def row(name, secs, work, err, note=""):
    return f"| {name} | {secs:.3g} | {work} | {err:.1e} | {note} |"


_REFS: dict = {}


def reference(side, mean, T):
    """x(T) by dopri5 at rtol 1e-10, atol 1e-12 on the side x side grid, kept
    for the scaling series, which repeats a case of the tables."""
    key = (side, mean, T)
    if key not in _REFS:
        g = sc.Graph.grid((side, side))
        _, ref = run(sc.SingleIntegrator(g, sc.Saturation(1.0)), state(g.n, mean), T, "dopri5", 1e-10, 1e-12)
        _REFS[key] = ref.x_final
    return _REFS[key]


def grid_case(side, mean, T, quick, methods=("auto", "dopri5", "rkc", "rodas")):
    g = sc.Graph.grid((side, side))
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = state(g.n, mean)
    xr = reference(side, mean, T)
    lines = [f"{side}x{side} grid, mean x0 = {mean}, t in [0, {T:g}]:", "",
             "| method | seconds | work | error | |", "|---|---|---|---|---|"]
    times = {}
    for method in methods:
        secs, r = run(m, x0, T, method)
        times[method] = secs
        work = f"{r.nfev} RHS + {r.nmatvec} products, {r.nstep} steps"
        if method == "rodas":
            work = f"{r.nfev} RHS, {r.njev} Jacobians, {r.nlu} LU, {r.nstep} steps"
        lines.append(row(f"satcons {method}", secs, work, np.max(np.abs(r.x_final - xr)), r.method))
    secs, r = bdf(g, x0, T)
    times["bdf"] = secs
    lines.append(row("scipy BDF, sparse Jacobian", secs, f"{r.nfev} RHS, {r.njev} Jacobians, {r.nlu} LU",
                     np.max(np.abs(r.y[:, -1] - xr))))
    lines += cvode_rows(g, x0, T, xr, times)
    ratios = [f"{a} / {b}: {times[a] / times[b]:.1f}x" for a, b in
              [("dopri5", "auto"), ("bdf", "auto"), ("cvode-gmres", "auto"), ("cvode-sparse", "auto"),
               ("dopri5", "rkc"), ("bdf", "rkc"), ("dopri5", "rodas"), ("bdf", "rodas"),
               ("cvode-gmres", "rodas"), ("cvode-sparse", "rodas")] if a in times and b in times]
    lines += ["", "; ".join(ratios) + "."]
    return "\n".join(lines)


SCALING: dict = {}  # the scaling series' seconds, by contender, for the figure


def scaling_case(sides, T, budget=60.0):
    """side x side grids, mean 0.3, t in [0, T]: seconds and errors of each
    contender against n. A contender is skipped at a size where its time at
    the size before, scaled by the growth of n, passes the budget."""
    contenders = [("satcons auto", lambda g, m, x0: _satcons(m, x0, T)),
                  ("scipy BDF", lambda g, m, x0: _scipy(g, x0, T))]
    if CVODE is not None:
        contenders[1:1] = [("CVODE GMRES", lambda g, m, x0: _cvode(g, x0, T, "gmres")),
                           ("CVODE sparse", lambda g, m, x0: _cvode(g, x0, T, "sparse"))]
    names = [c for c, _ in contenders]
    SCALING.clear()
    SCALING.update({"T": T, "n": [], **{c: [] for c in names}})
    lines = [f"Scaling: side x side grids, mean x0 = 0.3, t in [0, {T:g}]; seconds (error against dopri5 at "
             f"rtol 1e-10); a contender is skipped where its time at the size before, scaled by n, passes "
             f"{budget:g} s. satcons auto; "
             + (f"CVODE BDF with GMRES (krylov_dim {KRYLOV_DIM}) and with the sparse direct solver, as in the "
                "rows above; " if CVODE is not None else "")
             + "scipy BDF with the sparse Jacobian; one thread each.", "",
             "| n | side | " + " | ".join(names) + " |", "|---" * (len(names) + 2) + "|"]
    last = {}
    for side in sides:
        g = sc.Graph.grid((side, side))
        m = sc.SingleIntegrator(g, sc.Saturation(1.0))
        x0 = state(g.n, 0.3)
        xr = reference(side, 0.3, T)
        SCALING["n"].append(g.n)
        cells = []
        for name, fn in contenders:
            if name in last and last[name][0] * g.n / last[name][1] > budget:
                cells.append(f"skipped (> {budget:g} s: {last[name][0]:.3g} s at n = {last[name][1]})")
                SCALING[name].append(np.nan)
                continue
            secs, x, note = fn(g, m, x0)
            last[name] = (secs, g.n)
            SCALING[name].append(secs)
            cells.append(f"{secs:.3g} ({np.max(np.abs(x - xr)):.1e}{', ' + note if note else ''})")
        lines.append(f"| {g.n} | {side} | " + " | ".join(cells) + " |")
    slopes = []
    for name in names:
        n, t = np.array(SCALING["n"], float), np.array(SCALING[name])
        ok = np.isfinite(t)
        if ok.sum() >= 2:
            a, b = np.flatnonzero(ok)[-2:]
            slopes.append(f"{name} n^{np.log(t[b] / t[a]) / np.log(n[b] / n[a]):.2f} (n = {n[a]:.0f} to {n[b]:.0f})")
    if slopes:
        lines += ["", "Growth, the log-log slope between the two largest sizes each ran: " + "; ".join(slopes) + "."]
    return "\n".join(lines)


def _satcons(m, x0, T):
    secs, r = run(m, x0, T, "auto")
    return secs, r.x_final, ""


def _scipy(g, x0, T):
    secs, r = bdf(g, x0, T)
    return secs, r.y[:, -1], ""


def _cvode(g, x0, T, linsolver):
    secs, r, _, _ = cvode(g, x0, T, linsolver)
    return secs, r.y, cvode_note(r, T)


def scaling_figure(path):
    """Seconds against n, log-log, one line per contender of the scaling series."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4), layout="constrained")
    n = np.array(SCALING["n"], float)
    for name, marker in zip([k for k in SCALING if k not in ("T", "n")], "os^Dv"):
        ax.loglog(n, SCALING[name], marker=marker, label=name)
    ax.loglog(n, 0.5 * SCALING["satcons auto"][-1] * n / n[-1], ":", color="0.5", label="slope 1 (cost ∝ n)")
    ax.set_xlabel("agents n (side x side grid)")
    ax.set_ylabel("seconds, one thread")
    ax.set_title(f"Grids, mean 0.3, t in [0, {SCALING['T']:g}], rtol 1e-6, atol 1e-9")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.savefig(path, dpi=150)
    plt.close(fig)


def smooth_case(side, T):
    g = sc.Graph.grid((side, side))
    m = sc.SingleIntegrator(g, sc.SmoothSaturation(1.0))
    x0 = state(g.n, 0.3)
    _, ref = run(m, x0, T, "dopri5", 1e-10, 1e-12)
    xr = ref.x_final
    lines = [f"{side}x{side} grid, smooth saturation tanh, mean x0 = 0.3, t in [0, {T:g}] (never linear):", "",
             "| method | seconds | work | error | |", "|---|---|---|---|---|"]
    times = {}
    for method in ["auto", "dopri5", "rkc"]:
        secs, r = run(m, x0, T, method)
        times[method] = secs
        work = f"{r.nfev} RHS, {r.nstep} steps"
        lines.append(row(f"satcons {method}", secs, work, np.max(np.abs(r.x_final - xr)), r.method))
    secs, r = bdf(g, x0, T, smooth=True)
    times["bdf"] = secs
    lines.append(row("scipy BDF, sparse Jacobian", secs, f"{r.nfev} RHS, {r.njev} Jacobians, {r.nlu} LU",
                     np.max(np.abs(r.y[:, -1] - xr))))
    lines += cvode_rows(g, x0, T, xr, times, smooth=True)
    ratios = [f"{a} / auto: {times[a] / times['auto']:.1f}x" for a in
              ["dopri5", "bdf", "cvode-gmres", "cvode-sparse"] if a in times]
    lines += ["", "; ".join(ratios) + "."]
    return "\n".join(lines)


def directed_grid(side):
    """A strongly connected directed side x side grid: each agent follows its
    right and lower neighbours with weight 1, its left and upper ones with 0.5."""
    edges = []
    for r in range(side):
        for c in range(side):
            k = r * side + c
            if c + 1 < side:
                edges += [(k, k + 1, 1.0), (k + 1, k, 0.5)]
            if r + 1 < side:
                edges += [(k, k + side, 1.0), (k + side, k, 0.5)]
    return sc.Graph.from_edges(side * side, edges, directed=True)


def directed_case(side, mean, T, methods=("dopri5", "rodas")):
    g = directed_grid(side)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = state(g.n, mean)
    _, ref = run(m, x0, T, "dopri5", 1e-10, 1e-12)
    xr = ref.x_final
    lines = [f"Directed {side}x{side} grid (weights 1 right and down, 0.5 back), mean x0 = {mean}, "
             f"t in [0, {T:g}]:", "", "| method | seconds | work | error | |", "|---|---|---|---|---|"]
    times = {}
    for method in methods:
        secs, r = run(m, x0, T, method)
        times[method] = secs
        work = f"{r.nfev} RHS + {r.nmatvec} solves and products, {r.njev} Jacobians, {r.nlu} LU, {r.nstep} steps"
        lines.append(row(f"satcons {method}", secs, work, np.max(np.abs(r.x_final - xr)), r.method))
    secs, r = bdf(g, x0, T, directed=True)
    times["bdf"] = secs
    lines.append(row("scipy BDF, sparse Jacobian", secs, f"{r.nfev} RHS, {r.njev} Jacobians, {r.nlu} LU",
                     np.max(np.abs(r.y[:, -1] - xr))))
    lines += cvode_rows(g, x0, T, xr, times, directed=True)
    fastest = methods[-1]
    ratios = [f"{a} / {fastest}: {times[a] / times[fastest]:.1f}x" for a in
              [*methods[:-1], "bdf", "cvode-gmres", "cvode-sparse"] if a in times]
    lines += ["", "; ".join(ratios) + "."]
    return "\n".join(lines)


def directed_ring_case(n):
    g = sc.Graph.from_edges(n, [(i, (i + 1) % n, 1.0) for i in range(n)], directed=True)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    lam2 = 1 - np.cos(2 * np.pi / n)
    T = np.log(10 / 1e-6) / lam2
    x0 = state(n, 0.3)
    secs, r = run(m, x0, T, "auto")
    dp5_steps = T * 2.0 / 3.3
    return (f"Directed ring of {n} agents (each follows the next), mean 0.3, t in [0, {T:.3g}] (Re lambda_2 = "
            f"{lam2:.3g}): satcons auto {secs:.3g} s ({r.nfev} RHS + {r.nmatvec} solves and products, {r.nlu} LU, "
            f"{r.nstep} steps), final spread {r.spread():.2e}, {r.method}. dopri5 would need about "
            f"{dp5_steps:.2g} steps; not run."
            + ring_cvode(g, x0, T, r.x_final, secs, directed=True, linsolvers=("sparse",),
                         why=" CVODE GMRES not run (on the undirected ring above it is the slower of the two)."))


def ring_cvode(g, x0, T, xa, auto_secs, directed=False, linsolvers=("gmres", "sparse"), budget=60.0, why=""):
    """CVODE on a ring, each run held to the budget (seconds). There is no
    dopri5 reference here: its x(T) is compared with auto's."""
    if CVODE is None:
        return ""
    parts, ratios = [], []
    for linsolver in linsolvers:
        secs, r, nrhs, njac = cvode(g, x0, T, linsolver, directed, budget=budget)
        name = {"gmres": f"CVODE BDF GMRES (krylov_dim {KRYLOV_DIM})", "sparse": "CVODE BDF sparse direct"}[linsolver]
        note = cvode_note(r, T)
        parts.append(f"{name} {secs:.3g} s: {cvode_work(r, nrhs, njac)}, final spread {np.ptp(r.y):.2e}, "
                     f"{np.max(np.abs(r.y - xa)):.1e} from auto's x(T){'; ' + note if note else ''}")
        ratios.append(f"cvode-{linsolver} / auto: {secs / auto_secs:.1f}x")
    held = f"each held to {budget:g} s" if len(parts) > 1 else f"held to {budget:g} s"
    return (f" {'; '.join(parts)} ({held}).{why} " + "; ".join(ratios) + ".")


def ring_case(n, quick):
    g = sc.Graph.ring(n)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    lam2 = 2 - 2 * np.cos(2 * np.pi / n)
    T = np.log(10 / 1e-6) / lam2
    x0 = state(n, 0.3)
    secs, r = run(m, x0, T, "auto")
    dp5_steps = T * 4.0 / 3.3
    return (f"Ring of {n} agents, mean 0.3, t in [0, {T:.3g}] (lambda_2 = {lam2:.3g}): satcons auto "
            f"{secs:.3g} s ({r.nfev} RHS + {r.nmatvec} products, {r.nstep} steps), final spread "
            f"{r.spread():.2e}, {r.method}. dopri5 would need about {dp5_steps:.2g} steps "
            "(stability limit 3.3 / lambda_max); not run." + ring_cvode(g, x0, T, r.x_final, secs))


def regular_case(n):
    m = sc.SingleIntegrator(sc.Graph.random_regular(6, n, 1), sc.Saturation(1.0))
    x0 = state(n, 0.3)
    ta, ra = run(m, x0, 30.0, "auto")
    td, rd = run(m, x0, 30.0, "dopri5")
    return (f"Random 6-regular graph of {n} agents, mean 0.3, t in [0, 30] (not stiff): auto {ta:.3g} s "
            f"({ra.method}), dopri5 {td:.3g} s; dopri5 / auto {td / ta:.2f}x; the two differ by "
            f"{np.max(np.abs(ra.x_final - rd.x_final)):.1e}.")


def cube_case(side, T, T_dp5):
    g = sc.Graph.grid((side, side, side))
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = state(g.n, 0.3)
    ta, ra = run(m, x0, T, "auto")
    td, rd = run(m, x0, T_dp5, "dopri5")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return (f"3-D grid of {g.n} agents, mean 0.3: auto over [0, {T:g}] {ta:.3g} s ({ra.nstep} steps, "
            f"{ra.method}), {ta / T * 1e3:.3g} ms per unit time; dopri5 over [0, {T_dp5:g}] {td:.3g} s, "
            f"{td / T_dp5 * 1e3:.3g} ms per unit time: {td / T_dp5 / (ta / T):.0f}x. Peak memory of the "
            f"process: {rss:.0f} MiB.")


def tables(quick):
    note = [CVODE_MISSING] if CVODE_MISSING else []
    if quick:
        return [*note, grid_case(12, 0.3, 500.0, True), smooth_case(10, 300.0), scaling_case((5, 10), 300.0)]
    # rodas factors the 10^4-agent matrix at most steps: far slower than the
    # others there, so it runs on a 40x40 grid.
    big = ("auto", "dopri5", "rkc")
    return [*note, grid_case(100, 0.3, 15000.0, False, big), grid_case(100, 1.3, 15000.0, False, big),
            grid_case(40, 1.3, 3000.0, False), smooth_case(60, 3000.0),
            ring_case(10**4, False), regular_case(10**5), cube_case(100, 1000.0, 10.0),
            directed_case(40, 1.3, 3000.0), directed_case(100, 0.3, 15000.0, ("dopri5", "auto")),
            directed_ring_case(10**4), scaling_case((10, 32, 100, 316), 15000.0)]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="tiny sizes (CI)")
    p.add_argument("--out", default="benches/results", help="output folder")
    args = p.parse_args()
    text = "\n\n".join(tables(args.quick)) + "\n"
    if args.quick:
        print(text)
        return 0
    header = (f"Machine: {os.cpu_count()} cores, satcons {sc.__version__}; command: "
              "`python benches/stiff.py`; rtol 1e-6, atol 1e-9; errors against dopri5 at rtol 1e-10.\n\n")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "stiff.md").write_text(header + text)
    scaling_figure(Path(__file__).resolve().parent.parent / "docs" / "stiff.png")
    print(header + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
