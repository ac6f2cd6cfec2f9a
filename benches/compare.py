#!/usr/bin/env python3
"""Side-by-side benchmarks: satcons against scipy's solve_ivp (RK45), scipy's
ode('dopri5') (Hairer's Fortran DOPRI5) and, with --diffrax, diffrax's Dopri5
(JAX), on the same problems, on the same machine, in one run. Writes a
markdown table and a work-precision PNG.

    python benches/compare.py                 # full run (a few minutes)
    python benches/compare.py --quick         # tiny sizes, for CI
    python benches/compare.py --only small    # one section: small, overhead, work, large, stiff
    python benches/compare.py --only onecore  # one core at 10^6 agents: results/one_core.md
    python benches/compare.py --diffrax       # adds the diffrax row (pip install diffrax)

The problems are the named problems of satcons-core's `problems` module
(crates/satcons-core/src/problems.rs), which the Rust benches and tests use
too: the small case is `fig2b` (the paper's Section 6.1 graph ER(50, 0.08,
seed 1135), s = 1, x0 uniform on [-10, 10] with seed 2024 shifted to mean
1.306, t in [0, 150]). Here they are loaded from the scenario files that build
the identical problems (a Rust test holds the two together bit for bit), and
the scipy and diffrax right-hand sides are built from satcons's own edge list,
so every solver integrates the same problem.

Needs numpy and scipy (matplotlib for the PNG; jax and diffrax for
--diffrax). Set OPENBLAS_NUM_THREADS=1 on small machines: BLAS threading only
slows scipy here.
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

import tempfile  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
from scipy.integrate import ode, solve_ivp  # noqa: E402

import satcons as sc  # noqa: E402
import stiff  # noqa: E402  (benches/stiff.py: the long-horizon tables)
from satcons.paper import scenario_dir  # noqa: E402

#: The small case's name in satcons_core::problems (and its scenario file).
SMALL_CASE = "fig2b"


def problem(name):
    """The named problem `name` of satcons_core::problems (`fig2a`, `fig2b`,
    `fig3a`, `fig3b`): `(model, graph, levels, x0, t_span)`, from the scenario
    file that builds it."""
    scn = sc.load_scenario(scenario_dir() / f"{name}.toml")
    g = scn.model.topology
    # The Section 6.1 graph, as Graph.erdos_renyi draws it.
    assert g.edges() == sc.Graph.erdos_renyi(50, 0.08, seed=1135).edges(), name
    return scn.model, g, levels_of(scn.model), np.array(scn.x0), tuple(scn.t_span)


def levels_of(m):
    """The saturation levels of `m`, one per agent."""
    return np.broadcast_to(np.asarray(m.saturation.levels, float), (m.n,)).copy()


def regular6(n):
    """satcons_core::problems::regular(n): a random 6-regular graph (seed 1), s
    = 1, x0 uniform on [-5, 5] (seed 0) shifted to mean 0.3, through a scenario
    file written on the fly."""
    text = (f'name = "regular6"\nmodel = "single"\nt_span = [0.0, 0.2]\n'
            f'[graph]\nkind = "generator"\ngenerator = "random_regular"\nn = {n}\nd = 6\nseed = 1\n'
            '[saturation]\nkind = "symmetric"\nlevels = 1.0\n'
            '[initial]\nkind = "uniform"\nlo = -5.0\nhi = 5.0\nseed = 0\nmean = 0.3\n')
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "regular6.toml"
        path.write_text(text)
        scn = sc.load_scenario(path)
    return scn.model, scn.model.topology, np.array(scn.x0)


def csr_from_edges(g):
    """The adjacency as a scipy CSR matrix, built from satcons's edge list."""
    e = g.edges()
    i = np.array([a for a, _, _ in e], dtype=np.int64)
    j = np.array([b for _, b, _ in e], dtype=np.int64)
    w = np.array([c for _, _, c in e], dtype=float)
    if not g.directed:
        i, j, w = np.concatenate([i, j]), np.concatenate([j, i]), np.concatenate([w, w])
    return sp.csr_matrix((w, (i, j)), shape=(g.n, g.n))


def numpy_rhs(g, s):
    """The best plain numpy/scipy right-hand side: one sparse mat-vec."""
    A = csr_from_edges(g)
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


