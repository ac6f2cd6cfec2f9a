import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

import satcons as sc  # noqa: E402
import satcons.plot as sp  # noqa: E402


def _png_ok(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_trajectories_single_double_and_many(tmp_path, paper_schedule):
    cases = [
        sc.simulate(sc.SingleIntegrator(paper_schedule, sc.Saturation([1, 2, 3, 4])), [5.3, -1.6, 3.8, -2.5],
                    (0, 60), t_eval=np.linspace(0, 60, 601)),
        sc.simulate(sc.DoubleIntegrator(sc.Graph.path(5), sc.Saturation(1.0)), np.linspace(-2, 2, 10), (0, 20)),
        sc.simulate(sc.SingleIntegrator(sc.Graph.erdos_renyi(40, 0.2, seed=1), sc.Saturation(1.0)),
                    np.linspace(-5, 7, 40), (0, 20)),
    ]
    for k, res in enumerate(cases):
        ax = sp.trajectories(res)
        fig = (ax[0] if isinstance(ax, list) else ax).figure
        fig.savefig(tmp_path / f"t{k}.png")
        _png_ok(tmp_path / f"t{k}.png")
    assert len(sp.trajectories(cases[1])) == 2


def test_graph_schedule_and_domain(tmp_path, paper_directed, paper_schedule):
    sp.graph(paper_directed).figure.savefig(tmp_path / "g.png")
    sp.schedule(paper_schedule).figure.savefig(tmp_path / "s.png")
    m = sc.SingleIntegrator(sc.Graph.path(2), sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 100, box=(-3, 3), progress=False)
    axs = sp.domain_of_attraction(d)
    axs[0].figure.savefig(tmp_path / "d.png")
    for f in ("g.png", "s.png", "d.png"):
        _png_ok(tmp_path / f)
