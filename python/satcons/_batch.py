"""One batch on the Rust runner and its result, :class:`SweepResult`: what
:func:`satcons.sweep` runs locally and what each Dask task runs."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any, Dict, Optional, Sequence, Tuple

import numpy as np

from . import _satcons
from ._api import Model

if TYPE_CHECKING:
    import pandas
    import xarray

_VERDICTS = ("consensus", "no consensus", "undecided")


def _counts(col: np.ndarray, names: Sequence[str] = ()) -> dict:
    """``{value: count}`` for a column of strings, ``names`` first (even at 0)."""
    out = {k: 0 for k in names}
    vals, counts = np.unique(np.asarray(col, dtype=str), return_counts=True) if len(col) else ([], [])
    for v, c in zip(vals, counts):
        out[str(v)] = int(c)
    return out


def _summary(res: "SweepResult", agreement: dict) -> str:
    v = ", ".join(f"{k}: {c}" for k, c in _counts(res.verdict, _VERDICTS).items())
    st = ", ".join(f"{k}: {c}" for k, c in _counts(res.status).items())
    a = agreement
    return (f"{len(res)} runs; verdicts {{{v}}}; status {{{st}}}; agreement with the theory {{agree: {a['agree']}, "
            f"disagree: {a['disagree']}, undecided: {a['undecided']}, no prediction: {a['no_prediction']}, "
            f"not finished: {a['not_finished']}}}" + ("; interrupted" if res.interrupted else ""))


@dataclass(frozen=True, repr=False)
class SweepResult:
    """One row per initial state: final states ``(M, dim)`` and outcome columns.

    ``verdict`` is ``"consensus"``, ``"no consensus"`` or ``"undecided"``
    (the spread or the tolerance inside the integration noise band, or the
    spread still shrinking at the end), and ``consensus`` is true where the
    verdict is consensus. ``predicted`` is 1 where the theory predicts consensus, 0 where it
    predicts none, -1 where it does not say. ``time_to_consensus`` is the
    first output time from which the spread stays within the tolerance (NaN
    where never).

    After Ctrl-C (the ``partial_result`` of the ``KeyboardInterrupt`` that
    :func:`sweep` raises) ``interrupted`` is true, runs stopped while they ran
    have status ``"interrupted"`` (and keep the state they reached), and runs
    never started ``"cancelled"`` (NaN states); :attr:`n_finished` counts the
    others.
    """

    x0: np.ndarray
    x_final: np.ndarray
    t_final: np.ndarray
    consensus: np.ndarray
    verdict: np.ndarray
    predicted: np.ndarray
    decision_value: np.ndarray
    time_to_consensus: np.ndarray
    nfev: np.ndarray
    naccept: np.ndarray
    nreject: np.ndarray
    max_linear_drift: np.ndarray
    storage_increase: np.ndarray
    status: np.ndarray
    interrupted: bool = False

    def __len__(self) -> int:
        return len(self.consensus)

    def save(self, path: Any, compress: bool = False) -> None:
        """Writes every column, each run's ``x0`` included, to ``path``
        (``.npz``) or a binary file object, read back by
        :func:`satcons.load_result` (see :meth:`SimulationResult.save`: data
        only, no pickle); ``compress=True`` deflates the arrays."""
        from ._api import _flag
        from ._io import save

        save(self, path, compress=_flag("compress", compress))

    def _columns(self) -> Dict[str, np.ndarray]:
        """The one-entry-per-run fields, in the class's order (``x0``,
        ``x_final`` and ``interrupted`` left out)."""
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.name not in ("x0", "x_final", "interrupted")}

    def to_pandas(self) -> pandas.DataFrame:
        """One row per run, in the order of the ``x0s`` given to
        :func:`sweep` (the index, named ``run``, is the row of ``x0s``;
        interrupted and cancelled runs are kept, their ``status`` says so):
        the outcome columns ``t_final``, ``consensus``, ``verdict``,
        ``predicted``, ``decision_value``, ``time_to_consensus``, the
        statistics, the invariant drifts and ``status``, then the initial
        state as ``x0_0, x0_1, ...``, one column per component of the state
        vector (for a double integrator the positions, then the velocities;
        :meth:`DomainResult.to_pandas`, which knows the model, names them by
        agent). Needs pandas (the ``pandas`` extra)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("SweepResult.to_pandas needs pandas: pip install 'satcons[pandas]' (or pandas)") from None
        cols: Dict[str, Any] = dict(self._columns())
        for k in range(self.x0.shape[1]):
            cols[f"x0_{k}"] = self.x0[:, k]
        return pd.DataFrame(cols, index=pd.RangeIndex(len(self), name="run"))

    def to_xarray(self) -> xarray.Dataset:
        """The runs as an ``xarray.Dataset`` along the dimension ``run``
        (the row of ``x0s``): every column of :meth:`to_pandas` (``verdict``
        and ``status`` as strings, so that the dataset can be written with
        ``to_netcdf``), the initial and final states as ``x0`` and
        ``x_final`` of dimensions ``("run", "state")``, and ``interrupted``
        (0 or 1) as an attribute. Needs xarray (``pip install
        'satcons[xarray]'``)."""
        try:
            import xarray as xr
        except ImportError:
            raise ImportError("SweepResult.to_xarray needs xarray: pip install 'satcons[xarray]'") from None
        data: Dict[str, Any] = {k: ("run", v.astype(str) if v.dtype == object else v)
                                for k, v in self._columns().items()}
        data["x0"] = (("run", "state"), self.x0)
        data["x_final"] = (("run", "state"), self.x_final)
        return xr.Dataset(data, coords={"run": np.arange(len(self)), "state": np.arange(self.x0.shape[1])},
                          attrs={"interrupted": int(self.interrupted)})

    def __repr__(self) -> str:
        return f"SweepResult({_summary(self, self.agreement())})"

    def _repr_html_(self) -> str:
        from ._repr import sweep_html

        return sweep_html(self)

    @property
    def n_finished(self) -> int:
        """Runs that ended on their own (whatever their status): neither
        interrupted nor cancelled."""
        return len(self) - self.n_interrupted - self.n_cancelled

    @property
    def n_interrupted(self) -> int:
        """Runs stopped by Ctrl-C while they ran (status ``"interrupted"``)."""
        return int((self.status == "interrupted").sum())

    @property
    def n_cancelled(self) -> int:
        """Runs never started because of Ctrl-C (status ``"cancelled"``)."""
        return int((self.status == "cancelled").sum())

    def agreement(self) -> dict:
        """Counts of runs where prediction and observation agree, and the
        indices where they disagree. Only decided runs (verdict consensus or
        no consensus) are compared; undecided runs, runs with no prediction
        and runs that did not finish are counted apart (``undecided`` counts
        the finished, predicted runs whose verdict is undecided)."""
        finished = (self.status == "finished") | (self.status == "steady_state")
        predicted = (self.predicted >= 0) & finished
        decided = self.verdict != "undecided"
        known = predicted & decided
        agree = known & (self.consensus == (self.predicted == 1))
        disagree = known & ~agree
        return {
            "agree": int(agree.sum()),
            "disagree": int(disagree.sum()),
            "undecided": int((predicted & ~decided).sum()),
            "no_prediction": int(((self.predicted < 0) & finished).sum()),
            "not_finished": int((~finished).sum()),
            "disagreements": np.flatnonzero(disagree).tolist(),
        }

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SweepResult):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, f.name), getattr(other, f.name), equal_nan=f.name not in ("status", "verdict"))
            if isinstance(getattr(self, f.name), np.ndarray) and getattr(self, f.name).dtype.kind == "f"
            else np.array_equal(getattr(self, f.name), getattr(other, f.name))
            for f in fields(self)
        )

    @staticmethod
    def concat(parts: Sequence["SweepResult"]) -> "SweepResult":
        """Joins the results ``parts`` of consecutive chunks, in order."""
        cols = {}
        for f in fields(SweepResult):
            if f.name == "interrupted":
                cols[f.name] = any(p.interrupted for p in parts)
            else:
                cols[f.name] = np.concatenate([getattr(p, f.name) for p in parts])
        return SweepResult(**cols)


