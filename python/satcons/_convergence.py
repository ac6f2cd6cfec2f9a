"""How fast a run agreed: ``res.convergence()`` and ``convergence_study``.
The Rust core measures (``satcons_core::convergence``); this module checks
arguments, builds the graphs a study names and shapes what comes back.
The definitions are in docs/convergence.md."""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, List, Optional, Sequence, Tuple

import numpy as np

from . import _satcons
from ._api import SimulationResult, _count, _flag, _float, _opt_count
from ._options import SolverOptions, _given

if TYPE_CHECKING:
    import pandas
    import xarray
    from typing_extensions import Unpack

#: The spreads a report times by default.
DEFAULT_EPS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-6)

#: The graph families a study knows, and what their sizes mean (the core's
#: table, shared with scenario files' ``generator = ...``).
FAMILIES = {name: about for name, (_, about) in _satcons._generator_families().items()}

#: The parameters besides the size each family takes.
_FAMILY_PARAMS = {name: params for name, (params, _) in _satcons._generator_families().items()}


@dataclass(frozen=True)
class EpsTime:
    """The first sample from which the spread stays at most ``eps``; the
    crossing lies in ``(t - resolution, t]``."""

    eps: float
    t: float
    sample: int
    resolution: float


@dataclass(frozen=True)
class RateFit:
    """``ln spread ~ a - rate t`` over ``[t_start, t_end]`` (``samples``
    samples); ``rate_early`` and ``rate_late`` are the window's halves."""

    rate: float
    t_start: float
    t_end: float
    samples: int
    rate_early: float
    rate_late: float
    max_residual: float


@dataclass(frozen=True, repr=False)
class ConvergenceReport:
    """What :meth:`SimulationResult.convergence` measured (definitions in
    docs/convergence.md). ``linear`` is ``"reached"``, ``"not reached"`` or
    ``"no linear region"``; ``reference`` holds the theory's rate
    (``name``, ``value``, ``lambda_2``, ``note``) or is ``None``."""

    quantity: str
    samples: int
    span: Tuple[float, float]
    initial_spread: float
    final_spread: float
    eps_times: Tuple[EpsTime, ...]
    linear: str
    t_lin: Optional[float]
    t_lin_sample: Optional[int]
    t_lin_resolution: Optional[float]
    linear_from: Optional[float]
    saturated_duration: Optional[float]
    floor: float
    fit: Optional[RateFit]
    fit_note: Optional[str]
    reference: Optional[dict]
    notes: Tuple[str, ...] = field(default=())

    @property
    def rate(self) -> Optional[float]:
        """The fitted rate, or ``None`` (see ``fit_note``)."""
        return None if self.fit is None else self.fit.rate

    @property
    def reference_rate(self) -> Optional[float]:
        """The theory's rate (``lambda_2``, ``Re lambda_2``...), if computed."""
        return None if self.reference is None else self.reference["value"]

    def rows(self) -> List[Tuple[str, str, str]]:
        """The report as ``(quantity, value, remark)`` rows (the CLI's table)."""
        g = lambda v: "-" if v is None else f"{v:.6g}"  # noqa: E731
        rows = [("samples", str(self.samples), f"t in [{self.span[0]:.6g}, {self.span[1]:.6g}]"),
                (f"spread of {self.quantity}", f"{self.initial_spread:.3e} -> {self.final_spread:.3e}",
                 "max - min, first and last sample")]
        for e in self.eps_times:
            rows.append((f"time to spread <= {e.eps:g}", g(e.t),
                         f"sample {e.sample}; the crossing is in (t - {e.resolution:.3g}, t]"))
        reached = {e.eps for e in self.eps_times}
        missing = [f"{e:g}" for e in DEFAULT_EPS if e not in reached and e < self.initial_spread]
        if missing and len(self.eps_times) < len(DEFAULT_EPS):
            rows.append(("not reached", ", ".join(missing), "spreads the run never stayed below"))
        lin = {"reached": f"sample {self.t_lin_sample}; resolution {g(self.t_lin_resolution)}",
               "not reached": "some agent is saturated at the last sample",
               "no linear region": "the smooth saturation is nowhere the identity"}[self.linear]
        rows.append(("T_lin", g(self.t_lin), lin))
        if self.linear_from is not None:
            rows.append(("linear_from", g(self.linear_from),
                         "the auto method's hand-over: a proven upper bound on T_lin"))
        rows.append(("saturated phase", g(self.saturated_duration), "T_lin - t0"))
        if self.fit is not None:
            f = self.fit
            rows.append(("fitted rate", f"{f.rate:.6g}",
                         f"{f.samples} samples in [{f.t_start:.4g}, {f.t_end:.4g}]; halves "
                         f"{f.rate_early:.4g} / {f.rate_late:.4g}; spreads above {self.floor:.1e}"))
        else:
            rows.append(("fitted rate", "-", self.fit_note or ""))
        if self.reference is not None:
            r = self.reference
            rel = ""
            if r["value"] is not None and self.fit is not None and r["value"] > 0:
                rel = f" (fitted / theory = {self.fit.rate / r['value']:.4f})"
            rows.append((r["name"], g(r["value"]), r["note"] + rel))
        for n in self.notes:
            rows.append(("note", "", n))
        return rows

    def table(self) -> str:
        """The report as an aligned text table."""
        rows = self.rows()
        w0 = max(len(r[0]) for r in rows)
        w1 = max(len(r[1]) for r in rows)
        return "\n".join(f"{a:<{w0}}  {b:<{w1}}  {c}".rstrip() for a, b, c in rows)

    def __repr__(self) -> str:
        return "ConvergenceReport\n" + self.table()


