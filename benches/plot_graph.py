"""Time `satcons.plot.graph` against networkx's `draw_networkx` on the same
graph and layout: a random 6-regular graph (undirected) and the same edges
directed, both ways round, rendered to PNG with the Agg backend.

    python benches/plot_graph.py [N]        # N agents (default 2000)

Prints one line per case with the best of two wall times (drawing and
saving) and the ratio; exits non-zero if satcons takes more than twice as
long as networkx on any case.
"""

from __future__ import annotations

import io
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import networkx as nx  # noqa: E402

import satcons as sc  # noqa: E402
import satcons.plot as sp  # noqa: E402


def best_of(draw, repeat: int = 2) -> float:
    times = []
    for _ in range(repeat):
        fig, ax = plt.subplots(figsize=(6, 6))
        t = time.perf_counter()
        draw(ax)
        fig.savefig(io.BytesIO(), format="png", dpi=100)
        times.append(time.perf_counter() - t)
        plt.close(fig)
    return min(times)


def main(n: int) -> int:
    g = sc.Graph.random_regular(6, n, seed=1)
    und = g.to_networkx()
    pos = nx.circular_layout(und)
    dig = nx.DiGraph(und)  # both directions of every edge
    gd = sc.Graph.from_networkx(dig)
    worst = 0.0
    for name, ours, theirs in [
        (f"random 6-regular, {n} agents, {g.num_edges} edges", g, und),
        (f"the same, directed both ways, {gd.num_edges} edges", gd, dig),
    ]:
        t_ours = best_of(lambda ax: sp.graph(ours, ax=ax, pos=pos))
        t_nx = best_of(lambda ax: nx.draw_networkx(theirs, pos=pos, ax=ax, node_size=10, with_labels=False,
                                                  arrows=theirs.is_directed()))
        worst = max(worst, t_ours / t_nx)
        print(f"{name}: satcons.plot.graph {t_ours:.2f} s, nx.draw_networkx {t_nx:.2f} s, "
              f"ratio {t_ours / t_nx:.2f}")
    return 0 if worst <= 2.0 else 1


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000))