def _run_chunk(model: Model, x0s: np.ndarray, t_span: Optional[Tuple[float, float]], kw: dict,
               progress: Any = None) -> SweepResult:
    """One batch on the Rust runner. Ctrl-C raises the signal's exception
    with the :class:`SweepResult` of what ran as ``partial_result``."""
    # Dask may hand a chunk over as an unaligned view of its message buffer;
    # the Rust side needs aligned, C-contiguous memory.
    x0s = np.require(x0s, dtype=np.float64, requirements=["C", "A"])
    span = (0.0, None) if t_span is None else (t_span[0], t_span[1])
    d = _satcons._sweep(model, x0s, span, kw, progress)
    stopped_by = d.pop("interrupt")
    d["status"] = np.asarray(d["status"], dtype=object)
    d["verdict"] = np.asarray(d["verdict"], dtype=object)
    res = SweepResult(x0=x0s, **d)
    if stopped_by is not None:
        stopped_by.partial_result = res
        raise stopped_by
    return res


def _not_run(x0s: np.ndarray) -> SweepResult:
    """Rows of a sweep that never started, as a cancelled sweep returns them."""
    m, dim = x0s.shape
    nan = np.full(m, np.nan)
    zeros = np.zeros(m, dtype=np.int64)
    return SweepResult(x0=x0s, x_final=np.full((m, dim), np.nan), t_final=nan, consensus=np.zeros(m, dtype=bool),
                       verdict=np.full(m, "undecided", dtype=object), predicted=np.full(m, -1, dtype=np.int8), decision_value=nan, time_to_consensus=nan,
                       nfev=zeros, naccept=zeros, nreject=zeros, max_linear_drift=np.zeros(m),
                       storage_increase=np.zeros(m), status=np.full(m, "cancelled", dtype=object),
                       interrupted=True)
