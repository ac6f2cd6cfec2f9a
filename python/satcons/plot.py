"""Plots with matplotlib (the ``satcons[plot]`` extra), imported lazily.

Every function draws into ``ax`` (a new figure when ``None``) and returns the
axes, so figures compose; where there are several (a double integrator's
positions and velocities) they come as an :class:`AxesList`, which has a
``.figure`` too, so ``.figure.savefig`` works for every model. Agents are
named by the model's labels (``model.labels``) where it has them. Example::

    >>> import satcons as sc, satcons.plot as sp
    >>> m = sc.SingleIntegrator(sc.Graph.ring(8), sc.Saturation(1.0))
    >>> res = sc.simulate(m, [4, -3, 2, 0, 1, -1, 3, 2], (0, 30), t_eval=[0.1 * k for k in range(301)])
    >>> ax = sp.trajectories(res)
    >>> ax.figure.savefig("ring.png")     # doctest: +SKIP
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _satcons
from ._api import Prediction, SimulationResult, predict

if TYPE_CHECKING:
    from matplotlib.axes import Axes as _MplAxes
    from matplotlib.figure import Figure

    class Axes(_MplAxes):
        """matplotlib's ``Axes``, as the plots here return it (at run time
        it is exactly ``matplotlib.axes.Axes``; this name exists for type
        checkers only). matplotlib types ``Axes.figure`` as ``Figure |
        SubFigure``, and a ``SubFigure`` has no ``savefig``; the axes these
        functions make are in a ``Figure`` of their own, so ``figure`` is
        typed as that ``Figure`` and ``plot(...).figure.savefig(...)``
        checks. Axes passed in as ``ax`` come back as they were."""

        @property
        def figure(self) -> Figure: ...  # type: ignore[override]


class AxesList(List["Axes"]):
    """The axes of a figure with several panels, in order; ``.figure`` is
    the figure that holds them (so that ``trajectories(res).figure.savefig(...)``
    works whatever the model)."""

    @property
    def figure(self) -> Figure:
        """The ``Figure`` that holds the axes: the whole figure, also where
        they were drawn into a subfigure (which has no ``savefig``)."""
        fig = self[0].figure
        return getattr(fig, "figure", fig)  # a SubFigure's .figure is the Figure that holds it


def _names(model: Any, n: int) -> list:
    """The agents' names for legends: their labels, or ``agent i``."""
    labels = getattr(model, "labels", None)
    return [f"agent {i}" for i in range(n)] if labels is None else [str(v) for v in labels]


def _plt():
    try:
        import matplotlib.pyplot as plt
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("satcons.plot needs matplotlib: pip install 'satcons[plot]'") from None
    return plt


def _axes(ax, nrows: int = 1, figsize=(8.0, 4.5)):
    if ax is not None:
        if nrows == 1:
            return ax
        axs = np.atleast_1d(np.asarray(ax, dtype=object)).ravel()
        if len(axs) != nrows:
            raise _satcons.SatconsError(
                f"ax must be {nrows} Axes for this plot (a double integrator's positions and velocities are "
                f"drawn in two panels: ax=[ax_x, ax_v]), got {len(axs)}; or leave ax=None")
        return AxesList(axs)
    plt = _plt()
    fig, axs = plt.subplots(nrows, 1, figsize=(figsize[0], figsize[1] * (1 if nrows == 1 else 0.75 * nrows)),
                            sharex=True, constrained_layout=True)
    return axs if nrows == 1 else AxesList(axs)


def _agent_colours(n: int):
    plt = _plt()
    cmap = plt.get_cmap("viridis" if n > 10 else "tab10")
    return [cmap(i / max(n - 1, 1)) if n > 10 else cmap(i % 10) for i in range(n)]


def _level_bands(ax, sat: Any, n: int) -> None:
    """Shade where every agent is linear (``[max lo_i, min hi_i]``); draw each
    distinct level as a dotted line when there are only a few."""
    los = sorted({sat.bounds(i)[0] for i in range(n)})
    his = sorted({sat.bounds(i)[1] for i in range(n)})
    if not np.isfinite(los[0]):
        return
    lo, hi = los[-1], his[0]
    same = len(los) == 1 and len(his) == 1
    ax.axhspan(lo, hi, color="0.9", zorder=0,
               label=f"linear region [{lo:g}, {hi:g}]" if same else f"all agents linear [{lo:g}, {hi:g}]")
    levels = sorted(set(los) | set(his))
    if len(levels) <= 8:
        for k, v in enumerate(levels):
            ax.axhline(v, color="0.55", lw=0.8, ls=":", zorder=1,
                       label=None if same or k else "saturation levels")


