#!/usr/bin/env python3
"""Long horizons on large networks: satcons's methods against scipy's BDF with
a sparse Jacobian, on the same machine, in one run. Writes
benches/results/stiff.md (or prints one table with --quick).

    python benches/stiff.py            # full run (several minutes)
    python benches/stiff.py --quick    # tiny sizes, for CI
    python benches/compare.py --only stiff   # the same tables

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
  1e-6 (Re lambda_2 = 2e-7): advection, whose slow modes oscillate.

Errors are max |x(T) - x_ref(T)| against dopri5 at rtol 1e-10, atol 1e-12.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import satcons as sc  # noqa: E402

RTOL, ATOL = 1e-6, 1e-9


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


def row(name, secs, work, err, note=""):
    return f"| {name} | {secs:.3g} | {work} | {err:.1e} | {note} |"


def grid_case(side, mean, T, quick, methods=("auto", "dopri5", "rkc", "rodas")):
    g = sc.Graph.grid((side, side))
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = state(g.n, mean)
    _, ref = run(m, x0, T, "dopri5", 1e-10, 1e-12)
    xr = ref.x_final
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
    ratios = [f"{a} / {b}: {times[a] / times[b]:.1f}x" for a, b in
              [("dopri5", "auto"), ("bdf", "auto"), ("dopri5", "rkc"), ("bdf", "rkc"), ("dopri5", "rodas"),
               ("bdf", "rodas")] if a in times and b in times]
    lines += ["", "; ".join(ratios) + "."]
    return "\n".join(lines)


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
    lines += ["", f"dopri5 / auto: {times['dopri5'] / times['auto']:.1f}x; BDF / auto: "
              f"{times['bdf'] / times['auto']:.1f}x."]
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
    fastest = methods[-1]
    ratios = [f"{a} / {fastest}: {times[a] / times[fastest]:.1f}x" for a in [*methods[:-1], "bdf"]]
    lines += ["", "; ".join(ratios) + "."]
    return "\n".join(lines)


def directed_ring_case(n):
    g = sc.Graph.from_edges(n, [(i, (i + 1) % n, 1.0) for i in range(n)], directed=True)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    lam2 = 1 - np.cos(2 * np.pi / n)
    T = np.log(10 / 1e-6) / lam2
    secs, r = run(m, state(n, 0.3), T, "auto")
    dp5_steps = T * 2.0 / 3.3
    return (f"Directed ring of {n} agents (each follows the next), mean 0.3, t in [0, {T:.3g}] (Re lambda_2 = "
            f"{lam2:.3g}): satcons auto {secs:.3g} s ({r.nfev} RHS + {r.nmatvec} solves and products, {r.nlu} LU, "
            f"{r.nstep} steps), final spread {r.spread():.2e}, {r.method}. dopri5 would need about "
            f"{dp5_steps:.2g} steps; not run.")


def ring_case(n, quick):
    g = sc.Graph.ring(n)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    lam2 = 2 - 2 * np.cos(2 * np.pi / n)
    T = np.log(10 / 1e-6) / lam2
    secs, r = run(m, state(n, 0.3), T, "auto")
    dp5_steps = T * 4.0 / 3.3
    return (f"Ring of {n} agents, mean 0.3, t in [0, {T:.3g}] (lambda_2 = {lam2:.3g}): satcons auto "
            f"{secs:.3g} s ({r.nfev} RHS + {r.nmatvec} products, {r.nstep} steps), final spread "
            f"{r.spread():.2e}, {r.method}. dopri5 would need about {dp5_steps:.2g} steps "
            "(stability limit 3.3 / lambda_max); not run.")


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
    if quick:
        return [grid_case(12, 0.3, 500.0, True), smooth_case(10, 300.0)]
    # rodas factors the 10^4-agent matrix at most steps: far slower than the
    # others there, so it runs on a 40x40 grid.
    big = ("auto", "dopri5", "rkc")
    return [grid_case(100, 0.3, 15000.0, False, big), grid_case(100, 1.3, 15000.0, False, big),
            grid_case(40, 1.3, 3000.0, False), smooth_case(60, 3000.0),
            ring_case(10**4, False), regular_case(10**5), cube_case(100, 1000.0, 10.0),
            directed_case(40, 1.3, 3000.0), directed_case(100, 0.3, 15000.0, ("dopri5", "auto")),
            directed_ring_case(10**4)]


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
    print(header + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
