"""Reproduction of the paper's Section 6: the twelve simulations, their
figures (the paper's were lost), and a table setting each theorem's
prediction against what the simulation does."""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Callable, List, Optional

import numpy as np

from . import _satcons
from ._api import Prediction, SimulationResult, predict
from ._io import _check_output, _open_output, _save_png
from ._scenario import Scenario, load_scenario

#: The twelve runs: (scenario file, section, panel).
CASES = [
    ("fig2a", "6.1", "Fig. 2(a)"), ("fig2b", "6.1", "Fig. 2(b)"),
    ("fig3a", "6.1", "Fig. 3(a)"), ("fig3b", "6.1", "Fig. 3(b)"),
    ("fig5a", "6.2", "Fig. 5(a)"), ("fig5b", "6.2", "Fig. 5(b)"),
    ("fig6a", "6.2", "Fig. 6(a)"), ("fig6b", "6.2", "Fig. 6(b)"),
    ("fig7", "6.3", "Fig. 7"), ("fig8", "6.3", "Fig. 8"),
    ("fig10a", "6.4", "Fig. 10(a)"), ("fig10b", "6.4", "Fig. 10(b)"),
]

#: Spread below which agents count as agreeing at the final time.
CONSENSUS_TOL = 1e-3
#: How close agents with a closed-form limit must end to it.
LIMIT_TOL = 1e-3


def scenario_dir() -> Path:
    """Where the paper's scenario files are installed."""
    return Path(str(resources.files("satcons") / "scenarios"))


@dataclass
class CaseResult:
    key: str
    section: str
    panel: str
    scenario: Scenario
    result: SimulationResult
    prediction: Prediction
    observed_consensus: bool
    observed_value: Optional[float]
    limit_error: Optional[float]
    agrees: bool
    wall: float


def _fmt(v: Optional[float], digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{digits}f}"


def _limits_text(limit: Optional[np.ndarray]) -> str:
    if limit is None:
        return "-"
    known = np.unique(np.round(limit[np.isfinite(limit)], 4))
    open_count = int((~np.isfinite(limit)).sum())
    parts = [f"{v:g}" for v in known]
    return "{" + ", ".join(parts) + "}" + (f" + {open_count} open" if open_count else "")


def observe(sc: Scenario, res: SimulationResult, pred: Prediction) -> tuple:
    """What the run ``res`` of scenario ``sc`` shows, set against the
    prediction ``pred``: (observed consensus, observed value, limit error, agrees)."""
    observed = res.success and res.spread() <= CONSENSUS_TOL
    value = res.decision_value()
    limit_err = None
    if not res.success or pred.consensus is None:
        return observed, value, limit_err, False
    if pred.consensus:
        ok = observed and abs(value - pred.decision_value) <= CONSENSUS_TOL
        return observed, value, limit_err, ok
    ok = not observed
    if pred.limit is not None:
        x = res.x_final[: sc.model.n]
        known = np.isfinite(pred.limit)
        if known.any():
            limit_err = float(np.max(np.abs(x[known] - pred.limit[known])))
            ok = ok and limit_err <= LIMIT_TOL
        # Homogeneous: the open agents end between s and the largest x0.
        if (~known).any() and sc.model.saturation.is_homogeneous:
            s = pred.limit[known][0] if known.any() else None
            if s is not None:
                x0 = sc.x0[: sc.model.n]
                lo, hi = (s, x0.max()) if s > 0 else (x0.min(), s)
                ok = ok and bool(np.all((x[~known] >= lo - LIMIT_TOL) & (x[~known] <= hi + LIMIT_TOL)))
    return observed, value, limit_err, ok


def run_case(key: str, section: str, panel: str, directory: Path) -> CaseResult:
    """Runs the scenario ``key`` (from ``directory``) of the paper's
    ``section`` and figure ``panel``, and predicts its outcome."""
    sc = load_scenario(directory / f"{key}.toml")
    t = time.perf_counter()
    res = sc.simulate()
    wall = time.perf_counter() - t
    pred = predict(sc.model, sc.x0)
    observed, value, limit_err, ok = observe(sc, res, pred)
    return CaseResult(key, section, panel, sc, res, pred, observed, value, limit_err, ok, wall)


def _labels(n: int) -> List[str]:
    return [str(i + 1) for i in range(n)]