def _mark_prediction(ax, pred: Prediction, t_end: float, positions: bool = True) -> None:
    if pred.consensus and pred.decision_value is not None:
        ax.axhline(pred.decision_value, color="crimson", lw=1.4, ls="--", zorder=3,
                   label=f"predicted decision value {pred.decision_value:.4g}")
    if positions and pred.consensus is False and pred.limit is not None:
        known = np.unique(pred.limit[np.isfinite(pred.limit)])
        for k, v in enumerate(known):
            ax.axhline(v, color="crimson", lw=1.2, ls="-.", zorder=3,
                       label="predicted limits (Sec. 4.3)" if k == 0 else None)
            ax.plot([t_end], [v], marker="<", color="crimson", ms=7, zorder=4, clip_on=False)


def trajectories(
    res: SimulationResult,
    model: Any = None,
    ax: Any = None,
    prediction: Optional[Prediction] = None,
    title: Optional[str] = None,
) -> Union[Axes, AxesList]:
    """Each agent over time, the saturation levels as bands, and the theory's
    decision value (dashed) or Section 4.3 limits (dash-dot).

    Parameters
    ----------
    res : SimulationResult
        The run to draw (its output times; use ``t_eval`` for a smooth line).
    model : SingleIntegrator or DoubleIntegrator, optional
        The model whose levels are drawn (default: ``res.model``).
    ax : matplotlib Axes, optional
        Where to draw (two axes for double integrators); a new figure if ``None``.
    prediction : Prediction, optional
        The theory's prediction to mark (default: computed from ``res.x0``).
    title : str, optional
        The title.

    Returns
    -------
    Axes, or for double integrators an :class:`AxesList` of two (positions,
    velocities); either has ``.figure``.

    Agents in the plane (``dim=2``) are drawn as paths in the plane instead,
    start (hollow circle) and end (square) marked, with the saturation box
    (componentwise) or disk (radial) and the predicted consensus point.
    """
    model = model if model is not None else res.model
    if not isinstance(model, (_satcons.SingleIntegrator, _satcons.DoubleIntegrator)):
        raise _satcons.SatconsError(f"model must be a sc.SingleIntegrator or sc.DoubleIntegrator, "
                                    f"got {type(model).__name__}")
    if model.agent_dim > 1:
        from ._plot_plane import trajectories_plane

        if prediction is None and res.x0 is not None:
            prediction = predict(model, res.x0)
        return trajectories_plane(res, model, ax, prediction, title, _axes, _agent_colours,
                                  _names(model, model.n))
    t, y = np.asarray(res.t, dtype=float), np.asarray(res.y, dtype=float)
    if t.size == 0:
        raise _satcons.SatconsError("res has no output times to plot (it was run with t_eval=[]); "
                                    "pass t_eval with the times to draw, or leave it None")
    if y.shape != (model.dim, t.size):
        raise _satcons.SatconsError(f"res.y has shape {y.shape}, the model needs ({model.dim}, {t.size})")
    n = model.n
    double = isinstance(model, _satcons.DoubleIntegrator)
    if prediction is None and res.x0 is not None:
        prediction = predict(model, res.x0)
    axs = _axes(ax, 2 if double else 1)
    panels = [(axs[0], y[:n], "position $x_i$"), (axs[1], y[n:], "velocity $v_i$")] if double \
        else [(axs, y, "state $x_i$")]
    # One output time draws as dots; a span of zero width gets a margin so
    # that matplotlib has an interval to show.
    marker = "o" if t.size == 1 else None
    pad = 0.5 * max(abs(t[0]), 1.0) if t[0] == t[-1] else 0.0
    colours = _agent_colours(n)
    names = _names(model, n)
    sat = model.saturation
    for k, (a, ys, label) in enumerate(panels):
        finite = np.abs(ys[np.isfinite(ys)])
        # States near the float range (a run that blew up) overflow
        # matplotlib's limits and ticks: draw them in units of a power of ten
        # (the saturation levels and predictions vanish at that scale).
        scale = 10.0 ** np.floor(np.log10(finite.max())) if finite.size and finite.max() > _HUGE else 1.0
        if scale != 1.0:
            ys = ys / scale
            label = f"{label} / {scale:.0e}"
        for i in range(n):
            a.plot(t, ys[i], color=colours[i], lw=1.1, marker=marker, zorder=2,
                   label=names[i] if n <= 10 else None)
        if (not double or k == 1) and scale == 1.0:
            _level_bands(a, sat, n)
        # Double integrators: the decision value is the velocities' common limit.
        if prediction is not None and (not double or k == 1) and scale == 1.0:
            _mark_prediction(a, prediction, t[-1], positions=not double)
        a.set_ylabel(label)
        a.grid(True, alpha=0.3, lw=0.5)
        a.set_xlim(t[0] - pad, t[-1] + pad)
        if not np.isfinite(ys).all():
            # A run that failed (non_finite): the finite part is drawn; say
            # where the rest went.
            a.text(0.01, 0.02, f"non-finite values from t = {_first_bad_time(t, ys):.4g} not drawn",
                   transform=a.transAxes, fontsize=7, color="crimson", va="bottom")
    last = panels[-1][0]
    last.set_xlabel("time $t$")
    first = panels[0][0]
    if n <= 10:
        first.legend(loc="upper right", fontsize=7, ncol=2 if n > 5 else 1, framealpha=0.85)
        if last is not first:  # double integrators: the velocity panel's bands and prediction
            extra = [(h, l) for h, l in zip(*last.get_legend_handles_labels()) if l not in names]
            if extra:
                last.legend(*zip(*extra), loc="upper right", fontsize=7, framealpha=0.85)
    else:
        plt = _plt()
        sm = plt.cm.ScalarMappable(cmap="viridis", norm=plt.Normalize(0, n - 1))
        first.figure.colorbar(sm, ax=[p[0] for p in panels], pad=0.01, aspect=30).set_label("agent index")
        if last.get_legend_handles_labels()[0]:
            last.legend(loc="upper right", fontsize=7, framealpha=0.85)
    if title:
        first.set_title(title, fontsize=10)
    return axs


