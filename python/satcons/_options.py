"""The solver options' names and types, for type checkers and readers.

The names, defaults and checks belong to the Rust core (``sc.default_options()``
lists every option with its default); this ``TypedDict`` only tells type
checkers which keyword arguments ``simulate``, ``sweep`` and
``domain_of_attraction`` take, and the test suite holds it to the core's list.
``None`` for any option means its default.
"""

from __future__ import annotations

from typing import Literal, Optional, TypedDict

from numpy.typing import ArrayLike


class SolverOptions(TypedDict, total=False):
    """Solver options by name. Tolerances first, then the groups the core
    keeps them in: step control, output, monitors and limits."""

    #: Relative tolerance.
    rtol: Optional[float]
    #: Absolute tolerance.
    atol: Optional[float]
    #: Per-component relative tolerances (one per state; overrides ``rtol``).
    rtol_vec: Optional[ArrayLike]
    #: Per-component absolute tolerances (one per state; overrides ``atol``).
    atol_vec: Optional[ArrayLike]
    #: The integrator: ``"auto"`` (Dormand–Prince, then the exact linear
    #: propagator once every agent is inside its linear region), ``"dopri5"``,
    #: ``"rkc"`` (stabilised explicit Runge–Kutta–Chebyshev, order 2) or
    #: ``"rodas"`` (the linearly implicit Rosenbrock method RODAS, order 4,
    #: with the model's sparse Jacobian).
    method: Optional[Literal["auto", "dopri5", "rkc", "rodas"]]
    #: Initial step (default: chosen as Hairer's ``hinit`` does).
    first_step: Optional[float]
    #: Largest step (default: the whole span).
    max_step: Optional[float]
    #: Smallest step before the run stops.
    min_step: Optional[float]
    #: Estimate the error of each step that crosses a saturation level
    #: (which Dormand–Prince's embedded estimate does not see) and land on
    #: the crossings whose error exceeds the tolerance (default ``True``).
    locate_kinks: Optional[bool]
    #: How the components' error estimates are combined: ``"max"`` (every
    #: component within its tolerance, the default) or ``"rms"`` (their root
    #: mean square, as Hairer's code and scipy do).
    error_norm: Optional[Literal["max", "rms"]]
    #: Keep the dense output (``res.sol``).
    dense_output: Optional[bool]
    #: Stop once ``||x'||_inf`` has stayed at most this for a while.
    steady_tol: Optional[float]
    #: Evaluate the invariants at every accepted step.
    check_invariants: Optional[bool]
    #: Turn an invariant violation above this into a failed run.
    strict_invariants: Optional[float]
    #: Report the storage function's energy-balance residual.
    energy_balance: Optional[bool]
    #: Run the stiffness test every this many accepted steps (at every step under
    #: ``method="auto"`` where it may switch to RKC).
    stiffness_every: Optional[int]
    #: Largest number of steps.
    max_steps: Optional[int]
    #: Largest memory, in bytes, the stored output may take.
    memory_budget: Optional[int]


#: The options that count something: an integral float (``1e6``, the usual
#: way to write a million) is refused with the integer to write instead
#: (a float is never silently made a count).
_COUNTS = ("max_steps", "stiffness_every", "memory_budget")


def _given(options: dict) -> dict:
    """The options the caller set (``None`` means the default), each name
    checked against the core's list (an unknown one gets the list and the
    closest names); a count written as an integral float (``max_steps=1e6``)
    gets an error that says which integer to write."""
    import difflib

    from . import _satcons

    known = _satcons.default_options()
    out = {}
    for k, v in options.items():
        if k not in known:
            close = difflib.get_close_matches(str(k), list(known), n=2, cutoff=0.6)
            hint = f"; did you mean {' or '.join(close)}?" if close else ""
            raise _satcons.OptionError(f"unknown option {k!r}{hint} (the options: {', '.join(sorted(known))})")
        if v is None:
            continue
        if k in _COUNTS and isinstance(v, float) and v.is_integer() and 0 <= v < 2.0**63:
            raise _satcons.OptionError(f"{k} = {v!r} must be an integer: write {k}={int(v):_}")
        out[k] = v
    return out
