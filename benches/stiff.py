#!/usr/bin/env python3
"""Long horizons on large networks: satcons's methods against scipy's BDF with
a sparse Jacobian and SUNDIALS CVODE, on the same machine, in one run,
compared on trajectory errors and at matched accuracy.
Writes benches/results/stiff.md and the scaling figure docs/stiff.png (or
prints the tables with --quick).

    python benches/stiff.py            # full run (about 23 minutes on a loaded 2-core machine)
    python benches/stiff.py --quick    # tiny sizes, for CI (a few seconds)
    python benches/compare.py --only stiff   # the same tables

Every contender runs on one thread (OPENBLAS_NUM_THREADS and OMP_NUM_THREADS
are set to 1 before numpy loads; satcons's simulate is single-threaded).

CVODE (scikit-sundae, the `bench` extra; without it the CVODE rows are
skipped with a note) is BDF of variable order up to 5 at the same rtol and
atol, in its two best forms here:

- GMRES: Newton-Krylov without a matrix, SUNDIALS's difference-quotient
  Jacobian-vector products, no preconditioner, krylov_dim 20. On the 100x100
  grid at mean 0.3, krylov_dim 5, 10, 20 and 40 took 1.24, 1.32, 1.36 and
  1.41 s with errors at T of 2.2e-6, 1.2e-6, 4.0e-8 and 1.3e-8: 20 costs 10%
  more than the default 5 and is 50 times more accurate at T. The exact
  product -L diag(sigma'(x)) v through `jactimes` was slower (1.52 s at 5,
  1.73 s at 20), with as many products;
- sparse direct: the exact sparse Jacobian through `jacfn` (its values in
  the CSC order of its pattern) and SuperLU_MT on one thread (`nthreads=1`).

Cases (x0 uniform on [-5, 5], seed 0 of numpy's default_rng, shifted to the
mean; s = 1; rtol 1e-6, atol 1e-9). t_tr, where the tables' even grid of
output times ends (below), covers the saturated phase: the last time an
agent of the reference crosses its level (|x| passing 1 + 1e-9 either way,
so that agents resting at the level by rounding do not count) is given
after each t_tr, and every table says again where it falls among its
output times.

- a 100x100 grid, mean 0.3, t in [0, 15000], t_tr = 60: consensus, every
  agent inside its level after t = 50.8;
- the same grid, mean 1.3, t_tr = 300: no consensus, some agents stay
  saturated; the last crossing at t = 216, after which the agents inside
  approach the level from below;
- a ring of 10^4 agents, mean 0.3, to t = 4.2e7 (lambda_2 = 3.9e-7: spread
  below 1e-6);
- a random 6-regular graph of 10^5 agents, mean 0.3, t in [0, 30] (not stiff);
- a 3-D grid of 10^6 agents, mean 0.3, t in [0, 1000] (dopri5 over [0, 10]
  and reported per unit of simulated time);
- a 40x40 grid, mean 1.3, t in [0, 3000], t_tr = 100 (last crossing at 75),
  with rodas too;
- a 60x60 grid with the smooth saturation tanh, mean 0.3, t in [0, 3000],
  t_tr = 100: no linear region, so no exact tail, and dopri5 is held at its
  stability limit to the end; auto goes on with rkc where dopri5 finds it
  stiff (t = 79). tanh has no level: |x| = 1 (its scale) stands for one,
  last crossed at t = 20;
- a directed 40x40 grid (each agent follows its right and lower
  neighbours with weight 1, its left and upper ones with weight 0.5), mean
  1.3, t in [0, 3000], t_tr = 80 (last crossing at 55): complex spectrum,
  agents that stay saturated, never linear; rodas, dopri5 and scipy's BDF;
- the same directed grid at 100x100, mean 0.3, t in [0, 15000], t_tr = 40
  (last crossing at 30): consensus, and the auto method's directed linear
  tail (shift-and-invert Arnoldi);
- double integrators (x_i' = v_i, v_i' = sum_j a_ij ((x_j - x_i) +
  (sat(v_j) - sat(v_i))), the velocities saturated at 1; state [x, v] as
  satcons lays it out) on a 30x30 grid, positions and velocities uniform on
  [-5, 5] (one draw of 2n), shifted to mean 0 and 0.3 (so most velocities
  start saturated and Theorem 5.1 gives consensus), t in [0, 3000],
  t_tr = 30 (the last velocity crosses its level at t = 11). The unsaturated
  flow has the eigenvalues s^2 + lambda s + lambda = 0 for each Laplacian
  eigenvalue lambda: a fast real mode near -6.8 (lambda_max = 8) and slow
  ones that oscillate and decay at lambda_2 / 2 = 0.0055, so the spread is
  below 1e-6 by T, T is 2e4 times the fast time scale, and dopri5 is held
  at its stability limit for nearly all of [11, 3000]. auto is dopri5
  throughout here (no linear tail nor rkc for double integrators). A
  40x40 grid to t = 5000 would take rodas about 50 s at rtol 1e-6 and
  another 40 s for its looser rungs. scipy's BDF and CVODE use the exact
  sparse Jacobian [[0, I], [-L, -L diag(sat'(v))]], checked (like every
  case's) against a central difference of satcons's own right-hand side
  before the runs (System.check);
- a directed ring of 10^4 agents, mean 0.3, run until the spread is below
  1e-6 (Re lambda_2 = 2e-7): advection, whose slow modes oscillate;
- scaling: 2-D grids of 10^2, 10^3, 10^4 and 10^5 agents (side 10, 32, 100,
  316), mean 0.3, t in [0, 15000], with satcons auto, CVODE GMRES, CVODE
  sparse and scipy BDF; a contender is skipped at a size where its time at
  the size before, scaled by n, passes 60 s. The figure plots seconds
  against n.

Errors. In the tables (the grids, the smooth grid, the directed grids and
the double integrators) every contender outputs at the same times te: 241
evenly over [0, t_tr], 20 log-spaced over [0.05, t_tr] (the first fast time
units, coarsely sampled by the even grid when t_tr is long) and 40
log-spaced over [t_tr, T], 300 in all. The reference is dopri5 at rtol
1e-10, atol 1e-12 at those times (on the 40x40 grids and the double
integrators it is within 1.3e-9, 8e-10 and 7e-9 of dopri5 at rtol 1e-12
over the whole trajectory). Each row gives the trajectory error, max over
the output times and the agents of |x(t) - x_ref(t)|; the same in units of
rtol * max|x0| (what a tolerance of rtol asks for, roughly); and the error
at T alone. On the consensus cases the error at T measures little: x(T) is
the preserved average, which the Runge-Kutta methods keep to rounding.
Outputs: satcons `simulate(..., t_eval=te)` (its dense output; on the
100x100 grid at mean 0.3 auto's linear tail steps to each output, 5726
products instead of 1346, about 0.3 s more); scipy `solve_ivp(...,
t_eval=te)`; CVODE one internal step toward T first (`step(T, "onestep",
T)`), then `step(ti, "normal", T)` for each ti in turn, which interpolates
(the same steps and RHS counts as one output at T; about 0.1 s more with
GMRES on the 100x100 grid, nothing measurable with the sparse solver).
The first step matters: CVODE's initial step estimate depends on the
output time it is first asked for, and the runs are sensitive to it. On
the 40x40 grid at mean 1.3, asked first for t = 0.001, 0.05, 0.5 or 5, the
sparse form's trajectory error (over the outputs from there) was 1.6e-3,
2.7e-3, 3.3e-4 or 3.9e-4, and 3.8e-4 on the path of one output at T, which
the tables keep; GMRES's 1.5e-4, 1.4e-4, 1.1e-4 or 1.7e-4, and 2.6e-4. So
read a CVODE error within a factor of a few.

Comparisons. Every contender runs at rtol 1e-6, atol 1e-9, and the line
"at equal rtol" gives time ratios there. Equal requested rtol is not equal
accuracy: the peers' trajectory errors are tens of times rtol * max|x0|
where satcons's are below one. So each table's headline method (auto on
the 100x100 grids, the smooth grid, the directed 100x100 grid and the
double integrators; rodas on the 40x40 grid, with auto too, and on the
directed 40x40 grid; rodas on the double integrators too) also runs at
rtol 1e-5, 1e-4 and 1e-3 (atol = rtol * 1e-3), and the line "at matched
trajectory error" gives, for every other contender, the loosest of those
rtols (1e-6 included) at which the headline's trajectory error is at most
the contender's, and the time ratio contender / headline there (or says
that no rung is as accurate). The peers run at rtol 1e-6 only, one point
each on their work-precision curves; at a looser rtol they would be faster
and less accurate.

The rings, the 6-regular graph, the 10^6-agent grid and the scaling series
compare x(T) only: against the reference in the scaling series; on the
rings, which have no such reference, CVODE's x(T) is compared with auto's,
and each CVODE run on them is held to 60 s; on the 6-regular graph auto's
with dopri5's. CVODE does not run on the 6-regular graph (not stiff) nor
on the 10^6-agent grid.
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
# The headline methods' tolerance ladder (atol = rtol * 1e-3), for the
# comparisons at matched trajectory error.
LADDER = (1e-6, 1e-5, 1e-4, 1e-3)
# Output times of a table: N_DENSE evenly over [0, t_tr], N_EARLY log-spaced
# over [0.05, t_tr] and N_LOG log-spaced over [t_tr, T].
N_DENSE, N_EARLY, N_LOG = 241, 20, 40


def state(n, mean):
    x = np.random.default_rng(0).uniform(-5, 5, n)
    return x + mean - x.mean()


def double_state(n, mean_v):
    """Positions and velocities uniform on [-5, 5] (seed 0, one draw of 2n),
    the positions shifted to mean 0, the velocities to mean_v; satcons's
    layout [x_0 .. x_{n-1}, v_0 .. v_{n-1}]."""
    y = np.random.default_rng(0).uniform(-5, 5, 2 * n)
    y[:n] -= y[:n].mean()
    y[n:] += mean_v - y[n:].mean()
    return y


def output_times(t_tr, T):
    """The output times of a table: N_DENSE evenly over the transient [0, t_tr],
    N_EARLY log-spaced over [0.05, t_tr] (the first fast time units, which the
    even grid samples coarsely when t_tr is long) and N_LOG log-spaced over
    [t_tr, T]; T is the last."""
    te = np.unique(np.concatenate([np.linspace(0.0, t_tr, N_DENSE), np.geomspace(min(0.05, t_tr / 10), t_tr, N_EARLY),
                                   np.geomspace(t_tr, T, N_LOG + 1)]))
    te[-1] = T
    return te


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


def _sat(smooth):
    """sigma and sigma' for the clamp at 1 or (smooth) tanh."""
    if smooth:
        return np.tanh, lambda x: 1.0 - np.tanh(x) ** 2
    return (lambda x: np.clip(x, -1.0, 1.0)), (lambda x: (np.abs(x) < 1.0).astype(float))


