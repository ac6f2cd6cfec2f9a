"""Scenario files (TOML, parsed and checked by the Rust core)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, List, Tuple

import numpy as np

from . import _satcons
from ._api import SimulationResult, simulate


@dataclass(frozen=True)
class Scenario:
    """A checked scenario: model, initial state, span, solver and output settings."""

    path: str
    name: str
    description: str
    model: Any
    x0: np.ndarray
    t_span: Tuple[float, float]
    options: dict
    output: dict

    def simulate(self, **overrides: Any) -> SimulationResult:
        """Runs the scenario; ``overrides`` (keyword arguments of
        :func:`satcons.simulate`) replace its solver settings."""
        kw = dict(self.options)
        kw.update(overrides)
        return simulate(self.model, self.x0, self.t_span, **kw)


def _path(path: Any) -> str:
    if not isinstance(path, (str, os.PathLike)):
        raise _satcons.SatconsError(f"path must be a str or os.PathLike, got {type(path).__name__}")
    p = os.fspath(path)
    if not isinstance(p, str):
        raise _satcons.SatconsError(f"path must be a str or os.PathLike of str, got {type(p).__name__}")
    return p


def load_scenario(path: "str | os.PathLike[str]", allow_outside: bool = False) -> Scenario:
    """Reads a scenario file; a ``ScenarioError`` lists every problem with its line and key.

    An edge file it names (``[graph] kind = "file"``) must be a regular text
    file inside the scenario's folder; ``allow_outside=True`` also admits
    absolute paths and paths that leave the folder. Ctrl-C while a large edge
    file is read raises ``KeyboardInterrupt``.

    Example: ``sc.load_scenario("examples/scenarios/fig5a.toml").simulate()``
    """
    p = _path(path)
    d = _satcons._load_scenario(p, allow_outside)
    d.pop("dim")
    return Scenario(path=p, **d)


def validate_scenario(path: "str | os.PathLike[str]", allow_outside: bool = False) -> List[str]:
    """Every problem in the scenario file at ``path``, as ``"line N, key 'k': what"`` (empty: valid).

    ``allow_outside`` as for :func:`load_scenario`.
    """
    return list(_satcons._validate_scenario(_path(path), allow_outside))
