import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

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


def _save(ax, path):
    fig = (ax[0] if isinstance(ax, list) else ax).figure
    fig.savefig(path)
    _png_ok(path)
    matplotlib.pyplot.close(fig)


RING = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
X0 = [1.0, -2.0, 0.5, 3.0]


def _interrupted_run():
    """A real Ctrl-C in the middle of a long run: its partial result."""
    import os
    import signal
    import threading

    m = sc.SingleIntegrator(sc.Graph.ring(2000), sc.Saturation(1.0))
    x0 = np.random.default_rng(0).uniform(-5, 5, 2000)
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        # Dormand-Prince throughout: the auto method's linear tail would end it soon.
        sc.simulate(m, x0, (0, 1e9), max_steps=10**12, method="dopri5")
    except KeyboardInterrupt as e:
        return e.partial_result
    finally:
        timer.cancel()
    raise AssertionError("the run was not interrupted")


def test_trajectories_of_every_kind_of_result(tmp_path):
    """Each result a run can return draws, or is refused with a SatconsError
    (never an IndexError from an empty array or a matplotlib warning)."""
    import warnings

    double = sc.DoubleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))
    cases = {
        "single_point": sc.simulate(RING, X0, (0, 5), t_eval=[2.0]),
        "start_only": sc.simulate(RING, X0, (0, 5), t_eval=[0.0]),
        "non_finite": sc.simulate(double, [1e308, -1e308, 1e308] * 2, (0, 10)),
        "double": sc.simulate(double, np.linspace(-1, 1, 6), (0, 5)),
        "double_single_point": sc.simulate(double, np.linspace(-1, 1, 6), (0, 5), t_eval=[5.0]),
        "interrupted": _interrupted_run(),
    }
    assert cases["non_finite"].status == "non_finite" and cases["interrupted"].status == "interrupted"
    nan_tail = sc.simulate(RING, X0, (0, 5), t_eval=np.linspace(0, 5, 11))
    nan_tail.y[1, 5:] = np.inf
    nan_tail.y[2, 6:] = np.nan
    cases["nan_tail"] = nan_tail
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name, res in cases.items():
            _save(sp.trajectories(res), tmp_path / f"{name}.png")
    with pytest.raises(sc.SatconsError, match="t_eval"):
        sp.trajectories(sc.simulate(RING, X0, (0, 5), t_eval=[]))
    with pytest.raises(sc.SatconsError, match="model"):
        sp.trajectories(cases["single_point"], model="ring")
    with pytest.raises(sc.SatconsError, match="shape"):
        sp.trajectories(cases["double"], model=RING)


def test_domain_plot_of_an_interrupted_or_cancelled_sweep(tmp_path):
    import satcons._sweep as sw

    m = sc.SingleIntegrator(sc.Graph.path(2), sc.Saturation(1.0))
    d = sc.domain_of_attraction(m, 40, box=(-3, 3), progress=False)
    none_ran = sw._domain(m, sw._not_run(d.sweep.x0))
    with pytest.raises(sc.SatconsError, match="no run"):
        sp.domain_of_attraction(none_ran)
    half = sw.SweepResult.concat([sw._run_chunk(m, d.sweep.x0[:20], (0, 100), sw._options(
        m, {}, consensus_tol=1e-6, threads=1)),
        sw._not_run(d.sweep.x0[20:])])
    axs = sp.domain_of_attraction(sw._domain(m, half), title="half")
    assert "20 runs that did not finish" in axs[0].get_title()
    _save(axs, tmp_path / "half.png")


def test_schedule_plot_refuses_spans_it_cannot_draw(paper_schedule):
    with pytest.raises(sc.SatconsError, match="periods"):
        sp.schedule(paper_schedule, t_span=(0, 1e9))
    with pytest.raises(sc.SatconsError, match="t0 < t1"):
        sp.schedule(paper_schedule, t_span=(5, 1))
    with pytest.raises(sc.SatconsError, match="t_span"):
        sp.schedule(paper_schedule, t_span=("0", "1"))


def test_axes_list_figure_is_the_whole_figure_also_from_a_subfigure(tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    res = sc.simulate(sc.DoubleIntegrator(sc.Graph.path(3), sc.Saturation(1.0)), np.linspace(-1, 1, 6), (0, 5))
    fig = plt.figure()
    left, _ = fig.subfigures(1, 2)
    axs = sp.trajectories(res, ax=list(left.subplots(2, 1)))
    assert isinstance(axs, sp.AxesList) and axs.figure is fig and isinstance(axs.figure, Figure)
    axs.figure.savefig(tmp_path / "sub.png")
    _png_ok(tmp_path / "sub.png")
    own = sp.trajectories(res)
    assert isinstance(own.figure, Figure) and own.figure is own[0].figure
    plt.close("all")
