"""simulate's progress bar: shown when forced, never when off, only where
someone watches in automatic mode, and ending at the end of the span."""

from __future__ import annotations

import io
import re
import sys
import time

import numpy as np
import pytest

import satcons as sc
from satcons import _api

pytest.importorskip("tqdm")

T_END = 40.0


def _long_run(**kw):
    """Many small Dormand-Prince steps: long enough (about 0.5 s or more)
    for several progress reports."""
    m = sc.SingleIntegrator(sc.Graph.ring(20), sc.Saturation(1.0))
    x0 = np.linspace(-3.0, 3.0, 20)
    return sc.simulate(m, x0, (0.0, T_END), t_eval=[0.0, T_END], method="dopri5", max_step=5e-5, **kw)


def _times(text: str) -> list[tuple[float, float]]:
    """Every ``t = a / b`` the bar wrote."""
    return [(float(a), float(b)) for a, b in re.findall(r"t = ([-0-9.e+]+) / ([-0-9.e+]+)", text)]


def test_forced_bar_moves_and_ends_at_t_end(capsys):
    start = time.perf_counter()
    res = _long_run(progress=True)
    wall = time.perf_counter() - start
    err = capsys.readouterr().err
    assert res.success and res.t_final == T_END
    seen = _times(err)
    assert seen, err
    assert seen[-1] == (T_END, T_END), seen[-1]
    assert "100%" in err.rsplit("simulate:", 1)[-1]
    assert wall > 0.3, f"the run took {wall:.2f} s: too short to see reports"
    between = [a for a, _ in seen if 0.0 < a < T_END]
    assert between, f"no report while the run went on ({wall:.2f} s): {seen}"
    assert between == sorted(between), "the reported time went backwards"


def test_off_writes_nothing(capsys):
    res = _long_run(progress=False)
    assert res.success
    assert capsys.readouterr().err == ""


def test_auto_stays_quiet_when_nobody_watches(capsys, monkeypatch):
    monkeypatch.setattr(_api._RunProgress, "DELAY", 0.0)
    assert _long_run().success
    assert capsys.readouterr().err == ""


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_auto_shows_a_bar_on_a_terminal_once_the_run_is_long(monkeypatch):
    fake = _Terminal()
    monkeypatch.setattr(sys, "stderr", fake)
    monkeypatch.setattr(_api._RunProgress, "DELAY", 0.0)
    assert _long_run().success
    assert _times(fake.getvalue())[-1] == (T_END, T_END)


def test_auto_shows_nothing_for_a_short_run_on_a_terminal(monkeypatch):
    fake = _Terminal()
    monkeypatch.setattr(sys, "stderr", fake)
    m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
    assert sc.simulate(m, [1.0, -1.0, 0.5, 0.0], (0.0, 1.0)).success
    assert fake.getvalue() == ""


def test_a_run_that_settles_ends_its_bar_full_at_its_last_time(capsys):
    m = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))
    res = sc.simulate(m, [3.0, -2.0, 0.5, 1.0, -1.5, 0.2], (0.0, 100.0), steady_tol=1e-3, progress=True)
    assert res.status == "steady_state" and res.t_final < 100.0
    err = capsys.readouterr().err
    first, last = _times(err)[0], _times(err)[-1]
    assert first == (0.0, 100.0)
    assert last[0] == last[1] == pytest.approx(res.t_final, rel=1e-5)
    assert "100%" in err.rsplit("simulate:", 1)[-1]


def test_a_run_without_a_span_ends_its_bar_at_the_horizon(capsys):
    m = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))
    res = sc.simulate(m, [3.0, -2.0, 0.5, 1.0, -1.5, 0.2], progress=True)
    assert res.success and res.t_span is not None
    last = _times(capsys.readouterr().err)[-1]
    assert last[0] == last[1] == pytest.approx(res.t_span[1], rel=1e-5)


def test_progress_must_be_a_flag_or_none():
    m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))
    with pytest.raises(sc.OptionError, match="progress must be True or False"):
        sc.simulate(m, [1.0, 0.0, 0.0, 0.0], progress="yes")  # type: ignore[arg-type]


def test_an_exception_in_the_bar_turns_it_off_and_the_run_goes_on(monkeypatch):
    class Broken(Exception):
        pass

    calls = []

    def move(self, t):
        calls.append(t)
        if t > 1.0:
            raise Broken("bar failed")

    class Quiet:
        def close(self) -> None:
            pass

        def off(self) -> None:
            pass

    monkeypatch.setattr(_api._RunProgress, "_move", move)
    monkeypatch.setattr(_api._RunProgress, "_open", lambda self: Quiet())
    res = _long_run(progress=True)
    assert res.success and res.t_final == T_END
    assert len([t for t in calls if t > 1.0]) == 1, "the bar was called again after it failed"


