"""Figures a researcher can take as they are: large graphs drawn as
collections, legends that cover no data, a clear error for the wrong axes."""

from __future__ import annotations

import numpy as np
import pytest

import satcons as sc

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402

import satcons.plot as sp  # noqa: E402


def test_a_large_graph_is_one_line_collection_not_an_annotation_per_edge():
    g = sc.Graph.random_regular(6, 400, seed=1)
    ax = sp.graph(g)
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(lines) == 1 and len(lines[0].get_segments()) == g.num_edges
    assert not ax.texts or len(ax.texts) < 10
    assert not [c for c in ax.get_children() if type(c).__name__ == "Annotation"]
    plt.close(ax.figure)


def test_a_large_directed_graph_has_one_arrowhead_per_edge_and_keeps_both_directions_apart():
    n = 300
    edges = [(i, (i + 1) % n) for i in range(n)] + [((i + 1) % n, i) for i in range(n)]
    g = sc.Graph.from_edges(n, edges, directed=True)
    ax = sp.graph(g)
    heads = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(heads) == 1 and len(heads[0].get_paths()) == g.num_edges
    segs = [c for c in ax.collections if isinstance(c, LineCollection)][0].get_segments()
    # i -> i+1 and i+1 -> i are drawn apart (each offset to its right).
    a, b = segs[0], segs[n]
    assert np.abs(a.mean(axis=0) - b.mean(axis=0)).max() > 1e-4
    plt.close(ax.figure)


def test_small_graphs_keep_their_curved_arrows(paper_directed):
    ax = sp.graph(paper_directed)
    assert [c for c in ax.get_children() if type(c).__name__ == "Annotation"]
    plt.close(ax.figure)


def test_the_domain_legend_covers_no_run():
    m = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 60, box=(-3, 3), seed=1, t_span=(0, 0.05), progress=False)
    assert (d.sweep.verdict == "undecided").any()
    ax = sp.domain_of_attraction(d)
    fig = ax.figure
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    inside = ax.get_window_extent()
    assert legend.y1 <= inside.y0 + 1, (legend, inside)
    plt.close(fig)


def test_a_double_integrator_on_one_axes_is_a_clear_error():
    m = sc.DoubleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
    res = sc.simulate(m, np.r_[np.zeros(4), 0.1 * np.arange(4)], (0, 1))
    fig, ax = plt.subplots()
    with pytest.raises(sc.SatconsError, match=r"ax must be 2 Axes.*\[ax_x, ax_v\]"):
        sp.trajectories(res, ax=ax)
    fig2, axs = plt.subplots(2, 1)
    assert len(sp.trajectories(res, ax=axs)) == 2
    plt.close("all")


def test_rates_log_axes_have_labels_that_do_not_overlap():
    from satcons._plot_rates import time_vs_lambda2, time_vs_mean, tlin_vs_spread

    st = sc.convergence_study("ring", [8, 10, 12], [0.0, 0.9], progress=False)
    for draw in (time_vs_lambda2, time_vs_mean, tlin_vs_spread):
        ax = draw(st)
        fig = ax.figure
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        for axis in (ax.xaxis, ax.yaxis):
            boxes = [t.get_window_extent(r) for t in axis.get_ticklabels(which="both") if t.get_text()]
            assert all(not a.overlaps(b) for k, a in enumerate(boxes) for b in boxes[k + 1:]), draw.__name__
        assert "width" not in ax.get_title() or "x the level" in ax.get_title()
        plt.close(fig)