def run_satcons(m, x0, T, rtol, atol, locate_kinks=False):
    # Dormand-Prince throughout with Hairer's control (the RMS norm, no kink
    # handling unless asked), the method and controller of every other
    # contender here: the default "auto" may go on with RKC or the exact
    # linear tail (benches/stiff.py compares those), and the default control
    # is compared for accuracy in benches/accuracy.py.
    r = sc.simulate(m, x0, (0, T), rtol=rtol, atol=atol, t_eval=[T], locate_kinks=locate_kinks,
                    error_norm="rms", method="dopri5")
    return r.x_final, r.nfev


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
    if not solver.successful():
        # Hairer's code ends a run where its stiffness test fires (scipy warns
        # "problem is probably stiff"); the state is then not x(T).
        return np.full(len(x0), np.nan), calls[0]
    return np.array(y), calls[0]


def reference(f, x0, T):
    return solve_ivp(f, (0, T), x0, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]


def diffrax_dopri5(g, s, x0, T, rtol, atol):
    """A jitted diffrax Dopri5 solve of the same problem: JAX in float64, the
    right-hand side from satcons's edge list (a dense mat-vec, which is what
    XLA does best at N = 50), a PIDController with the same rtol and atol
    (its defaults otherwise: an I controller), the state saved at T alone.
    Compiled and run once here, so that the timing sees the solve alone.
    Returns a callable giving `(x(T), RHS calls)`, the calls counted as 6 per
    step attempt from diffrax's own `num_steps` (FSAL Dopri5)."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import diffrax
    import jax.numpy as jnp

    A = jnp.asarray(csr_from_edges(g).toarray())
    d = A.sum(axis=1)
    lv = jnp.asarray(s)

    def vf(t, x, args):
        y = jnp.clip(x, -lv, lv)
        return A @ y - d * y

    term, solver = diffrax.ODETerm(vf), diffrax.Dopri5()
    controller = diffrax.PIDController(rtol=rtol, atol=atol)

    @jax.jit
    def solve(y0):
        sol = diffrax.diffeqsolve(term, solver, 0.0, T, None, y0, stepsize_controller=controller,
                                  saveat=diffrax.SaveAt(t1=True), max_steps=100_000)
        return sol.ys[-1], sol.stats["num_steps"]

    y0 = jnp.asarray(x0, dtype=jnp.float64)
    jax.block_until_ready(solve(y0))  # compile and warm up

    def run():
        y, steps = jax.block_until_ready(solve(y0))
        return np.asarray(y), 6 * int(steps)

    return run


def have_diffrax():
    """Whether jax and diffrax can be imported (without importing them)."""
    from importlib.util import find_spec

    return find_spec("jax") is not None and find_spec("diffrax") is not None


def small_case_table(quick, with_diffrax=False):
    m, g, s, x0, (t0, T) = problem(SMALL_CASE)
    assert t0 == 0.0
    f = numpy_rhs(g, s)
    rtol, atol = 1e-6, 1e-9
    ref = reference(f, x0, T)
    rows = []
    contenders = [
        ("satcons (Python API)", lambda: run_satcons(m, x0, T, rtol, atol), 5 if quick else 50),
        ("scipy solve_ivp RK45", lambda: run_rk45(f, x0, T, rtol, atol), 1 if quick else 7),
        ("scipy ode dopri5 (Hairer)", lambda: run_dopri5(f, x0, T, rtol, atol), 1 if quick else 7),
    ]
    note = ""
    if with_diffrax:
        contenders.append(("diffrax Dopri5 (JAX, jit, x64)", diffrax_dopri5(g, s, x0, T, rtol, atol),
                           5 if quick else 50))
    base = None
    finals = {}
    for name, fn, rep in contenders:
        t, (y, nfev) = timed(fn, rep)
        finals[name] = y
        err = float(np.max(np.abs(y - ref)))
        base = base or t
        rows.append((name, f"{1e3 * t:.3f}", str(nfev), f"{err:.1e}", f"{t / base:.1f}x"))
    if with_diffrax:
        # The same problem at the same tolerances: diffrax must end where satcons does.
        gap = float(np.max(np.abs(finals["diffrax Dopri5 (JAX, jit, x64)"] - finals["satcons (Python API)"])))
        # Each code's global error here is a few (atol + rtol max|x(T)|); twenty of them allow for luck.
        bound = 20 * (atol + rtol * float(np.max(np.abs(ref))))
        if not gap <= bound:
            raise SystemExit(f"diffrax ends {gap:.1e} from satcons on {SMALL_CASE}, more than {bound:.1e}")
        note = (f" diffrax's x(T) is within {gap:.1e} of satcons's (allowed: 20 (atol + rtol max|x(T)|) = "
                f"{bound:.1e}); its RHS calls are 6 per step attempt, from its num_steps; its time excludes "
                "the one-off compilation.")
    lam = g.laplacian_spectrum()
    head = (f"Small case `{SMALL_CASE}` (satcons_core::problems::small_case, the paper's Fig. 2(b)): "
            f"ER(50, 0.08, seed 1135) (lambda_2 = {lam[1]:.4f}, lambda_max = {lam[-1]:.2f}), "
            f"s = 1, x0 uniform on [-10, 10] (seed 2024) shifted to mean {x0.mean():.4f}, t in [0, {T:g}], "
            f"rtol {rtol:g}, atol {atol:g}; error = max |x(T) - ref| against DOP853 at 1e-13; median wall time."
            + note)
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
    cases = [("fig2a: homogeneous, consensus (mean -0.9821)", "fig2a"),
             ("fig2b: homogeneous, no consensus (mean 1.306)", "fig2b"),
             ("fig3a: heterogeneous, consensus (mean -0.9821)", "fig3a"),
             ("fig3b: heterogeneous, no consensus (mean 1.306)", "fig3b")]
    rtols = [1e-4, 1e-6] if quick else [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
    results = {}
    spans = {}
    for title, name in (cases[:1] if quick else cases):
        m, g, s, x0, (_, T) = problem(name)
        spans[title] = T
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
    lines.append("\nAn error of nan marks a run that stopped before T: Hairer's DOPRI5 ends a run where its "
                 "stiffness test fires (satcons warns and goes on), so its evaluations there cover part of "
                 "the span only.\n")
    lines.append("\nEvaluations to reach an error level: for each code, the fewest evaluations among its "
                 "runs above whose error is at most the level (- if none reached it); the last column is "
                 "satcons (without kink location, its default) against Hairer's DOPRI5.\n")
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
            ax.set_xlabel(f"error max |x({spans[title]:g}) - ref|")
            ax.grid(True, which="both", alpha=0.3)
            ax.invert_xaxis()
        axs[0][0].set_ylabel("right-hand-side evaluations")
        axs[0][0].legend(fontsize=7)
        fig.suptitle("Work-precision, the paper's Section 6.1 problems (satcons_core::problems), "
                     "t in [0, 150] (fig2) and [0, 400] (fig3), rtol 1e-3 .. 1e-10, atol = rtol/1000", fontsize=10)
        path = out / "work_precision.png"
        fig.savefig(path, dpi=110)
        lines.append(f"\n![work-precision]({path.name})")
    except ImportError:
        pass
    return ("Work-precision on the named problems fig2a, fig2b, fig3a, fig3b of satcons_core::problems (the "
            "paper's Section 6.1 graph and x0, each over its own span; satcons with method=\"dopri5\"; RHS "
            "evaluations and error against DOP853 at 1e-13):\n" + "\n".join(lines))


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
        m, g, x0 = regular6(n)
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
    return ("Large sparse networks: the named problem `regular6` of satcons_core::problems (random 6-regular, "
            "seed 1, s = 1, x0 uniform on [-5, 5], seed 0, mean 0.3), fixed steps h = 0.02, time per step "
            "(best of 5 for satcons and the triad, of 3 for RK45):\n\n"
            + "\n".join(lines))


def one_core(quick):
    """The right-hand side and one fixed DP5 step at 10^6 agents on one core
    (`examples/one_core`, Rust, built here) against the bound that core's
    triad and random-line rates give, and scipy's `-(L @ clip(x, -1, 1))`
    on the same core: the random 6-regular `regular6` and the 100x100x100
    grid. The whole process, and the example it starts, runs on core 0."""
    import json
    import subprocess

    os.sched_setaffinity(0, {0})
    root = Path(__file__).resolve().parent.parent
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "satcons-benches", "--example", "one_core", "--",
           "--json"]
    env = dict(os.environ, CARGO_BUILD_JOBS="1")
    r = json.loads(subprocess.run(cmd, cwd=root, env=env, check=True, capture_output=True, text=True).stdout)
    n = r["n"]
    rng = np.random.default_rng(0)
    graphs = {"regular6": lambda: regular6(n)[1], "grid100^3": lambda: sc.Graph.grid((100, 100, 100))}
    reps = 3 if quick else 20
    lines = ["| graph | satcons RHS ms | its bound ms (streams + random lines) | satcons / bound | "
             "fused bound ms | scipy `-(L @ clip(x))` ms | scipy / satcons | satcons step ms "
             "(Hairer's step alone) | step bound ms | step / bound |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for c in r["cases"]:
        g = graphs[c["name"]]()
        A = csr_from_edges(g)
        L = (sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A).tocsr()
        x = rng.uniform(-5.0, 5.0, g.n)
        t_sp, _ = timed(lambda: -(L @ np.clip(x, -1.0, 1.0)), reps, min)
        stream_ms = 1e3 * c["stream_bytes"] / r["triad_rhs_bytes_per_s"]
        lines_ms = 1e3 * c["random_lines"] / r["lines_per_s"]
        lines.append(
            f"| {c['name']} | {1e3 * c['rhs_s']:.2f} | {1e3 * c['rhs_bound_s']:.2f} ({stream_ms:.2f} + "
            f"{lines_ms:.2f}) | {c['rhs_s'] / c['rhs_bound_s']:.2f} | {1e3 * c['rhs_bound_fused_s']:.2f} | "
            f"{1e3 * t_sp:.2f} | {t_sp / c['rhs_s']:.1f}x | {1e3 * c['step_s']:.1f} "
            f"({1e3 * c['step_bare_s']:.1f}) | {1e3 * c['step_bound_s']:.1f} | "
            f"{c['step_s'] / c['step_bound_s']:.2f} |")
    return (f"One core, {n:.0e} agents (`benches/examples/one_core.rs`; the process pinned to core 0, so the "
            f"step's kernel runs on {r['cores']} thread): the triad `a = b + 3c` reaches "
            f"{r['triad_rhs_bytes_per_s'] / 1e9:.1f} GB/s over the RHS's footprint and "
            f"{r['triad_step_bytes_per_s'] / 1e9:.1f} GB/s over the step's (32 B an element, the "
            f"write-allocate read counted), and one thread loads {r['lines_per_s'] / 1e6:.0f} M random cache "
            "lines a second from a vector the size of the kernel's padded y. The RHS bound is its contiguous "
            "streams at the triad rate (x, offsets, the u32 columns, out, and the padded y written and read "
            "back: 80 B an agent on regular6; a grid's neighbours sit in lines the row pass has just streamed) "
            "plus one random line a nonzero at the line rate (regular6 only). The fused bound drops the padded "
            "y (56 B an agent). The step bound is six RHS bounds plus the stage combinations' and the error "
            f"norm's {r['step_vector_bytes_per_agent']:.0f} B an agent at the step-footprint triad; a step is "
            "a tenth of the difference between runs of 12 and 2 fixed steps of 0.02, with the default options "
            "(method auto, kink location and invariant checks on) and, in parentheses, Hairer's step alone (dopri5, "
            "neither kink location nor invariant checks). Best of "
            "several throughout.\n\n" + "\n".join(lines))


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
    p.add_argument("--only", choices=["small", "overhead", "work", "large", "stiff", "onecore"],
                   help="run one section and print it (compare.md is left alone; onecore also writes "
                        "one_core.md)")
    p.add_argument("--diffrax", action="store_true",
                   help="add a diffrax Dopri5 row to the small case (needs jax and diffrax: pip install diffrax)")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with_diffrax = args.diffrax and have_diffrax()
    if args.diffrax and not with_diffrax:
        print("compare.py: --diffrax given but jax or diffrax is not installed; the diffrax row is skipped",
              file=sys.stderr)
    sections = {"small": lambda: small_case_table(args.quick, with_diffrax), "overhead": overhead,
                "work": lambda: work_precision(args.quick, out), "large": lambda: large_n(args.quick),
                "stiff": lambda: "\n\n".join(stiff.tables(args.quick))}
    if args.only == "onecore":
        # Not part of the full run: it pins the process to one core.
        text = one_core(args.quick) + "\n"
        (out / "one_core.md").write_text(text)
        print(text)
        return 0
    if args.only:
        print(sections[args.only]())
        return 0
    parts = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
             f"numpy {np.__version__}, satcons {sc.__version__}; command: `python benches/compare.py"
             f"{' --quick' if args.quick else ''}{' --diffrax' if with_diffrax else ''}`."]
    parts += [run() for run in sections.values()]
    text = "\n\n".join(parts) + "\n"
    (out / "compare.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
