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
        """Runs the scenario (keyword arguments override its solver settings)."""
        kw = dict(self.options)
        kw.update(overrides)
        return simulate(self.model, self.x0, self.t_span, **kw)


def load_scenario(path: "str | os.PathLike[str]") -> Scenario:
    """Reads a scenario file; a ``ScenarioError`` lists every problem with its line and key.

    Example: ``sc.load_scenario("examples/scenarios/6_2_hetero_b.toml").simulate()``
    """
    d = _satcons._load_scenario(os.fspath(path))
    d.pop("dim")
    return Scenario(path=os.fspath(path), **d)


def validate_scenario(path: "str | os.PathLike[str]") -> List[str]:
    """Every problem in a scenario file, as ``"line N, key 'k': what"`` (empty: valid)."""
    return list(_satcons._validate_scenario(os.fspath(path)))
