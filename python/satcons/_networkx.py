"""``Graph.from_networkx``: a networkx graph read, in Python, as the edges,
direction and node names that ``Graph.from_edges`` and ``Graph.with_labels``
take (``Graph.from_networkx`` calls :func:`from_networkx`)."""

from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ._satcons import Graph, GraphError, SatconsError


def _weight(w: Any, key: str, u: Any, v: Any) -> float:
    """An edge's weight as a float: a real number, not a bool, a string or a
    complex number (the rule of the core's real-number arguments)."""
    if type(w) is float:
        return w
    kind = type(w).__name__
    if not (isinstance(w, (str, bytes)) or kind.startswith("bool") or "complex" in kind):
        try:
            return float(w)
        except (TypeError, ValueError):
            pass
    raise SatconsError(f"the '{key}' of edge ({u}, {v}) must be a real number, got {kind} ({w!r:.60})")


def _checked_arguments(weight: Any, multiedges: Any, drop_zero_weights: Any) -> None:
    """Refuses options of the wrong kind, naming the argument."""
    if weight is not None and not isinstance(weight, str):
        raise SatconsError("weight must be the name of an edge attribute (a str) or None, "
                           f"got {type(weight).__name__} ({weight!r:.60})")
    if multiedges is not None and not (isinstance(multiedges, str) and multiedges == "sum"):
        raise SatconsError(f"multiedges must be None (refuse multigraphs) or 'sum', got {multiedges!r:.60}")
    if not isinstance(drop_zero_weights, (bool, np.bool_)):
        raise SatconsError("drop_zero_weights must be True or False, "
                           f"got {type(drop_zero_weights).__name__} ({drop_zero_weights!r:.60})")


def _check_sum(x: float, u: Any, v: Any, drop_zero_weights: bool) -> None:
    """Refuses an edge whose (summed) weight is not positive and finite; one
    of weight 0 is left out instead with ``drop_zero_weights``."""
    if x == 0.0 and not drop_zero_weights:
        raise GraphError(f"edge ({u}, {v}) of g has weight 0; satcons edges have positive weights "
                         "(pass drop_zero_weights=True to leave such edges out)")
    if x != 0.0 and not (x > 0.0 and math.isfinite(x)):
        raise GraphError(f"edge ({u}, {v}) of g has weight {x!r}; weights must be positive and finite")


def from_networkx(g: Any, weight: Optional[str] = "weight", multiedges: Optional[str] = None,
                  drop_zero_weights: bool = False) -> Graph:
    """The :class:`Graph` of networkx graph ``g`` (see ``Graph.from_networkx``)."""
    _checked_arguments(weight, multiedges, drop_zero_weights)
    try:
        multi, directed, nodes = g.is_multigraph(), g.is_directed(), list(g.nodes)
        listed = g.edges(data=weight, default=1.0) if weight is not None else g.edges()
    except Exception as e:  # not a networkx graph (KeyboardInterrupt is no Exception)
        raise SatconsError(f"g must be a networkx Graph or DiGraph, got {type(g).__name__} ({e})") from e
    if multi and multiedges is None:
        raise SatconsError("g is a networkx multigraph; merge its parallel edges first: "
                           "sc.Graph.from_networkx(G, multiedges='sum') adds up their weights, "
                           "nx.Graph(G) (or nx.DiGraph(G)) keeps one edge per pair")
    index = {node: k for k, node in enumerate(nodes)}
    # [u, v, weight] per pair of agents (undirected: the smaller first);
    # only a multigraph's parallel edges meet an existing pair.
    pairs: Dict[Tuple[int, int], List[Any]] = {}
    for u, v, *w in listed:
        i, j = index[u], index[v]
        if i == j:
            raise GraphError(f"g has a self-loop on node {u}; agents do not listen to themselves "
                             "(remove them with G.remove_edges_from(list(nx.selfloop_edges(G))))")
        x = 1.0 if weight is None else _weight(w[0], weight, u, v)
        pair = (i, j) if directed or i < j else (j, i)
        if pair in pairs:
            pairs[pair][2] += x
        else:
            pairs[pair] = [u, v, x]
    for u, v, x in pairs.values():
        _check_sum(x, u, v, drop_zero_weights)
    edges = [(i, j, x) for (i, j), (_, _, x) in pairs.items() if x != 0.0]
    return Graph.from_edges(len(nodes), edges, directed=directed).with_labels(nodes)
