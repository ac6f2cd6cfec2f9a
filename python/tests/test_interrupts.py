"""Ctrl-C stops every long call promptly and cleanly.

Each test starts a child that prints ``started`` just before a call that
runs for many seconds, sends it a real SIGINT half a second later, and
expects the child to report the KeyboardInterrupt (with the partial result,
where a run had computed something) and exit normally within a few seconds
of the signal. The CLI must exit with 130 and no traceback.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

#: Seconds from SIGINT to the child's exit that still count as prompt (the
#: core polls every ~0.1 s; the rest is slack for a loaded machine).
PROMPT = 20.0

#: How long a child may take to reach the long call.
START_TIMEOUT = 60.0


def _start(args, cwd):
    env = dict(os.environ, PYTHONUNBUFFERED="1", RUST_BACKTRACE="0")
    env.pop("PYTHONFAULTHANDLER", None)
    return subprocess.Popen(args, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_for_started(p):
    deadline = time.monotonic() + START_TIMEOUT
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        if not line:
            break
        if line.strip() == "started":
            return
    p.kill()
    out, err = p.communicate()
    pytest.fail(f"the child never reached the long call: {out!r} {err[-2000:]!r}")


def _interrupt(p, delay=0.5):
    """Sends SIGINT after ``delay`` s; returns (returncode, stdout, stderr, seconds to exit)."""
    time.sleep(delay)
    assert p.poll() is None, f"the call ended before the signal: {p.communicate()}"
    sent = time.monotonic()
    os.kill(p.pid, signal.SIGINT)
    try:
        out, err = p.communicate(timeout=PROMPT)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        pytest.fail(f"still running {PROMPT} s after SIGINT; stdout {out[-500:]!r}, stderr {err[-1000:]!r}")
    return p.returncode, out, err, time.monotonic() - sent


def _run_python(code, cwd, delay=0.5):
    p = _start([sys.executable, "-c", textwrap.dedent(code)], cwd)
    _wait_for_started(p)
    rc, out, err, took = _interrupt(p, delay)
    assert rc == 0, f"exit code {rc}: {err[-2000:]}"
    assert "interrupted" in out, f"no KeyboardInterrupt reached Python: {out[-1000:]!r} {err[-1000:]!r}"
    return out


def _report(out, key):
    """The child's ``key=value`` lines as a dict."""
    vals = {}
    for line in out.splitlines():
        if line.startswith(key):
            for kv in line.split()[1:]:
                k, _, v = kv.partition("=")
                vals[k] = v
    return vals


RING_SIM = """
import numpy as np, satcons as sc
n = 2 * 10**5
m = sc.SingleIntegrator(sc.Graph.ring(n), sc.Saturation(1.0))
x0 = np.random.default_rng(0).uniform(-5, 5, n)
"""


def test_simulate_stops_on_sigint_with_partial_result(tmp_path):
    out = _run_python(RING_SIM + """
print("started", flush=True)
try:
    sc.simulate(m, x0, (0.0, 1e5))
    print("finished")
except KeyboardInterrupt as e:
    r = getattr(e, "partial_result", None)
    print("interrupted", "status=%s" % (None if r is None else r.status),
          "t_final=%r" % (None if r is None else r.t_final),
          "points=%s" % (None if r is None else r.t.size), flush=True)
""", tmp_path)
    r = _report(out, "interrupted")
    assert r["status"] == "interrupted", out
    assert float(r["t_final"]) >= 0.0 and int(r["points"]) >= 1, out


def test_a_run_stopped_between_output_times_is_judged_where_it_got(tmp_path):
    # Sparse t_eval: the only sample before the signal is t = 0, whose
    # spread is the initial one; the verdict must use the state reached.
    out = _run_python("""
import numpy as np, satcons as sc
m = sc.SingleIntegrator(sc.Graph.grid([100, 100]), sc.SmoothSaturation(1.0))
x0 = np.random.default_rng(0).uniform(-5, 5, 10**4)
print("started", flush=True)
try:
    sc.simulate(m, x0, (0.0, 1e7), t_eval=[0.0, 1e7])
    print("finished")
except KeyboardInterrupt as e:
    r = e.partial_result
    print("interrupted", "points=%d" % r.t.size, "settled=%s" % r.settled,
          "spread=%r" % r.spread(), "spread0=%r" % float(np.ptp(x0)), "t_final=%r" % r.t_final, flush=True)
""", tmp_path)
    r = _report(out, "interrupted")
    assert r["points"] == "1" and float(r["t_final"]) > 0.0, out
    # However far the run got before the signal, the spread is that of the
    # state it reached, below the initial one.
    assert float(r["spread"]) < float(r["spread0"]) and r["settled"] == "False", out


def test_generator_stops_on_sigint(tmp_path):
    _run_python("""
import satcons as sc
print("started", flush=True)
try:
    g = sc.Graph.erdos_renyi(3 * 10**6, 1e-5, seed=1)
    print("finished", g.num_edges)
except KeyboardInterrupt:
    print("interrupted", flush=True)
""", tmp_path)


