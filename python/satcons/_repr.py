"""One-line reprs and small HTML tables (``_repr_html_``, shown by Jupyter)
for the compiled classes and the results. Each says what an object is in a
few numbers and never prints a whole array, whatever its size."""

from __future__ import annotations

import html
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from . import _satcons

def bytes_text(n: int) -> str:
    """A byte count for a message: the count and, from a KiB up, its size in
    binary units, as the Rust core writes it (``"3221225472 bytes (3.0 GiB)"``)."""
    size, unit = float(n), ""
    for u in ("KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if size < 1024:
            break
        size, unit = size / 1024, u
    return f"{n} bytes ({size:.1f} {unit})" if unit else f"{n} bytes"


#: Labels shown before "...".
_SHOWN = 3


def _labels(labels: Optional[Sequence[Any]]) -> str:
    if labels is None:
        return ""
    head = ", ".join(_short(v) for v in labels[:_SHOWN])
    more = f", ... ({len(labels)})" if len(labels) > _SHOWN else ""
    return f", labels=[{head}{more}]"


def _short(v: Any, width: int = 24) -> str:
    r = repr(v)
    return r if len(r) <= width else r[: width - 3] + "..."


def _range(lo: float, hi: float) -> str:
    return f"{lo:g}" if lo == hi else f"{lo:g}..{hi:g}"


def _weights(edges: Sequence[Tuple[int, int, float]]) -> str:
    if not edges:
        return ""
    w = [e[2] for e in edges]
    lo, hi = min(w), max(w)
    return "" if lo == hi == 1.0 else f", weights {_range(lo, hi)}"


#: Above this many edges a repr does not list them to find the weights.
_MAX_SCAN = 100_000


def graph_repr(g: Any) -> str:
    """``Graph(n=77, num_edges=254, directed=False, weights 1..31, labels=[...])``"""
    w = _weights(g.edges()) if g.num_edges <= _MAX_SCAN else ""
    return f"Graph(n={g.n}, num_edges={g.num_edges}, directed={g.directed}{w}{_labels(g.labels)})"


def saturation_text(sat: Any) -> str:
    """A saturation in a few words: its kind and level range."""
    kind = type(sat).__name__
    if isinstance(sat, _satcons.Identity):
        return "Identity()"
    n = sat.n
    agents = 1 if n is None else n
    if isinstance(sat, _satcons.AsymmetricSaturation):
        lo = [sat.bounds(i)[0] for i in range(agents)]
        hi = [sat.bounds(i)[1] for i in range(agents)]
        return f"{kind}(lo {_range(min(lo), max(lo))}, hi {_range(min(hi), max(hi))})"
    levels = np.atleast_1d(np.asarray(sat.levels if hasattr(sat, "levels") else
                                      [sat.bounds(i)[1] for i in range(agents)], dtype=float))
    if n is None:
        return f"{kind}({levels[0]:g})"
    return f"{kind}(levels {_range(levels.min(), levels.max())} for {n} agents)"


def _topology_text(m: Any) -> str:
    top = m.topology
    if isinstance(top, _satcons.Schedule):
        return schedule_repr(top)
    return f"Graph(n={top.n}, num_edges={top.num_edges}, directed={top.directed})"


def model_repr(m: Any) -> str:
    """``SingleIntegrator(Graph(n=50, ...), Saturation(1), labels=[...])``"""
    d = getattr(m, "agent_dim", 1)
    dim = f", dim={d}" if d > 1 else ""
    return f"{type(m).__name__}({_topology_text(m)}, {saturation_text(m.saturation)}{dim}{_labels(m.labels)})"


def schedule_repr(s: Any) -> str:
    directed = ", directed=True" if s.directed else ""
    return f"Schedule(n={s.n}, {len(s.segments)} segments, length={s.length:g}, periodic={s.periodic}{directed})"


def table(title: str, rows: List[Tuple[str, Any]]) -> str:
    """A two-column HTML table under a bold title; every cell escaped."""
    body = "".join(f"<tr><th style='text-align:left'>{html.escape(str(k))}</th>"
                   f"<td style='text-align:left'>{html.escape(str(v))}</td></tr>" for k, v in rows)
    return f"<div><b>{html.escape(title)}</b><table>{body}</table></div>"


def _labels_row(labels: Optional[Sequence[Any]]) -> List[Tuple[str, Any]]:
    if labels is None:
        return []
    head = ", ".join(_short(v) for v in labels[:5])
    return [("labels", head + (f", ... ({len(labels)} in all)" if len(labels) > 5 else ""))]


def graph_html(g: Any) -> str:
    edges = g.edges() if g.num_edges <= _MAX_SCAN else []
    rows: List[Tuple[str, Any]] = [("agents", g.n), ("edges", g.num_edges), ("directed", g.directed)]
    if edges:
        w = [e[2] for e in edges]
        rows.append(("weights", _range(min(w), max(w))))
    d = g.degrees()
    if len(d):
        rows.append(("degrees", _range(float(d.min()), float(d.max()))))
    rows.append(("strongly connected" if g.directed else "connected",
                 g.is_strongly_connected() if g.directed else g.is_connected()))
    return table("satcons.Graph", rows + _labels_row(g.labels))


def model_html(m: Any) -> str:
    top = m.topology
    rows: List[Tuple[str, Any]] = [("agents", m.n), ("state dimension", m.dim), ("topology", _topology_text(m)),
                                   ("saturation", saturation_text(m.saturation))]
    if isinstance(top, _satcons.Graph):
        rows.append(("strongly connected" if top.directed else "connected",
                     top.is_strongly_connected() if top.directed else top.is_connected()))
    return table(f"satcons.{type(m).__name__}", rows + _labels_row(m.labels))


def schedule_html(s: Any) -> str:
    rows: List[Tuple[str, Any]] = [("agents", s.n), ("segments", len(s.segments)), ("length", f"{s.length:g}"),
                                   ("periodic", s.periodic), ("directed", s.directed),
                                   ("weights", _range(*s.weight_bounds())),
                                   ("integrally connected (rooted)" if s.directed else "integrally connected",
                                    s.is_integrally_connected())]
    for k, seg in enumerate(s.segments[:6]):
        rows.append((f"segment {k}", f"{seg.duration:g} long, {len(seg.edges)} edge(s)"))
    if len(s.segments) > 6:
        rows.append(("...", f"{len(s.segments) - 6} more segments"))
    return table("satcons.Schedule", rows)


def _range_text(a: np.ndarray) -> str:
    """The range of the finite entries of ``a`` and how many are NaN (open)."""
    finite = a[np.isfinite(a)]
    if not finite.size:
        return "open"
    nan = f" ({a.size - finite.size} open)" if finite.size < a.size else ""
    return f"in [{finite.min():.4g}, {finite.max():.4g}]{nan}"


def _values(a: Optional[np.ndarray]) -> str:
    """A numeric array in a few words: how many values it has and their
    range, and how many entries are NaN (open)."""
    if a is None:
        return "None"
    a = np.asarray(a, dtype=float)
    finite = a[np.isfinite(a)]
    if not finite.size:
        return f"{a.size} open"
    rng = f" in [{finite.min():.4g}, {finite.max():.4g}]"
    nan = f", {a.size - finite.size} open" if finite.size < a.size else ""
    return f"{finite.size} value{'s' if finite.size != 1 else ''}{rng}{nan}"


def _limit_text(a: Optional[np.ndarray]) -> str:
    """A limit in a few words: flat as :func:`_values`; of shape ``(n, d)``
    (agents in ``R^d``) its shape, then each component's range."""
    if a is None or np.ndim(a) != 2:
        return _values(a)
    n, d = np.shape(a)
    a = np.asarray(a, dtype=float)
    parts = [f"[{k}] {_range_text(a[:, k])}" for k in range(d)]
    return f"{n} agents x {d} components: " + "; ".join(parts)


def _decision_text(p: Any) -> Tuple[str, str]:
    """``(name, value)`` of the decision value: one number, or for agents in
    ``R^d`` with a componentwise saturation the point of per-component
    values."""
    if p.components is not None:
        per = [c.decision_value for c in p.components]
        return "decision_values", "[" + ", ".join("None" if v is None else f"{v:.6g}" for v in per) + "]"
    return "decision_value", "None" if p.decision_value is None else f"{p.decision_value:.6g}"


def _components_text(p: Any) -> Optional[str]:
    """Each component's verdict, for agents in ``R^d`` with a componentwise
    saturation."""
    if p.components is None:
        return None
    return "[" + ", ".join(str(c.consensus) for c in p.components) + "]"


def prediction_repr(p: Any) -> str:
    name, value = _decision_text(p)
    per = _components_text(p)
    per = "" if per is None else f", per component={per}"
    return (f"Prediction(theorem={p.theorem!r}, consensus={p.consensus}{per}, {name}={value}, "
            f"limit={_limit_text(p.limit)}, reason={p.reason!r})")


def prediction_html(p: Any) -> str:
    name, value = _decision_text(p)
    rows: List[Tuple[str, Any]] = [("theorem", p.theorem or "none applies"), ("consensus", p.consensus)]
    per = _components_text(p)
    if per is not None:
        rows.append(("consensus per component", per))
    rows += [(name.replace("_", " "), value), ("limit", _limit_text(p.limit)), ("reason", p.reason)]
    return table("satcons.Prediction", rows)


def result_html(r: Any) -> str:
    j = r.verdict()
    rows: List[Tuple[str, Any]] = [
        ("model", model_repr(r.model)), ("status", f"{r.status}: {r.message}"), ("verdict", j.verdict.value),
        ("reason", j.reason), ("final spread", f"{j.spread:.3e} (tolerance {j.tol:.3e})"),
        ("t_final", f"{r.t_final:.6g}"), ("output times", len(r.t)), ("state dimension", r.x_final.shape[0]),
        ("evaluations", r.nfev), ("steps", f"{r.naccept} accepted, {r.nreject} rejected"),
        ("dense output", r.sol is not None)]
    rows += [(f"invariant: {k}", f"{v:.3g}" if isinstance(v, float) else v) for k, v in r.invariants.items()]
    rows += [("warning", w) for w in r.warnings[:5]]
    return table("satcons.SimulationResult", rows)


def _counts_text(d: dict) -> str:
    return ", ".join(f"{k}: {v}" for k, v in d.items())


def sweep_html(s: Any, agreement: Optional[dict] = None, title: str = "satcons.SweepResult",
               extra: Sequence[Tuple[str, Any]] = ()) -> str:
    from ._batch import _VERDICTS, _counts

    a = s.agreement() if agreement is None else agreement
    rows: List[Tuple[str, Any]] = list(extra) + [
        ("runs", len(s)), ("state dimension", s.x0.shape[1] if s.x0.ndim == 2 else "?"),
        ("verdicts", _counts_text(_counts(s.verdict, _VERDICTS))), ("status", _counts_text(_counts(s.status))),
        ("agree with the theory", a["agree"]), ("disagree", a["disagree"]), ("undecided", a["undecided"]),
        ("no prediction", a["no_prediction"]), ("not finished", a["not_finished"])]
    if s.interrupted:
        rows.append(("interrupted", True))
    return table(title, rows)


def domain_html(d: Any) -> str:
    theorem = "none" if d.theorem is None else d.theorem
    extra = [("model", model_repr(d.model)), ("theorem", theorem),
             ("consensus predicted for", f"{d.bounds[0]:g} <= {d.decision_name} <= {d.bounds[1]:g}")]
    return sweep_html(d.sweep, d.agreement(), "satcons.DomainResult", extra)