def draw_figures(cases: List[CaseResult], out: Path) -> List[Path]:
    """One PNG per trajectory panel of ``cases``, plus the graph drawings of
    Figs. 4 and 9, written into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import plot

    written = []
    for c in cases:
        ax = plot.trajectories(c.result, c.scenario.model, prediction=c.prediction,
                               title=c.scenario.output["title"] or f"{c.panel}: {c.scenario.name}")
        fig = (ax[0] if isinstance(ax, list) else ax).figure
        path = out / f"{c.key}.png"
        _save_png(fig, str(path), dpi=120)
        plt.close(fig)
        written.append(path)
    # Fig. 4: the three graphs of the switching sequence.
    sched = next(c for c in cases if c.key == "fig5a").scenario.model.topology
    fig, axs = plt.subplots(1, 3, figsize=(10, 3.4), constrained_layout=True)
    pos = {0: (0, 1), 1: (0, 0), 2: (1, 0), 3: (1, 1)}     # the paper's square layout
    laws = [r"3 + \sin t", r"2 - \cos t", r"1.5 - \sin t"]
    spans = ["[t_k, t_k + 3)", "[t_k + 3, t_k + 6)", "[t_k + 6, t_k + 10)"]
    for k, seg in enumerate(sched.segments):
        (i, j, _), = seg.edges
        g = _satcons.Graph.from_edges(4, [(i, j)])
        plot.graph(g, ax=axs[k], pos=pos, labels=_labels(4),
                   title=f"({'abc'[k]}) $t \\in {spans[k]}$:  $a_{{{i + 1}{j + 1}}} = {laws[k]}$")
    fig.suptitle("Fig. 4: the switching graphs of Section 6.2 (paper's agent numbers)", fontsize=11)
    path = out / "fig4_graphs.png"
    _save_png(fig, str(path), dpi=120)
    plt.close(fig)
    written.append(path)
    ax = plot.schedule(sched, (0, 20), labels=_labels(4),
                       title="Fig. 4 as a timeline: which edge is active when (two periods)")
    path = out / "fig4_schedule.png"
    _save_png(ax.figure, str(path), dpi=120)
    plt.close(ax.figure)
    written.append(path)
    # Fig. 9: the directed graph, with its Laplacian.
    g = next(c for c in cases if c.key == "fig10a").scenario.model.topology
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.5, 4.2), constrained_layout=True,
                               gridspec_kw={"width_ratios": [1.1, 1]})
    hexagon = {0: (-0.5, 0.87), 1: (0.5, 0.87), 2: (1, 0), 3: (0.5, -0.87), 4: (-0.5, -0.87), 5: (-1, 0)}
    plot.graph(g, ax=a, pos=hexagon, labels=_labels(6), edge_labels=True,
               title="(a) topology: an arrow i -> j is the edge (i, j): agent i listens to j")
    lap = g.laplacian()
    b.axis("off")
    rows = "\n".join("  ".join(f"{v:4g}" for v in row) for row in lap)
    p = g.left_null_vector()
    b.text(0.0, 0.95, "(b) Laplacian L = D - A\n\n" + rows, family="monospace", va="top", fontsize=10)
    b.text(0.0, 0.25, "left null vector p (p^T L = 0, sum p = 1):\n" + np.array2string(p, precision=4),
           family="monospace", va="top", fontsize=9)
    fig.suptitle("Fig. 9: the directed graph of Section 6.4 (the paper's agent numbers 1..6: "
                 "node k is satcons's agent k - 1)", fontsize=11)
    path = out / "fig9_graph.png"
    _save_png(fig, str(path), dpi=120)
    plt.close(fig)
    written.append(path)
    return written


HEADER = ["case", "panel", "theorem", "predicted", "observed", "predicted value / limits",
          "observed value", "limit error", "invariant drift", "storage rise", "nfev", "wall ms", "agrees"]


def rows(cases: List[CaseResult]) -> List[List[str]]:
    """The summary table's rows, one per case of ``cases``."""
    out = []
    for c in cases:
        p = c.prediction
        drift = max((v for k, v in c.result.invariants.items() if k not in ("storage increase", "order bounds")),
                    default=0.0)
        out.append([
            c.scenario.name, c.panel, p.theorem or "none",
            {True: "consensus", False: "no consensus", None: "no prediction"}[p.consensus],
            "consensus" if c.observed_consensus else "no consensus",
            (_fmt(p.decision_value) if p.consensus else _limits_text(p.limit)),
            _fmt(c.observed_value),
            f"{c.limit_error:.1e}" if c.limit_error is not None else "-",
            f"{drift:.1e}", f"{c.result.invariants.get('storage increase', 0.0):.1e}",
            str(c.result.nfev), f"{1e3 * c.wall:.1f}", "yes" if c.agrees else "NO",
        ])
    return out