class System:
    """A case's right-hand side in numpy for scipy and CVODE, and its exact
    sparse Jacobian as values in a fixed CSC pattern.

    Single integrators: f(x) = -L sigma(x), J = -L diag(sigma'(x)), L's pattern.
    Double integrators (state [x, v], satcons's layout): f = [v, -L (x + sigma(v))],
    J = [[0, I], [-L, -L diag(sigma'(v))]]: only the lower right block moves."""

    def __init__(self, g, directed=False, smooth=False, double=False):
        L = laplacian(g, directed)
        self.n, self.double, self.L = g.n, double, L
        self.sat, self.slope = _sat(smooth)
        if double:
            pat = sp.bmat([[None, sp.identity(g.n)], [-L, -L]], format="csc")
        else:
            pat = (-L).tocsc()
        pat.sort_indices()
        self.pattern = pat
        cols = np.repeat(np.arange(pat.shape[1]), np.diff(pat.indptr))
        # The entries scaled by sigma' of their column's saturated variable
        # (every entry for single integrators), and that variable's index.
        self.moving = ((pat.indices >= g.n) & (cols >= g.n)) if double else np.ones(pat.nnz, bool)
        self.var = cols[self.moving] - (g.n if double else 0)
        self.base = pat.data.copy()
        self.base_moving = self.base[self.moving]

    def levelled(self, y):
        """The saturated variables: x, or the velocities of double integrators."""
        return y[self.n:] if self.double else y

    def f(self, y):
        if self.double:
            return np.concatenate([y[self.n:], -(self.L @ (y[:self.n] + self.sat(y[self.n:])))])
        return -(self.L @ self.sat(y))

    def jac_values(self, y):
        """J's values in the pattern's CSC order."""
        d = self.base.copy()
        d[self.moving] = self.base_moving * self.slope(self.levelled(y))[self.var]
        return d

    def jac(self, y):
        p = self.pattern
        return sp.csc_matrix((self.jac_values(y), p.indices, p.indptr), shape=p.shape)

    def check(self, m, y, columns=12, eps=1e-6):
        """f against satcons's own right-hand side at y, and J against a
        central difference of it on a few columns whose saturated variable is
        not within 10 eps of a kink; raises if either is off."""
        scale = 1.0 + np.max(np.abs(m.rhs(0.0, y)))
        err_f = np.max(np.abs(self.f(y) - m.rhs(0.0, y)))
        lv = np.abs(np.abs(self.levelled(y)) - 1.0) > 10 * eps
        ok = np.flatnonzero(np.concatenate([np.ones(self.n, bool), lv]) if self.double else lv)
        J = self.jac(y)
        err_j = 0.0
        for c in ok[np.linspace(0, len(ok) - 1, min(columns, len(ok))).astype(int)]:
            e = np.zeros_like(y)
            e[c] = eps
            fd = (m.rhs(0.0, y + e) - m.rhs(0.0, y - e)) / (2 * eps)
            err_j = max(err_j, np.max(np.abs(J[:, [c]].toarray().ravel() - fd)))
        if err_f > 1e-12 * scale or err_j > 1e-6 * scale:
            raise AssertionError(f"the numpy right-hand side is off satcons's: f by {err_f:.1e}, J by {err_j:.1e}")


