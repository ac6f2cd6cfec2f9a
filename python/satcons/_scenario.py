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


def shipped_scenarios() -> dict:
    """The scenarios shipped in the package, ``{name: path}``, paper order first."""
    from . import paper

    folder = paper.scenario_dir()
    found = {p.stem: p for p in sorted(folder.glob("*.toml"))}
    order = [k for k, _, _ in paper.CASES if k in found]
    return {k: found[k] for k in order + sorted(set(found) - set(order))}


def resolve_scenario(path: "str | os.PathLike[str]") -> str:
    """The file a scenario argument names, as every command reads it: the
    path itself if it is a file; else ``path + ".toml"`` (``mine`` finds
    ``mine.toml``); else the shipped scenario of that name (``fig6b`` or
    ``fig6b.toml``; a bare name only). A bare name that is none of these is
    a ``SatconsError`` listing the shipped names; a path is returned as
    given (reading it then says what is wrong)."""
    p = _path(path)
    if os.path.exists(p):
        return p
    if not p.endswith(".toml") and os.path.isfile(p + ".toml"):
        return p + ".toml"
    if os.sep in p or "/" in p:
        return p
    shipped = shipped_scenarios()
    name = p[:-5] if p.endswith(".toml") else p
    if name in shipped:
        return str(shipped[name])
    raise _satcons.SatconsError(f"{p}: no such file, nor {name}.toml, and no shipped scenario of that name "
                                f"(shipped: {', '.join(shipped)})")


def load_scenario(path: "str | os.PathLike[str]", allow_outside: bool = False) -> Scenario:
    """Reads a scenario file; a ``ScenarioError`` lists every problem with its line and key.

    ``path`` is found as the command line finds it (:func:`resolve_scenario`):
    a file, the same name with ``.toml`` added, or the name of a shipped
    scenario (``"fig6b"``; ``satcons examples`` lists them). An edge file it
    names (``[graph] kind = "file"``) must be a regular text file inside the
    scenario's folder; ``allow_outside=True`` also admits absolute paths and
    paths that leave the folder. Ctrl-C while a large edge file is read
    raises ``KeyboardInterrupt``.

    Example::

        >>> import satcons as sc
        >>> sc.load_scenario("fig5a").simulate().consensus()
        Verdict.CONSENSUS
    """
    p = resolve_scenario(path)
    d = _satcons._load_scenario(p, allow_outside)
    d.pop("dim")
    return Scenario(path=p, **d)


def validate_scenario(path: "str | os.PathLike[str]", allow_outside: bool = False) -> List[str]:
    """Every problem in the scenario file at ``path``, as ``"line N, key 'k': what"`` (empty: valid).

    ``path`` and ``allow_outside`` as for :func:`load_scenario`.
    """
    return list(_satcons._validate_scenario(resolve_scenario(path), allow_outside))