#: The columns that come out the same on every run and machine: what is
#: predicted and observed, to the four digits shown (the README's table).
STABLE = ["case", "panel", "theorem", "predicted", "observed", "predicted value / limits", "observed value",
          "agrees"]


def markdown_table(cases: List[CaseResult], columns: Optional[List[str]] = None) -> str:
    """The summary table of ``cases`` in Markdown, with every column of
    :data:`HEADER` or only ``columns`` (for instance :data:`STABLE`)."""
    cols = list(HEADER) if columns is None else list(columns)
    pick = [HEADER.index(c) for c in cols]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(r[k] for k in pick) + " |" for r in rows(cases)]
    return "\n".join(lines)


#: The figures :func:`draw_figures` writes besides one per case.
GRAPH_FIGURES = ["fig4_graphs.png", "fig4_schedule.png", "fig9_graph.png"]


def outputs(figures: bool = True) -> List[str]:
    """The names of the files :func:`run` writes into its folder: the
    summaries, and with ``figures`` the PNGs."""
    pngs = [f"{key}.png" for key, _, _ in CASES] + GRAPH_FIGURES if figures else []
    return pngs + ["summary.md", "summary.csv"]


def run(out: Path, progress: Callable[[str], None] = print, figures: bool = True) -> List[CaseResult]:
    """Runs all twelve cases, writes the summaries (and with ``figures`` the
    figures) into ``out``, and reports each case through ``progress``.
    Every file is written as a regular file through the checked opener of
    :mod:`satcons._io`; a symlink, FIFO, folder or device where one of
    :func:`outputs` goes is refused before the runs."""
    out.mkdir(parents=True, exist_ok=True)
    for name in outputs(figures):  # refused before the runs, not after them
        _check_output(str(out / name))
    directory = scenario_dir()
    g61 = load_scenario(directory / "fig2a.toml").model.topology
    l2, lmax = g61.algebraic_connectivity(), g61.lambda_max()
    progress(f"Section 6.1 graph: lambda_2 = {l2:.4f}, lambda_50 = {lmax:.4f} (paper: 0.5327, 12.3631)")
    cases = []
    for k, (key, section, panel) in enumerate(CASES, 1):
        c = run_case(key, section, panel, directory)
        cases.append(c)
        progress(f"[{k:2d}/{len(CASES)}] {panel:<11} theorem {c.prediction.theorem or '-':<4} "
                 f"{'agrees' if c.agrees else 'DISAGREES'} ({c.result.nfev} evaluations, {1e3 * c.wall:.1f} ms)")
    if figures:
        progress("drawing figures ...")
        for p in draw_figures(cases, out):
            progress(f"  wrote {p}")
    notes = [
        "# satcons paper: Section 6 reproduced",
        "",
        f"- Section 6.1 graph: G(50, 0.08) with seed 1135, lambda_2 = {l2:.4f} and lambda_50 = {lmax:.4f} "
        "(the paper's: 0.5327 and 12.3631).",
        "- Section 6.4 uses s = 1 for every agent, as the text says (the caption of Fig. 10 says heterogeneous).",
        f"- Observed consensus: final spread max - min <= {CONSENSUS_TOL:g}; agents with a closed-form limit "
        f"(Section 4.3) must end within {LIMIT_TOL:g} of it; 'open' agents are those the theory leaves free.",
        "- Invariant drift: largest drift of the linear invariant (sum x, p . x, sum v, sum x - t sum v), relative"
        " to the largest sum |w_i x_i| seen during the run;"
        " storage rise: largest increase of the storage function W (never rises in exact arithmetic).",
        "",
        markdown_table(cases),
        "",
    ]
    with _open_output(str(out / "summary.md"), text=True) as f:
        f.write("\n".join(notes))
    with _open_output(str(out / "summary.csv"), text=True) as f:
        w = csv.writer(f)
        w.writerow(HEADER)
        w.writerows(rows(cases))
    return cases