def _times(T):
    """Output times: T alone (a number) or an increasing array ending at T."""
    return np.atleast_1d(np.asarray(T, dtype=float))


def run(m, x0, T, method, rtol=RTOL, atol=ATOL):
    te = _times(T)
    t = time.perf_counter()
    r = sc.simulate(m, x0, (0.0, te[-1]), t_eval=te, method=method, rtol=rtol, atol=atol)
    return time.perf_counter() - t, r


def bdf(system, x0, T):
    """scipy's BDF with the exact sparse Jacobian, output at T (or at the
    times T)."""
    te = _times(T)
    t = time.perf_counter()
    r = solve_ivp(lambda t, y: system.f(y), (0.0, te[-1]), x0, method="BDF", jac=lambda t, y: system.jac(y),
                  rtol=RTOL, atol=ATOL, t_eval=te)
    return time.perf_counter() - t, r


def cvode(system, x0, T, linsolver, krylov_dim=None, budget=None):
    """SUNDIALS CVODE (scikit-sundae), BDF of variable order up to 5, output
    at T, or at each of the times T in turn (solver.step(ti, "normal", T):
    CVODE steps past ti and interpolates, tstop at the end). linsolver "gmres":
    Newton-Krylov without a matrix, Jacobian-vector products by SUNDIALS's
    difference quotient (one RHS each; the exact product -L diag(sigma'(x)) v
    was slower: it is frozen between Jacobian updates, and Newton then needed
    more iterations); "sparse": the exact sparse Jacobian in its CSC pattern
    and SuperLU_MT on one thread. With a budget (seconds) it steps one step
    at a time to T and stops once the budget is spent. Returns (seconds, last
    result, outputs (dim, k), RHS calls, Jacobian calls); the seconds include
    the solver's setup; outputs stop where the solver failed."""
    te = _times(T)
    T = te[-1]
    calls = {"rhs": 0, "jac": 0}

    def rhs(t, y, yp):
        calls["rhs"] += 1
        yp[:] = system.f(y)

    opts = {"method": "BDF", "rtol": RTOL, "atol": ATOL, "max_num_steps": 10**8}
    if linsolver == "gmres":
        opts.update(linsolver="gmres", krylov_dim=krylov_dim or KRYLOV_DIM)
    else:
        def jac(t, y, yp, JJ):
            calls["jac"] += 1
            JJ[:] = system.jac_values(y)

        opts.update(linsolver="sparse", sparsity=system.pattern, jacfn=jac, nthreads=1)
    t = time.perf_counter()
    with warnings.catch_warnings():
        # scikit-sundae warns that its own sparse difference Jacobian is not used, as asked.
        warnings.simplefilter("ignore")
        solver = CVODE(rhs, **opts)
    y0 = np.array(x0, dtype=float)
    solver.init_step(0.0, y0)
    outs = []
    if budget is not None:  # step by step, to stop at the budget
        r = solver.step(T, "onestep", T)
        while r.success and r.t < T and time.perf_counter() - t < budget:
            r = solver.step(T, "onestep", T)
        outs.append(np.array(r.y))
    else:
        # The first internal step toward T, as with one output at T: CVODE's
        # initial step estimate depends on the output time it is given, and
        # the runs here are sensitive to it (see the module docstring). The
        # outputs inside that step are interpolated within it.
        r = solver.step(T, "onestep", T)
        for ti in te:
            if ti == 0.0:
                outs.append(y0.copy())
                continue
            if not r.success:
                break
            r = solver.step(ti, "normal", T)
            if not r.success:
                break
            outs.append(np.array(r.y))
    return time.perf_counter() - t, r, np.column_stack(outs), calls["rhs"], calls["jac"]