#: Above this magnitude states are drawn on a symmetric log axis.
_HUGE = 1e100


def _first_bad_time(t: np.ndarray, ys: np.ndarray) -> float:
    bad = ~np.isfinite(ys).all(axis=0)
    return float(t[np.argmax(bad)])


def _layout(n: int, pos: Any, labels: Optional[Sequence[Any]] = None) -> np.ndarray:
    if pos is not None:
        # A networkx layout of a labelled graph is keyed by the labels.
        keys = labels if labels is not None and hasattr(pos, "keys") and all(k in pos for k in labels) \
            else range(n)
        try:
            xy = np.asarray([pos[k] for k in keys], dtype=float)
        except (KeyError, IndexError, TypeError, ValueError) as e:
            raise _satcons.SatconsError(f"pos must give an (x, y) for every agent: {e!r}") from None
        if xy.shape != (n, 2):
            raise _satcons.SatconsError(f"pos must give an (x, y) for each of the {n} agents, got shape {xy.shape}")
        return xy
    ang = np.pi / 2 - 2 * np.pi * np.arange(n) / n
    return np.c_[np.cos(ang), np.sin(ang)]


#: Up to this many agents, names are written inside the nodes.
_INSIDE = 12
#: Up to this many agents on the default circle, names are written outside
#: it along the radius (each takes one line height of the circumference).
_RADIAL = 80


#: Up to this many edges, each is drawn as its own (curved, shrunk) arrow;
#: beyond, all of them as one line collection and one of arrowheads, which
#: matplotlib draws in one pass (thousands of edges in a fraction of a second).
_ANNOTATED = 200


