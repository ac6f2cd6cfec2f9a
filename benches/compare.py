#!/usr/bin/env python3
"""Side-by-side benchmarks: satcons against scipy's solve_ivp (RK45), scipy's
ode('dopri5') (Hairer's Fortran DOPRI5) and, where installed, diffrax, on the
same problems, on the same machine, in one run. Writes a markdown table and a
work-precision PNG.

    python benches/compare.py                 # full run (a few minutes)
    python benches/compare.py --quick         # tiny sizes, for CI
    python benches/compare.py --only small    # one section: small, overhead, work, large

Needs numpy, scipy, networkx (and matplotlib for the PNG). Set
OPENBLAS_NUM_THREADS=1 on small machines: BLAS threading only slows scipy here.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import networkx as nx  # noqa: E402
import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
from scipy.integrate import ode, solve_ivp  # noqa: E402

import satcons as sc  # noqa: E402


def small_case(levels=None, mean=1.3060):
    """The issue's case: networkx G(50, 0.09, seed 42), x0 uniform on [-10, 10]
    (numpy seed 2024) shifted to the given mean."""
    G = nx.gnp_random_graph(50, 0.09, seed=42)
    g = sc.Graph.from_networkx(G)
    x0 = np.random.default_rng(2024).uniform(-10, 10, 50)
    x0 += mean - x0.mean()
    s = np.full(50, 1.0) if levels is None else np.asarray(levels, float)
    return g, s, x0


def numpy_rhs(g, s):
    """The best plain numpy/scipy right-hand side: one sparse mat-vec."""
    A = sp.csr_matrix(g.adjacency())
    d = np.asarray(A.sum(axis=1)).ravel()

    def f(t, x):
        y = np.clip(x, -s, s)
        return A @ y - d * y

    return f


def timed(fn, repeat, stat=statistics.median):
    """`(stat of the wall times, last result)` over `repeat` calls."""
    times = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return stat(times), out


def run_satcons(m, x0, T, rtol, atol, locate_kinks=None):
    r = sc.simulate(m, x0, (0, T), rtol=rtol, atol=atol, t_eval=[T], locate_kinks=locate_kinks)
    return r.final, r.nfev


def run_rk45(f, x0, T, rtol, atol):
    r = solve_ivp(f, (0, T), x0, method="RK45", rtol=rtol, atol=atol, t_eval=[T])
    return r.y[:, -1], r.nfev


def run_dopri5(f, x0, T, rtol, atol):
    calls = [0]

    def counted(t, x):
        calls[0] += 1
        return f(t, x)

    # beta = 0.04 is Hairer's own default (scipy's wrapper defaults to 0, no PI control).
    solver = ode(counted).set_integrator("dopri5", rtol=rtol, atol=atol, nsteps=10**7, beta=0.04)
    solver.set_initial_value(x0, 0.0)
    y = solver.integrate(T)
    return np.array(y), calls[0]


def reference(f, x0, T):
    return solve_ivp(f, (0, T), x0, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]


def small_case_table(quick):
    g, s, x0 = small_case()
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    f = numpy_rhs(g, s)
    T, rtol, atol = 50.0, 1e-6, 1e-9
    ref = reference(f, x0, T)
    rows = []
    contenders = [
        ("satcons (Python API)", lambda: run_satcons(m, x0, T, rtol, atol), 5 if quick else 50),
        ("scipy solve_ivp RK45", lambda: run_rk45(f, x0, T, rtol, atol), 1 if quick else 7),
        ("scipy ode dopri5 (Hairer)", lambda: run_dopri5(f, x0, T, rtol, atol), 1 if quick else 7),
    ]
    try:
        import diffrax  # noqa: F401
        contenders.append(("diffrax", None, 0))
    except ImportError:
        pass
    base = None
    for name, fn, rep in contenders:
        if fn is None:
            rows.append((name, "installed but not wired up", "", "", ""))
            continue
        t, (y, nfev) = timed(fn, rep)
        err = float(np.max(np.abs(y - ref)))
        base = base or t
        rows.append((name, f"{1e3 * t:.3f}", str(nfev), f"{err:.1e}", f"{t / base:.1f}x"))
    lam = g.laplacian_spectrum()
    head = (f"Small case: networkx G(50, 0.09, seed 42) (lambda_2 = {lam[1]:.3f}, lambda_max = {lam[-1]:.2f}), "
            f"s = 1, mean x0 = 1.3060, t in [0, {T:g}], rtol {rtol:g}, atol {atol:g}; error = max |x(T) - ref| "
            "against DOP853 at 1e-13; median wall time.")
    table = ["| contender | ms per solve | RHS calls | error | time / satcons |", "|---|---|---|---|---|"]
    table += ["| " + " | ".join(r) + " |" for r in rows]
    return head + "\n\n" + "\n".join(table) + "\n\n" + tolerance_band(m, f, x0, T, rtol, atol, ref, quick)


def tolerance_band(m, f, x0, T, rtol, atol, ref, quick):
    """Errors at tolerances within a fraction of a percent of `rtol`.

    On this saturated problem the error at one tolerance is erratic: a step
    that straddles a saturation kink has a local error that depends on where
    the kink falls in it, so changing rtol by 0.1% moves the error by up to 3x
    for every code. The median over a band of nearby tolerances is the
    statistic that compares codes rather than luck.
    """
    ks = range(-1, 2) if quick else range(-6, 7)
    runs = {"satcons": lambda r: run_satcons(m, x0, T, r, atol),
            "Hairer DOPRI5": lambda r: run_dopri5(f, x0, T, r, atol),
            "RK45": lambda r: run_rk45(f, x0, T, r, atol)}
    lines = ["| contender | median error | min .. max error | median RHS calls |", "|---|---|---|---|"]
    for name, run in runs.items():
        errs, calls = [], []
        for k in ks:
            y, nfev = run(rtol * (1 + 1e-3 * k))
            errs.append(float(np.max(np.abs(y - ref))))
            calls.append(nfev)
        lines.append(f"| {name} | {np.median(errs):.2e} | {min(errs):.1e} .. {max(errs):.1e} | "
                     f"{int(np.median(calls))} |")
    return (f"The same case at {len(ks)} tolerances rtol = {rtol:g} x (1 + k/1000), k = {ks.start} .. {ks.stop - 1} "
            "(at a single tolerance the error is luck: within this band it spans a factor of 3 to 5 for every code):\n\n"
            + "\n".join(lines))


def work_precision(quick, out):
    rng = np.random.default_rng(7)
    het = rng.uniform(1.0, 7.0, 50)
    het[rng.choice(50, 3, replace=False)] = 1.0
    cases = [("homogeneous, consensus (mean -0.9821)", None, -0.9821),
             ("homogeneous, no consensus (mean 1.3060)", None, 1.3060),
             ("heterogeneous, consensus (mean -0.9821)", het, -0.9821),
             ("heterogeneous, no consensus (mean 1.3060)", het, 1.3060)]
    rtols = [1e-4, 1e-6] if quick else [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
    T = 50.0
    results = {}
    for title, lv, mean in (cases[:1] if quick else cases):
        g, s, x0 = small_case(lv, mean)
        sat = sc.Saturation(1.0) if lv is None else sc.Saturation(list(lv))
        m = sc.SingleIntegrator(g, sat)
        f = numpy_rhs(g, s)
        ref = reference(f, x0, T)
        curves = {"satcons": [], "satcons + kink location": [], "Hairer DOPRI5 (scipy ode)": [],
                  "scipy RK45": []}
        for r in rtols:
            a = r * 1e-3
            for name, fn in [("satcons", lambda: run_satcons(m, x0, T, r, a, False)),
                             ("satcons + kink location", lambda: run_satcons(m, x0, T, r, a, True)),
                             ("Hairer DOPRI5 (scipy ode)", lambda: run_dopri5(f, x0, T, r, a)),
                             ("scipy RK45", lambda: run_rk45(f, x0, T, r, a))]:
                y, nfev = fn()
                curves[name].append((r, nfev, float(np.max(np.abs(y - ref)))))
        results[title] = curves
    lines = []
    for title, curves in results.items():
        lines.append(f"\n{title}\n")
        lines.append("| rtol | " + " | ".join(f"{k} nfev / error" for k in curves) + " |")
        lines.append("|---|" + "---|" * len(curves))
        for k, r in enumerate(rtols):
            cells = [f"{curves[c][k][1]} / {curves[c][k][2]:.1e}" for c in curves]
            lines.append(f"| {r:.0e} | " + " | ".join(cells) + " |")
    lines.append("\nEvaluations to reach an error level: for each code, the fewest evaluations among its "
                 "runs above whose error is at most the level (- if none reached it); the last column is "
                 "satcons's default against Hairer's DOPRI5.\n")
    levels = [10.0 ** -k for k in range(4, 11)]
    names = list(next(iter(results.values())))
    lines.append("| case | error level | " + " | ".join(names) + " | satcons / Hairer |")
    lines.append("|---|---|" + "---|" * (len(names) + 1))
    for title, curves in results.items():
        for level in levels:
            need = {c: min((nfev for _, nfev, err in curves[c] if err <= level), default=None) for c in names}
            cells = ["-" if need[c] is None else str(need[c]) for c in names]
            a, b = need["satcons"], need["Hairer DOPRI5 (scipy ode)"]
            ratio = "-" if a is None or b is None else f"{a / b:.2f}"
            lines.append(f"| {title.split(' (')[0]} | {level:.0e} | " + " | ".join(cells) + f" | {ratio} |")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axs = plt.subplots(1, len(results), figsize=(4.2 * len(results), 4.0), squeeze=False,
                                constrained_layout=True)
        styles = {"satcons": ("tab:blue", "o-"), "satcons + kink location": ("tab:green", "s--"),
                  "Hairer DOPRI5 (scipy ode)": ("tab:red", "x:"), "scipy RK45": ("0.5", "^-.")}
        for ax, (title, curves) in zip(axs[0], results.items()):
            for name, pts in curves.items():
                c, st = styles[name]
                ax.loglog([p[2] for p in pts], [p[1] for p in pts], st, color=c, label=name, ms=4)
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("error max |x(50) - ref|")
            ax.grid(True, which="both", alpha=0.3)
            ax.invert_xaxis()
        axs[0][0].set_ylabel("right-hand-side evaluations")
        axs[0][0].legend(fontsize=7)
        fig.suptitle("Work-precision, 50 saturated agents, t in [0, 50] (rtol 1e-3 .. 1e-10, atol = rtol/1000)",
                     fontsize=10)
        path = out / "work_precision.png"
        fig.savefig(path, dpi=110)
        lines.append(f"\n![work-precision]({path.name})")
    except ImportError:
        pass
    return "Work-precision (RHS evaluations and error against DOP853 at 1e-13):\n" + "\n".join(lines)


def triad_bandwidth(n, repeat=5):
    """GB/s of a[:] = b + s*c done in place with numpy (5 passes of 8n bytes)."""
    a, b, c = np.zeros(n), np.ones(n), np.full(n, 2.0)

    def triad():
        np.multiply(c, 3.0, out=a)
        np.add(a, b, out=a)

    t, _ = timed(triad, repeat, min)
    return 40 * n / t / 1e9


def large_n(quick):
    sizes = [10**4] if quick else [10**5, 10**6]
    lines = ["| N | satcons ms/step | scipy RK45 ms/step | RK45 / satcons | bandwidth bound ms/step "
             "(920 B/agent at the same-footprint triad) | satcons / bound |", "|---|---|---|---|---|---|"]
    for n in sizes:
        g = sc.Graph.random_regular(n, 6, seed=1)
        m = sc.SingleIntegrator(g, sc.Saturation(1.0))
        x0 = np.random.default_rng(0).uniform(-5, 5, n)
        steps, h = (5, 0.02) if quick else (20, 0.02)
        T = steps * h
        opts = dict(first_step=h, max_step=h, rtol=0.5, atol=1e6, t_eval=[T])
        # Best of several, for every contender and the triad alike: on a
        # shared machine the minimum is the repeatable statistic here.
        t_sc, r = timed(lambda: sc.simulate(m, x0, (0, T), **opts), 5, min)
        assert r.naccept == steps, r.naccept
        f = numpy_rhs(g, np.ones(n))
        t_rk, sol = timed(lambda: solve_ivp(f, (0, T), x0, method="RK45", first_step=h, max_step=h, rtol=0.5,
                                            atol=1e6), 1 if quick else 3, min)
        rk_steps = len(sol.t) - 1
        # The triad over the same memory the step touches (~150 B per agent:
        # twelve state-sized vectors, two of weights, the kernel's offsets,
        # columns and padded y), so that both run from the same cache level
        # (L3 at 1e5, DRAM at 1e6).
        bw = triad_bandwidth(150 * n // 24)
        bound = 920 * n / (bw * 1e9)
        lines.append(f"| {n:.0e} | {1e3 * t_sc / steps:.2f} | {1e3 * t_rk / rk_steps:.2f} | "
                     f"{(t_rk / rk_steps) / (t_sc / steps):.1f}x | {1e3 * bound:.2f} ({bw:.1f} GB/s) | "
                     f"{(t_sc / steps) / bound:.2f} |")
    return ("Large sparse networks (random 6-regular, s = 1), fixed steps h = 0.02, time per step "
            "(best of 5 for satcons and the triad, of 3 for RK45):\n\n"
            + "\n".join(lines))


def overhead():
    g = sc.Graph.ring(4)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = np.array([1.0, -0.5, 0.3, 0.2])
    t, r = timed(lambda: sc.simulate(m, x0, (0, 1), t_eval=[1.0]), 2000)
    return f"Per-call cost of `simulate` on a 4-agent, 1-second problem: {1e6 * t:.1f} us ({r.nfev} RHS calls)."


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="tiny sizes (CI)")
    p.add_argument("--out", default="benches/results", help="output folder")
    p.add_argument("--only", choices=["small", "overhead", "work", "large"],
                   help="run one section and print it (compare.md is left alone)")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sections = {"small": lambda: small_case_table(args.quick), "overhead": overhead,
                "work": lambda: work_precision(args.quick, out), "large": lambda: large_n(args.quick)}
    if args.only:
        print(sections[args.only]())
        return 0
    parts = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
             f"numpy {np.__version__}, satcons {sc.__version__}; command: `python benches/compare.py"
             f"{' --quick' if args.quick else ''}`."] + [run() for run in sections.values()]
    text = "\n\n".join(parts) + "\n"
    (out / "compare.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