CVODE_ROWS = (("gmres", "CVODE BDF, GMRES (matrix-free, difference-quotient J v, krylov_dim {k})"),
              ("sparse", "CVODE BDF, sparse direct (exact sparse Jacobian, SuperLU_MT, 1 thread)"))


def cvode_work(r, nrhs, njac):
    if nrhs > r.nfev:  # the difference quotients' evaluations are not in CVODE's nfev
        return f"{nrhs} RHS ({nrhs - r.nfev} of them in J v products)"
    return f"{nrhs} RHS, {njac} Jacobians"


def cvode_note(r, T):
    if r.success and r.t == T:
        return ""
    return f"stopped at t = {r.t:.4g}: " + (r.message if not r.success else "the time budget was spent")


def satcons_work(r, method):
    if method == "rodas":
        return f"{r.nfev} RHS, {r.njev} Jacobians, {r.nlu} LU + {r.nmatvec} sweeps, {r.nstep} steps"
    if r.njev or r.nlu:
        return f"{r.nfev} RHS + {r.nmatvec} solves and products, {r.njev} Jacobians, {r.nlu} LU, {r.nstep} steps"
    return f"{r.nfev} RHS + {r.nmatvec} products, {r.nstep} steps"


def _x(ratio):
    """A time ratio: one decimal from 1 up, two significant digits below."""
    return f"{ratio:.1f}x" if ratio >= 1 else f"{ratio:.2g}x"


