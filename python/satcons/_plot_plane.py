"""Plots of agents in the plane (``SingleIntegrator(..., dim=2)``): each
agent's path with its start and end, the saturation box (componentwise) or
disk (radial), and for the domain of attraction the outcome of every run
against the conserved mean in the plane. :mod:`satcons.plot` calls these
for models with ``agent_dim == 2``."""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from . import _satcons


def _plane_model(model: Any) -> int:
    d = getattr(model, "agent_dim", 1)
    if d != 2:
        raise _satcons.SatconsError(
            f"plane plots need agents in R^2, this model's agents are in R^{d}: plot res.x[:, :, k] "
            "per component instead")
    return d


def _draw_region(ax: Any, model: Any) -> None:
    """The saturation box of each distinct level (componentwise) or disk of
    each distinct radius (radial), the smallest drawn solid."""
    plt = __import__("matplotlib.pyplot", fromlist=["pyplot"])
    sat = model.saturation
    n = model.n
    if isinstance(sat, _satcons.RadialSaturation):
        levels = np.broadcast_to(np.asarray(sat.levels, dtype=float), (n,))
        for k, r in enumerate(sorted(set(levels.tolist()))):
            ax.add_patch(plt.Circle((0.0, 0.0), r, fill=k == 0, alpha=0.12 if k == 0 else 1.0,
                                    color="tab:green", ls="-" if k == 0 else ":", lw=1.2,
                                    label=f"saturation disk ||y|| <= {r:g}" if k == 0 else None))
        return
    if isinstance(sat, _satcons.Identity):
        return
    boxes = sorted({sat.bounds(i) for i in range(n)}, key=lambda b: b[1] - b[0])
    for k, (lo, hi) in enumerate(boxes):
        ax.add_patch(plt.Rectangle((lo, lo), hi - lo, hi - lo, fill=k == 0, alpha=0.12 if k == 0 else 1.0,
                                   color="tab:green", ls="-" if k == 0 else ":", lw=1.2,
                                   label=f"saturation box [{lo:g}, {hi:g}]^2" if k == 0 else None))


def trajectories_plane(res: Any, model: Any, ax: Any, prediction: Any, title: Optional[str],
                       axes: Any, colours: Any, names: list) -> Any:
    """:func:`satcons.plot.trajectories` for agents in ``R^2``."""
    _plane_model(model)
    t = np.asarray(res.t, dtype=float)
    if t.size == 0:
        raise _satcons.SatconsError("res has no output times to plot (it was run with t_eval=[]); "
                                    "pass t_eval with the times to draw, or leave it None")
    n = model.n
    if res.y.shape != (2 * n, t.size):
        raise _satcons.SatconsError(f"res.y has shape {res.y.shape}, the model needs ({2 * n}, {t.size})")
    x = res.y.T.reshape(t.size, n, 2)
    a = axes(ax, 1)
    _draw_region(a, model)
    cs = colours(n)
    for i in range(n):
        a.plot(x[:, i, 0], x[:, i, 1], color=cs[i], lw=1.1, zorder=2, label=names[i] if n <= 10 else None)
    a.scatter(x[0, :, 0], x[0, :, 1], s=28, facecolors="none", edgecolors=cs, zorder=3, lw=1.2)
    a.scatter(x[-1, :, 0], x[-1, :, 1], s=28, c=cs, marker="s", zorder=4)
    a.scatter([], [], s=28, facecolors="none", edgecolors="k", label="start")
    a.scatter([], [], s=28, c="k", marker="s", label=f"end (t = {t[-1]:.3g})")
    if prediction is not None and prediction.decision_values is not None and prediction.consensus:
        c = prediction.decision_values
        a.scatter([c[0]], [c[1]], s=140, marker="*", c="crimson", zorder=5,
                  label="predicted consensus (per component)")
    mean = _satcons._decision_values(model, np.ascontiguousarray(res.x_final, dtype=np.float64))
    if mean is not None and (prediction is None or prediction.decision_values is None):
        a.scatter([mean[0]], [mean[1]], s=90, marker="+", c="crimson", zorder=5, label="mean (conserved)")
    a.set_xlabel("component 0")
    a.set_ylabel("component 1")
    a.set_aspect("equal", adjustable="datalim")
    a.grid(True, alpha=0.3, lw=0.5)
    a.legend(loc="best", fontsize=7, framealpha=0.85)
    if title:
        a.set_title(title, fontsize=10)
    return a


def domain_plane(result: Any, ax: Any, title: Optional[str]) -> Any:
    """:func:`satcons.plot.domain_of_attraction` for agents in ``R^2``: each
    run's conserved mean ``mean x0`` in the plane, coloured by its verdict,
    with the region where the theory predicts consensus (componentwise:
    the box of levels) or the saturation disk (radial: no theorem, drawn
    for reference)."""
    plt = __import__("matplotlib.pyplot", fromlist=["pyplot"])
    _plane_model(result.model)
    ran = ~np.isin(result.sweep.status.astype(str), ["interrupted", "cancelled"])
    if not ran.any():
        raise _satcons.SatconsError(f"no run of the {len(result.sweep)} in the sweep finished "
                                    "(all were interrupted or cancelled): nothing to plot")
    c = np.asarray(result.decision_value)[ran]
    verdict = result.sweep.verdict[ran].astype(str)
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 5.2), constrained_layout=True)
    _draw_region(ax, result.model)
    radial = isinstance(result.model.saturation, _satcons.RadialSaturation)
    lo, hi = result.bounds
    if not radial and np.isfinite(lo) and np.isfinite(hi):
        ax.add_patch(plt.Rectangle((lo, lo), hi - lo, hi - lo, fill=False, ec="k", ls="--", lw=1,
                                   label="theorem: consensus iff mean inside"))
    for v, colour, marker in (("consensus", "tab:blue", "o"), ("no consensus", "tab:orange", "o"),
                              ("undecided", "0.55", "x")):
        sel = verdict == v
        if sel.any():
            ax.scatter(c[sel, 0], c[sel, 1], s=10, c=colour, marker=marker, alpha=0.7, label=v)
    ax.set_xlabel(f"{result.decision_name}, component 0")
    ax.set_ylabel(f"{result.decision_name}, component 1")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    left_out = int((~ran).sum())
    if left_out:
        title = (title + "; " if title else "") + f"{left_out} runs that did not finish left out"
    if title:
        ax.set_title(title, fontsize=10)
    return ax