def _edge_collections(ax: Any, xy: np.ndarray, edges: list, directed: bool, weights: np.ndarray,
                      span: Optional[Tuple[float, float]], thin: float, alpha: float) -> None:
    """Every edge as a segment of one ``LineCollection``; directed edges
    offset to their right (so that ``i -> j`` and ``j -> i`` stay apart),
    stopped short of the node and capped by a triangle, all the triangles
    one ``PolyCollection``."""
    from matplotlib.collections import LineCollection, PolyCollection

    ij = np.array([(i, j) for i, j, _ in edges], dtype=np.intp)
    src, dst = xy[ij[:, 0]], xy[ij[:, 1]]
    lw = thin * (0.6 + 2.4 * (weights - span[0]) / (span[1] - span[0]) if span else np.ones(len(edges)))
    if directed:
        extent = float(np.ptp(xy, axis=0).max()) or 1.0
        d = dst - src
        length = np.hypot(d[:, 0], d[:, 1])
        u = d / np.where(length > 0, length, 1.0)[:, None]
        perp = np.c_[u[:, 1], -u[:, 0]]
        gap, head = 0.012 * extent, np.minimum(0.02 * extent, 0.3 * length)
        src = src + perp * gap * 0.5 + u * gap
        tip = dst + perp * gap * 0.5 - u * gap
        base = tip - u * head[:, None]
        half = 0.45 * head[:, None] * perp
        ax.add_collection(PolyCollection(np.stack([tip, base + half, base - half], axis=1), facecolors="0.35",
                                         edgecolors="none", alpha=alpha, zorder=1))
        dst = base
    ax.add_collection(LineCollection(np.stack([src, dst], axis=1), colors="0.35", linewidths=lw, alpha=alpha,
                                     zorder=1))
    ax.autoscale_view()