def _rt(rtol):
    return f"{rtol:.0e}".replace("e-0", "e-")


class Table:
    """One table of a case: every contender's seconds, work and errors
    against the reference at the output times te, and the ratio lines.

    heads: satcons's headline method(s); each is also run at the looser
    rungs of LADDER, and for each the matched-accuracy line says, for every
    other contender at rtol 1e-6, the loosest rung whose trajectory error is
    at most that contender's, and their time ratio."""

    def __init__(self, title, m, x0, te, t_tr, heads, system, label=None):
        self.title, self.m, self.x0, self.te, self.t_tr, self.heads = title, m, x0, te, t_tr, heads
        self.system = system
        self.label = label or {}
        _, ref = run(m, x0, te, "dopri5", 1e-10, 1e-12)
        self.yref = ref.y
        self.scale = float(np.max(np.abs(x0)))
        self.rows = []

    def add(self, key, name, rtol, secs, work, y, note=""):
        k = y.shape[1]
        traj = float(np.max(np.abs(y - self.yref[:, :k])))
        final = float(np.max(np.abs(y[:, -1] - self.yref[:, -1]))) if k == len(self.te) else np.nan
        if k < len(self.te):
            note = (note + "; " if note else "") + f"outputs up to t = {self.te[k - 1]:.4g} only"
        self.rows.append({"key": key, "name": name, "rtol": rtol, "secs": secs, "work": work, "traj": traj,
                          "final": final, "note": note})

    def satcons(self, methods):
        """satcons's methods at rtol 1e-6, each headline also at the looser rungs."""
        for method in methods:
            rungs = LADDER if method in self.heads else (RTOL,)
            for rtol in rungs:
                secs, r = run(self.m, self.x0, self.te, method, rtol, rtol * 1e-3)
                note = r.method if r.success else f"{r.method}; {r.status}: {r.message}"
                self.add(method, f"satcons {method}", rtol, secs, satcons_work(r, method), r.y, note)

    def peers(self, skip=()):
        """scipy's BDF and the two CVODE forms, at rtol 1e-6, outputs at te."""
        secs, r = bdf(self.system, self.x0, self.te)
        self.add("bdf", "scipy BDF, sparse Jacobian", RTOL, secs, f"{r.nfev} RHS, {r.njev} Jacobians, {r.nlu} LU",
                 r.y, "" if r.success else r.message)
        if CVODE is None:
            return
        for linsolver, name in CVODE_ROWS:
            name = name.format(k=KRYLOV_DIM)
            if linsolver in skip:
                continue
            secs, r, ys, nrhs, njac = cvode(self.system, self.x0, self.te, linsolver)
            self.add(f"cvode-{linsolver}", name, RTOL, secs, cvode_work(r, nrhs, njac), ys,
                     cvode_note(r, self.te[-1]))

    def crossing(self):
        """Where the reference's agents last cross their level (|x| = 1; the
        velocities of double integrators), among the output times."""
        out = np.abs(self.system.levelled(self.yref)) > 1.0 + 1e-9
        moved = np.flatnonzero(np.any(out[:, 1:] != out[:, :-1], axis=0))
        nsat = int(out[:, -1].sum())
        tail = f"; {nsat} agents beyond it at T" if nsat else ""
        if not len(moved):
            return f"no agent of the reference crosses its level between output times{tail}"
        a, b = self.te[moved[-1]], self.te[moved[-1] + 1]
        where = "inside" if b <= self.t_tr else "BEYOND"
        return (f"the reference's agents last cross their level between t = {a:.4g} and {b:.4g}, {where} "
                f"the even grid{tail}")

    def _main(self):
        return {r["key"]: r for r in self.rows if r["rtol"] == RTOL}

    def text(self, equal_pairs):
        te = self.te
        times = (f"Output times: {len(te)} ({N_DENSE} evenly over [0, {self.t_tr:g}], {N_EARLY} log-spaced over "
                 f"[{min(0.05, self.t_tr / 10):g}, {self.t_tr:g}], {N_LOG} over [{self.t_tr:g}, {te[-1]:g}]); "
                 f"{self.crossing()}. Trajectory error: max over those times and agents of |x - x_ref|; "
                 f"unit: rtol * max|x0| = rtol * {self.scale:.3g}.")
        lines = [self.title, "", times, "",
                 "| method | rtol | seconds | work | trajectory error | in units of rtol max abs x0 | error at T | |",
                 "|---|---|---|---|---|---|---|---|"]
        for r in self.rows:
            u = r["traj"] / (r["rtol"] * self.scale)
            lines.append(f"| {r['name']} | {_rt(r['rtol'])} | {r['secs']:.3g} | {r['work']} | {r['traj']:.1e} | "
                         f"{u:.2g} | {r['final']:.1e} | {r['note']} |")
        main = self._main()
        eq = [f"{a} / {b}: {_x(main[a]['secs'] / main[b]['secs'])}" for a, b in equal_pairs
              if a in main and b in main]
        lines += ["", "At equal rtol 1e-6 (time ratios): " + "; ".join(eq) + "."]
        for head in self.heads:
            lines += ["", self.matched(head)]
        return "\n".join(lines)

    def matched(self, head):
        # Rungs and contenders that stopped before T are left out.
        rungs = sorted((r for r in self.rows if r["key"] == head and np.isfinite(r["final"])), key=lambda r: -r["rtol"])
        parts = []
        for p in self.rows:
            if p["key"] == head or p["rtol"] != RTOL:
                continue
            name = self.label.get(p["key"], p["key"])
            if not np.isfinite(p["final"]) or not rungs:
                parts.append(f"{name}: not compared ({'it' if rungs else head} stopped before T)")
                continue
            hit = next((r for r in rungs if r["traj"] <= p["traj"]), None)
            if hit is None:
                tight = rungs[-1]
                parts.append(f"{name} ({p['traj']:.1e}): no rung of {head} is as accurate (at rtol "
                             f"{_rt(tight['rtol'])} it errs {tight['traj']:.1e})")
            else:
                parts.append(f"{name} ({p['traj']:.1e}) / {head} at rtol {_rt(hit['rtol'])} ({hit['traj']:.1e}): "
                             f"{_x(p['secs'] / hit['secs'])}")
        return (f"At matched trajectory error (each contender at rtol 1e-6 against the loosest rtol of {head} in "
                f"{{{', '.join(_rt(x) for x in LADDER)}}} whose trajectory error is at most the contender's; "
                f"time ratios): " + "; ".join(parts) + ".")