def test_random_regular_stops_on_sigint(tmp_path):
    _run_python("""
import satcons as sc
print("started", flush=True)
try:
    g = sc.Graph.random_regular(20, 2 * 10**6, seed=1)
    print("finished", g.num_edges)
except KeyboardInterrupt:
    print("interrupted", flush=True)
""", tmp_path)


def _write_edge_file(path: Path, n: int, target_bytes: int) -> None:
    """Distinct undirected edges ``i, i + 1 + w`` (w = 0, 1, ...) until the file is ``target_bytes`` long."""
    import numpy as np

    i = np.arange(n)
    size, w = 0, 0
    with open(path, "w") as f:
        while size < target_bytes:
            block = "".join(map("{},{},1.5\n".format, i.tolist(), ((i + 1 + w) % n).tolist()))
            f.write(block)
            size += len(block)
            w += 1


def test_scenario_file_read_stops_on_sigint(tmp_path):
    n = 10**6
    _write_edge_file(tmp_path / "edges.csv", n, 50 * 2**20)
    (tmp_path / "big.toml").write_text(
        'model = "single"\nt_span = [0.0, 1.0]\n[graph]\nkind = "file"\npath = "edges.csv"\n'
        f"n = {n}\n[saturation]\nkind = \"symmetric\"\nlevels = 1.0\n"
        "[initial]\nkind = \"uniform\"\nlo = -1.0\nhi = 1.0\nseed = 1\n")
    _run_python("""
import satcons as sc
print("started", flush=True)
try:
    s = sc.load_scenario("big.toml")
    print("finished", s.model.n)
except KeyboardInterrupt:
    print("interrupted", flush=True)
except sc.SatconsError as e:
    print("refused", e)
""", tmp_path, delay=0.3)


def test_sweep_stops_on_sigint_with_partial_result(tmp_path):
    out = _run_python("""
import numpy as np, satcons as sc
n = 2000
m = sc.SingleIntegrator(sc.Graph.ring(n), sc.Saturation(1.0))
x0s = np.random.default_rng(0).uniform(-5, 5, (64, n))
print("started", flush=True)
try:
    r = sc.sweep(m, x0s, (0.0, 1e5), progress=False, threads=2)
    print("finished", "interrupted=%s" % r.interrupted)
except KeyboardInterrupt as e:
    r = getattr(e, "partial_result", None)
    if r is None:
        print("interrupted", "partial=None")
    else:
        print("interrupted", "partial=yes", "runs=%d" % len(r), "flag=%s" % r.interrupted,
              "finished=%d" % int((r.status == "finished").sum()),
              "cancelled=%d" % int((r.status == "cancelled").sum()), flush=True)
""", tmp_path)
    r = _report(out, "interrupted")
    assert r["partial"] == "yes", out
    assert int(r["runs"]) == 64 and r["flag"] == "True", out
    assert int(r["cancelled"]) > 0 and int(r["finished"]) + int(r["cancelled"]) <= 64, out


SLOW_SCENARIO = """\
name = "slow"
model = "single"
t_span = [0.0, 100000.0]

[graph]
kind = "generator"
generator = "ring"
n = 5000

[saturation]
kind = "symmetric"
levels = 1.0

[initial]
kind = "uniform"
lo = -5.0
hi = 5.0
seed = 1

[solver]
# Dormand-Prince throughout: the run must last long enough to be interrupted
# (the auto method's exact linear tail would end it in about a second).
method = "dopri5"

[output]
n_points = 11
"""


def _run_cli(args, cwd):
    """Runs ``satcons ARGS`` (``satcons.cli.main``, as the entry point does) and
    interrupts it once the imports are done and the command has started."""
    code = ("import sys, satcons.cli\nprint('started', flush=True)\n"
            f"sys.exit(satcons.cli.main({list(args)!r}))\n")
    p = _start([sys.executable, "-c", code], cwd)
    _wait_for_started(p)
    rc, out, err, took = _interrupt(p, delay=1.0)
    assert "Traceback" not in err, err[-3000:]
    assert rc == 130, f"exit code {rc}; stdout {out[-500:]!r}; stderr {err[-1000:]!r}"
    return out, err


def test_cli_run_exits_130_on_sigint(tmp_path):
    (tmp_path / "slow.toml").write_text(SLOW_SCENARIO)
    _run_cli(["run", "slow.toml", "--no-plot"], tmp_path)


def test_cli_sweep_exits_130_and_counts_only_finished(tmp_path):
    (tmp_path / "slow.toml").write_text(SLOW_SCENARIO.replace("n = 5000", "n = 50"))
    out, err = _run_cli(["domain", "slow.toml", "--samples", "300000", "--threads", "2"], tmp_path)
    assert "300000 runs" not in out, out