def graph(g: Any, ax: Any = None, pos: Any = None, labels: Optional[Sequence[Any]] = None,
          edge_labels: Optional[bool] = None, title: Optional[str] = None,
          show_labels: Optional[bool] = None) -> Axes:
    """Draws a graph. A directed edge ``(i, j)`` (agent ``i`` listens to
    ``j``) is an arrow from ``i`` to ``j``, as in the paper's Fig. 9.

    Names never overlap: up to 12 agents they are written inside the nodes;
    on the default circle, up to 80 are written outside it along the radius;
    beyond that (or with ``pos`` and more than 12 agents) none are written
    unless ``show_labels=True``. Where weights differ, line widths follow
    them (the legend gives the range) and, with few edges, each is written.

    Parameters
    ----------
    g : Graph
        The graph.
    ax : matplotlib Axes, optional
        Where to draw; a new figure if ``None``.
    pos : mapping or array, optional
        Agent positions ``(x, y)``, by index or, for a labelled graph, by
        label (as ``nx.spring_layout(G)`` gives them); default: a circle.
    labels : sequence, optional
        One name per agent (default: ``g.labels``, else the indices).
    edge_labels : bool, optional
        Write the weights on the edges (default: when they differ and there
        are at most 16 edges).
    title : str, optional
        The title.
    show_labels : bool, optional
        Write the agents' names (default: when they fit, as above).

    Returns
    -------
    Axes
    """
    n = g.n
    if labels is None:
        labels = g.labels
    if labels is not None and len(labels) != n:
        raise _satcons.SatconsError(f"labels has {len(labels)} entries, the graph has {n} agents")
    ax = _axes(ax, figsize=(5.0, 5.0))
    xy = _layout(n, pos, labels)
    edges = g.edges()
    weights = np.array([w for _, _, w in edges]) if edges else np.ones(0)
    varies = weights.size > 0 and weights.min() != weights.max()
    if edge_labels is None:
        edge_labels = len(edges) <= 16 and varies
    small = n <= _INSIDE
    r = 0.09 if small else 0.04
    wlo, whi = (weights.min(), weights.max()) if varies else (1.0, 1.0)
    # Many edges: thinner and lighter, so that the drawing stays readable.
    thin = 1.0 if len(edges) <= 200 else max(0.25, (200 / len(edges)) ** 0.5)
    alpha = 1.0 if len(edges) <= 200 else 0.5
    if len(edges) > _ANNOTATED:
        _edge_collections(ax, xy, edges, g.directed, weights, (wlo, whi) if varies else None, thin, alpha)
    for i, j, w in (edges if len(edges) <= _ANNOTATED else []):
        src, dst = xy[i], xy[j]
        lw = thin * (0.6 + 2.4 * (w - wlo) / (whi - wlo) if varies else 1.0)
        ax.annotate("", xy=dst, xytext=src, zorder=1,
                    arrowprops=dict(arrowstyle="-|>" if g.directed else "-", color="0.35", lw=lw, alpha=alpha,
                                    shrinkA=r * 150, shrinkB=r * 150,
                                    connectionstyle="arc3,rad=0.12" if g.directed else "arc3"))
        if edge_labels:
            # Midpoint of the drawn curve (matplotlib's arc3 control point is
            # mid + rad * (dy, -dx); the quadratic's midpoint is half way there).
            d = dst - src
            mid = 0.5 * (src + dst) + (0.06 * np.array([d[1], -d[0]]) if g.directed else 0.0)
            ax.text(mid[0], mid[1], f"{w:g}", fontsize=8, ha="center", va="center", zorder=3,
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.9))
    if varies and not edge_labels:
        ax.plot([], [], color="0.35", lw=0.6, label=f"weight {wlo:g}")
        ax.plot([], [], color="0.35", lw=3.0, label=f"weight {whi:g}")
        ax.legend(loc="lower right", fontsize=7, framealpha=0.85)
    ax.scatter(xy[:, 0], xy[:, 1], s=(420 if small else 60 if n <= 40 else 25 if n <= 200 else 10), c="white", edgecolors="0.1",
               zorder=2, linewidths=1.0 if n <= 200 else 0.5)
    names = [str(v) for v in labels] if labels is not None else [str(i) for i in range(n)]
    circle = pos is None
    if show_labels is None:
        show_labels = small or (circle and n <= _RADIAL)
    if show_labels and small:
        for i in range(n):
            ax.text(xy[i, 0], xy[i, 1], names[i], ha="center", va="center", fontsize=9, zorder=4)
    elif show_labels and circle:
        size = 7 if n <= 40 else 5
        for i in range(n):
            ang = np.degrees(np.arctan2(xy[i, 1], xy[i, 0]))
            left = 90 < ang % 360 < 270
            ax.text(1.08 * xy[i, 0], 1.08 * xy[i, 1], names[i], fontsize=size, zorder=4,
                    rotation=ang + 180 if left else ang, rotation_mode="anchor",
                    ha="right" if left else "left", va="center")
        ax.margins(0.35)
    elif show_labels:
        for i in range(n):
            ax.annotate(names[i], xy[i], xytext=(3, 3), textcoords="offset points", fontsize=6, zorder=4)
    ax.set_aspect("equal")
    ax.axis("off")
    if not (show_labels and circle and not small):
        ax.margins(0.12)
    if title:
        ax.set_title(title, fontsize=10)
    return ax


#: The most periods :func:`schedule` draws.
_MAX_PERIODS = 200


def _law_text(law: Any) -> str:
    """``Sine(3, 1)`` as ``3 + sin(t)``, ``Const(2)`` as ``2``."""
    if isinstance(law, _satcons.Const):
        return f"{law.a:g}"
    arg = "t" if law.omega == 1 else f"{law.omega:g}t"
    if law.phase:
        arg += f" + {law.phase:.3g}"
    sign = "+" if law.amplitude >= 0 else "-"
    amp = "" if abs(law.amplitude) == 1 else f"{abs(law.amplitude):g} "
    return f"{law.offset:g} {sign} {amp}sin({arg})"