LABELS = {"auto": "satcons auto", "dopri5": "satcons dopri5", "rkc": "satcons rkc", "rodas": "satcons rodas",
          "bdf": "scipy BDF", "cvode-gmres": "CVODE GMRES", "cvode-sparse": "CVODE sparse"}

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


def grid_case(side, mean, T, t_tr, methods=("auto", "dopri5", "rkc", "rodas"), heads=("auto",)):
    g = sc.Graph.grid((side, side))
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = state(g.n, mean)
    system = System(g)
    system.check(m, x0)
    tab = Table(f"{side}x{side} grid, mean x0 = {mean}, t in [0, {T:g}]:", m, x0, output_times(t_tr, T), t_tr,
                heads, system, LABELS)
    _REFS[(side, mean, T)] = tab.yref[:, -1]
    tab.satcons(methods)
    tab.peers()
    return tab.text([("dopri5", "auto"), ("bdf", "auto"), ("cvode-gmres", "auto"), ("cvode-sparse", "auto"),
                     ("dopri5", "rkc"), ("bdf", "rkc"), ("dopri5", "rodas"), ("bdf", "rodas"),
                     ("cvode-gmres", "rodas"), ("cvode-sparse", "rodas")])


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
    secs, r = bdf(System(g), x0, T)
    return secs, r.y[:, -1], ""


