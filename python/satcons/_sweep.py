"""sweep() and domain_of_attraction(): many runs at once on the Rust batch
runner (rayon threads, GIL released), locally or on Dask."""

from __future__ import annotations

import math
import secrets
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any, Optional, Sequence, Tuple

import numpy as np
from numpy.typing import ArrayLike

from . import _satcons
from ._api import Model, _array, _count, _flag, _float, _model, _opt_count, _opt_tol, _span, predict
from ._batch import SweepResult, _not_run, _run_chunk, _summary  # noqa: F401  (_not_run: for tests)
from ._options import SolverOptions, _given
from ._progress import SafeBar, stderr_watched
from ._repr import bytes_text

if TYPE_CHECKING:
    import pandas
    import xarray
    from typing_extensions import Unpack


def _progress_bar(total: int, enabled: bool):
    """A tqdm bar on a terminal, else nothing (never writes to a pipe); a
    :class:`~satcons._progress.SafeBar`, which turns itself off where
    stderr fails instead of breaking the sweep."""
    if not enabled or not stderr_watched():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return SafeBar.open(tqdm, total=total, unit="run")


def _x0_matrix(model: Model, x0s: Any) -> np.ndarray:
    d = model.agent_dim
    if d > 1 and np.ndim(x0s) == 3:
        a = _array("x0s", x0s, 3)
        if a.shape[1:] != (model.n, d):
            raise _satcons.StateError(f"x0s must have shape (M, {model.n}, {d}) or (M, {model.dim}), got {a.shape}")
        return np.ascontiguousarray(a.reshape(len(a), model.dim))
    a = _array("x0s", x0s, 2)
    if a.shape[1] != model.dim:
        raise _satcons.StateError(f"x0s must have shape (M, {model.dim}), got {a.shape}")
    return a


def _options(model: Model, options: dict, consensus_tol: Any, threads: Any) -> dict:
    """The sweep's settings, each checked before any run starts: the solver
    options by the core (every one, with its default filled in), the rest
    here (the core refuses more threads than it can use)."""
    return dict(options=_satcons._check_options(_given(options), model.dim),
                consensus_tol=_opt_tol("consensus_tol", consensus_tol),
                threads=_opt_count("threads", threads, minimum=1))