def _eps_list(eps: Any) -> Optional[List[float]]:
    if eps is None:
        return None
    try:
        values = list(eps) if not isinstance(eps, (str, bytes)) else None
    except TypeError:
        values = [eps]
    if values is None:
        raise _satcons.SatconsError(f"eps must be a number or a sequence of numbers, got {type(eps).__name__}")
    out = [_float("eps", v) for v in values]
    for v in out:
        if not v > 0:
            raise _satcons.SatconsError(f"eps must be positive, got {v}")
    return out


def convergence(res: SimulationResult, eps: Any = None, floor: Optional[float] = None,
                reference: bool = True) -> ConvergenceReport:
    """How fast the run ``res`` agreed, measured from its samples
    ``res.t``, ``res.y`` (never the dense output).

    Parameters
    ----------
    res : SimulationResult
        The run. Under ``method="auto"`` its linear tail has few samples:
        pass ``t_eval`` to :func:`simulate` for a rate.
    eps : float or sequence of float, optional
        The spreads to give the time to (default 1e-1, 1e-2, 1e-3, 1e-4,
        1e-6); only those reached are listed.
    floor : float, optional
        Spreads at or below it are left out of the rate fit (default: the
        integration noise band ``10 (atol + rtol max|x|)``, or round-off).
    reference : bool
        Compute the theory's rate (``lambda_2``, ``Re lambda_2``...), whose
        spectrum can cost more than the report on large graphs.

    Returns
    -------
    ConvergenceReport
        Times to ``eps``, ``T_lin``, the saturated phase and the fitted
        rate beside the theory's, each time a sample time with its
        resolution.
    """
    if not isinstance(res, SimulationResult):
        raise _satcons.SatconsError(f"res must be a SimulationResult, got {type(res).__name__}")
    fl = None if floor is None else _float("floor", floor)
    o = res.options or _satcons.default_options()
    y = np.ascontiguousarray(res.y.T, dtype=np.float64)
    t = np.ascontiguousarray(res.t, dtype=np.float64)
    d = _satcons._convergence(res.model, t, y, dict(
        eps=_eps_list(eps), floor=fl, accuracy=(float(o["rtol"]), float(o["atol"])), linear_from=res.linear_from,
        reference=_flag("reference", reference)))
    d["eps_times"] = tuple(EpsTime(*e) for e in d["eps_times"])
    d["fit"] = None if d["fit"] is None else RateFit(**d["fit"])
    d["notes"] = tuple(d["notes"])
    d["span"] = tuple(d["span"])
    return ConvergenceReport(**d)


def _family_graph(family: str, n: int, k: Optional[int], d: Optional[int], p: Optional[float],
                  seed: int) -> Any:
    """The family's graph of size ``n``, from the parameters it takes (the
    others do not apply to it); a study needs it connected."""
    given = {"k": k, "d": d, "p": p, "seed": seed}
    takes = {name: v for name, v in given.items() if name in _FAMILY_PARAMS[family] and v is not None}
    g = _satcons._generate(family, n, **takes)
    if not g.is_connected():
        args = ", ".join([str(n)] + [f"{name}={v:.4g}" if name == "p" else f"{name}={v}"
                                     for name, v in takes.items()])
        hint = "raise p or change graph_seed" if "p" in _FAMILY_PARAMS[family] else "change graph_seed"
        raise _satcons.GraphError(f"{family}({args}) is not connected: {hint}")
    return g