def _cvode(g, x0, T, linsolver):
    secs, r, _, _, _ = cvode(System(g), x0, T, linsolver)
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


def smooth_case(side, T, t_tr):
    g = sc.Graph.grid((side, side))
    m = sc.SingleIntegrator(g, sc.SmoothSaturation(1.0))
    x0 = state(g.n, 0.3)
    system = System(g, smooth=True)
    system.check(m, x0)
    tab = Table(f"{side}x{side} grid, smooth saturation tanh, mean x0 = 0.3, t in [0, {T:g}] (never linear; "
                "its level: |x| = 1, tanh's scale):", m, x0, output_times(t_tr, T), t_tr, ("auto",), system, LABELS)
    tab.satcons(["auto", "dopri5", "rkc"])
    tab.peers()
    return tab.text([(a, "auto") for a in ["dopri5", "rkc", "bdf", "cvode-gmres", "cvode-sparse"]])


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


def directed_case(side, mean, T, t_tr, methods=("dopri5", "rodas"), heads=("rodas",)):
    g = directed_grid(side)
    m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = state(g.n, mean)
    system = System(g, directed=True)
    system.check(m, x0)
    tab = Table(f"Directed {side}x{side} grid (weights 1 right and down, 0.5 back), mean x0 = {mean}, "
                f"t in [0, {T:g}]:", m, x0, output_times(t_tr, T), t_tr, heads, system, LABELS)
    tab.satcons(methods)
    tab.peers()
    head = heads[0]
    return tab.text([(a, head) for a in [*methods, "bdf", "cvode-gmres", "cvode-sparse"] if a != head])


