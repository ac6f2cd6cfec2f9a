"""The figures of a convergence study (:func:`satcons.convergence_study`):
time to consensus against lambda_2 and against the mean, T_lin against the
initial spread. Each draws into ``ax`` (a new figure when ``None``) and
returns it; :func:`rates_figures` writes all three with their CSV files.
The points are measurements, one per run; nothing here is fitted."""

from __future__ import annotations

from pathlib import Path
from typing import Any, List

import numpy as np

from .plot import _axes, _plt


def _series(ax: Any, x: np.ndarray, y: np.ndarray, label: str, marker: str, colour: Any, **kw: Any) -> None:
    keep = np.isfinite(x) & np.isfinite(y) & (y > 0)
    if not keep.any():
        return
    order = np.argsort(x[keep], kind="stable")
    ax.plot(x[keep][order], y[keep][order], marker=marker, ms=5, lw=1.0, color=colour, label=label, **kw)


def _log_ticks(ax: Any) -> None:
    """Labels on the log axes of ``ax`` that cannot overlap: at 1, 2 and 5
    times each power of ten across less than two decades, at the powers of
    ten beyond, and never at the minor ticks (matplotlib labels those on
    short spans, where they collide)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        if axis.get_scale() != "log" or not (lo > 0 and hi > 0):
            continue
        decades = abs(np.log10(hi / lo))
        subs = (1.0, 2.0, 5.0) if decades < 2 else (1.0,)
        axis.set_major_locator(LogLocator(base=10, subs=subs, numticks=30))
        axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())


def _widest(c: dict) -> Any:
    """The rows of the widest initial draw (the most saturated start)."""
    return c["width"] == c["width"].max()


def _colours(k: int) -> List[Any]:
    cmap = _plt().get_cmap("viridis")
    return [cmap(0.85 * i / max(k - 1, 1)) for i in range(k)]


def time_vs_lambda2(study: Any, ax: Any = None) -> Any:
    """Time to consensus against ``lambda_2`` (log-log), one line per mean,
    with the linear theory's ``ln(spread0 / eps) / lambda_2`` dashed, for
    the widest initial draw of the study.

    Parameters
    ----------
    study : StudyResult
        What :func:`satcons.convergence_study` returned.
    ax : matplotlib Axes, optional
        Where to draw (default: a new figure).
    """
    ax = _axes(ax, figsize=(6.4, 4.6))
    c = study.columns
    wide = _widest(c)
    means = sorted(set(c["mean"].tolist()))
    for m, colour in zip(means, _colours(len(means))):
        rows = wide & (c["mean"] == m)
        _series(ax, c["lambda_2"][rows], c["t_consensus"][rows], f"mean x0 / s = {m:g}", "o", colour)
    rows = wide & (c["mean"] == means[0])
    _series(ax, c["lambda_2"][rows], c["estimate"][rows], "ln(spread0 / eps) / lambda_2", "", "0.4", ls="--")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("lambda_2 of the graph")
    ax.set_ylabel(f"time to spread <= {study.eps:g}")
    ax.set_title(f"{study.family}: time to consensus against lambda_2\n"
                 f"(measured; initial half-width {c['width'].max():g} x the level)",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    _log_ticks(ax)
    return ax


def time_vs_mean(study: Any, ax: Any = None) -> Any:
    """Time to consensus (solid) and ``T_lin`` (dotted) against
    ``|mean x0| / s``, one colour per graph size, for the widest initial
    draw: the slowing-down as the mean nears the saturation level.

    Parameters
    ----------
    study : StudyResult
        What :func:`satcons.convergence_study` returned.
    ax : matplotlib Axes, optional
        Where to draw (default: a new figure).
    """
    ax = _axes(ax, figsize=(6.4, 4.6))
    c = study.columns
    ns = sorted(set(c["n"].tolist()))
    x = np.abs(c["mean"])
    wide = _widest(c)
    for n, colour in zip(ns, _colours(len(ns))):
        rows = wide & (c["n"] == n)
        _series(ax, x[rows], c["t_consensus"][rows], f"n = {n}: time to {study.eps:g}", "o", colour)
        _series(ax, x[rows], c["t_lin"][rows], f"n = {n}: T_lin", "s", colour, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("|mean x0| / s")
    ax.set_ylabel("time")
    ax.set_title(f"{study.family}: slowing down as the mean nears the level\n"
                 f"(measured; initial half-width {c['width'].max():g} x the level)",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    _log_ticks(ax)
    return ax


def tlin_vs_spread(study: Any, ax: Any = None) -> Any:
    """``T_lin`` (the time after which every agent stays linear) against
    the initial spread ``max x0 - min x0``, one colour per mean and one
    marker per graph size.

    Parameters
    ----------
    study : StudyResult
        What :func:`satcons.convergence_study` returned.
    ax : matplotlib Axes, optional
        Where to draw (default: a new figure).
    """
    ax = _axes(ax, figsize=(6.4, 4.6))
    c = study.columns
    means = sorted(set(c["mean"].tolist()))
    ns = sorted(set(c["n"].tolist()))
    markers = "os^vD<>ph*"
    colours = _colours(len(means))
    for m, colour in zip(means, colours):
        for j, n in enumerate(ns):
            rows = (c["mean"] == m) & (c["n"] == n)
            _series(ax, c["initial_spread"][rows], c["t_lin"][rows], "_", markers[j % len(markers)], colour)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=col, lw=2, label=f"mean {m:g}") for m, col in zip(means, colours)]
    handles += [Line2D([], [], color="0.3", ls="", marker=markers[j % len(markers)], label=f"n = {n}")
                for j, n in enumerate(ns)]
    ax.legend(handles=handles, fontsize=7, ncol=2)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("initial spread max x0 - min x0")
    ax.set_ylabel("T_lin")
    ax.set_title(f"{study.family}: end of the saturated phase (measured)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    _log_ticks(ax)
    return ax


#: Each figure, the columns its CSV holds.
FIGURES = {
    "time_vs_lambda2": (time_vs_lambda2, ["n", "lambda_2", "mean", "width", "seed", "initial_spread",
                                          "t_consensus", "resolution", "estimate"]),
    "time_vs_mean": (time_vs_mean, ["n", "lambda_2", "mean", "width", "seed", "t_consensus", "t_lin",
                                    "linear_from", "resolution"]),
    "tlin_vs_spread": (tlin_vs_spread, ["n", "mean", "width", "seed", "initial_spread", "t_lin",
                                        "linear_from", "resolution"]),
}


def rates_figures(study: Any, out: Any, stem: str = "rates", dpi: int = 110) -> List[Path]:
    """Draws the three figures of ``study`` into ``out`` as
    ``{stem}_{figure}.png``, each with ``{stem}_{figure}.csv`` of the
    numbers it shows, and returns the paths written.

    Parameters
    ----------
    study : StudyResult
        What :func:`satcons.convergence_study` returned.
    out : str or os.PathLike
        The folder (it must exist).
    stem : str
        The files' common prefix.
    dpi : int
        Resolution of the PNGs.
    """
    from ._io import _save_png

    plt = _plt()
    paths = []
    for name, (draw, cols) in FIGURES.items():
        ax = draw(study)
        png = Path(out) / f"{stem}_{name}.png"
        _save_png(ax.figure, str(png), dpi=dpi)
        plt.close(ax.figure)
        csv = png.with_suffix(".csv")
        study.to_csv(csv, cols)
        paths += [png, csv]
    return paths