def sweep(
    model: Model,
    x0s: ArrayLike,
    t_span: Optional[Sequence[float]] = None,
    *,
    consensus_tol: Optional[float] = None,
    threads: Optional[int] = None,
    progress: bool = True,
    client: Any = None,
    chunk_size: Optional[int] = None,
    **options: Unpack[SolverOptions],
) -> SweepResult:
    """Run ``model`` from every row of ``x0s`` in parallel.

    Results are bitwise identical whatever ``threads`` is, and on Dask the
    same as locally. Each run's verdict is three-way (see
    :class:`SweepResult`).

    Parameters
    ----------
    model : SingleIntegrator or DoubleIntegrator
        The network to run.
    x0s : array_like, shape (M, dim) or (M, n, d)
        One initial state per row; for agents in ``R^d`` each row flat and
        agent-major, or ``(M, n, d)``.
    t_span : (float, float), optional
        Start and end time of every run. Without it every run gets its own
        horizon, from 0 to the cap :func:`simulate` uses for that initial
        state, with the same steady stop; a model without a decay rate (a
        disconnected graph) needs a ``t_span``.
    consensus_tol : float, optional
        The tolerance on each run's final spread; by default a hundred times
        ``atol + rtol * scale``.
    threads : int, optional
        Worker threads (default: one per core).
    progress : bool
        Show a progress bar (when tqdm is installed).
    client : distributed.Client, optional
        Run on Dask, the batch split into chunks of ``chunk_size`` runs.
    chunk_size : int, optional
        Runs per Dask task.
    **options
        Every solver option :func:`simulate` takes (:class:`SolverOptions`,
        defaults in ``sc.default_options()``). Output options have no
        effect: a sweep keeps each run's final state only.

    Returns
    -------
    SweepResult
        One row per initial state.

    Raises
    ------
    OptionError
        A bad option, named, before any run starts.
    StateError
        ``x0s`` not real numbers of shape ``(M, dim)``.
    KeyboardInterrupt
        On Ctrl-C, which stops the runs in progress within about 0.1 s; its
        ``partial_result`` is the :class:`SweepResult` of what ran, with
        ``interrupted=True`` and the runs stopped or never started marked
        ``"interrupted"`` and ``"cancelled"`` (see :attr:`SweepResult.n_finished`).

    Example::

        >>> import numpy as np, satcons as sc
        >>> m = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))
        >>> r = sc.sweep(m, np.array([[0.5, -0.2, 0.1], [5.0, 4.0, 3.0]]), progress=False)
        >>> r.verdict.tolist(), r.agreement()["disagree"]
        (['consensus', 'no consensus'], 0)
    """
    _model(model)
    x = _x0_matrix(model, x0s)
    t = None if t_span is None else _span(t_span)
    kw = _options(model, dict(options), consensus_tol, threads)
    show = _flag("progress", progress)
    chunk = _opt_count("chunk_size", chunk_size, minimum=1)
    if client is not None:
        if not all(hasattr(client, a) for a in ("submit", "gather", "scatter", "cancel")):
            raise _satcons.SatconsError(f"client must be a distributed.Client, got {type(client).__name__}")
        from .dask import sweep_on
        return sweep_on(client, model, x, t, kw, chunk_size=chunk)
    bar = _progress_bar(len(x), show)
    last = [0]

    def tick(done: int) -> None:
        if bar is not None and done > last[0]:
            bar.update(done - last[0])
            last[0] = done

    try:
        return _run_chunk(model, x, t, kw, tick if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()


@dataclass(frozen=True, repr=False)
class DomainResult:
    """A sweep over sampled initial states with the theory's region.

    ``decision_value`` is what the theorem tests per run (``mean x0``,
    ``p . x0`` or ``mean v0``, named by ``decision_name``); ``bounds`` the
    interval in which it predicts consensus. For agents in ``R^d`` it has
    shape ``(M, d)``, one mean per component, and ``bounds`` hold for each
    component (radial saturation: no theorem, the smallest radius).
    """

    sweep: SweepResult
    decision_value: np.ndarray
    decision_name: str
    bounds: Tuple[float, float]
    theorem: Optional[str]
    model: Any
    #: The sampling seed (the caller's, or the fresh one of ``seed=None``):
    #: ``domain_of_attraction(..., seed=d.seed)`` draws the same states.
    seed: Optional[int] = None

    def __repr__(self) -> str:
        if self.theorem is None:
            region = (f"no theorem, so no region is predicted ({self.decision_name} against the levels "
                      f"{self.bounds[0]:g}..{self.bounds[1]:g})")
        else:
            region = (f"Theorem {self.theorem}, consensus predicted for {self.bounds[0]:g} <= {self.decision_name} <= "
                      f"{self.bounds[1]:g}")
        return f"DomainResult({region}; {_summary(self.sweep, self.agreement())})"

    def save(self, path: Any, compress: bool = False) -> None:
        """Writes the sweep (each run's ``x0`` included), the decision values,
        the bounds and the model to ``path`` (``.npz``) or a binary file
        object, read back by
        :func:`satcons.load_result` (see :meth:`SimulationResult.save`: data
        only, no pickle); ``compress=True`` deflates the arrays."""
        from ._io import save

        save(self, path, compress=_flag("compress", compress))

    def _repr_html_(self) -> str:
        from ._repr import domain_html

        return domain_html(self)

    def table(self) -> dict:
        """One column per name, one row per run that ended (interrupted and
        cancelled runs left out): the decision value(s), the prediction,
        the verdict, the time to consensus, the evaluations, the status and
        the initial state as ``x0_0, x0_1, ...`` (``v0_*`` for double
        integrators; ``x0_i_k`` for agents in ``R^d``), so any row can be
        run again. ``satcons domain`` writes this table."""
        sw = self.sweep
        done = ~np.isin(sw.status.astype(str), ["interrupted", "cancelled"])
        value = np.asarray(self.decision_value)
        cols: dict = {}
        if value.ndim == 2:
            for k in range(value.shape[1]):
                cols[f"decision_value_{k}"] = value[:, k]
        else:
            cols["decision_value"] = value
        cols.update({"predicted": sw.predicted, "consensus": sw.consensus.astype(int), "verdict": sw.verdict,
                     "time_to_consensus": sw.time_to_consensus, "nfev": sw.nfev, "status": sw.status})
        m = self.model
        n, d = m.n, getattr(m, "agent_dim", 1)
        if d > 1:
            names = [f"x0_{i}_{k}" for i in range(n) for k in range(d)]
        elif isinstance(m, _satcons.DoubleIntegrator):
            names = [f"x0_{i}" for i in range(n)] + [f"v0_{i}" for i in range(n)]
        else:
            names = [f"x0_{i}" for i in range(n)]
        for k, name in enumerate(names):
            cols[name] = sw.x0[:, k]
        return {k: np.asarray(v)[done] for k, v in cols.items()}

    def to_pandas(self) -> pandas.DataFrame:
        """:meth:`table` as a ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.table())

    def to_xarray(self) -> xarray.Dataset:
        """:meth:`table` as an ``xarray.Dataset`` along the dimension
        ``run``, with the theorem, the bounds, the decision's name and the
        seed as attributes (needs xarray)."""
        import xarray as xr

        attrs = {"theorem": self.theorem or "none", "decision_name": self.decision_name,
                 "bounds": list(self.bounds), "seed": -1 if self.seed is None else self.seed}
        data = {k: ("run", v.astype(str) if v.dtype == object else v) for k, v in self.table().items()}
        return xr.Dataset(data, attrs=attrs)

    def agreement(self, margin: float = 0.0) -> dict:
        """As :meth:`SweepResult.agreement`, ignoring runs within ``margin``
        of the region's boundary (where finite time decides nothing)."""
        lo, hi = self.bounds
        away = (np.abs(self.decision_value - lo) > margin) & (np.abs(self.decision_value - hi) > margin)
        if away.ndim == 2:  # agents in R^d: every component away from the bounds
            away = away.all(axis=1)
        sub = SweepResult(**{f.name: (getattr(self.sweep, f.name)[away]
                                      if isinstance(getattr(self.sweep, f.name), np.ndarray)
                                      else getattr(self.sweep, f.name))
                             for f in fields(SweepResult)})
        out = sub.agreement()
        idx = np.flatnonzero(away)
        out["disagreements"] = idx[out["disagreements"]].tolist()
        return out


def _sample(n_samples: int, dim: int, sampler: str, box: Tuple[float, float], seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = box
    if sampler == "uniform":
        return rng.uniform(lo, hi, size=(n_samples, dim))
    return rng.normal(0.5 * (lo + hi), 0.25 * (hi - lo), size=(n_samples, dim))


def _box(box: Any) -> Tuple[float, float]:
    try:
        pair = list(box) if not isinstance(box, (str, bytes)) else None
    except TypeError:
        pair = None
    if pair is None or len(pair) != 2:
        raise _satcons.SatconsError(f"box must be a pair (lo, hi) of numbers, got {box!r}")
    lo, hi = _float("box[0]", pair[0]), _float("box[1]", pair[1])
    if not lo < hi:
        raise _satcons.SatconsError(f"box = ({lo:g}, {hi:g}) must have lo < hi")
    if not (math.isfinite(lo) and math.isfinite(hi) and math.isfinite(hi - lo)):
        raise _satcons.SatconsError(f"box = ({lo:g}, {hi:g}) must be finite, with hi - lo finite (the samples "
                                    "are drawn across its width)")
    return lo, hi


def _vector_domain(model: Model, res: SweepResult, seed: Optional[int]) -> DomainResult:
    """Agents in ``R^d``: each run's decision value is the point of
    per-component means (``p``-weighted on directed graphs), conserved
    whatever the output map; the bounds are the box every component's
    mean must lie in (componentwise; for the radial map, which no theorem
    covers, the interval of the smallest radius, drawn for reference)."""
    values = [_satcons._decision_values(model, np.ascontiguousarray(x)) for x in res.x0]
    nan = [float("nan")] * model.agent_dim
    c = np.array([nan if v is None else v for v in values], dtype=np.float64).reshape(len(res.x0), model.agent_dim)
    first = predict(model, res.x0[0])
    name = "p . x0" if model.topology.directed else "mean x0"
    return DomainResult(sweep=res, decision_value=c, decision_name=name, bounds=region_bounds(model),
                        theorem=first.theorem, model=model, seed=seed)


#: What a DomainResult's ``decision_name`` may be: the quantity its theorem
#: tests, or the plain mean where nothing is conserved.
DECISION_NAMES = ("mean x0", "p . x0", "mean v0", "mean x0 (not conserved)", "mean v0 (not conserved)")


def region_bounds(model: Model) -> Tuple[float, float]:
    """A DomainResult's ``bounds`` for ``model``: the largest lower and the
    smallest upper saturation bound over the agents (empty, low above high,
    for asymmetric levels that do not overlap), or for the radial map the
    interval of the smallest radius."""
    sat = model.saturation
    if isinstance(sat, _satcons.RadialSaturation):
        r = float(np.min(sat.levels))
        return -r, r
    return (max(sat.bounds(i)[0] for i in range(model.n)), min(sat.bounds(i)[1] for i in range(model.n)))


def _domain(model: Model, res: SweepResult, seed: Optional[int] = None) -> DomainResult:
    if model.agent_dim > 1:
        return _vector_domain(model, res, seed)
    first = predict(model, res.x0[0])
    name = {"5.1": "mean v0", "5.2": "p . x0", "5.2-asym": "p . x0"}.get(first.theorem or "", "mean x0")
    value = np.asarray(res.decision_value, dtype=float)
    if len(value) and np.isnan(value).all():
        # Nothing is conserved (an unbalanced directed schedule, a double
        # integrator on a digraph): the runs are placed at the plain mean
        # of their initial positions, or velocities, which says so.
        double = isinstance(model, _satcons.DoubleIntegrator)
        part = res.x0[:, model.n:] if double else res.x0
        value = part.mean(axis=1)
        name = "mean v0 (not conserved)" if double else "mean x0 (not conserved)"
    return DomainResult(sweep=res, decision_value=value, decision_name=name, bounds=region_bounds(model),
                        theorem=first.theorem, model=model, seed=seed)


def domain_of_attraction(
    model: Model,
    n_samples: int,
    sampler: str = "uniform",
    box: Tuple[float, float] = (-10.0, 10.0),
    seed: Optional[int] = None,
    t_span: Optional[Sequence[float]] = None,
    **sweep_kwargs: Any,
) -> DomainResult:
    """Sample ``n_samples`` initial states in ``box``, run them, and set the
    outcomes against the theorem's region (``|mean x0| <= min s_i`` and kin).

    Parameters
    ----------
    model : SingleIntegrator or DoubleIntegrator
        The network to run.
    n_samples : int
        How many initial states to draw.
    sampler : {"uniform", "normal"}
        Uniform in ``box``, or normal around its middle with a standard
        deviation of a quarter of its width.
    box : (float, float)
        The sampling box for every component.
    seed : int, optional
        The sampling seed (numpy's ``default_rng``); ``None`` draws a fresh
        one, as numpy does. Either way the result keeps it as
        :attr:`DomainResult.seed`, so the same states can be drawn again.
    t_span : (float, float), optional
        As for :func:`sweep`: without it each run has its own horizon.
    **sweep_kwargs
        Everything else :func:`sweep` takes: ``consensus_tol``, ``threads``,
        ``progress``, ``client``, ``chunk_size`` and every solver option.

    Returns
    -------
    DomainResult
        The sweep, each run's decision value and the theorem's bounds;
        undecided runs are counted apart in :meth:`DomainResult.agreement`.

    Raises
    ------
    SatconsError
        A bad sampler, box or size (the samples are held to the memory budget).
    KeyboardInterrupt
        On Ctrl-C, with the :class:`DomainResult` of what ran as ``partial_result``.

    Example::

        >>> import satcons as sc
        >>> m = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))
        >>> d = sc.domain_of_attraction(m, 50, box=(-3, 3), progress=False)
        >>> d.agreement(margin=0.05)["disagree"]
        0
    """
    _model(model)
    n = _count("n_samples", n_samples, minimum=1)
    if sampler not in ("uniform", "normal"):
        raise _satcons.SatconsError(f"unknown sampler {sampler!r} (uniform or normal)")
    lo, hi = _box(box)
    seed = secrets.randbits(63) if seed is None else _count("seed", seed)
    # The samples, their copy for the runner and the results' final states.
    need = 3 * 8 * n * model.dim
    if need > _satcons.memory_budget():
        raise _satcons.SatconsError(
            f"n_samples = {n} of {model.dim} states would need {bytes_text(need)}, above the memory budget of "
            f"{bytes_text(_satcons.memory_budget())} (sc.set_memory_budget)")
    x0s = _sample(n, model.dim, sampler, (lo, hi), seed)
    try:
        res = sweep(model, x0s, t_span, **sweep_kwargs)
    except KeyboardInterrupt as e:
        part = getattr(e, "partial_result", None)
        if isinstance(part, SweepResult):
            e.partial_result = _domain(model, part, seed)
        raise
    return _domain(model, res, seed)
