"""Typical user code, checked with ``mypy --strict`` by test_typed_usage.py
(and run by it): arrays go in as lists or numpy, come out as
``NDArray[np.float64]``, and nothing needs a cast or an ignore."""

from __future__ import annotations

import io
import os
import tempfile
from typing import List, Optional

import numpy as np
import numpy.typing as npt

import satcons as sc
import satcons.plot as sp

Vector = npt.NDArray[np.float64]

# Graphs from lists, numpy arrays and generators.
g_list = sc.Graph.from_edges(4, [(0, 1), (1, 2, 0.5), (2, 3)])
g_array = sc.Graph.from_edges(4, np.array([[0, 1], [1, 2], [2, 3]]), directed=True)
g_adj = sc.Graph.from_adjacency(np.array([[0.0, 1.0], [1.0, 0.0]]))
g_nested = sc.Graph.from_adjacency([[0, 1], [1, 0]])
ring = sc.Graph.ring(6)
lap: Vector = ring.laplacian()
l2: float = ring.algebraic_connectivity()
spectrum: Vector = g_list.laplacian_spectrum()

# Saturations from a number, a list or an array; evaluated on both.
s_one = sc.Saturation(1.0)
s_list = sc.Saturation([1.0, 2.0, 1.5, 1.0])
s_array = sc.Saturation(np.full(6, 1.0))
asym = sc.AsymmetricSaturation([-1.0, -2.0, -1.0, -1.0], np.ones(4))
y_scalar: float = s_one(3.0)
y_vector: Vector = s_list([3.0, -5.0, 0.5, 0.0])

# Models, predictions, runs from lists.
m = sc.SingleIntegrator(ring, s_array)
x0: List[float] = [3.0, -2.0, 0.5, 1.0, -1.5, 0.2]
p = sc.predict(m, x0)
theorem: Optional[str] = p.theorem
limit: Optional[Vector] = p.limit
res = sc.simulate(m, x0, (0.0, 20.0), t_eval=np.linspace(0.0, 20.0, 41), rtol=1e-8, atol_vec=[1e-10] * 6,
                  dense_output=True, progress=False)
t: Vector = res.t
y: Vector = res.y
final: Vector = res.x_final
verdict: sc.Verdict = res.consensus()
spread: float = res.verdict().spread
if res.sol is not None:
    mid: Vector = res.sol(2.5)
    many: Vector = res.sol([1.0, 2.0])
res_auto = sc.simulate(sc.SingleIntegrator(g_list, asym), np.zeros(4), t_eval=[0.0, 0.5, 1.0])
double = sc.DoubleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
res2 = sc.simulate(double, [1.0, 0.0, -1.0, 0.1, 0.0, -0.2], (0, 10))
res_list_span = sc.simulate(double, [1.0, 0.0, -1.0, 0.1, 0.0, -0.2], [0, 10])  # a list, as numpy users write it
sol_rep: sc.ConvergenceReport = res2.convergence()

# Sweeps and domains of attraction.
x0s = np.random.default_rng(0).uniform(-3.0, 3.0, size=(20, 6))
sw = sc.sweep(m, x0s, progress=False, rtol=1e-7)
sw_lists = sc.sweep(m, x0s.tolist(), (0.0, 30.0), progress=False)
agree: dict[str, object] = sw.agreement()
sw_frame = sw.to_pandas()
sw_runs: int = len(sw_frame)
sw_dataset = sw.to_xarray()
sw_states: int = sw_dataset.sizes["state"]
dom = sc.domain_of_attraction(m, 20, box=(-3.0, 3.0), seed=1, progress=False)
bounds: tuple[float, float] = dom.bounds

# Time-varying topologies.
sched = sc.Schedule(3, [sc.Segment(1.0, [(0, 1, sc.Const(1.0))]),
                        sc.Segment(1.0, [(1, 2, sc.Sine(2.0, 1.0))])], periodic=True)
res_sched = sc.simulate(sc.SingleIntegrator(sched, sc.Saturation(1.0)), [1.0, 0.0, -0.5], (0.0, 6.0))
times: Vector = sched.breakpoints(0.0, 6.0)

# Plots.
ax = sp.trajectories(res, prediction=p, title="ring")
ax.figure.savefig(os.path.join(tempfile.mkdtemp(), "ring.png"))
sp.graph(ring)
sp.schedule(sched, (0.0, 4.0))
sp.domain_of_attraction(dom)

# Save and load.
path = os.path.join(tempfile.mkdtemp(), "run.npz")
res.save(path)
back = sc.load_result(path)
assert isinstance(back, sc.SimulationResult)
same: bool = bool(np.array_equal(back.y, res.y))
assert same

# Save to and load from file objects, as np.savez and np.load take them.
buf = io.BytesIO()
res.save(buf)
buf.seek(0)
from_buffer = sc.load_result(buf)
assert isinstance(from_buffer, sc.SimulationResult)
with open(path, "rb") as fh:
    from_file = sc.load_result(fh)

# Results and plots have their real types: a load narrows by isinstance, a
# graph goes to networkx, a plot is matplotlib's Axes in a Figure.
loaded = sc.load_result(path)
if isinstance(loaded, sc.SweepResult):
    rows: int = len(loaded)
elif isinstance(loaded, sc.DomainResult):
    name: str = loaded.decision_name
else:
    final_again: Vector = loaded.x_final
nx_graph = ring.to_networkx()
ds_run = res.to_xarray()
dom_frame = dom.to_pandas()
from matplotlib.axes import Axes
from matplotlib.figure import Figure

g_axes: Axes = sp.graph(ring)
g_fig: Figure = sp.graph(ring).figure
s_axes: Axes = sp.schedule(sched, (0.0, 4.0))
both = sp.trajectories(res2)
both_fig: Figure = both.figure
d_plot = sp.domain_of_attraction(dom)
d_fig: Figure = d_plot.figure
