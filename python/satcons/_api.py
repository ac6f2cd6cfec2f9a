"""simulate() and predict(): thin wrappers that shape arguments for the Rust
core and wrap what it returns. No numerics happen here."""

from __future__ import annotations

import importlib
import sys
import time
import warnings
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _satcons
from ._options import SolverOptions, _given
from ._progress import SafeBar, counting_from, stderr_watched
from ._repr import bytes_text
from ._satcons import SatconsError, StateError

if TYPE_CHECKING:
    import xarray
    from typing_extensions import Unpack

    from ._convergence import ConvergenceReport

Model = Union[_satcons.SingleIntegrator, _satcons.DoubleIntegrator]


# Argument checks. Each argument is checked once, here, and strictly: a value
# of the wrong kind is an error naming the argument, never coerced (the
# string 'no' is not False, 2.7 steps are not 2, True is not 1.0).

#: The largest count an argument may hold (the core counts in 64 bits).
_MAX_COUNT = 2**63 - 1


def _type(v: Any) -> str:
    return type(v).__name__


def _is_bool(v: Any) -> bool:
    return isinstance(v, (bool, np.bool_))


def _is_int(v: Any) -> bool:
    return isinstance(v, (int, np.integer)) and not _is_bool(v)


def _is_real(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not _is_bool(v)


def _flag(name: str, v: Any) -> bool:
    """``True`` or ``False`` (a numpy bool too), nothing else."""
    if not _is_bool(v):
        raise _satcons.OptionError(f"{name} must be True or False, got {_type(v)} ({v!r})")
    return bool(v)


def _opt_flag(name: str, v: Any) -> Optional[bool]:
    return None if v is None else _flag(name, v)


def _count(name: str, v: Any, minimum: int = 0, maximum: int = _MAX_COUNT) -> int:
    """An integer in ``[minimum, maximum]`` (a Python or numpy integer; not a
    bool, a float or a string)."""
    if not _is_int(v):
        raise _satcons.OptionError(f"{name} must be an integer, got {_type(v)} ({v!r})")
    k = int(v)
    if k < minimum:
        what = "non-negative" if minimum == 0 else f">= {minimum}"
        raise _satcons.OptionError(f"{name} must be {what}, got {k}")
    if k > maximum:
        raise _satcons.OptionError(f"{name} = {k} is too large (at most {maximum})")
    return k


def _opt_count(name: str, v: Any, minimum: int = 0, maximum: int = _MAX_COUNT) -> Optional[int]:
    return None if v is None else _count(name, v, minimum, maximum)


def _float(name: str, v: Any) -> float:
    """A finite real number (a Python or numpy integer or float; not a bool
    or a string)."""
    if not _is_real(v):
        raise _satcons.OptionError(f"{name} must be a number, got {_type(v)} ({v!r})")
    f = float(v)
    if not np.isfinite(f):
        raise _satcons.OptionError(f"{name} must be finite, got {f}")
    return f


def _opt_float(name: str, v: Any) -> Optional[float]:
    return None if v is None else _float(name, v)


def _model(v: Any) -> Any:
    if not isinstance(v, (_satcons.SingleIntegrator, _satcons.DoubleIntegrator)):
        raise SatconsError(f"model must be a sc.SingleIntegrator or sc.DoubleIntegrator, got {_type(v)}")
    return v


def _array(name: str, x: Any, ndim: int) -> np.ndarray:
    """A C-contiguous float64 array of ``ndim`` dimensions from real numbers
    only (bools, complex numbers, strings and objects are refused, not cast)."""
    if isinstance(x, (str, bytes)):
        raise StateError(f"{name} must be an array of numbers, got {_type(x)}")
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as e:
        raise StateError(f"{name} must be an array of numbers: {e}") from None
    if a.dtype.kind not in "iuf":
        if a.dtype.kind == "O" and a.size:
            # A list mixing numpy and Python scalars; each must be real.
            bad = [v for v in a.flat if not _is_real(v)]
            if bad:
                raise StateError(f"{name} must hold real numbers, got {_type(bad[0])} ({bad[0]!r})")
        elif not (a.size == 0 and a.dtype.kind == "O"):
            raise StateError(f"{name} must hold real numbers, got an array of dtype {a.dtype}")
    if a.ndim != ndim:
        raise StateError(f"{name} must be {ndim}-D, got shape {a.shape}")
    if not (a.dtype == np.float64 and a.flags.c_contiguous):
        # A broadcast or strided view costs nothing until it is copied.
        need = a.size * 8
        if need > _satcons.memory_budget():
            raise SatconsError(
                f"{name} has {a.size} entries: {bytes_text(need)} as a float64 copy, above the "
                f"memory budget of {bytes_text(_satcons.memory_budget())} (sc.set_memory_budget)"
            )
    try:
        f = a.astype(np.float64, copy=False)
    except (OverflowError, TypeError, ValueError) as e:
        raise StateError(f"{name} must hold numbers that fit a float64: {e}") from None
    return np.require(f, requirements=["C", "A"])


def _vector(name: str, x: Any) -> np.ndarray:
    """A contiguous float64 1-D array, or a SatconsError naming ``name``."""
    return _array(name, x, 1)


def _state(model: Any, name: str, x: Any) -> np.ndarray:
    """A state of ``model`` as the flat float64 vector the core takes.

    Scalar agents: a 1-D array of ``model.dim`` entries, as always. Agents
    in ``R^d`` (``model.agent_dim = d > 1``): shape ``(n, d)``, or flat
    ``(n * d,)`` in agent-major order (``x[i * d + k]``); any other shape is
    a ``StateError`` naming it.
    """
    d = getattr(model, "agent_dim", 1)
    if d == 1:
        return _vector(name, x)
    n = model.n
    want = f"agents in R^{d}: give shape ({n}, {d}), or flat ({n * d},) in agent-major order"
    try:
        nd = np.ndim(x) if not isinstance(x, (str, bytes)) else 1
    except (TypeError, ValueError):
        nd = 1  # ragged input: let the array check name it
    if nd == 2:
        a = _array(name, x, 2)
        if a.shape != (n, d):
            raise StateError(f"{name} has shape {a.shape}; {want}")
        return np.ascontiguousarray(a.reshape(-1))
    if nd != 1:
        raise StateError(f"{name} has shape {np.shape(x)}; {want}")
    a = _array(name, x, 1)
    if a.shape != (n * d,):
        raise StateError(f"{name} has shape {a.shape}; {want}")
    return a


def _span(t_span: Any) -> Tuple[float, float]:
    try:
        pair = list(t_span) if not isinstance(t_span, (str, bytes)) else None
    except TypeError:
        pair = None
    if pair is None or len(pair) != 2 or not all(_is_real(v) for v in pair):
        raise SatconsError(f"t_span must be a pair (t0, t1) of numbers, got {t_span!r}")
    t0, t1 = float(pair[0]), float(pair[1])
    if not (np.isfinite(t0) and np.isfinite(t1)):
        raise SatconsError(f"t_span = ({t0}, {t1}) must be finite")
    return t0, t1


def _opt_tol(name: str, v: Any) -> Optional[float]:
    """``None`` or a positive finite number, else an ``OptionError`` naming ``name``."""
    if v is None:
        return None
    f = _float(name, v)
    if not f > 0:
        raise _satcons.OptionError(f"{name} must be positive, got {f}")
    return f


class Verdict(str, Enum):
    """One of three answers to "did the agents agree?".

    ``bool(v)`` is true only for :attr:`CONSENSUS`; :attr:`UNDECIDED` means the
    run cannot tell (the spread or the tolerance lies inside the integration
    noise band, or the spread was still shrinking when the run ended).
    """

    CONSENSUS = "consensus"
    NO_CONSENSUS = "no consensus"
    UNDECIDED = "undecided"

    def __bool__(self) -> bool:
        return self is Verdict.CONSENSUS

    def __repr__(self) -> str:
        return f"Verdict.{self.name}"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Judgement:
    """A verdict with the numbers behind it (see :meth:`SimulationResult.verdict`).

    ``noise`` is the integration noise band (ten times ``atol + rtol * scale``),
    ``rate`` how fast the spread fell over the last tenth of the run
    (``-d ln(spread)/dt``), ``time_needed`` the time still needed to reach
    ``tol`` at that rate when the run ended while still shrinking.
    """

    verdict: Verdict
    spread: float
    tol: float
    noise: float
    rate: float
    time_needed: Optional[float]
    reason: str

    @staticmethod
    def _of(d: dict) -> "Judgement":
        d = dict(d)
        d["verdict"] = Verdict(d["verdict"])
        return Judgement(**d)


def _label_array(labels: Sequence[Any]) -> np.ndarray:
    """Agent labels as a 1-D array: of their own dtype when all are strings
    or all integers, else of objects (tuples stay tuples)."""
    if all(isinstance(v, str) for v in labels) or all(_is_int(v) for v in labels):
        return np.asarray(labels)
    out = np.empty(len(labels), dtype=object)
    for i, v in enumerate(labels):
        out[i] = v
    return out


@dataclass(slots=True, repr=False)
class SimulationResult:
    """The outcome of :func:`simulate`, after ``scipy.integrate.solve_ivp``.

    ``t`` has shape ``(K,)`` and ``y`` shape ``(dim, K)``; ``sol`` is a callable
    dense output when ``dense_output=True``. For agents in ``R^d`` the state
    is flat and agent-major (``y[i * d + k]``, ``x_final[i * d + k]``);
    :attr:`x` gives it as ``(K, n, d)``. A run that stopped early
    (``success`` false) keeps everything it computed up to ``t_final``.
    ``settled`` is true exactly when the run's verdict is decided
    (consensus or no consensus); when it is undecided, ``warnings`` says why
    and what would decide it (a longer run, with the time still needed, or
    tighter tolerances).
    """

    t: NDArray[np.float64]
    y: NDArray[np.float64]
    t_final: float
    x_final: NDArray[np.float64]
    nfev: int
    nstep: int
    naccept: int
    nreject: int
    nbreakpoints: int
    nkinks: int
    nstiff: int
    #: Steps of the exact linear propagator (counted in ``nstep`` too).
    nlinear: int
    #: Products with the linear operator those steps took, and RODAS's
    #: sweeps over its Jacobian on short steps (not in ``nfev``).
    nmatvec: int
    #: What integrated the run, in words (``"dopri5"``, ``"rkc"``, ``"rodas"``,
    #: ``"dopri5, then the exact linear propagator from t = ..."``, or
    #: ``"dopri5, then rkc from t = ..., then the exact linear propagator
    #: from t = ..."``; each change in time order, including a return to
    #: ``dopri5`` where a schedule segment leaves the propagator).
    method: str
    #: When the run first handed over to the exact linear propagator, if it did.
    linear_from: Optional[float]
    status: str
    message: str
    success: bool
    invariants: Dict[str, float]
    warnings: List[str]
    sol: Optional[_satcons.DenseSolution]
    model: Any = field(repr=False)
    x0: Optional[NDArray[np.float64]] = field(default=None, repr=False)
    t_span: Optional[Tuple[float, float]] = None
    settled: bool = True
    #: Every solver option the run used (see ``sc.default_options()``).
    options: Dict[str, Any] = field(default_factory=dict, repr=False)
    #: Jacobian evaluations of the implicit method (0 for the explicit ones).
    njev: int = 0
    #: LU factorisations of the implicit method's matrix (0 for the explicit ones).
    nlu: int = 0
    #: Accepted steps whose saturation crossings had their leading error
    #: removed (one more evaluation each, counted in ``nfev``).
    ncorrected: int = 0

    def __repr__(self) -> str:
        j = self.verdict()
        span = "" if self.t_span is None else f", t_span=({self.t_span[0]:g}, {self.t_span[1]:g})"
        warn = f", {len(self.warnings)} warning(s)" if self.warnings else ""
        return (f"SimulationResult(status={self.status!r}, success={self.success}, t_final={self.t_final:.6g}"
                f"{span}, nfev={self.nfev}, verdict={j.verdict.value!r}, spread={j.spread:.3e}, "
                f"settled={self.settled}{warn}, dim={self.x_final.shape[0]}, steps={len(self.t)})")

    def save(self, path: Any, compress: bool = False) -> None:
        """Writes the whole result to ``path`` (ending in ``.npz``, or with no
        suffix to have ``.npz`` added; another suffix, or a folder, is a
        ``SatconsError``) or to a binary file object such as ``io.BytesIO``
        (written from its position and left open, as ``np.savez`` does),
        read back by :func:`satcons.load_result`: ``t``, ``y``, the
        statistics, status, message, warnings, invariants, options, the model
        (with its agent labels) and the dense output. Arrays go in as arrays,
        the rest as JSON text, never as a pickle, so loading a file runs no
        code from it. ``compress=True`` deflates the arrays.

        A path is written as a regular file only: an existing file is
        overwritten, but a symlink there (dangling or not) is refused, never
        written through, and so is a FIFO, folder or device.

        Example::

            >>> import os, tempfile, satcons as sc
            >>> m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
            >>> res = sc.simulate(m, [1.0, -1.0, 0.5, 0.0], dense_output=True)
            >>> path = os.path.join(tempfile.mkdtemp(), "ring.npz")
            >>> res.save(path)
            >>> back = sc.load_result(path)
            >>> bool((back.y == res.y).all()), bool((back.sol(0.7) == res.sol(0.7)).all())
            (True, True)
        """
        from ._io import save

        save(self, path, compress=_flag("compress", compress))

    def to_xarray(self) -> "xarray.Dataset":
        """The trajectory as an ``xarray.Dataset`` with dimensions ``time``
        and ``agent`` (the agent labels as coordinates when the model has
        them; labels that are neither all strings nor all integers, such as
        networkx's ``(i, j)`` grid nodes, as their text, so that the dataset
        can be written with ``to_netcdf``): ``x`` (and ``v`` for double integrators), the initial state as
        ``x0`` (``v0``), and the status, message, statistics, invariants and
        options as attributes. Needs xarray (``pip install 'satcons[xarray]'``).
        """
        try:
            import xarray as xr
        except ImportError:
            raise ImportError("SimulationResult.to_xarray needs xarray: pip install 'satcons[xarray]'") from None
        import json

        n = self.model.n
        labels = getattr(self.model, "labels", None)
        agent = np.arange(n) if labels is None else _label_array(labels)
        if agent.dtype == object:
            # Tuples (networkx's grid nodes) and mixed labels cannot be
            # written to netCDF: the coordinate holds their text, and
            # model.labels the labels themselves.
            agent = np.asarray([str(v) for v in labels])
        double = isinstance(self.model, _satcons.DoubleIntegrator)
        d = getattr(self.model, "agent_dim", 1)
        data: Dict[str, Any] = {"x": (("time", "agent"), self.y[:n].T)}
        if d > 1:
            data = {"x": (("time", "agent", "component"), self.x)}
        if double:
            data["v"] = (("time", "agent"), self.y[n:].T)
        if self.x0 is not None and d > 1:
            data["x0"] = (("agent", "component"), self.x0.reshape(n, d))
        elif self.x0 is not None:
            data["x0"] = (("agent",), self.x0[:n])
            if double:
                data["v0"] = (("agent",), self.x0[n:])
        attrs = {"model": type(self.model).__name__, "status": self.status, "message": self.message,
                 "success": int(self.success), "settled": int(self.settled), "t_final": self.t_final,
                 "nfev": self.nfev, "nstep": self.nstep, "naccept": self.naccept, "nreject": self.nreject,
                 "nbreakpoints": self.nbreakpoints, "nkinks": self.nkinks, "nstiff": self.nstiff,
                 "njev": self.njev, "nlu": self.nlu, "ncorrected": self.ncorrected,
                 "warnings": "\n".join(self.warnings),
                 "invariants": json.dumps(self.invariants, default=float),
                 "options": json.dumps(self.options, default=lambda v: np.asarray(v).tolist())}
        if self.t_span is not None:
            attrs["t_span"] = list(self.t_span)
        return xr.Dataset(data, coords={"time": self.t, "agent": agent}, attrs=attrs)

    def _repr_html_(self) -> str:
        from ._repr import result_html

        return result_html(self)

    @property
    def x(self) -> NDArray[np.float64]:
        """The positions over time: shape ``(K, n)`` for scalar agents (the
        first ``n`` rows of ``y``, transposed), ``(K, n, d)`` for agents in
        ``R^d`` (``x[t, i, k]`` is component ``k`` of agent ``i``)."""
        n, d = self.model.n, getattr(self.model, "agent_dim", 1)
        if d == 1:
            return self.y[:n].T
        return self.y.T.reshape(len(self.t), n, d)

    def spread(self) -> float:
        """``max - min`` of the final positions (and velocities, double
        integrators); for agents in ``R^d``, the largest such spread of one
        component."""
        return _satcons._spread(self.model, self.x_final)

    def decision_value(self) -> Optional[float]:
        """``p . x`` (``mean x`` on undirected graphs) or ``mean v`` at the final
        time: the conserved quantity the predicted decision value is."""
        return _satcons._decision_value(self.model, self.x_final)

    def decision_values(self) -> Optional[NDArray[np.float64]]:
        """For agents in ``R^d``: the ``p``-weighted mean of each component
        at the final time (``mean`` on undirected graphs), conserved
        whatever the output map; ``None`` for scalar agents."""
        v = _satcons._decision_values(self.model, self.x_final)
        return None if v is None else np.array(v, dtype=np.float64)

    def verdict(self, tol: Optional[float] = None) -> Judgement:
        """The verdict on the run, with its numbers and a reason.

        ``tol`` is the consensus tolerance on the final spread; by default a
        hundred times ``atol + rtol * scale``, ten times above the
        integration noise band, with ``scale`` that of the spread (the final
        spread; for double integrators also the largest ``|v_i|``), never
        the state's offset. A ``tol`` inside the noise band, or the default
        one at ``rtol >= 5e-3`` (where it is half the spread or more), gives
        an undecided verdict for spreads it cannot resolve. Double
        integrators are judged over periods of their slowest mode (see the
        reason).
        """
        tol = _opt_tol("tol", tol)
        y = np.ascontiguousarray(self.y.T, dtype=np.float64)
        t = np.ascontiguousarray(self.t, dtype=np.float64)
        o = self.options or _satcons.default_options()
        return Judgement._of(_satcons._judge(self.model, t, y, (o["rtol"], o["atol"]), tol,
                                            self.status == "steady_state"))

    def consensus(self, tol: Optional[float] = None) -> Verdict:
        """:attr:`Verdict.CONSENSUS`, :attr:`Verdict.NO_CONSENSUS` or
        :attr:`Verdict.UNDECIDED` (see :meth:`verdict`, which ``tol`` is
        passed to); ``bool()`` of it is true only for consensus."""
        return self.verdict(tol).verdict

    def convergence(self, eps: Any = None, floor: Optional[float] = None, reference: bool = True) -> "ConvergenceReport":
        """How fast the run agreed, from its samples: the time to each
        ``eps``, ``T_lin``, the saturated phase and the fitted rate beside
        ``lambda_2`` (docs/convergence.md).

        Parameters
        ----------
        eps : float or sequence of float, optional
            The spreads to time (default 1e-1, 1e-2, 1e-3, 1e-4, 1e-6).
        floor : float, optional
            Spreads at or below it are left out of the rate fit.
        reference : bool
            Compute the theory's rate (``lambda_2``, ``Re lambda_2``...).

        Returns
        -------
        ConvergenceReport
            As :func:`satcons.convergence`.
        """
        from ._convergence import convergence

        return convergence(self, eps=eps, floor=floor, reference=reference)


#: Every theorem a :class:`Prediction` can name (the core's ``Theorem::label``).
THEOREMS = ("3.1", "4.1", "4.2", "5.1", "5.2", "3.1-asym", "5.2-asym")


@dataclass(frozen=True, repr=False)
class Prediction:
    """What the paper's theory says for a model and initial state.

    ``theorem`` is one of :data:`THEOREMS` (``"3.1"``, ``"4.1"``, ``"4.2"``,
    ``"5.1"``, ``"5.2"``, ``"3.1-asym"``, ``"5.2-asym"``) or ``None``; ``consensus`` is ``None`` when no result
    applies; ``limit`` holds closed-form limits with NaN where the theory
    leaves an agent open.

    For agents in ``R^d`` with a componentwise saturation the theorems hold
    per component: ``components`` holds one prediction per component (its
    ``decision_value`` the ``p``-weighted mean of that component), and the
    whole prediction says consensus when every component does, none when
    one does not; ``limit`` then has shape ``(n, d)`` and
    ``decision_value`` is ``None`` (see :attr:`decision_values`). For the
    radial saturation no theorem applies (``theorem`` and ``consensus``
    are ``None``, ``reason`` says why).
    """

    theorem: Optional[str]
    consensus: Optional[bool]
    decision_value: Optional[float]
    limit: Optional[NDArray[np.float64]]
    reason: str
    components: Optional[List["Prediction"]] = None

    @property
    def decision_values(self) -> Optional[NDArray[np.float64]]:
        """The per-component decision values (agents in ``R^d`` with a
        componentwise saturation), ``None`` otherwise or where one is
        unknown."""
        if self.components is None:
            return None
        vals = [c.decision_value for c in self.components]
        if any(v is None for v in vals):
            return None
        return np.array(vals, dtype=np.float64)

    def __repr__(self) -> str:
        from ._repr import prediction_repr

        return prediction_repr(self)

    def _repr_html_(self) -> str:
        from ._repr import prediction_html

        return prediction_html(self)


class _RunProgress:
    """The progress bar of one :func:`simulate` call.

    The core calls it with ``(t, t_end)``: once before the run, then with
    the time the integration has reached at most every 0.1 s. In automatic
    mode (``forced is None``) the bar opens only once the run has lasted
    :attr:`DELAY` seconds, and only where someone watches (a terminal, or a
    Jupyter kernel); ``forced=True`` opens it at once, on stderr. A bar
    that opens late starts where the run already is (its first frame shows
    the time reached so far), and its elapsed time counts from the run's
    start, not from when the bar appeared.
    """

    #: Seconds before an automatic bar appears.
    DELAY = 2.0
    #: The clock the delay and the elapsed time are read from.
    clock = staticmethod(time.perf_counter)

    __slots__ = ("forced", "wanted", "start", "t0", "t", "total", "bar")

    def __init__(self, forced: Optional[bool]) -> None:
        self.forced = forced
        self.wanted = forced is not False
        self.start = self.clock()
        self.t0 = 0.0
        self.t = 0.0
        self.total = 0.0
        self.bar: Any = None

    def __call__(self, t: float, t_end: float) -> None:
        try:
            self._report(t, t_end)
        except Exception:  # noqa: BLE001 - a bar never stops the run it decorates
            self.wanted = False
            if self.bar is not None:
                self.bar.off()
                self.bar = None

    def _report(self, t: float, t_end: float) -> None:
        if self.bar is None:
            if self.total == 0.0 and t_end > t:
                self.t0, self.t, self.total = t, t, t_end - t
            elif self.total > 0.0 and t > self.t:
                self.t = t  # where a bar that opens now starts
            if not self.wanted or (self.forced is None and self.clock() - self.start < self.DELAY):
                return
            self.bar = self._open()
            if self.bar is None:
                self.wanted = False
            return
        self._move(t)

    def _open(self) -> Any:
        if sys.stderr is None:
            return None
        jupyter = _in_jupyter()
        if self.forced is None and not (stderr_watched() or jupyter):
            return None
        try:  # tqdm.auto draws a widget in Jupyter
            tqdm = importlib.import_module("tqdm.auto" if jupyter else "tqdm").tqdm
        except ImportError:
            if self.forced:
                warnings.warn("simulate(progress=True) needs tqdm: pip install 'satcons[progress]'", stacklevel=3)
            return None
        bar = SafeBar.open(counting_from(tqdm, self.start, self.clock), total=self.total, initial=self.t - self.t0,
                           desc=self._where(self.t), leave=True, dynamic_ncols=True,
                           bar_format="{desc} {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]")
        return bar if bar is not None and bar.alive else None

    def _where(self, t: float) -> str:
        return f"simulate: t = {t:.6g} / {self.t0 + self.total:.6g}"

    def _move(self, t: float) -> None:
        if t > self.t:
            self.bar.set_description_str(self._where(t), refresh=False)
            self.bar.update(t - self.t)
            self.t = t

    def finish(self, t_final: float, success: bool) -> None:
        """Moves an open bar to where the run ended: the end of the span,
        or the time a steady state stopped it (the bar's end, then)."""
        if self.bar is None:
            return
        if success and self.t0 + self.total != t_final:
            self.total = t_final - self.t0
            self.bar.set_total(self.total)
        self._move(t_final)

    def close(self) -> None:
        """Closes the bar, if one opened (a finished run has moved it to the
        end of the span; an interrupted one leaves it where it stopped)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _in_jupyter() -> bool:
    """Whether this runs in a Jupyter kernel (where tqdm draws a widget)."""
    shell = sys.modules.get("IPython")
    try:
        ip = shell.get_ipython() if shell is not None else None  # type: ignore[attr-defined]
    except Exception:  # an IPython too old or half torn down
        return False
    return ip is not None and hasattr(ip, "kernel")


def simulate(
    model: Model,
    x0: ArrayLike,
    t_span: Optional[Sequence[float]] = None,
    t_eval: Optional[ArrayLike] = None,
    *,
    progress: Optional[bool] = None,
    **options: Unpack[SolverOptions],
) -> SimulationResult:
    """Integrate ``model`` from ``x0`` with adaptive Dormand–Prince 5(4),
    handing over to the exact linear propagator where that is proven.

    Under the default ``method="auto"``, once every agent is inside the
    linear region common to all (where no saturation is active, and which a
    Laplacian flow never leaves) on an undirected graph, the rest of the run
    is ``x' = -L x``, propagated exactly by a Chebyshev expansion of
    ``exp(-h L)`` instead of by stability-limited steps. Where
    Dormand–Prince finds an undirected network stiff before that (its steps
    held at the stability limit while the state still moves), the run goes
    on with the stabilised method ``"rkc"`` (at ``rtol >= 1e-8``).
    ``res.method`` says what stepped the run, and from when.
    ``method="dopri5"`` keeps Dormand–Prince throughout. The GIL is released for the whole integration, and Ctrl-C stops it (the
    ``KeyboardInterrupt`` carries the run so far as ``partial_result``).
    Segment boundaries of a schedule are hit exactly.

    Parameters
    ----------
    model : SingleIntegrator or DoubleIntegrator
        The network to run.
    x0 : array_like, shape (dim,) or (n, d)
        The initial state (positions, then velocities for double
        integrators). Agents in ``R^d`` (``SingleIntegrator(..., dim=d)``):
        shape ``(n, d)``, or flat ``(n * d,)`` in agent-major order.
    t_span : (float, float), optional
        Start and end time. Without it (and without ``t_eval``) the run goes
        from 0 until it settles, ending within a few slowest time constants
        after its verdict is decided (``res.message`` says when), or at a
        cap that follows from the network: ten times
        ``(ln(spread0 / tol) + 1) / rate`` plus the saturated phase
        ``excess / (s * rate)`` (``rate`` the disagreement's decay rate,
        ``lambda_2`` on undirected graphs), with a steady stop at
        ``steady_tol = 0.1 * rate * tol`` unless one is given. A model
        without such a rate (a disconnected graph) needs a ``t_span``.
    t_eval : array_like, optional
        Output times, increasing, inside the span (default: every step).
        Without a ``t_span`` they set it: from 0 (or the first of them, if
        earlier) to the last.
    progress : bool, optional
        A progress bar (tqdm, the ``progress`` extra) driven by how far the
        integration has got towards the end of the span, updated at most
        ten times a second. ``None`` (the default) shows it once a run has
        lasted about 2 s, on a terminal or in Jupyter only, starting at the
        time the run has reached and with its elapsed time counted from the
        run's start; ``True`` shows it from the start wherever stderr goes;
        ``False`` never.
    **options
        Solver options by name (:class:`SolverOptions`; every default is in
        ``sc.default_options()``): the tolerances ``rtol``, ``atol``,
        ``rtol_vec``, ``atol_vec``; the integrator ``method``; step control ``first_step``,
        ``max_step``, ``min_step``, ``locate_kinks``; output
        ``dense_output``; monitors ``steady_tol`` (stop once
        ``||x'||_inf <= steady_tol`` held for a while; raised, with a
        warning, to what the tolerances can resolve), ``check_invariants``,
        ``strict_invariants`` (an invariant violation above it fails the
        run), ``energy_balance``, ``stiffness_every``; limits
        ``max_steps``, ``memory_budget``. ``None`` means the default.

    Returns
    -------
    SimulationResult
        The trajectory, the statistics, the status, the invariants and the
        warnings; ``res.consensus()`` is the verdict. A run whose verdict
        is undecided has ``settled = False`` and a warning saying what would
        decide it.

    Raises
    ------
    OptionError
        An unknown option, an option of the wrong type (a flag must be
        ``True``/``False``, a count an integer; nothing is coerced) or out
        of range, each named.
    StateError
        ``x0`` or ``t_eval`` not real numbers of the right shape.
    SatconsError
        A span the schedule cannot resolve, no horizon without a
        ``t_span``, or an output above the memory budget.

    Example::

        >>> import satcons as sc
        >>> m = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))
        >>> res = sc.simulate(m, [3, -2, 0.5, 1, -1.5, 0.2])
        >>> res.success, res.settled, res.consensus()
        (True, True, Verdict.CONSENSUS)
    """
    _model(model)
    x = _state(model, "x0", x0)
    te = None if t_eval is None else _vector("t_eval", t_eval)
    if t_span is None and te is not None and len(te):
        # Output times without a span: they are the span.
        t_span = (min(0.0, float(te[0])), float(te[-1]))
    t0, t1 = (0.0, None) if t_span is None else _span(t_span)
    bar = _RunProgress(_opt_flag("progress", progress))
    try:
        d = _satcons._simulate(model, x, (t0, t1), te, _given(dict(options)), bar if bar.wanted else None)
        stopped_by = d.pop("interrupt")
        res = SimulationResult(model=model, x0=x, **d)
        if stopped_by is None:
            bar.finish(res.t_final, res.success)
    finally:
        bar.close()
    if stopped_by is not None:
        stopped_by.partial_result = res
        raise stopped_by
    return res


def predict(model: Model, x0: ArrayLike) -> Prediction:
    """What the paper's theorems predict for ``model`` started at ``x0``.

    Parameters
    ----------
    model : SingleIntegrator or DoubleIntegrator
        The network.
    x0 : array_like, shape (dim,) or (n, d)
        The initial state, as for :func:`simulate`.

    Returns
    -------
    Prediction
        The theorem, the verdict, the decision value and the limits; per
        component for agents in ``R^d`` with a componentwise saturation.

    Example::

        >>> import satcons as sc
        >>> m = sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation([1.0, 2.0, 3.0]))
        >>> p = sc.predict(m, [3.0, 2.0, 1.0])
        >>> p.theorem, p.consensus, p.limit.tolist()
        ('3.1', False, [4.0, 1.0, 1.0])
    """
    d = _satcons._predict(_model(model), _state(model, "x0", x0))
    parts = d.pop("components")
    if parts is not None:
        d["components"] = [Prediction(**p) for p in parts]
        if d["limit"] is not None:
            d["limit"] = d["limit"].reshape(model.n, model.agent_dim)
    return Prediction(**d)
