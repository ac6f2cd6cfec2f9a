"""Plots return something with a .figure for every model; graph drawings
never overlap their names and show weights where they vary."""

import numpy as np
import pytest

import satcons as sc

pytest.importorskip("matplotlib")
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import satcons.plot as sp  # noqa: E402


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


@pytest.mark.parametrize("double", [False, True])
def test_trajectories_has_figure(tmp_path, double):
    g = sc.Graph.ring(6)
    m = sc.DoubleIntegrator(g, sc.Saturation(1.0)) if double else sc.SingleIntegrator(g, sc.Saturation(1.0))
    x0 = np.linspace(-2, 3, m.dim)
    out = sp.trajectories(sc.simulate(m, x0, (0, 10), t_eval=np.linspace(0, 10, 51)))
    # The README's line, for every model.
    out.figure.savefig(tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 1000
    if double:
        assert len(out) == 2 and out[0].figure is out[1].figure is out.figure


def test_domain_plot_has_figure(tmp_path):
    for n in (2, 3):
        d = sc.domain_of_attraction(sc.SingleIntegrator(sc.Graph.path(n), sc.Saturation(1.0)), 30, box=(-3, 3),
                                    progress=False)
        sp.domain_of_attraction(d).figure.savefig(tmp_path / f"d{n}.png")


def _boxes(ax):
    ax.figure.canvas.draw()
    r = ax.figure.canvas.get_renderer()
    return [t.get_window_extent(r) for t in ax.texts if t.get_text()]


def _overlaps(boxes):
    return sum(a.overlaps(b) for k, a in enumerate(boxes) for b in boxes[k + 1:])


@pytest.mark.parametrize("n", [6, 12, 13, 30, 77])
def test_graph_names_do_not_overlap(n):
    names = [f"agent-{i:03d}-long" for i in range(n)]
    g = sc.Graph.ring(n).with_labels(names)
    ax = sp.graph(g)
    boxes = _boxes(ax)
    assert len(boxes) == n
    if n <= 12:
        assert _overlaps(boxes) == 0
    else:
        # Written along the radius outside the circle: neighbours are apart
        # by the arc between them at the inner end, which must exceed the
        # text's height (the rotated boxes' axis-aligned hulls do overlap).
        texts = [t for t in ax.texts if t.get_text()]
        centre = ax.transData.transform((0.0, 0.0))
        r = min(np.hypot(*(ax.transData.transform(t.get_position()) - centre)) for t in texts)
        height = max(t.get_fontsize() for t in texts) * ax.figure.dpi / 72
        assert 2 * np.pi * r / n > height
        # and no name reaches into the circle of nodes.
        assert all(abs(t.get_rotation() % 180 - np.degrees(np.arctan2(*(ax.transData.transform(t.get_position())
                                                                        - centre)[::-1])) % 180) < 1e-6
                   for t in texts)


def test_big_graph_without_names():
    ax = sp.graph(sc.Graph.erdos_renyi(300, 0.02, seed=1))
    assert _boxes(ax) == []
    g = sc.Graph.erdos_renyi(30, 0.2, seed=1)
    assert _boxes(sp.graph(g, pos=np.random.default_rng(0).uniform(size=(30, 2)))) == []
    assert len(_boxes(sp.graph(g, pos=np.random.default_rng(0).uniform(size=(30, 2)), show_labels=True))) == 30


def test_weights_shown_where_they_vary():
    few = sc.Graph.from_edges(3, [(0, 1, 2.0), (1, 2, 0.5)])
    assert {"2", "0.5"} <= {t.get_text() for t in sp.graph(few).texts}
    many = sc.Graph.from_edges(30, [(i, (i + 1) % 30, 1.0 + i) for i in range(30)])
    ax = sp.graph(many)
    widths = {round(a.arrow_patch.get_linewidth(), 3) for a in ax.texts if hasattr(a, "arrow_patch")
              and a.arrow_patch is not None}
    assert len(widths) > 10
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["weight 1", "weight 30"]
    same = sp.graph(sc.Graph.ring(30))
    assert same.get_legend() is None


def test_networkx_layout_by_label():
    nx = pytest.importorskip("networkx")
    G = nx.karate_club_graph()
    G = nx.relabel_nodes(G, {i: f"m{i}" for i in G})
    pos = nx.spring_layout(G, seed=1)
    ax = sp.graph(sc.Graph.from_networkx(G), pos=pos)
    xy = np.vstack([c.get_offsets() for c in ax.collections])
    assert np.allclose(xy[0], pos["m0"])
    with pytest.raises(sc.SatconsError, match="pos must give"):
        sp.graph(sc.Graph.ring(5), pos=[(0, 0)])