class _Failing(io.TextIOBase):
    """A terminal whose writes fail as ``error`` does (a reader gone, a
    closed descriptor)."""

    def __init__(self, error):
        self.error = error

    def isatty(self):
        return True

    def write(self, s):
        raise self.error

    def flush(self):
        raise self.error


def _closed():
    f = io.StringIO()
    f.close()
    return f


@pytest.mark.parametrize("stream", [None, "closed", BrokenPipeError(32, "Broken pipe"),
                                    OSError(9, "Bad file descriptor")],
                         ids=["none", "closed", "broken-pipe", "closed-fd"])
def test_a_missing_or_failing_stderr_never_breaks_a_run(monkeypatch, stream):
    err = _closed() if stream == "closed" else stream if stream is None else _Failing(stream)
    monkeypatch.setattr(sys, "stderr", err)
    res = _long_run(progress=True)
    assert res.success and res.t_final == T_END
    m = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))
    x0s = np.random.default_rng(0).uniform(-1, 1, (20, 6))
    assert sc.sweep(m, x0s, (0, 5)).n_finished == 20
    assert len(sc.domain_of_attraction(m, 10, box=(-2, 2), t_span=(0, 5)).sweep) == 10
    st = sc.convergence_study("ring", [8], [0.0], samples=16)
    assert len(st.columns["n"]) >= 1


def _frames(text: str) -> list[str]:
    """The frames a bar drew on a terminal, first to last."""
    return [f for f in re.split(r"[\r\n]", text) if f.strip()]


def test_a_late_bar_counts_from_the_run_start_and_starts_where_the_run_is(monkeypatch):
    """An automatic bar that opens 2 s into an 8 s run: its first frame
    shows the time reached and 2 s elapsed, and at the end it says 8 s, not
    the 6 s since it appeared (a fake clock, read by the delay and the bar)."""
    now = [100.0]
    monkeypatch.setattr(_api._RunProgress, "clock", staticmethod(lambda: now[0]))
    fake = _Terminal()
    monkeypatch.setattr(sys, "stderr", fake)
    bar = _api._RunProgress(None)
    bar(0.0, 8.0)
    now[0] = 101.0
    bar(1.0, 8.0)
    assert bar.bar is None and fake.getvalue() == ""
    now[0] = 102.0
    bar(2.0, 8.0)
    first = _frames(fake.getvalue())
    assert len(first) == 1, first
    assert "t = 2 / 8" in first[0] and " 25%" in first[0] and "[00:02<00:06]" in first[0], first[0]
    tq = bar.bar.bar
    assert tq.n == 2.0 and tq.format_dict["elapsed"] == 2.0
    now[0] = 105.0
    bar(5.0, 8.0)
    assert tq.n == 5.0 and tq.format_dict["elapsed"] == 5.0
    now[0] = 108.0
    bar.finish(8.0, True)
    bar.close()
    last = _frames(fake.getvalue())[-1]
    assert "t = 8 / 8" in last and "100%" in last and "[00:08<00:00]" in last, last


def test_a_forced_bar_counts_from_the_run_start(monkeypatch):
    now = [10.0]
    monkeypatch.setattr(_api._RunProgress, "clock", staticmethod(lambda: now[0]))
    fake = io.StringIO()
    monkeypatch.setattr(sys, "stderr", fake)
    bar = _api._RunProgress(True)
    now[0] = 10.5  # the core's first call comes a little after the start
    bar(0.0, 4.0)
    assert "t = 0 / 4" in _frames(fake.getvalue())[0]
    assert bar.bar.bar.format_dict["elapsed"] == 0.5
    bar.close()


def test_a_late_bar_of_a_real_run_opens_where_the_run_is(monkeypatch):
    """With the real core and clock: a bar that opens after the run's first
    report starts at the time reached, not at 0."""
    fake = _Terminal()
    monkeypatch.setattr(sys, "stderr", fake)
    monkeypatch.setattr(_api._RunProgress, "DELAY", 0.05)
    assert _long_run().success
    frames = _frames(fake.getvalue())
    first = _times(frames[0])
    assert first and 0.0 < first[0][0] <= T_END, frames[0]
    assert _times(frames[-1])[-1] == (T_END, T_END)
