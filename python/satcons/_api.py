"""simulate() and predict(): thin wrappers that shape arguments for the Rust
core and wrap what it returns. No numerics happen here."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from . import _satcons
from ._satcons import SatconsError, StateError

Model = Union[_satcons.SingleIntegrator, _satcons.DoubleIntegrator]


def _vector(name: str, x: Any) -> np.ndarray:
    """A contiguous float64 1-D array, or a SatconsError naming ``name``."""
    try:
        a = np.require(x, dtype=np.float64, requirements=["C", "A"])
    except (TypeError, ValueError) as e:
        raise StateError(f"{name} must be a 1-D array of numbers: {e}") from None
    if a.ndim != 1:
        raise StateError(f"{name} must be 1-D, got shape {a.shape}")
    return a


def _float(name: str, v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        raise _satcons.OptionError(f"{name} must be a number, got {v!r}") from None


def _opt_float(name: str, v: Any) -> Optional[float]:
    return None if v is None else _float(name, v)


def _span(t_span: Any) -> Tuple[float, float]:
    try:
        t0, t1 = (float(v) for v in t_span)
    except (TypeError, ValueError):
        raise SatconsError(f"t_span must be a pair (t0, t1) of numbers, got {t_span!r}") from None
    return t0, t1


@dataclass(slots=True)
class SimulationResult:
    """The outcome of :func:`simulate`, after ``scipy.integrate.solve_ivp``.

    ``t`` has shape ``(K,)`` and ``y`` shape ``(dim, K)``; ``sol`` is a callable
    dense output when ``dense_output=True``. A run that stopped early
    (``success`` false) keeps everything it computed up to ``t_final``.
    """

    t: np.ndarray
    y: np.ndarray
    t_final: float
    x_final: np.ndarray
    nfev: int
    nstep: int
    naccept: int
    nreject: int
    nbreakpoints: int
    nkinks: int
    nstiff: int
    status: str
    message: str
    success: bool
    invariants: dict
    warnings: list
    sol: Optional[Any]
    model: Any = field(repr=False)
    x0: Optional[np.ndarray] = field(default=None, repr=False)
    t_span: Optional[Tuple[float, float]] = None

    @property
    def final(self) -> np.ndarray:
        """The state at the end of the run (``y[:, -1]`` when every step is output)."""
        return self.x_final

    def spread(self) -> float:
        """``max - min`` of the final positions (and velocities, double integrators)."""
        return _satcons._spread(self.model, self.x_final)

    def decision_quantity(self) -> Optional[float]:
        """``p . x`` (``mean x`` on undirected graphs) or ``mean v`` at the final
        time: what the predicted decision value refers to."""
        return _satcons._decision_quantity(self.model, self.x_final)

    def consensus(self, tol: float = 1e-6) -> bool:
        """Whether the agents agree to within ``tol`` at the final time."""
        return self.spread() <= tol


@dataclass(frozen=True)
class Prediction:
    """What the paper's theory says for a model and initial state.

    ``theorem`` is ``"3.1"``, ``"4.1"``, ``"4.2"``, ``"5.1"``, ``"5.2"``,
    ``"3.1-asym"`` or ``None``; ``consensus`` is ``None`` when no result
    applies; ``limit`` holds closed-form limits with NaN where the theory
    leaves an agent open.
    """

    theorem: Optional[str]
    consensus: Optional[bool]
    decision_value: Optional[float]
    limit: Optional[np.ndarray]
    reason: str


def simulate(
    model: Model,
    x0: Sequence[float],
    t_span: Tuple[float, float] = (0.0, 50.0),
    rtol: float = 1e-6,
    atol: float = 1e-9,
    t_eval: Optional[Sequence[float]] = None,
    dense_output: bool = False,
    max_steps: int = 10**6,
    steady_tol: Optional[float] = None,
    locate_kinks: Optional[bool] = None,
    first_step: Optional[float] = None,
    max_step: Optional[float] = None,
    strict_invariants: Optional[float] = None,
    energy_balance: bool = False,
    memory_budget: Optional[int] = None,
) -> SimulationResult:
    """Integrate ``model`` from ``x0`` over ``t_span`` with adaptive Dormand–Prince 5(4).

    The GIL is released for the whole integration. Segment boundaries of a
    schedule are hit exactly; ``locate_kinks`` (default chosen from the
    project's work-precision measurements) restarts steps at saturation kinks.
    ``steady_tol`` stops once ``||x'||_inf <= steady_tol``; ``strict_invariants``
    turns an invariant violation above it into a failed run.

    Example::

        >>> import satcons as sc
        >>> m = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))
        >>> res = sc.simulate(m, [3, -2, 0.5, 1, -1.5, 0.2], t_span=(0, 60))
        >>> res.success, res.consensus(1e-4)
        (True, True)
    """
    x = _vector("x0", x0)
    t0, t1 = _span(t_span)
    te = None if t_eval is None else _vector("t_eval", t_eval)
    if not isinstance(max_steps, (int, np.integer)) or max_steps < 0:
        raise _satcons.OptionError(f"max_steps must be a non-negative integer, got {max_steps!r}")
    d = _satcons._simulate(
        model, x, t0, t1, _float("rtol", rtol), _float("atol", atol), te, bool(dense_output),
        int(max_steps), _opt_float("steady_tol", steady_tol), locate_kinks,
        _opt_float("first_step", first_step), _opt_float("max_step", max_step),
        _opt_float("strict_invariants", strict_invariants), bool(energy_balance), memory_budget,
    )
    stopped_by = d.pop("interrupt")
    res = SimulationResult(model=model, x0=x, t_span=(t0, t1), **d)
    if stopped_by is not None:
        stopped_by.partial_result = res
        raise stopped_by
    return res


def predict(model: Model, x0: Sequence[float]) -> Prediction:
    """What the paper's theorems predict for ``model`` started at ``x0``.

    Example::

        >>> import satcons as sc
        >>> m = sc.SingleIntegrator(sc.Graph.path(3), sc.Saturation([1.0, 2.0, 3.0]))
        >>> p = sc.predict(m, [3.0, 2.0, 1.0])
        >>> p.theorem, p.consensus, p.limit.tolist()
        ('3.1', False, [4.0, 1.0, 1.0])
    """
    return Prediction(**_satcons._predict(model, _vector("x0", x0)))