def schedule(sched: Any, t_span: Optional[Sequence[float]] = None, ax: Any = None,
             labels: Optional[Sequence[str]] = None, title: Optional[str] = None) -> Axes:
    """Which edges are active when: one row per edge, bars over its active
    intervals, shaded by the weight, with the weight law written on it (a
    directed edge ``(i, j)``, agent ``i`` listening to ``j``, reads ``i←j``).

    Parameters
    ----------
    sched : Schedule
        The schedule.
    t_span : (float, float), optional
        The times shown (default: two passes through the segments); at most
        a few hundred periods.
    ax : matplotlib Axes, optional
        Where to draw; a new figure if ``None``.
    labels : sequence of str, optional
        One label per agent, used in the row names (default: the indices).
    title : str, optional
        The title.

    Returns
    -------
    Axes
    """
    from ._api import _span

    t0, t1 = (0.0, 2 * sched.length) if t_span is None else _span(t_span)
    if not t0 < t1:
        raise _satcons.SatconsError(f"t_span = ({t0:g}, {t1:g}) must have t0 < t1")
    # Each period is drawn bar by bar: a span of millions of periods would
    # never finish, and could not be read if it did.
    passes = (t1 - t0) / sched.length if sched.periodic and sched.length > 0 else 1.0
    if passes > _MAX_PERIODS:
        raise _satcons.SatconsError(f"t_span covers {passes:.3g} periods of the schedule; "
                                    f"plot at most {_MAX_PERIODS}")
    plt = _plt()
    ax = _axes(ax, figsize=(8.0, 2.6))
    names = labels if labels is not None else [str(i) for i in range(sched.n)]
    directed = bool(getattr(sched, "directed", False))

    def key(i: int, j: int) -> tuple:
        # A directed edge (i, j), agent i listening to j, has a row of its own.
        return (i, j) if directed else (min(i, j), max(i, j))

    rows: dict = {}
    for seg in sched.segments:
        for i, j, _ in seg.edges:
            rows.setdefault(key(i, j), len(rows))
    cmap = plt.get_cmap("Blues")
    wmax = max(sched.weight_bounds()[1], 1e-12)
    length = sched.length
    passes = range(int(t0 // length), int(t1 // length) + 1) if sched.periodic else [0]
    for k in passes:
        start = k * length
        for s_idx, seg in enumerate(sched.segments):
            last = s_idx == len(sched.segments) - 1
            a = max(start, t0)
            b = t1 if (last and not sched.periodic) else min(start + seg.duration, t1)
            start += seg.duration
            if b <= a:
                continue
            ts = np.linspace(a, b, 60)
            for i, j, law in seg.edges:
                r = rows[key(i, j)]
                w = np.array([law(t) for t in ts])
                for q in range(len(ts) - 1):
                    ax.fill_between(ts[q:q + 2], r - 0.35, r + 0.35, color=cmap(0.25 + 0.75 * w[q] / wmax), lw=0)
                ax.plot([a, a], [r - 0.35, r + 0.35], color="0.2", lw=0.6)
    bounds = [t0] + list(sched.breakpoints(t0, t1)) + [t1]
    laws: dict = {}
    for seg in sched.segments:
        for i, j, law in seg.edges:
            laws.setdefault(key(i, j), _law_text(law))
    ax.set_yticks(range(len(rows)))
    link = "\u2190" if directed else "-"
    ax.set_yticklabels([f"{names[i]}{link}{names[j]}: {laws[(i, j)]}" for (i, j) in rows])
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_xlim(t0, t1)
    ax.set_xlabel("time $t$")
    ax.set_ylabel("edge")
    for b in bounds[1:-1]:
        ax.axvline(b, color="0.8", lw=0.5, zorder=0)
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, wmax))
    ax.figure.colorbar(sm, ax=ax, pad=0.02, aspect=15).set_label("weight")
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def _rows(sw: Any, keep: np.ndarray) -> Any:
    """The sweep result restricted to the rows ``keep``."""
    import dataclasses

    return dataclasses.replace(sw, **{f.name: getattr(sw, f.name)[keep] for f in dataclasses.fields(sw)
                                      if isinstance(getattr(sw, f.name), np.ndarray)})