def _numbers(name: str, v: Any) -> List[float]:
    try:
        values = list(v) if not isinstance(v, (str, bytes)) else None
    except TypeError:
        values = None
    if not values:
        raise _satcons.SatconsError(f"{name} must be a non-empty sequence of numbers, got {v!r}")
    return [_float(f"{name}[{i}]", x) for i, x in enumerate(values)]


def _counts(name: str, v: Any, minimum: int) -> List[int]:
    try:
        values = list(v) if not isinstance(v, (str, bytes)) else None
    except TypeError:
        values = None
    if not values:
        raise _satcons.SatconsError(f"{name} must be a non-empty sequence of integers, got {v!r}")
    return [_count(f"{name}[{i}]", x, minimum=minimum) for i, x in enumerate(values)]


@dataclass(repr=False)
class StudyResult:
    """The rows of :func:`convergence_study`, one per run, as columns.

    ``n`` (agents), ``size`` (the family's size parameter), ``lambda_2``,
    ``mean`` (``mean x0 / s``), ``width``, ``seed``, ``initial_spread``,
    ``t_consensus`` (time to ``eps``), ``resolution`` (the gap between
    samples), ``t_lin``, ``linear_from``, ``rate`` (fitted), ``estimate``
    (``ln(initial_spread / eps) / lambda_2``, the linear theory's time
    from an unsaturated start), ``t_end``, ``status``, ``fit_note``. NaN
    where a run did not get there.
    """

    family: str
    eps: float
    columns: dict
    interrupted: bool = False

    def __len__(self) -> int:
        return len(self.columns["n"])

    def __getattr__(self, name: str) -> Any:
        cols = self.__dict__.get("columns", {})
        if name in cols:
            return cols[name]
        raise AttributeError(name)

    def __repr__(self) -> str:
        done = int(np.isfinite(self.columns["t_consensus"]).sum())
        return (f"StudyResult(family={self.family!r}, runs={len(self)}, reached eps={self.eps:g}: {done}"
                f"{', interrupted' if self.interrupted else ''})")

    def to_pandas(self) -> pandas.DataFrame:
        """The rows as a ``pandas.DataFrame``, one column per entry of
        :attr:`columns` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v) for k, v in self.columns.items()})

    def to_xarray(self) -> xarray.Dataset:
        """The rows as an ``xarray.Dataset`` along the dimension ``run``,
        with ``family`` and ``eps`` as attributes (needs xarray)."""
        import xarray as xr

        data = {k: ("run", np.asarray(v).astype(str) if np.asarray(v).dtype == object else np.asarray(v))
                for k, v in self.columns.items()}
        return xr.Dataset(data, attrs={"family": self.family, "eps": self.eps})

    def to_csv(self, path: Any, columns: Optional[Sequence[str]] = None) -> None:
        """Writes the rows (all columns, or ``columns``) to ``path`` as CSV,
        floats with every digit.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.
        columns : sequence of str, optional
            Which columns, in order (default: all).
        """
        names = list(self.columns) if columns is None else list(columns)
        for c in names:
            if c not in self.columns:
                raise _satcons.SatconsError(f"no column {c!r}; the columns are {', '.join(self.columns)}")
        cell = lambda v: repr(float(v)) if isinstance(v, (float, np.floating)) else ("" if v is None else str(v))  # noqa: E731
        from ._io import _open_regular, _path_arg

        p = _path_arg(path)
        if p == "" or p.endswith(os.sep) or os.path.isdir(p):
            raise _satcons.SatconsError(f"path = {p!r} is a folder, not a file name; give a file such as "
                                        f"{os.path.join(p or '.', 'study.csv')!r}")
        with io.TextIOWrapper(_open_regular(p, write=True), encoding="utf-8", newline="") as f:
            f.write(",".join(names) + "\n")
            for r in range(len(self)):
                f.write(",".join(cell(self.columns[c][r]).replace(",", ";") for c in names) + "\n")


def convergence_study(
    family: str,
    sizes: Sequence[int],
    means: Sequence[float],
    *,
    widths: Sequence[float] = (2.0,),
    seeds: Sequence[int] = (0,),
    level: float = 1.0,
    k: Optional[int] = None,
    d: Optional[int] = None,
    p: Optional[float] = None,
    graph_seed: int = 0,
    eps: float = 1e-3,
    samples: int = 2000,
    threads: Optional[int] = None,
    max_agent_steps: float = 1e10,
    progress: bool = True,
    **options: Unpack[SolverOptions],
) -> StudyResult:
    """Time to consensus, ``T_lin`` and the final rate over a family of
    graphs and initial means: every size x mean x width x seed is a run of
    single integrators with ``sc.Saturation(level)``, from
    ``x0 = level (mean + width (u - mean u))``, ``u`` uniform on
    ``[-1, 1)``; the runs go in parallel on the core's threads.

    The families and their defaults are those of scenario files'
    ``generator = ...`` (docs/scenarios.md); a parameter a family does not
    take is not used.

    Parameters
    ----------
    family : str
        A graph generator: one of :data:`FAMILIES`.
    sizes : sequence of int
        The family's size parameter (agents; the side for ``grid``).
    means : sequence of float
        ``mean x0 / level``; consensus needs ``|mean| <= 1`` (Theorem 3.1).
    widths : sequence of float
        Half-widths of the initial draw, in units of ``level``.
    seeds : sequence of int
        Seeds of the initial draws (one run each).
    level : float
        The saturation level ``s``.
    k : int, optional
        Neighbours per side (``ring``, default 1); neighbours in all, ``k / 2``
        on each side (``watts_strogatz``, default 2, as networkx's ``k``).
    d : int, optional
        Degree (``random_regular``, default 4).
    p : float, optional
        Edge probability (``erdos_renyi``; default ``min(1, 2 ln(n) / n)``),
        or rewiring probability (``watts_strogatz``; default 0.2).
    graph_seed : int
        Seed of the random graphs.

    eps : float
        Consensus means a spread at most ``eps``.
    samples : int
        Output times of each measured run (the resolution of every time).
    threads : int, optional
        Worker threads (default: one per core).
    max_agent_steps : float
        The study is refused if its estimated work (agents times
        Dormand–Prince steps over each run's horizon) is above this.
    progress : bool
        A progress bar on a terminal (needs tqdm).
    **options
        Solver options (default ``rtol=1e-9``, ``atol=1e-12`` here).

    Returns
    -------
    StudyResult
        One row per run. Ctrl-C raises ``KeyboardInterrupt`` with the rows
        so far (unfinished ones NaN) as ``partial_result``.

    Example::

        >>> import satcons as sc
        >>> st = sc.convergence_study("ring", [8, 16], [0.0, 0.8], progress=False)
        >>> len(st), bool((st.t_consensus[st.mean == 0.8] > st.t_consensus[st.mean == 0.0]).all())
        (4, True)
    """
    if family not in FAMILIES:
        raise _satcons.SatconsError(f"family must be one of {', '.join(FAMILIES)}, got {family!r}")
    size_list = _counts("sizes", sizes, minimum=2)
    mean_list = _numbers("means", means)
    width_list = _numbers("widths", widths)
    seed_list = _counts("seeds", seeds, minimum=0)
    lv = _float("level", level)
    graphs = [_family_graph(family, n, None if k is None else _count("k", k, 1),
                            None if d is None else _count("d", d, 1),
                            None if p is None else _float("p", p),
                            _count("graph_seed", graph_seed)) for n in size_list]
    models = [_satcons.SingleIntegrator(g, _satcons.Saturation(lv)) for g in graphs]
    cases = [(i, m, w, s) for i in range(len(models)) for m in mean_list for w in width_list for s in seed_list]
    from ._sweep import _progress_bar

    bar = _progress_bar(len(cases), _flag("progress", progress))
    last = [0]

    def tick(done: int) -> None:
        if bar is not None:
            bar.update(done - last[0])
            last[0] = done

    try:
        settings = dict(eps=_float("eps", eps), samples=_count("samples", samples),
                        threads=_opt_count("threads", threads, minimum=1),
                        max_agent_steps=_float("max_agent_steps", max_agent_steps))
        out = _satcons._convergence_study(models, cases, _given(dict(options)), settings, tick)
    finally:
        if bar is not None:
            bar.close()
    stopped_by = out.pop("interrupt")
    interrupted = out.pop("interrupted")
    idx = out.pop("model")
    cols = {"n": np.array([graphs[i].n for i in idx], dtype=np.int64),
            "size": np.array([size_list[i] for i in idx], dtype=np.int64),
            "lambda_2": out.pop("reference")}
    cols.update(out)
    cols["status"] = np.array(cols["status"])
    cols["fit_note"] = np.array(cols["fit_note"], dtype=object)
    res = StudyResult(family=family, eps=float(eps), columns=cols, interrupted=interrupted)
    if stopped_by is not None:
        stopped_by.partial_result = res
        raise stopped_by
    return res
