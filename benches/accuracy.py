#!/usr/bin/env python3
"""Does the error follow the tolerance? The largest error over a trajectory,
divided by ``rtol * max|x0|``, for satcons's default method, Dormand-Prince
with and without its kink handling, RKC, and scipy's RK45 and DOP853, on
saturated networks, at rtol 1e-4 to 1e-10; with the evaluations and times
each took. Writes ``benches/results/accuracy.md`` and a work-precision PNG
(also shown in ``docs/accuracy.md``).

    python benches/accuracy.py            # full run (about a minute)
    python benches/accuracy.py --quick    # two tolerances, for a smoke test

The reference of each case is satcons's Dormand-Prince at rtol 1e-13 with
kink location, checked against scipy's DOP853 at rtol 1e-12 on a right-hand
side written here from the edge list (``-L @ clip(x, -s, s)``): the table
gives the two references' difference, which bounds what the smallest ratios
can mean. Every solver sees the same 401 output times.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import satcons as sc  # noqa: E402

HERE = Path(__file__).resolve().parent


def uniform_case(graph: sc.Graph, seed: int = 0):
    x0 = np.random.default_rng(seed).uniform(-3, 3, graph.n)
    x0 += 0.3 - x0.mean()
    return sc.SingleIntegrator(graph, sc.Saturation(1.0)), x0, (0.0, 200.0)


def cases():
    fig2b = sc.load_scenario("fig2b")
    return {
        "30x30 grid, uniform[-3, 3], mean 0.3": uniform_case(sc.Graph.grid((30, 30))),
        "ring of 1000, uniform[-3, 3], mean 0.3": uniform_case(sc.Graph.ring(1000)),
        "paper fig2b (ER(50, 0.08), mean 1.306)": (fig2b.model, np.asarray(fig2b.x0), tuple(fig2b.t_span)),
    }


SATCONS = {
    "satcons default (auto)": {},
    "dopri5": {"method": "dopri5"},
    "dopri5, Hairer's control": {"method": "dopri5", "locate_kinks": False, "error_norm": "rms"},
    "rkc": {"method": "rkc"},
}


def laplacian_rhs(model):
    g = model.topology
    n = g.n
    edges = np.asarray(g.edges(), dtype=float).reshape(-1, 3) if g.num_edges else np.zeros((0, 3))
    i, j, w = edges[:, 0].astype(int), edges[:, 1].astype(int), edges[:, 2]
    a = sp.coo_matrix((np.r_[w, w], (np.r_[i, j], np.r_[j, i])), shape=(n, n)).tocsr()
    lap = (sp.diags(np.asarray(a.sum(axis=1)).ravel()) - a).tocsr()
    s = np.broadcast_to(np.asarray(model.saturation.levels, dtype=float), (n,))
    return lambda t, x: -(lap @ np.clip(x, -s, s))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    rtols = [1e-4, 1e-8] if args.quick else [1e-4, 1e-6, 1e-8, 1e-10]
    rows, points = [], []
    for name, (model, x0, span) in cases().items():
        te = np.linspace(span[0], span[1], 401)
        ref = sc.simulate(model, x0, span, te, method="dopri5", rtol=1e-13, atol=1e-15, max_steps=10**7)
        rhs = laplacian_rhs(model)
        check = solve_ivp(rhs, span, x0, "DOP853", te, rtol=1e-12, atol=1e-14)
        ref_gap = float(np.abs(check.y - ref.y).max())
        scale = float(np.abs(x0).max())
        rows.append(f"\n### {name}\n\nreferences differ by {ref_gap:.1e} (= {ref_gap / (1e-10 * scale):.2f} at rtol 1e-10)\n")
        rows.append("| solver | " + " | ".join(f"rtol {r:g}" for r in rtols) + " |")
        rows.append("|---" * (len(rtols) + 1) + "|")
        contenders = [(label, "satcons", opts) for label, opts in SATCONS.items()]
        contenders += [("scipy RK45", "scipy", "RK45"), ("scipy DOP853", "scipy", "DOP853")]
        for label, kind, opts in contenders:
            cells = []
            for rtol in rtols:
                atol = 1e-3 * rtol
                t0 = time.perf_counter()
                if kind == "satcons":
                    r = sc.simulate(model, x0, span, te, rtol=rtol, atol=atol, max_steps=10**7, **opts)
                    y, nfev = r.y, r.nfev + r.nmatvec
                else:
                    r = solve_ivp(rhs, span, x0, opts, te, rtol=rtol, atol=atol)
                    y, nfev = r.y, r.nfev
                dt = time.perf_counter() - t0
                ratio = float(np.abs(y - ref.y).max()) / (rtol * scale)
                cells.append(f"{ratio:.2g}x, {nfev} ev, {dt * 1e3:.0f} ms")
                points.append((name, label, rtol, ratio * rtol * scale, nfev, dt))
            rows.append(f"| {label} | " + " | ".join(cells) + " |")
            print(rows[-1], flush=True)
    head = [
        "# Error against tolerance",
        "",
        "Largest error over 401 output times divided by `rtol * max|x0|`, with",
        "`atol = 1e-3 rtol`; `ev` counts right-hand-side evaluations (plus the",
        "exact tail's matrix-vector products for satcons). Regenerate with",
        "`python benches/accuracy.py`.",
    ]
    out = HERE / "results" / "accuracy.md"
    out.write_text("\n".join(head + rows) + "\n")
    print(f"wrote {out}")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    names = list(dict.fromkeys(p[0] for p in points))
    fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 4), squeeze=False)
    for ax, name in zip(axes[0], names):
        for label in dict.fromkeys(p[1] for p in points):
            pts = [(p[4], p[3]) for p in points if p[0] == name and p[1] == label]
            ax.loglog(*zip(*pts), "o-", label=label)
        ax.set(title=name, xlabel="evaluations", ylabel="largest error")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    for path in (HERE / "results" / "accuracy.png", HERE.parent / "docs" / "accuracy.png"):
        fig.savefig(path, dpi=110)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