def domain_of_attraction(result: Any, ax: Any = None, title: Optional[str] = None) -> Union[Axes, AxesList]:
    """Observed outcome against the quantity the theorem tests (``mean x0``,
    ``p . x0`` or ``mean v0``), with the theorem's bounds as vertical lines;
    for two agents also the phase plane of initial states with the predicted
    region shaded. Runs that were interrupted or cancelled are left out and
    counted in the title.

    Parameters
    ----------
    result : DomainResult
        From :func:`satcons.domain_of_attraction`.
    ax : matplotlib Axes or a list of them, optional
        Where to draw (two for two agents); a new figure if ``None``.
    title : str, optional
        The title.

    Returns
    -------
    Axes, or an :class:`AxesList` of two for two agents; either has ``.figure``.

    For agents in the plane (``dim=2``): one panel, each run's mean in the
    plane coloured by its verdict, with the theorem's box (componentwise)
    or the saturation disk (radial, where no theorem applies).
    """
    if result.model.agent_dim > 1:
        from ._plot_plane import domain_plane

        _plt()
        return domain_plane(result, ax, title)
    plt = _plt()
    # Only runs that ended on their own say anything: an interrupted sweep's
    # stopped and cancelled runs are left out (and counted in the title).
    ran = ~np.isin(result.sweep.status.astype(str), ["interrupted", "cancelled"])
    if not ran.any():
        raise _satcons.SatconsError(f"no run of the {len(result.sweep)} in the sweep finished "
                                    "(all were interrupted or cancelled): nothing to plot")
    sw = _rows(result.sweep, ran)
    coordinate = np.asarray(result.decision_value)[ran]
    left_out = int((~ran).sum())
    if left_out:
        title = (title + "; " if title else "") + f"{left_out} runs that did not finish left out"
    two = result.model.n == 2 and not isinstance(result.model, _satcons.DoubleIntegrator)
    if ax is None:
        fig, axs = plt.subplots(1, 2 if two else 1, figsize=(11 if two else 7.5, 4.2), constrained_layout=True)
        axs = AxesList(np.atleast_1d(axs))
    else:
        axs = AxesList(np.atleast_1d(ax))
    a = axs[0]
    rng = np.random.default_rng(0)
    jitter = 0.08 * rng.standard_normal(len(sw))
    # Undecided runs sit at 0.5, between the two verdicts, in grey.
    undecided = sw.verdict == "undecided"
    obs = np.where(undecided, 0.5, sw.consensus.astype(float))
    known = (sw.predicted >= 0) & ~undecided
    agree = known & (sw.consensus == (sw.predicted == 1))
    other = ~agree & ~undecided
    a.scatter(coordinate[agree], obs[agree] + jitter[agree], s=9, c="tab:blue", alpha=0.6,
              label="agrees with the theorem")
    if undecided.any():
        a.scatter(coordinate[undecided], obs[undecided] + jitter[undecided], s=12, c="0.55",
                  label="undecided")
    if other.any():
        a.scatter(coordinate[other], obs[other] + jitter[other], s=22, c="tab:red", marker="x",
                  label="disagrees / no prediction")
    lo, hi = result.bounds
    bounds_label = "theorem bounds" if result.theorem is not None else "saturation levels (no theorem)"
    for k, v in enumerate((lo, hi)):
        if np.isfinite(v):
            a.axvline(v, color="k", ls="--", lw=1, label=bounds_label if k == 0 else None)
    a.set_yticks([0, 0.5, 1])
    a.set_yticklabels(["no consensus", "undecided", "consensus"])
    a.set_xlabel(result.decision_name)
    a.set_ylim(-0.5, 1.5)
    a.grid(True, alpha=0.3)
    # Below the axes: inside, any corner may hold runs (undecided ones sit
    # in the middle band).
    handles, names = a.get_legend_handles_labels()
    a.legend(handles, names, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=min(len(names), 4),
             fontsize=8, frameon=False)
    if two:
        b = axs[1]
        x = sw.x0
        c = np.where(sw.consensus, "tab:blue", "tab:orange")
        b.scatter(x[:, 0], x[:, 1], s=8, c=c, alpha=0.7)
        lim = np.array(b.get_xlim())
        if np.isfinite(lo) and np.isfinite(hi):
            b.fill_between(lim, 2 * lo - lim, 2 * hi - lim, color="tab:blue", alpha=0.12,
                           label="predicted consensus region")
        b.set_xlim(*lim)
        b.set_xlabel("$x_0(0)$")
        b.set_ylabel("$x_1(0)$")
        b.set_aspect("equal", adjustable="box")
        b.scatter([], [], c="tab:blue", s=8, label="consensus reached")
        b.scatter([], [], c="tab:orange", s=8, label="not reached")
        b.legend(loc="upper right", fontsize=7)
    if title:
        axs[0].set_title(title, fontsize=10)
    return axs if two else a
