"""satcons: consensus networks whose agents see each other through
saturating outputs (Lim & Ahn, *Consensus with Output Saturations*).

The numerics live in a Rust core (adaptive Dormand–Prince 5(4) with dense
output, exact switching times, kink location and invariant checks); this
package is the Python face: numpy in and out, the paper's theorems as
:func:`predict`, plots in :mod:`satcons.plot`, sweeps on threads or Dask, and
the ``satcons`` command line.

Example::

    >>> import satcons as sc
    >>> g = sc.Graph.erdos_renyi(20, 0.3, seed=1)
    >>> m = sc.SingleIntegrator(g, sc.Saturation(1.0))
    >>> x0 = [0.1 * i - 0.9 for i in range(20)]          # mean 0.05
    >>> sc.predict(m, x0).consensus
    True
    >>> sc.simulate(m, x0).consensus()
    Verdict.CONSENSUS
"""

from ._satcons import (
    AsymmetricSaturation,
    Const,
    DenseSolution,
    DoubleIntegrator,
    Graph,
    GraphError,
    Identity,
    OptionError,
    RadialSaturation,
    Saturation,
    SatconsError,
    SaturationError,
    ScenarioError,
    Schedule,
    Segment,
    Sine,
    SingleIntegrator,
    SmoothSaturation,
    StateError,
    default_options,
    memory_budget,
    set_memory_budget,
)
from ._options import SolverOptions
from ._api import Judgement, Prediction, SimulationResult, Verdict, predict, simulate
from ._sweep import DomainResult, SweepResult, domain_of_attraction, sweep
from ._scenario import Scenario, load_scenario, validate_scenario
from ._io import load_result

__all__ = [
    "AsymmetricSaturation", "Const", "DenseSolution", "DoubleIntegrator", "DomainResult", "Graph",
    "GraphError", "Identity", "Judgement", "OptionError", "Prediction", "RadialSaturation", "Saturation", "SatconsError",
    "SaturationError", "Scenario", "ScenarioError", "Schedule", "Segment", "SimulationResult", "Sine",
    "SingleIntegrator", "SmoothSaturation", "SolverOptions", "StateError", "SweepResult", "Verdict", "default_options",
    "domain_of_attraction", "load_result", "load_scenario", "memory_budget", "predict", "set_memory_budget", "simulate", "sweep",
    "validate_scenario",
]
from ._convergence import ConvergenceReport, StudyResult, convergence, convergence_study

__all__ += ["ConvergenceReport", "StudyResult", "convergence", "convergence_study"]
__version__ = "0.1.0"