def double_case(side, mean_v, T, t_tr, methods=("auto", "dopri5", "rkc", "rodas"), heads=("auto", "rodas")):
    g = sc.Graph.grid((side, side))
    m = sc.DoubleIntegrator(g, sc.Saturation(1.0))
    x0 = double_state(g.n, mean_v)
    system = System(g, double=True)
    system.check(m, x0)
    lam2 = 2 - 2 * np.cos(np.pi / side)
    tab = Table(f"Double integrators on a {side}x{side} grid, velocities saturated at 1, positions mean 0, velocities "
                f"mean {mean_v} (both uniform on [-5, 5] before the shift), t in [0, {T:g}] (slowest decay "
                f"lambda_2 / 2 = {lam2 / 2:.3g}, fastest mode about -{(g.lambda_max() + np.sqrt(g.lambda_max() ** 2 - 4 * g.lambda_max())) / 2:.3g}):",
                m, x0, output_times(t_tr, T), t_tr, heads, system, LABELS)
    tab.satcons(methods)
    tab.peers()
    return tab.text([(a, "auto") for a in ["dopri5", "rkc", "rodas", "bdf", "cvode-gmres", "cvode-sparse"]]
                    + [(a, "rodas") for a in ["bdf", "cvode-gmres", "cvode-sparse"]])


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
        secs, r, _, nrhs, njac = cvode(System(g, directed), x0, T, linsolver, budget=budget)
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
        return [*note, grid_case(12, 0.3, 500.0, 30.0, heads=("auto", "rodas")), smooth_case(10, 300.0, 30.0),
                directed_case(8, 1.3, 300.0, 60.0), double_case(6, 0.3, 300.0, 30.0),
                scaling_case((5, 10), 300.0)]
    # rodas factors the 10^4-agent matrix at most steps: far slower than the
    # others there, so it runs on a 40x40 grid. The transients t_tr: see the
    # module docstring.
    big = ("auto", "dopri5", "rkc")
    return [*note, grid_case(100, 0.3, 15000.0, 60.0, big), grid_case(100, 1.3, 15000.0, 300.0, big),
            grid_case(40, 1.3, 3000.0, 100.0, heads=("rodas", "auto")), smooth_case(60, 3000.0, 100.0),
            ring_case(10**4, False), regular_case(10**5), cube_case(100, 1000.0, 10.0),
            directed_case(40, 1.3, 3000.0, 80.0), directed_case(100, 0.3, 15000.0, 40.0, ("dopri5", "auto"), ("auto",)),
            double_case(30, 0.3, 3000.0, 30.0), directed_ring_case(10**4), scaling_case((10, 32, 100, 316), 15000.0)]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="tiny sizes (CI)")
    p.add_argument("--out", default="benches/results", help="output folder")
    args = p.parse_args()
    start = time.perf_counter()
    text = "\n\n".join(tables(args.quick)) + "\n"
    if args.quick:
        print(text)
        return 0
    header = (f"Machine: {os.cpu_count()} cores, satcons {sc.__version__}; command: "
              f"`python benches/stiff.py`, {(time.perf_counter() - start) / 60:.0f} minutes; rtol 1e-6, atol 1e-9 "
              "unless a row says otherwise (the headline methods also at rtol 1e-5, 1e-4 and 1e-3, atol = rtol * "
              "1e-3); errors against dopri5 at rtol 1e-10, atol 1e-12: in the tables over their output times "
              "(the trajectory error) and at T, elsewhere at T only.\n\n")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    (Path(args.out) / "stiff.md").write_text(header + text)
    scaling_figure(Path(__file__).resolve().parent.parent / "docs" / "stiff.png")
    print(header + text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
