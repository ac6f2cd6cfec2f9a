"""Hostile and careless inputs for test_adversarial.py, and the child-process
runner that judges them.

Each case runs in a child process (forked from a server that has done the
imports) under an address-space limit and a timeout, so that an allocation
failure shows up as SIGABRT, heap corruption as a signal, and an endless
loop as a timeout, instead of taking the test run down with it. A Python case passes when its code finishes (``ok``) or
raises a ``SatconsError``; a CLI case passes when the command exits with
0, 1 or 2 and prints no traceback.
"""

from __future__ import annotations

import atexit
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Union

#: The child's address-space limit: the interpreter with numpy, scipy,
#: networkx, matplotlib and the extension peaks near 0.5 GiB, so 3 GiB leaves
#: room for every legitimate case while any input-sized allocation of tens
#: of GiB fails.
MEMORY_LIMIT = 3 * 2**30

#: Seconds a case may run before it counts as a hang: far above what any
#: case needs alone, so that a 2-core machine under other work does not
#: decide (numpy alone took 7 s for one case's input at a load of 12).
TIMEOUT = 30.0

#: Seconds from a case's SIGINT to the child's exit that still count as a
#: prompt stop (the core polls every 20 ms; the rest is slack for a loaded
#: machine). A lost signal shows as a call that ran to its end.
PROMPT = 10.0

Files = Dict[str, Union[str, bytes]]


@dataclass
class Case:
    """One hostile input.

    ``code`` is the body of a Python snippet (``sc``, ``np`` and ``scen`` are
    in scope and the working directory holds ``files``); ``argv`` instead
    makes it a ``satcons`` command line. ``expect`` is ``"ok"``, ``"error"``
    (any ``SatconsError``), an error class name, or ``None`` (either a
    result or a ``SatconsError``). ``match`` must occur in the error
    message, ``forbid`` nowhere in the output. ``seconds`` bounds the time
    the snippet itself may take. ``fresh`` runs it in a new interpreter
    (its own address-space layout and hash seed) instead of a fork.

    ``sigint`` sends the child a real SIGINT that many seconds after the
    snippet calls ``started()`` (in scope): the case then expects the
    ``KeyboardInterrupt`` to reach the snippet's end (``expect`` is
    ``"interrupt"``), within :data:`PROMPT` seconds of the signal, with no
    panic, no "Exception ignored" and nothing else on the way.
    """

    id: str
    code: str = ""
    argv: Optional[List[str]] = None
    expect: Optional[str] = None
    match: Optional[str] = None
    forbid: Sequence[str] = ()
    files: Files = field(default_factory=dict)
    setup: Optional[Callable[[Path], None]] = None
    seconds: Optional[float] = None
    timeout: float = TIMEOUT
    json_stdout: bool = False
    fresh: bool = False
    sigint: Optional[float] = None

    def __repr__(self) -> str:
        return self.id


def scen(graph: str = 'kind = "generator"\ngenerator = "ring"\nn = 6', *, model: str = "single",
         t_span: str = "[0.0, 5.0]", saturation: str = 'kind = "symmetric"\nlevels = 1.0',
         initial: str = 'kind = "uniform"\nlo = -1.0\nhi = 1.0\nseed = 1', solver: str = "",
         output: str = "", schedule: Optional[str] = None, top: str = "") -> str:
    """A scenario file, valid unless a section is replaced by a bad one."""
    parts = [f'name = "adv"\nmodel = "{model}"\nt_span = {t_span}\n{top}']
    parts.append(f"[schedule]\n{schedule}" if schedule is not None else f"[graph]\n{graph}")
    parts.append(f"[saturation]\n{saturation}")
    parts.append(f"[initial]\n{initial}")
    if solver:
        parts.append(f"[solver]\n{solver}")
    if output:
        parts.append(f"[output]\n{output}")
    return "\n\n".join(parts) + "\n"


# A fork server: one interpreter imports numpy, scipy, networkx, matplotlib
# and satcons once, then forks a fresh child per case (so a case costs a
# fork, not an interpreter start). The child sets the limits, runs the case
# with its output in files, and ends with os._exit; the server waits for it
# under the timeout (SIGKILL after it) and reports how it ended. The server
# itself runs no library code: nothing it caches (such as the memory
# budget, which depends on the limit) leaks into the children.
_SERVER = r"""
import json, os, resource, signal, sys, time, traceback
import numpy as np
import scipy.sparse, networkx
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot
import satcons as sc
from satcons import _satcons, plot, cli

def verdict(t, s):
    sys.stdout.write("\n@@verdict %.3f %s\n" % (time.perf_counter() - t, s.replace("\n", " ")[:2000]))

def child(req):
    os.chdir(req["cwd"])
    lim = req["memory"]
    resource.setrlimit(resource.RLIMIT_AS, (lim, lim))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    fin = os.open(os.devnull, os.O_RDONLY)
    os.dup2(fin, 0)
    os.dup2(os.open(req["out"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC), 1)
    os.dup2(os.open(req["err"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC), 2)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    rc = 0
    if req["argv"] is not None:
        try:
            rc = cli.main(req["argv"])
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
            if not isinstance(e.code, (int, type(None))):
                print(e.code, file=sys.stderr)
        except BaseException:
            traceback.print_exc()
            rc = 1
    else:
        t = time.perf_counter()
        def started():
            os.write(req["started_fd"], b"s")
        try:
            exec(compile(req["code"], "<case>", "exec"), {"sc": sc, "np": np, "_satcons": _satcons, "__name__": "__case__",
                                                          "started": started})
        except sc.SatconsError as e:
            verdict(t, "error %s: %s" % (type(e).__name__, e))
        except BaseException as e:
            verdict(t, "exception %s.%s: %s" % (type(e).__module__, type(e).__name__, e))
        else:
            verdict(t, "ok")
    for stream in (sys.stdout, sys.stderr):
        try:  # a case may have closed or replaced them
            stream.flush()
        except Exception:
            pass
    os._exit(rc if isinstance(rc, int) and 0 <= rc < 256 else 1)

proto = sys.stdout
sys.stdout = open(os.devnull, "w")
print("ready", file=proto, flush=True)
for line in sys.stdin:
    req = json.loads(line)
    proto.flush()
    t = time.monotonic()
    r_fd, w_fd = os.pipe()
    req["started_fd"] = w_fd
    pid = os.fork()
    if pid == 0:
        try:
            os.close(r_fd)
            sys.stdout = open(1, "w", closefd=False)
            child(req)
        finally:
            os._exit(99)
    os.close(w_fd)
    os.set_blocking(r_fd, False)
    status, timed_out, sig_at, sent = None, False, None, None
    while True:
        done, st = os.waitpid(pid, os.WNOHANG)
        if done:
            status = st
            break
        now = time.monotonic()
        if now - t > req["timeout"]:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            timed_out = True
            break
        if req["sigint"] is not None and sig_at is None:
            try:
                if os.read(r_fd, 1):
                    sig_at = now + req["sigint"]
            except BlockingIOError:
                pass
        if sig_at is not None and sent is None and now >= sig_at:
            os.kill(pid, signal.SIGINT)
            sent = time.monotonic()
        time.sleep(0.005)
    os.close(r_fd)
    end = time.monotonic()
    rc = None if status is None else (-os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status))
    print(json.dumps({"rc": rc, "timed_out": timed_out, "seconds": end - t,
                      "after_sigint": None if sent is None else end - sent}), file=proto, flush=True)
"""

_local = threading.local()
_servers: List[subprocess.Popen] = []


def _start_server() -> subprocess.Popen:
    env = dict(os.environ, MPLBACKEND="Agg", OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", RUST_BACKTRACE="0")
    env.pop("PYTHONFAULTHANDLER", None)
    p = subprocess.Popen([sys.executable, "-c", _SERVER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         env=env, text=True, bufsize=1)
    line = p.stdout.readline()
    if line.strip() != "ready":
        raise RuntimeError(f"the fork server did not start: {line!r}")
    _servers.append(p)
    return p


def _server() -> subprocess.Popen:
    """This thread's fork server (started on first use)."""
    p = getattr(_local, "server", None)
    if p is None or p.poll() is not None:
        p = _local.server = _start_server()
    return p


@atexit.register
def _stop_servers() -> None:
    for p in _servers:
        if p.poll() is None:
            p.stdin.close()
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()


@dataclass
class Outcome:
    passed: bool
    why: str
    seconds: float


def _write_files(tmp: Path, case: Case) -> None:
    for name, content in case.files.items():
        p = tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)
    if case.setup is not None:
        case.setup(tmp)


def _signal_name(rc: int) -> str:
    import signal

    try:
        return signal.Signals(-rc).name
    except ValueError:
        return f"signal {-rc}"


def run_case(case: Case) -> Outcome:
    """Runs one case in a forked child and judges it."""
    with tempfile.TemporaryDirectory(prefix="satcons-adv-") as d, \
            tempfile.TemporaryDirectory(prefix="satcons-adv-out-") as o:
        tmp, outdir = Path(d), Path(o)
        _write_files(tmp, case)
        req = {"cwd": str(tmp), "memory": MEMORY_LIMIT, "timeout": case.timeout, "argv": case.argv,
               "code": case.code, "out": str(outdir / "stdout"), "err": str(outdir / "stderr"),
               "sigint": case.sigint}
        server = _start_server() if case.fresh else _server()
        server.stdin.write(json.dumps(req) + "\n")
        server.stdin.flush()
        reply = server.stdout.readline()
        if case.fresh:
            server.stdin.close()
            server.wait()
        if not reply:
            return Outcome(False, "the fork server died", 0.0)
        r = json.loads(reply)
        wall = r["seconds"]
        if r["rc"] is None and not r["timed_out"]:
            return Outcome(False, "the child could not be reaped", wall)
        if r["timed_out"]:
            return Outcome(False, f"hang: no result after {case.timeout:.0f} s", wall)
        out = (outdir / "stdout").read_bytes().decode("utf-8", "replace")
        err = (outdir / "stderr").read_bytes().decode("utf-8", "replace")
        if r["rc"] < 0:
            tail = (err.strip().splitlines() or [""])[0][:300]
            return Outcome(False, f"killed by {_signal_name(r['rc'])}: {tail}", wall)
        for s in case.forbid:
            if s in out or s in err:
                return Outcome(False, f"output leaks {s!r}", wall)
        if case.argv is not None:
            return _judge_cli(case, r["rc"], out, err, wall)
        if case.sigint is not None:
            return _judge_interrupt(case, r["rc"], out, err, wall, r.get("after_sigint"))
        return _judge_py(case, r["rc"], out, err, wall)


def _judge_cli(case: Case, rc: int, out: str, err: str, wall: float) -> Outcome:
    if "Traceback" in err:
        last = err.strip().splitlines()[-1][:300]
        return Outcome(False, f"traceback (exit {rc}): {last}", wall)
    if rc not in (0, 1, 2):
        return Outcome(False, f"exit code {rc}: {err.strip()[-300:]}", wall)
    if case.expect == "error" and rc == 0:
        return Outcome(False, f"exit 0, expected a refusal; stdout: {out.strip()[-200:]}", wall)
    if case.match is not None and case.match.lower() not in err.lower():
        return Outcome(False, f"stderr does not mention {case.match!r}: {err.strip()[-300:]}", wall)
    if case.json_stdout and rc == 0:
        def no_constant(c: str) -> None:
            raise ValueError(f"not JSON: {c}")
        try:
            json.loads(out, parse_constant=no_constant)
        except ValueError as e:
            return Outcome(False, f"stdout is not strict JSON ({e})", wall)
    if case.seconds is not None and wall > case.seconds:
        return Outcome(False, f"took {wall:.1f} s, the bound is {case.seconds} s", wall)
    return Outcome(True, f"exit {rc}", wall)


_VERDICT = re.compile(r"^@@verdict (\S+) (ok|error|exception)(.*)$", re.M)


def _judge_py(case: Case, rc: int, out: str, err: str, wall: float) -> Outcome:
    m = None
    for m in _VERDICT.finditer(out):
        pass
    if m is None:
        tail = (err.strip().splitlines() or [""])[-1][:300]
        return Outcome(False, f"no verdict (exit {rc}): {tail}", wall)
    body_s, kind, rest = float(m.group(1)), m.group(2), m.group(3).strip()
    if kind == "exception":
        name = rest.split(":", 1)[0]
        what = "panic" if "PanicException" in name else "wrong exception"
        return Outcome(False, f"{what}: {rest[:300]}", wall)
    if rc != 0:
        return Outcome(False, f"exit code {rc} after verdict {kind}", wall)
    if case.expect == "ok" and kind != "ok":
        return Outcome(False, f"expected a result, got {rest[:300]}", wall)
    if case.expect not in (None, "ok") and kind != "error":
        return Outcome(False, "expected a SatconsError, got a result (silently accepted)", wall)
    if kind == "error" and case.expect not in (None, "ok", "error"):
        cls = rest.split(":", 1)[0]
        if cls != case.expect:
            return Outcome(False, f"expected {case.expect}, got {rest[:300]}", wall)
    if kind == "error" and case.match is not None and case.match.lower() not in rest.lower():
        return Outcome(False, f"message does not name {case.match!r}: {rest[:300]}", wall)
    if case.seconds is not None and body_s > case.seconds:
        return Outcome(False, f"took {body_s:.1f} s, the bound is {case.seconds} s", wall)
    return Outcome(True, f"{kind} {rest[:200]}", wall)


def _judge_interrupt(case: Case, rc: int, out: str, err: str, wall: float, after: Optional[float]) -> Outcome:
    m = None
    for m in _VERDICT.finditer(out):
        pass
    if after is None:
        return Outcome(False, "no SIGINT was sent: the snippet ended before started() plus the delay", wall)
    if "Exception ignored" in err:
        return Outcome(False, f"the KeyboardInterrupt was printed and dropped: {err.strip()[:300]}", wall)
    if m is None:
        tail = (err.strip().splitlines() or [""])[-1][:300]
        return Outcome(False, f"no verdict (exit {rc}): {tail}", wall)
    kind, rest = m.group(2), m.group(3).strip()
    if kind == "ok":
        return Outcome(False, "the call ran to its end: the SIGINT was lost", wall)
    name = rest.split(":", 1)[0]
    if name != "builtins.KeyboardInterrupt":
        what = "panic" if "PanicException" in name else "not a KeyboardInterrupt"
        return Outcome(False, f"{what}: {rest[:300]}", wall)
    if rc != 0:
        return Outcome(False, f"exit code {rc} after the interrupt", wall)
    if after > PROMPT:
        return Outcome(False, f"exited {after:.1f} s after SIGINT, the bound is {PROMPT} s", wall)
    return Outcome(True, f"interrupted, exit {after:.2f} s after SIGINT", wall)


# ---------------------------------------------------------------------------
# The cases.

CASES: List[Case] = []


def case(id: str, code: str = "", **kw) -> None:
    CASES.append(Case(id=id, code=code, **kw))


def cli(id: str, *argv: str, **kw) -> None:
    CASES.append(Case(id=id, argv=list(argv), **kw))


RING = "m = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))\nx0 = np.linspace(-1, 1, 6)\n"
SCHED = ("sched = sc.Schedule(4, [sc.Segment(1.0, [(0, 1, sc.Const(1.0)), (1, 2, sc.Const(1.0))]),"
         " sc.Segment(1.0, [(2, 3, sc.Const(1.0)), (3, 0, sc.Const(1.0))])], periodic=True)\n"
         "m = sc.SingleIntegrator(sched, sc.Saturation(1.0))\nx0 = np.array([1.0, -1.0, 0.5, 0.2])\n")
SCHED_TOML = ('n = 4\nperiodic = true\n[[schedule.segments]]\nduration = 1.0\nedges = [[0, 1], [1, 2]]\n'
              '[[schedule.segments]]\nduration = 1.0\nedges = [[2, 3], [3, 0]]')
PASSWD = ("root:", "daemon:", "/bin/")

# 1. Memory: sizes from input are checked against the budget before allocating.
case("mem-path-1e9", "sc.Graph.path(10**9)", expect="error")
case("mem-complete-1e5", "sc.Graph.complete(10**5)", expect="error")
case("mem-erdos-renyi-1e5-p1", "sc.Graph.erdos_renyi(10**5, 1.0)", expect="error")
case("mem-random-regular-1e7-d6", "sc.Graph.random_regular(6, 10**7)", timeout=40)
case("mem-ring-1e9", "sc.Graph.ring(10**9)", expect="error")
case("mem-star-1e9", "sc.Graph.star(10**9)", expect="error")
case("mem-ring-1e7-k4e6", "sc.Graph.ring(10**7, 4 * 10**6)", expect="error")
case("mem-watts-strogatz-1e8", "sc.Graph.watts_strogatz(10**8, 20, 0.1)", expect="error")
case("mem-from-edges-n-1e12", "sc.Graph.from_edges(10**12, [(0, 1)])", expect="error")
case("mem-schedule-n-1e12", "sc.Schedule(10**12, [sc.Segment(1.0, [(0, 1, sc.Const(1.0))])])", expect="error")
case("mem-scenario-ring-1e7-k4e6", "sc.load_scenario('s.toml')", expect="error",
     files={"s.toml": scen('kind = "generator"\ngenerator = "ring"\nn = 10000000\nk = 4000000')})
case("mem-dense-eval-1e6-points-1000-agents",
     "m = sc.SingleIntegrator(sc.Graph.ring(1000), sc.Saturation(1.0))\n"
     "res = sc.simulate(m, np.random.default_rng(1).uniform(-1, 1, 1000), (0, 5), dense_output=True)\n"
     "res.sol(np.linspace(0, 5, 10**6))", expect="error")
case("mem-t-eval-1e8-points-100-agents",
     "m = sc.SingleIntegrator(sc.Graph.ring(100), sc.Saturation(1.0))\n"
     "sc.simulate(m, np.linspace(-1, 1, 100), (0, 1), t_eval=np.linspace(0, 1, 10**8))", expect="error")
case("mem-laplacian-sparse-1e5", "import scipy.sparse as sps\nassert sps.issparse(sc.Graph.ring(10**5).laplacian())")
case("mem-spectrum-dense-1e5", "sc.Graph.ring(10**5).laplacian_spectrum()", expect="error")
case("mem-unpickle-graph-n-1e12",
     "_satcons._unpickle('Graph', '{\"n\": 1000000000000, \"directed\": false, \"edges\": [[0, 1, 1.0]]}')",
     expect="error")
case("mem-unpickle-schedule-n-1e12",
     "_satcons._unpickle('Schedule', '{\"n\": 1000000000000, \"segments\": [{\"duration\": 1.0, \"edges\": "
     "[[0, 1, {\"law\": \"const\", \"a\": 1.0}]]}], \"periodic\": false}')", expect="error")
case("mem-schedule-breakpoints-period-1e-9",
     "s = sc.Schedule(2, [sc.Segment(1e-9, [(0, 1, sc.Const(1.0))])], periodic=True)\ns.breakpoints(0, 1e3)",
     expect="error")
case("mem-model-breakpoints-period-1e-9",
     "s = sc.Schedule(2, [sc.Segment(1e-9, [(0, 1, sc.Const(1.0))])], periodic=True)\n"
     "sc.SingleIntegrator(s, sc.Saturation(1.0)).breakpoints(0, 1e3)", expect="error")
case("mem-simulate-period-1e-9",
     "s = sc.Schedule(2, [sc.Segment(1e-9, [(0, 1, sc.Const(1.0))])], periodic=True)\n"
     "sc.simulate(sc.SingleIntegrator(s, sc.Saturation(1.0)), [1.0, -1.0], (0, 1e3), max_steps=1000)")
case("mem-domain-of-attraction-1e12-samples",
     RING + "sc.domain_of_attraction(m, 10**12, progress=False)", expect="error")
case("mem-budget-tiny-simulate",
     RING + "sc.set_memory_budget(1000)\nsc.simulate(m, x0, (0, 5))")
case("mem-simulate-memory-budget-arg-1",
     RING + "sc.simulate(m, x0, (0, 50), memory_budget=1)")

# 2. No panics: indices, counts and arithmetic on input are checked.
case("panic-saturation-bounds-5-of-3", "sc.Saturation([1.0, 2.0, 3.0]).bounds(5)", expect="error", match="agent")
case("panic-saturation-kinks-5-of-3", "sc.Saturation([1.0, 2.0, 3.0]).kinks(5)", expect="error", match="agent")
case("panic-saturation-linear-region-5-of-3", "sc.Saturation([1.0, 2.0, 3.0]).linear_region(5)",
     expect="error", match="agent")
case("panic-saturation-call-agent-5-of-3", "sc.Saturation([1.0, 2.0, 3.0])(0.5, agent=5)", expect="error",
     match="agent")
case("panic-smooth-antiderivative-agent-99", "sc.SmoothSaturation([1.0, 2.0])(np.zeros(3), agent=99)",
     expect="error")
case("panic-asym-bounds-agent-2**40", "sc.AsymmetricSaturation([-1.0, -1.0], [1.0, 1.0]).bounds(2**40)",
     expect="error", match="agent")
case("panic-saturation-call-agent-negative", "sc.Saturation(1.0)(0.5, agent=-1)", expect="error", match="agent")
case("panic-saturation-vector-call-length-mismatch", "sc.Saturation([1.0, 2.0, 3.0])(np.zeros(5))")
case("panic-ring-k-2**63", "sc.Graph.ring(3, 2**63)", expect="error")
case("panic-ring-k-2**64-1", "sc.Graph.ring(3, 2**64 - 1)", expect="error")
case("panic-random-regular-2**33-2**31+1", "sc.Graph.random_regular(2**31 + 1, 2**33)", expect="error")
case("panic-watts-strogatz-k-2**62", "sc.Graph.watts_strogatz(10, 2**62, 0.1)", expect="error")
case("panic-unpickle-asym-lo-above-hi",
     "s = _satcons._unpickle('AsymmetricSaturation', '{\"kind\":\"asymmetric\",\"lo\":[1.0, 2.0],\"hi\":[-1.0, -2.0]}')\n"
     "s(np.array([0.5, 0.5]))\ns.bounds(0)", expect="error")
case("panic-unpickle-asym-length-mismatch",
     "s = _satcons._unpickle('AsymmetricSaturation', '{\"kind\":\"asymmetric\",\"lo\":[-1.0],\"hi\":[1.0, 2.0, 3.0]}')\n"
     "s(np.zeros(3))\ns.bounds(2)", expect="error")
case("panic-unpickle-saturation-negative-level",
     "s = _satcons._unpickle('Saturation', '{\"kind\":\"symmetric\",\"levels\":[-1.0, 0.0]}')\ns(np.ones(2))",
     expect="error")
case("panic-unpickle-graph-edge-out-of-range",
     "g = _satcons._unpickle('Graph', '{\"n\": 3, \"directed\": false, \"edges\": [[0, 7, 1.0]]}')\n"
     "g.laplacian(); g.degrees()", expect="error")
case("panic-unpickle-graph-negative-n",
     "_satcons._unpickle('Graph', '{\"n\": -3, \"directed\": false, \"edges\": []}')", expect="error")
case("panic-unpickle-graph-nan-weight",
     "g = _satcons._unpickle('Graph', '{\"n\": 2, \"directed\": false, \"edges\": [[0, 1, -1.0]]}')\n"
     "g.laplacian_spectrum()", expect="error")
case("panic-unpickle-model-mismatched-levels",
     "m = _satcons._unpickle('SingleIntegrator', '{\"kind\":\"single\",\"topology\":{\"fixed\":{\"n\":4,\"directed\":false,"
     "\"edges\":[[0,1,1.0],[1,2,1.0],[2,3,1.0]]}},\"saturation\":{\"kind\":\"symmetric\",\"levels\":[1.0, 2.0]}}')\n"
     "m.rhs(0.0, np.zeros(4))\nsc.simulate(m, np.zeros(4), (0, 1))", expect="error")
case("panic-unpickle-schedule-negative-duration",
     "s = _satcons._unpickle('Schedule', '{\"n\": 2, \"segments\": [{\"duration\": -1.0, \"edges\": "
     "[[0, 1, {\"law\": \"const\", \"a\": 1.0}]]}], \"periodic\": true}')\ns.breakpoints(0, 10)\ns.active_edges(0.5)",
     expect="error")
case("panic-unpickle-schedule-edge-out-of-range",
     "s = _satcons._unpickle('Schedule', '{\"n\": 2, \"segments\": [{\"duration\": 1.0, \"edges\": "
     "[[0, 9, {\"law\": \"const\", \"a\": 1.0}]]}], \"periodic\": true}')\n"
     "sc.simulate(sc.SingleIntegrator(s, sc.Saturation(1.0)), [1.0, 0.0], (0, 3))", expect="error")
case("panic-unpickle-schedule-no-segments",
     "s = _satcons._unpickle('Schedule', '{\"n\": 2, \"segments\": [], \"periodic\": true}')\n"
     "s.breakpoints(0, 10)\ns.active_edges(3.0)\ns.length", expect="error")
case("panic-unpickle-garbage-json", "_satcons._unpickle('Graph', '[[[')", expect="error")
case("panic-unpickle-unknown-kind", "_satcons._unpickle('Rocket', '{}')", expect="error")
case("panic-unpickle-json-not-str", "_satcons._unpickle('Graph', 5)", expect="error")
case("panic-rhs-wrong-length", RING + "m.rhs(0.0, np.zeros(2))", expect="error")
case("panic-spread-wrong-length", RING + "_satcons._spread(m, np.zeros(1))", expect="error")
case("panic-decision-value-empty", RING + "_satcons._decision_value(m, np.zeros(0))", expect="error")
case("panic-dense-from-parts-mismatch",
     "d = _satcons._dense_from_parts(3, np.array([0.0, 1.0]), np.zeros(5))\nd(0.5)", expect="error")
case("panic-dense-from-parts-dim-huge",
     "d = _satcons._dense_from_parts(2**62, np.array([0.0, 1.0]), np.zeros(5))\nd(0.5)", expect="error")
case("panic-dense-from-parts-dim-zero",
     "d = _satcons._dense_from_parts(0, np.array([0.0, 1.0]), np.zeros(5))\nd(np.linspace(0, 1, 3))")
case("panic-dense-from-parts-unsorted-t",
     "d = _satcons._dense_from_parts(1, np.array([1.0, 0.0, 2.0]), np.zeros(10))\nd(0.5); d(1.5)")
case("panic-predict-wrong-length", RING + "sc.predict(m, np.zeros(3))", expect="error")
case("panic-active-edges-nan", SCHED + "sched.active_edges(float('nan'))")
case("panic-active-edges-inf", SCHED + "sched.active_edges(float('inf'))")
case("panic-active-edges-negative-huge", SCHED + "sched.active_edges(-1e300)")
case("panic-segment-self-loop", "sc.Schedule(2, [sc.Segment(1.0, [(0, 0, sc.Const(1.0))])])", expect="error")
case("panic-segment-edge-out-of-range", "sc.Schedule(2, [sc.Segment(1.0, [(0, 5, sc.Const(1.0))])])",
     expect="error")
case("panic-segment-negative-duration", "sc.Schedule(2, [sc.Segment(-1.0, [(0, 1, sc.Const(1.0))])])",
     expect="error")
case("panic-segment-nan-duration", "sc.Schedule(2, [sc.Segment(float('nan'), [(0, 1, sc.Const(1.0))])])",
     expect="error")
case("panic-schedule-no-segments", "sc.Schedule(2, [], periodic=True).breakpoints(0, 5)")
case("panic-graph-path-0", "g = sc.Graph.path(0)\ng.laplacian_spectrum()\ng.algebraic_connectivity()")
case("panic-graph-single-agent",
     "g = sc.Graph.path(1)\ng.laplacian_spectrum(); g.algebraic_connectivity(); g.lambda_max(); g.left_null_vector()\n"
     "sc.simulate(sc.SingleIntegrator(g, sc.Saturation(1.0)), [0.5], (0, 1))")
case("panic-left-null-vector-disconnected-directed",
     "sc.Graph.from_edges(4, [(0, 1), (2, 3)], directed=True).left_null_vector()")
case("panic-watts-strogatz-k-half-n", "sc.Graph.watts_strogatz(10, 5, 0.5)", expect="error", match="k")
case("panic-random-regular-odd-degree-sum", "sc.Graph.random_regular(3, 5)", expect="error")
case("panic-random-regular-d-equals-n", "sc.Graph.random_regular(4, 4)", expect="error")
case("panic-dense-solution-outside-span",
     RING + "res = sc.simulate(m, x0, (0, 5), dense_output=True)\nres.sol(float('nan')); res.sol(1e300); res.sol(-5.0)")

# 4. No unbounded loops.
case("loop-periodic-span-1e17", SCHED + "sc.simulate(m, x0, (1e17, 1e17 + 100))", seconds=10)
case("loop-periodic-span-1e300", SCHED + "sc.simulate(m, x0, (1e300, 1e300 * 1.0000001), max_steps=1000)",
     seconds=10)
case("loop-schedule-breakpoints-1e17", SCHED + "sched.breakpoints(1e17, 1e17 + 100)", seconds=5)
case("loop-rkc-weights-1e12",
     # max_steps bounds RKC's work (its steps take up to 250 evaluations),
     # not only its steps: about 6e6 evaluations, not 2.5e8.
     "g = sc.Graph.from_edges(50, [(i, (i + 1) % 50, 1e12) for i in range(50)])\n"
     "m = sc.SingleIntegrator(g, sc.Saturation(1.0))\n"
     "res = sc.simulate(m, np.random.default_rng(0).uniform(-3, 3, 50), (0, 10.0), method='rkc')\n"
     "assert res.status == 'max_steps' and 'rodas' in res.message, res.message",
     seconds=15)
WEIGHTED_RING = ("g = sc.Graph.from_edges(6, [(i, (i + 1) % 6, {w}) for i in range(6)])\n"
                 "m = sc.SingleIntegrator(g, sc.Saturation(1.0))\nx0 = np.linspace(-2, 2, 6)\n")
# Extreme weights: the exact tail ends a run that has settled below the
# tolerance however large |M| is; RODAS's first step does not underflow.
case("weights-1e300-auto", WEIGHTED_RING.format(w="1e300") +
     "res = sc.simulate(m, x0, (0, 1))\nassert res.status == 'finished' and res.nstep < 200, res.message\n"
     "assert abs(res.y[:, -1]).max() < 1e-6", seconds=10)
case("weights-1e150-rodas", WEIGHTED_RING.format(w="1e150") +
     "res = sc.simulate(m, x0, (0, 1), method='rodas')\nassert res.status == 'finished', res.message\n"
     "assert abs(res.y[:, -1]).max() < 1e-6", seconds=10)
case("weights-subnormal-auto-span-1e308", WEIGHTED_RING.format(w="5e-324") +
     "res = sc.simulate(m, x0, (0, 1e308))\nassert res.status == 'finished', res.message", seconds=10)
case("weights-1e150-dopri5-message-short", WEIGHTED_RING.format(w="1e150") +
     "res = sc.simulate(m, x0, (0, 1), method='dopri5', max_steps=1000)\n"
     "assert res.status == 'max_steps' and res.message.startswith('stopped at t = 7.7'), res.message\n"
     "assert len(res.message.split(':')[0]) < 40, res.message", seconds=10)
case("loop-schedule-breakpoints-infinite", SCHED + "sched.breakpoints(0, float('inf'))", expect="error", seconds=5)
case("loop-schedule-breakpoints-nan", SCHED + "sched.breakpoints(float('nan'), 1.0)", seconds=5)
case("loop-periodic-span-1e308-max-steps", SCHED + "sc.simulate(m, x0, (0, 1e308), max_steps=1000)", seconds=10)
case("loop-scenario-span-1e17", "sc.load_scenario('s.toml').simulate()", seconds=10,
     files={"s.toml": scen(schedule=SCHED_TOML, t_span="[1e17, 100000000000000100.0]",
                           initial='kind = "explicit"\nvalues = [1.0, -1.0, 0.5, 0.2]')})
case("loop-scenario-span-1e17-validate", "sc.validate_scenario('s.toml'); sc.load_scenario('s.toml').simulate()",
     seconds=10, files={"s.toml": scen(schedule=SCHED_TOML, t_span="[1e17, 1.00000000000001e17]",
                                       initial='kind = "explicit"\nvalues = [1.0, -1.0, 0.5, 0.2]')})
case("loop-random-regular-1000-998", "g = sc.Graph.random_regular(998, 1000)\nassert g.num_edges == 499000",
     expect="ok", seconds=10)
case("loop-random-regular-40-38", "g = sc.Graph.random_regular(38, 40, seed=3)\nassert g.num_edges == 760",
     expect="ok", seconds=5)
case("loop-random-regular-41-40", "g = sc.Graph.random_regular(40, 41)\nassert g.num_edges == 820",
     expect="ok", seconds=5)
case("loop-erdos-renyi-3e5-sparse", "g = sc.Graph.erdos_renyi(3 * 10**5, 1e-5)\nassert g.n == 3 * 10**5",
     expect="ok", seconds=10)
case("loop-erdos-renyi-p-nan", "sc.Graph.erdos_renyi(10, float('nan'))", expect="error", match="p")
case("loop-erdos-renyi-p-2", "sc.Graph.erdos_renyi(10, 2.0)", expect="error", match="p")
case("loop-erdos-renyi-p-negative", "sc.Graph.erdos_renyi(10, -0.1)", expect="error", match="p")
case("loop-watts-strogatz-p-nan", "sc.Graph.watts_strogatz(10, 2, float('nan'))", expect="error", match="p")
case("loop-simulate-tiny-max-step", RING + "sc.simulate(m, x0, (0, 1e6), max_step=1e-300, max_steps=2000)",
     seconds=10)
case("loop-simulate-span-infinite", RING + "sc.simulate(m, x0, (0, float('inf')))", expect="error", seconds=5)
case("loop-simulate-span-nan", RING + "sc.simulate(m, x0, (float('nan'), 1.0))", expect="error")
case("loop-sweep-periodic-1e17", SCHED + "sc.sweep(m, np.tile(x0, (4, 1)), (1e17, 1e17 + 100), progress=False)",
     seconds=10)

# 5. Files: confined, regular, bounded; no content of other files in errors.
def _fifo(name: str) -> Callable[[Path], None]:
    return lambda tmp: os.mkfifo(tmp / name)


def _symlink(name: str, target: str) -> Callable[[Path], None]:
    return lambda tmp: os.symlink(target, tmp / name)


def _sparse(name: str, size: int) -> Callable[[Path], None]:
    def make(tmp: Path) -> None:
        with open(tmp / name, "wb") as f:
            f.truncate(size)
    return make


def _file_graph(path: str) -> str:
    return scen(f'kind = "file"\npath = "{path}"')


for _id, _path in [("traversal", "../../../../../../../../etc/passwd"), ("absolute", "/etc/passwd")]:
    case(f"file-graph-path-{_id}", "sc.load_scenario('s.toml')", expect="error", forbid=PASSWD,
         files={"s.toml": _file_graph(_path)})
    case(f"file-graph-path-{_id}-validate", "print(sc.validate_scenario('s.toml'))", forbid=PASSWD,
         files={"s.toml": _file_graph(_path)})
    cli(f"cli-run-graph-path-{_id}", "run", "s.toml", "--no-plot", expect="error", forbid=PASSWD,
        files={"s.toml": _file_graph(_path)})
    cli(f"cli-validate-graph-path-{_id}", "validate", "s.toml", expect="error", forbid=PASSWD,
        files={"s.toml": _file_graph(_path)})
case("file-graph-symlink-escaping", "sc.load_scenario('s.toml')", expect="error", forbid=PASSWD,
     files={"s.toml": _file_graph("edges.csv")}, setup=_symlink("edges.csv", "/etc/passwd"))
case("file-graph-fifo", "sc.load_scenario('s.toml')", expect="error", seconds=5,
     files={"s.toml": _file_graph("pipe.csv")}, setup=_fifo("pipe.csv"))
case("file-graph-dev-zero", "sc.load_scenario('s.toml')", expect="error", seconds=5,
     files={"s.toml": _file_graph("/dev/zero")})
case("file-graph-symlink-dev-zero", "sc.load_scenario('s.toml')", expect="error", seconds=5,
     files={"s.toml": _file_graph("zero.csv")}, setup=_symlink("zero.csv", "/dev/zero"))
case("file-graph-directory", "sc.load_scenario('s.toml')", expect="error",
     files={"s.toml": _file_graph("sub"), "sub/x": "0,1\n"})
case("file-graph-missing", "sc.load_scenario('s.toml')", expect="error", files={"s.toml": _file_graph("no.csv")})
case("file-graph-nul-bytes-1mb", "sc.load_scenario('s.toml')", expect="error", forbid=("no agents",),
     files={"s.toml": _file_graph("e.csv"), "e.csv": b"\0" * 2**20})
case("file-graph-nul-bytes-2gb-sparse", "sc.load_scenario('s.toml')", expect="error", forbid=("no agents",),
     seconds=5, files={"s.toml": _file_graph("e.csv")}, setup=_sparse("e.csv", 2 * 2**30))
case("file-graph-invalid-utf8", "sc.load_scenario('s.toml')", expect="error",
     files={"s.toml": _file_graph("e.csv"), "e.csv": bytes(range(256)) * 64})
case("file-graph-huge-index", "sc.load_scenario('s.toml')", expect="error",
     files={"s.toml": _file_graph("e.csv"), "e.csv": "0,1\n1,99999999999999\n"})
case("file-graph-huge-n", "sc.load_scenario('s.toml')", expect="error",
     files={"s.toml": scen('kind = "file"\npath = "e.csv"\nn = 100000000000'), "e.csv": "0,1\n"})
case("file-graph-nan-weight", "sc.load_scenario('s.toml')", expect="error",
     files={"s.toml": _file_graph("e.csv"), "e.csv": "0,1,nan\n1,2,1\n"})
case("file-graph-empty", "sc.load_scenario('s.toml')", expect="error",
     files={"s.toml": _file_graph("e.csv"), "e.csv": ""})
case("file-graph-good-relative", "sc.load_scenario('s.toml').simulate()", expect="ok",
     files={"s.toml": _file_graph("data/e.csv"), "data/e.csv": "i,j,w\n0,1\n1,2,0.5\n2,3\n3,4\n4,5\n"})
case("file-scenario-fifo", "sc.load_scenario('s.toml')", expect="error", seconds=5, setup=_fifo("s.toml"))
case("file-scenario-dev-zero", "sc.load_scenario('/dev/zero')", expect="error", seconds=5)
case("file-scenario-validate-dev-zero", "print(sc.validate_scenario('/dev/zero'))", seconds=5)
case("file-scenario-2gb-sparse", "sc.load_scenario('s.toml')", expect="error", seconds=5,
     setup=_sparse("s.toml", 2 * 2**30))
case("file-scenario-directory", "sc.load_scenario('.')", expect="error")
case("file-scenario-nul-in-path", "sc.load_scenario('s\\x00.toml')", expect="error")
case("file-scenario-path-int", "sc.load_scenario(123)", expect="error")
case("file-scenario-path-none", "sc.validate_scenario(None)", expect="error")
case("file-scenario-binary", "sc.load_scenario('s.toml')", expect="error", files={"s.toml": bytes(range(256))})
cli("cli-run-graph-fifo", "run", "s.toml", "--no-plot", expect="error", seconds=8,
    files={"s.toml": _file_graph("pipe.csv")}, setup=_fifo("pipe.csv"))
cli("cli-validate-dev-zero", "validate", "/dev/zero", expect="error", seconds=8)
cli("cli-validate-fifo", "validate", "s.toml", expect="error", seconds=8, setup=_fifo("s.toml"))

# Scenario files with bad values (each must be a ScenarioError).
for _id, _text in [
    ("n-negative", scen('kind = "generator"\ngenerator = "ring"\nn = -5')),
    ("n-huge", scen('kind = "generator"\ngenerator = "path"\nn = 9223372036854775807')),
    ("n-float", scen('kind = "generator"\ngenerator = "path"\nn = 5.5')),
    ("ring-k-huge", scen('kind = "generator"\ngenerator = "ring"\nn = 10\nk = 9223372036854775807')),
    ("random-regular-huge", scen('kind = "generator"\ngenerator = "random_regular"\nn = 8589934592\nd = 2147483649')),
    ("erdos-renyi-p-nan", scen('kind = "generator"\ngenerator = "erdos_renyi"\nn = 10\np = nan')),
    ("watts-strogatz-k-huge", scen('kind = "generator"\ngenerator = "watts_strogatz"\nn = 10\nk = 4611686018427387904\np = 0.1')),
    ("seed-negative", scen('kind = "generator"\ngenerator = "erdos_renyi"\nn = 10\np = 0.5\nseed = -1')),
    ("edges-index-huge", scen('kind = "edges"\nn = 3\nedges = [[0, 9223372036854775807]]')),
    ("edges-index-negative", scen('kind = "edges"\nn = 3\nedges = [[0, -1]]')),
    ("edges-weight-inf", scen('kind = "edges"\nn = 3\nedges = [[0, 1, inf], [1, 2]]')),
    ("edges-wrong-arity", scen('kind = "edges"\nn = 3\nedges = [[0, 1, 2, 3]]')),
    ("edges-n-huge", scen('kind = "edges"\nn = 1000000000000\nedges = [[0, 1]]')),
    ("span-nan", scen(t_span="[nan, 1.0]")),
    ("span-inf", scen(t_span="[0.0, inf]")),
    ("span-reversed", scen(t_span="[5.0, 0.0]")),
    ("span-one-value", scen(t_span="[5.0]")),
    ("levels-negative", scen(saturation='kind = "symmetric"\nlevels = -1.0')),
    ("levels-wrong-count", scen(saturation='kind = "symmetric"\nlevels = [1.0, 2.0]')),
    ("asym-lo-above-hi", scen(saturation='kind = "asymmetric"\nlo = 1.0\nhi = -1.0')),
    ("initial-uniform-lo-above-hi", scen(initial='kind = "uniform"\nlo = 5.0\nhi = -5.0')),
    ("initial-uniform-inf", scen(initial='kind = "uniform"\nlo = -inf\nhi = inf')),
    ("initial-explicit-nan", scen(initial='kind = "explicit"\nvalues = [nan, 1, 2, 3, 4, 5]')),
    ("initial-mean-huge", scen(initial='kind = "uniform"\nlo = -1.0\nhi = 1.0\nmean = 1e308')),
    ("solver-rtol-negative", scen(solver="rtol = -1.0")),
    ("solver-rtol-nan", scen(solver="rtol = nan")),
    ("solver-max-steps-negative", scen(solver="max_steps = -1")),
    ("solver-max-step-zero", scen(solver="max_step = 0.0")),
    ("output-n-points-huge", scen(output="n_points = 9223372036854775807")),
    ("output-n-points-1e9", scen(output="n_points = 1000000000")),
    ("output-format-unknown", scen(output='format = "xlsx"')),
    ("schedule-period-tiny", scen(schedule='n = 2\nperiodic = true\n[[schedule.segments]]\nduration = 1e-300\nedges = [[0, 1]]')),
    ("schedule-n-huge", scen(schedule='n = 1000000000000\n[[schedule.segments]]\nduration = 1.0\nedges = [[0, 1]]')),
    ("schedule-law-nan", scen(schedule='n = 2\n[[schedule.segments]]\nduration = 1.0\nedges = [[0, 1, { law = "sine", offset = nan, amplitude = 1.0 }]]')),
    ("deep-nesting", 'model = "single"\nt_span = [0.0, 1.0]\nx = ' + "[" * 5000 + "]" * 5000 + "\n"),
    ("not-toml", "this is = = not toml [[[\n"),
]:
    case(f"scenario-{_id}", "sc.load_scenario('s.toml').simulate(max_steps=5000)", files={"s.toml": _text},
         seconds=10)

# 6. Numbers that overflow.
case("overflow-predict-order-independent",
     "m = sc.SingleIntegrator(sc.Graph.complete(4), sc.Saturation(1.0))\n"
     "a = sc.predict(m, [1.7e308, 1.7e308, -1.7e308, -1.7e308])\n"
     "b = sc.predict(m, [1.7e308, -1.7e308, 1.7e308, -1.7e308])\n"
     "c = sc.predict(m, [-1.7e308, -1.7e308, 1.7e308, 1.7e308])\n"
     "assert a.consensus == b.consensus == c.consensus, (a, b, c)\n"
     "assert a.decision_value == b.decision_value == c.decision_value, (a, b, c)")
case("overflow-predict-sum-overflows",
     "m = sc.SingleIntegrator(sc.Graph.complete(3), sc.Saturation(1.0))\n"
     "p = sc.predict(m, [1.7e308, 1.7e308, 1.7e308])\n"
     "assert p.decision_value is None or np.isfinite(p.decision_value), p")
case("overflow-double-integrator-velocity-1e150",
     "m = sc.DoubleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))\n"
     "r = sc.simulate(m, [0, 0, 0, 0, 1e150, -1e150, 1e150, -1e150], (0, 10))\n"
     "assert r.success or r.t_final > 0, r.message")
case("overflow-simulate-x0-1e308", RING + "sc.simulate(m, np.array([1e308, -1e308, 1e308, -1e308, 1e308, -1e308]), (0, 5), max_steps=10000)")
case("overflow-simulate-span-full-range", RING + "sc.simulate(m, x0, (-1e308, 1e308), max_steps=1000)", seconds=10)
case("overflow-sine-weights-huge",
     "s = sc.Schedule(2, [sc.Segment(1.0, [(0, 1, sc.Sine(1e308, 1e308))])])\n"
     "sc.simulate(sc.SingleIntegrator(s, sc.Saturation(1.0)), [1.0, -1.0], (0, 1), max_steps=1000)")
case("overflow-graph-weights-1e308",
     "g = sc.Graph.from_edges(3, [(0, 1, 1e308), (1, 2, 1e308), (0, 2, 1e308)])\n"
     "g.laplacian_spectrum(); g.lambda_max()\nsc.simulate(sc.SingleIntegrator(g, sc.Saturation(1.0)), [1.0, 0.0, -1.0], (0, 1), max_steps=1000)")
case("overflow-saturation-level-max", "s = sc.Saturation(1.7976931348623157e308)\ns.antiderivative(np.array([1e308, -1e308]))")
case("overflow-sweep-x0-1e308",
     RING + "sc.sweep(m, np.full((2, 6), 1e308) * np.array([1, -1, 1, -1, 1, -1]), (0, 5), max_steps=10000, progress=False)")
case("overflow-set-memory-budget-2**64", "sc.set_memory_budget(2**64)", expect="error", match="nbytes")
case("overflow-set-memory-budget-negative", "sc.set_memory_budget(-1)", expect="error", match="nbytes")
case("overflow-simulate-memory-budget-negative", RING + "sc.simulate(m, x0, memory_budget=-1)", expect="error",
     match="memory_budget")
case("overflow-simulate-max-steps-2**64", RING + "sc.simulate(m, x0, max_steps=2**64)", expect="error",
     match="max_steps")
case("overflow-sweep-max-steps-negative", RING + "sc.sweep(m, np.tile(x0, (2, 1)), max_steps=-1, progress=False)",
     expect="error", match="max_steps")

# 7. One error type, naming the argument; no silent coercions.
case("type-complete-negative", "sc.Graph.complete(-1)", expect="error", match="n")
case("type-ring-negative", "sc.Graph.ring(-1)", expect="error", match="n")
case("type-ring-k-negative", "sc.Graph.ring(5, -1)", expect="error", match="k")
case("type-path-float", "sc.Graph.path(2.5)", expect="error", match="n")
case("type-path-str", "sc.Graph.path('3')", expect="error", match="n")
case("type-path-none", "sc.Graph.path(None)", expect="error", match="n")
case("type-path-bool", "sc.Graph.path(True)", expect="error", match="n")
case("type-star-2**64", "sc.Graph.star(2**64)", expect="error", match="n")
case("type-erdos-renyi-seed-negative", "sc.Graph.erdos_renyi(5, 0.5, seed=-1)", expect="error", match="seed")
case("type-erdos-renyi-seed-2**64", "sc.Graph.erdos_renyi(5, 0.5, seed=2**64)", expect="error", match="seed")
case("type-erdos-renyi-p-str", "sc.Graph.erdos_renyi(5, '0.5')", expect="error", match="p")
case("type-random-regular-seed-float", "sc.Graph.random_regular(2, 6, seed=1.5)", expect="error", match="seed")
case("type-watts-strogatz-p-complex", "sc.Graph.watts_strogatz(10, 2, 0.1j)", expect="error", match="p")
case("type-from-edges-n-negative", "sc.Graph.from_edges(-1, [])", expect="error", match="n")
case("type-from-edges-str", "sc.Graph.from_edges(3, 'abc')", expect="error", match="edges")
case("type-from-edges-none", "sc.Graph.from_edges(3, None)", expect="error", match="edges")
case("type-from-edges-negative-index", "sc.Graph.from_edges(3, [(0, -1)])", expect="error")
case("type-from-edges-index-2**64", "sc.Graph.from_edges(3, [(0, 2**64)])", expect="error")
case("type-from-edges-float-index", "sc.Graph.from_edges(3, [(0, 1.5)])", expect="error")
case("type-from-edges-str-weight", "sc.Graph.from_edges(3, [(0, 1, 'heavy')])", expect="error")
case("type-from-edges-nan-weight", "sc.Graph.from_edges(3, [(0, 1, float('nan'))])", expect="error")
case("type-from-edges-directed-str", "sc.Graph.from_edges(3, [(0, 1)], directed='no')", expect="error",
     match="directed")
case("type-from-edges-numpy-array", "sc.Graph.from_edges(3, np.array([[0, 1], [1, 2]]))")
case("type-from-networkx-str-weight",
     "import networkx as nx\nG = nx.path_graph(3)\nG[0][1]['weight'] = 'heavy'\nsc.Graph.from_networkx(G)",
     expect="error", match="weight")
case("type-from-networkx-not-a-graph", "sc.Graph.from_networkx([1, 2, 3])", expect="error")
case("type-from-networkx-weight-int", "import networkx as nx\nsc.Graph.from_networkx(nx.path_graph(3), weight=5)",
     expect="error", match="weight")
case("type-from-networkx-multigraph",
     "import networkx as nx\nG = nx.MultiGraph([(0, 1), (0, 1), (1, 2)])\nsc.Graph.from_networkx(G)")
case("type-from-networkx-self-loop", "import networkx as nx\nG = nx.Graph([(0, 0), (0, 1)])\nsc.Graph.from_networkx(G)")
case("type-double-integrator-on-schedule", SCHED + "sc.DoubleIntegrator(sched, sc.Saturation(1.0))",
     expect="ok")
case("type-double-integrator-on-schedule-levels-mismatch",
     SCHED + "sc.DoubleIntegrator(sched, sc.Saturation([1.0, 2.0]))", expect="error")
case("type-schedule-directed-str", "sc.Schedule(2, [sc.Segment(1.0, [(0, 1, 1.0)])], directed='yes')",
     expect="error", match="directed")
case("type-single-integrator-topology-str", "sc.SingleIntegrator('ring', sc.Saturation(1.0))", expect="error",
     match="topology")
case("type-single-integrator-saturation-none", "sc.SingleIntegrator(sc.Graph.ring(3), None)", expect="error",
     match="saturation")
case("type-single-integrator-levels-mismatch",
     "sc.SingleIntegrator(sc.Graph.ring(3), sc.Saturation([1.0, 2.0]))", expect="error")
case("type-graph-as-segment", "sc.Schedule(4, [sc.Graph.ring(4)])", expect="error", match="segment")
case("type-schedule-segments-none", "sc.Schedule(4, None)", expect="error", match="segments")
case("type-schedule-n-negative", "sc.Schedule(-1, [sc.Segment(1.0, [(0, 1, sc.Const(1.0))])])", expect="error",
     match="n")
case("type-schedule-period-str", "sc.Schedule(2, [sc.Segment(1.0, [(0, 1, sc.Const(1.0))])], periodic='no')",
     expect="error", match="period")
case("type-segment-edges-str", "sc.Segment(1.0, 'abc')", expect="error", match="edges")
case("type-segment-law-str", "sc.Segment(1.0, [(0, 1, 'fast')])", expect="error")
case("type-const-str", "sc.Const('a')", expect="error")
case("type-sine-nan", "s = sc.Schedule(2, [sc.Segment(1.0, [(0, 1, sc.Sine(float('nan'), 1.0))])])", expect="error")
case("type-saturation-negative", "sc.Saturation(-1.0)", expect="error", match="level")
case("type-saturation-nan", "sc.Saturation(float('nan'))", expect="error", match="level")
case("type-saturation-empty", "sc.Saturation([])", expect="error", match="level")
case("type-saturation-str", "sc.Saturation('1')", expect="error", match="level")
case("type-saturation-none", "sc.Saturation(None)", expect="error", match="level")
case("type-saturation-2d", "sc.Saturation([[1.0, 2.0], [3.0, 4.0]])", expect="error", match="level")
case("type-saturation-complex", "sc.Saturation(1 + 1j)", expect="error", match="level")
case("type-saturation-complex-array", "sc.Saturation(np.array([1 + 1j, 2]))", expect="error", match="level")
case("type-asym-lo-above-hi", "sc.AsymmetricSaturation(1.0, -1.0)", expect="error")
case("type-asym-length-mismatch", "sc.AsymmetricSaturation([-1.0, -1.0], [1.0])", expect="error")
case("type-saturation-call-str", "sc.Saturation(1.0)('x')", expect="error")
case("type-saturation-call-none", "sc.Saturation(1.0)(None)", expect="error")
case("type-saturation-call-2d", "sc.Saturation(1.0)(np.zeros((2, 2)))")
case("type-saturation-call-agent-float", "sc.Saturation([1.0, 2.0])(0.5, agent=1.5)", expect="error",
     match="agent")
case("type-simulate-dense-output-str", RING + "sc.simulate(m, x0, dense_output='no')", expect="error",
     match="dense_output")
case("type-simulate-energy-balance-str", RING + "sc.simulate(m, x0, energy_balance='no')", expect="error",
     match="energy_balance")
case("type-simulate-locate-kinks-str", RING + "sc.simulate(m, x0, locate_kinks='no')", expect="error",
     match="locate_kinks")
case("type-simulate-max-steps-float", RING + "sc.simulate(m, x0, max_steps=2.7)", expect="error",
     match="max_steps")
case("type-simulate-max-steps-bool", RING + "sc.simulate(m, x0, max_steps=True)", expect="error",
     match="max_steps")
case("type-simulate-max-steps-negative", RING + "sc.simulate(m, x0, max_steps=-1)", expect="error",
     match="max_steps")
case("type-simulate-memory-budget-str", RING + "sc.simulate(m, x0, memory_budget='1GB')", expect="error",
     match="memory_budget")
case("type-simulate-model-none", "sc.simulate(None, [1.0, 2.0])", expect="error", match="model")
case("type-simulate-model-graph", "sc.simulate(sc.Graph.ring(3), [1.0, 2.0, 3.0])", expect="error",
     match="model")
case("type-simulate-x0-complex", RING + "sc.simulate(m, x0 + 1j)", expect="error", match="x0")
case("type-simulate-x0-nan", RING + "x0[2] = np.nan\nsc.simulate(m, x0)", expect="error", match="x0")
case("type-simulate-x0-wrong-length", RING + "sc.simulate(m, x0[:4])", expect="error", match="x0")
case("type-simulate-x0-0d", RING + "sc.simulate(m, np.float64(1.0))", expect="error", match="x0")
case("type-simulate-x0-3d", RING + "sc.simulate(m, np.zeros((1, 2, 3)))", expect="error", match="x0")
case("type-simulate-x0-ragged", RING + "sc.simulate(m, [1.0, [2.0, 3.0], 4.0, 5, 6, 7])", expect="error",
     match="x0")
case("type-simulate-x0-object-none", RING + "sc.simulate(m, np.array([None] * 6))", expect="error", match="x0")
case("type-simulate-x0-str", RING + "sc.simulate(m, 'abcdef')", expect="error", match="x0")
case("type-simulate-x0-uint64-2**63", RING + "sc.simulate(m, np.full(6, 2**63, dtype=np.uint64), max_steps=1000)")
case("type-simulate-x0-int8", RING + "r = sc.simulate(m, np.arange(6, dtype=np.int8))\nassert r.success",
     expect="ok")
case("type-simulate-x0-non-contiguous", RING + "r = sc.simulate(m, np.linspace(-1, 1, 12)[::2])\nassert r.success",
     expect="ok")
case("type-simulate-x0-bool", RING + "sc.simulate(m, np.array([True, False] * 3))")
case("type-simulate-t-span-str", RING + "sc.simulate(m, x0, t_span='0,5')", expect="error", match="t_span")
case("type-simulate-t-span-triple", RING + "sc.simulate(m, x0, t_span=(0, 1, 2))", expect="error", match="t_span")
case("type-simulate-t-span-complex", RING + "sc.simulate(m, x0, t_span=(0, 1j))", expect="error", match="t_span")
case("type-simulate-t-span-zero-length", RING + "sc.simulate(m, x0, t_span=(1.0, 1.0))")
case("type-simulate-t-span-reversed", RING + "sc.simulate(m, x0, t_span=(5.0, 0.0))")
case("type-simulate-rtol-zero", RING + "sc.simulate(m, x0, rtol=0.0, atol=0.0)", expect="error")
case("type-simulate-rtol-nan", RING + "sc.simulate(m, x0, rtol=float('nan'))", expect="error", match="rtol")
case("type-simulate-atol-negative", RING + "sc.simulate(m, x0, atol=-1.0)", expect="error", match="atol")
case("type-simulate-rtol-complex", RING + "sc.simulate(m, x0, rtol=1j)", expect="error", match="rtol")
case("type-simulate-first-step-nan", RING + "sc.simulate(m, x0, first_step=float('nan'))", expect="error",
     match="first_step")
case("type-simulate-max-step-zero", RING + "sc.simulate(m, x0, max_step=0.0)", expect="error", match="max_step")
case("type-simulate-max-step-negative", RING + "sc.simulate(m, x0, max_step=-1.0)", expect="error",
     match="max_step")
case("type-simulate-steady-tol-nan", RING + "sc.simulate(m, x0, steady_tol=float('nan'))", expect="error",
     match="steady_tol")
case("type-simulate-strict-invariants-negative", RING + "sc.simulate(m, x0, strict_invariants=-1.0)")
case("type-simulate-t-eval-2d", RING + "sc.simulate(m, x0, (0, 5), t_eval=np.zeros((2, 2)))", expect="error",
     match="t_eval")
case("type-simulate-t-eval-unsorted", RING + "sc.simulate(m, x0, (0, 5), t_eval=[3.0, 1.0, 2.0])")
case("type-simulate-t-eval-outside", RING + "sc.simulate(m, x0, (0, 5), t_eval=[-1.0, 10.0])")
case("type-simulate-t-eval-nan", RING + "sc.simulate(m, x0, (0, 5), t_eval=[1.0, float('nan')])")
case("type-simulate-t-eval-empty", RING + "sc.simulate(m, x0, (0, 5), t_eval=[])")
case("type-simulate-t-eval-complex", RING + "sc.simulate(m, x0, (0, 5), t_eval=[1.0 + 1j])", expect="error",
     match="t_eval")
case("type-predict-x0-complex", RING + "sc.predict(m, x0 + 1j)", expect="error", match="x0")
case("type-predict-model-str", "sc.predict('model', [1.0])", expect="error", match="model")
case("type-dense-call-str", RING + "res = sc.simulate(m, x0, (0, 5), dense_output=True)\nres.sol('abc')",
     expect="error")
case("type-dense-call-none", RING + "res = sc.simulate(m, x0, (0, 5), dense_output=True)\nres.sol(None)",
     expect="error")
case("type-dense-call-2d", RING + "res = sc.simulate(m, x0, (0, 5), dense_output=True)\nres.sol(np.ones((2, 2)))")
case("type-dense-call-complex", RING + "res = sc.simulate(m, x0, (0, 5), dense_output=True)\nres.sol(1j)",
     expect="error")
case("type-adjacency-complex", "sc.Graph.from_adjacency(np.array([[0, 1j], [1j, 0]]))", expect="error")
case("type-adjacency-complex-real-part", "sc.Graph.from_adjacency(np.array([[0, 1 + 1j], [1 + 1j, 0]]))",
     expect="error")
case("type-adjacency-object", "sc.Graph.from_adjacency(np.array([[0, 'a'], ['a', 0]], dtype=object))",
     expect="error")
case("type-adjacency-str", "sc.Graph.from_adjacency('abc')", expect="error")
case("type-adjacency-none", "sc.Graph.from_adjacency(None)", expect="error")
case("type-adjacency-0d", "sc.Graph.from_adjacency(np.float64(1.0))", expect="error")
case("type-adjacency-3d", "sc.Graph.from_adjacency(np.zeros((2, 2, 2)))", expect="error")
case("type-adjacency-non-square", "sc.Graph.from_adjacency(np.zeros((2, 3)))", expect="error")
case("type-adjacency-ragged", "sc.Graph.from_adjacency([[0, 1], [1]])", expect="error")
case("type-adjacency-nan", "sc.Graph.from_adjacency(np.array([[0, np.nan], [np.nan, 0]]))", expect="error")
case("type-adjacency-inf", "sc.Graph.from_adjacency(np.array([[0, np.inf], [np.inf, 0]]))", expect="error")
case("type-adjacency-negative", "sc.Graph.from_adjacency(np.array([[0, -1.0], [-1.0, 0]]))")
case("type-adjacency-fortran", "a = np.asfortranarray([[0, 1.0, 0], [0, 0, 2.0], [3.0, 0, 0]])\n"
     "g = sc.Graph.from_adjacency(a, directed=True)\nassert sorted(g.edges()) == [(0, 1, 1.0), (1, 2, 2.0), (2, 0, 3.0)], g.edges()",
     expect="ok")
case("type-adjacency-non-contiguous", "a = np.zeros((6, 6))\na[0, 2] = a[2, 0] = 1.0\n"
     "g = sc.Graph.from_adjacency(a[::2, ::2])\nassert g.num_edges == 1", expect="ok")
case("type-adjacency-int8", "assert sc.Graph.from_adjacency(np.array([[0, 1], [1, 0]], dtype=np.int8)).num_edges == 1",
     expect="ok")
case("type-adjacency-uint64-2**63", "sc.Graph.from_adjacency(np.array([[0, 2**63], [2**63, 0]], dtype=np.uint64))")
case("type-adjacency-bool", "sc.Graph.from_adjacency(np.array([[False, True], [True, False]]))")
case("type-adjacency-directed-str", "sc.Graph.from_adjacency(np.array([[0, 1.0], [1.0, 0]]), directed='no')",
     expect="error", match="directed")
case("type-adjacency-empty", "sc.Graph.from_adjacency(np.zeros((0, 0)))", expect="error")
case("type-sweep-threads-1e6", RING + "sc.sweep(m, np.tile(x0, (2, 1)), threads=10**6, progress=False)",
     expect="error", match="threads", seconds=2)
case("type-sweep-threads-zero", RING + "sc.sweep(m, np.tile(x0, (2, 1)), threads=0, progress=False)",
     expect="error", match="threads")
case("type-sweep-threads-negative", RING + "sc.sweep(m, np.tile(x0, (2, 1)), threads=-1, progress=False)",
     expect="error", match="threads")
case("type-sweep-threads-float", RING + "sc.sweep(m, np.tile(x0, (2, 1)), threads=2.5, progress=False)",
     expect="error", match="threads")
case("type-sweep-threads-str", RING + "sc.sweep(m, np.tile(x0, (2, 1)), threads='4', progress=False)",
     expect="error", match="threads")
case("type-sweep-max-steps-float", RING + "sc.sweep(m, np.tile(x0, (2, 1)), max_steps=2.7, progress=False)",
     expect="error", match="max_steps")
case("type-sweep-locate-kinks-str", RING + "sc.sweep(m, np.tile(x0, (2, 1)), locate_kinks='no', progress=False)",
     expect="error", match="locate_kinks")
case("type-sweep-x0s-3d", RING + "sc.sweep(m, np.zeros((2, 6, 1)), progress=False)", expect="error", match="x0s")
case("type-sweep-x0s-empty", RING + "sc.sweep(m, np.zeros((0, 6)), progress=False)")
case("type-sweep-x0s-complex", RING + "sc.sweep(m, np.zeros((2, 6)) + 1j, progress=False)", expect="error",
     match="x0s")
case("type-sweep-x0s-nan", RING + "sc.sweep(m, np.full((2, 6), np.nan), progress=False)", expect="error")
case("type-sweep-x0s-fortran", RING + "r = sc.sweep(m, np.asfortranarray(np.tile(x0, (3, 1))), (0, 5), progress=False)\n"
     "assert len(r) == 3", expect="ok")
case("type-sweep-consensus-tol-nan", RING + "sc.sweep(m, np.tile(x0, (2, 1)), consensus_tol=float('nan'), progress=False)",
     expect="error", match="consensus_tol")
case("type-sweep-model-none", "sc.sweep(None, np.zeros((2, 3)), progress=False)", expect="error", match="model")
case("type-sweep-chunk-size-negative",
     RING + "sc.sweep(m, np.tile(x0, (2, 1)), progress=False, chunk_size=-1)")
case("type-doa-n-samples-bool", RING + "sc.domain_of_attraction(m, True, progress=False)", expect="error",
     match="n_samples")
case("type-doa-box-reversed-normal", RING + "sc.domain_of_attraction(m, 4, sampler='normal', box=(5, -5), progress=False)",
     expect="error", match="box")
case("type-doa-box-nan", RING + "sc.domain_of_attraction(m, 4, box=(float('nan'), 1), progress=False)",
     expect="error", match="box")
case("type-doa-seed-negative", RING + "sc.domain_of_attraction(m, 4, seed=-1, progress=False)", expect="error",
     match="seed")
case("type-doa-box-str", RING + "sc.domain_of_attraction(m, 4, box='wide', progress=False)", expect="error",
     match="box")
case("type-set-memory-budget-float", "sc.set_memory_budget(1.5e9)", expect="error", match="nbytes")
case("type-set-memory-budget-zero", "sc.set_memory_budget(0)", expect="error", match="nbytes")
case("type-pickle-roundtrip-everything",
     "import pickle\n" + SCHED +
     "objs = [sc.Graph.ring(5), sched, m, sc.AsymmetricSaturation([-1.0, -2.0], [1.0, 2.0]), sc.Identity(),\n"
     "        sc.SmoothSaturation(2.0), sc.DoubleIntegrator(sc.Graph.path(3), sc.Saturation(1.0))]\n"
     "for o in objs:\n    assert repr(pickle.loads(pickle.dumps(o))) == repr(o)", expect="ok")

# 8. Inconsistent sparse input is refused before scipy sees it.
_BAD_CSR = ("import scipy.sparse as sp\n"
            "a = sp.csr_matrix((np.ones(4), np.array([0, 1, 2, 0]), np.array([0, 3, 1, 4])), shape=(3, 3))\n")
for _k in range(5):
    case(f"sparse-indptr-not-monotone-run{_k + 1}", _BAD_CSR + "sc.Graph.from_adjacency(a)", expect="error",
         match="indptr", fresh=True)
case("sparse-indptr-not-monotone-directed",
     _BAD_CSR + "sc.Graph.from_adjacency(a, directed=True)", expect="error", match="indptr")
case("sparse-indptr-past-nnz", "import scipy.sparse as sp\n"
     "a = sp.csr_matrix(np.ones((3, 3)) - np.eye(3))\na.indptr[-1] = 100\nsc.Graph.from_adjacency(a)", expect="error")
case("sparse-indptr-negative", "import scipy.sparse as sp\n"
     "a = sp.csr_matrix(np.ones((3, 3)) - np.eye(3))\na.indptr[1] = -5\nsc.Graph.from_adjacency(a)", expect="error")
case("sparse-indices-out-of-range", "import scipy.sparse as sp\n"
     "a = sp.csr_matrix(np.ones((3, 3)) - np.eye(3))\na.indices[0] = 77\nsc.Graph.from_adjacency(a)", expect="error")
case("sparse-indices-negative", "import scipy.sparse as sp\n"
     "a = sp.csr_matrix(np.ones((3, 3)) - np.eye(3))\na.indices[0] = -2\nsc.Graph.from_adjacency(a)", expect="error")
case("sparse-data-short", "import scipy.sparse as sp\n"
     "a = sp.csr_matrix(np.ones((3, 3)) - np.eye(3))\na.data = a.data[:2]\nsc.Graph.from_adjacency(a)", expect="error")
case("sparse-indptr-short", "import scipy.sparse as sp\n"
     "a = sp.csr_matrix(np.ones((3, 3)) - np.eye(3))\na.indptr = a.indptr[:2]\nsc.Graph.from_adjacency(a)",
     expect="error")
case("sparse-csc-bad-indptr", "import scipy.sparse as sp\n"
     "a = sp.csc_matrix((np.ones(4), np.array([0, 1, 2, 0]), np.array([0, 3, 1, 4])), shape=(3, 3))\n"
     "sc.Graph.from_adjacency(a)", expect="error")
case("sparse-complex", "import scipy.sparse as sp\nsc.Graph.from_adjacency(sp.csr_matrix(np.array([[0, 1j], [1j, 0]])))",
     expect="error")
case("sparse-nan", "import scipy.sparse as sp\n"
     "sc.Graph.from_adjacency(sp.csr_matrix(np.array([[0, np.nan], [np.nan, 0]])))", expect="error")
case("sparse-non-square", "import scipy.sparse as sp\nsc.Graph.from_adjacency(sp.csr_matrix(np.ones((2, 3))))",
     expect="error")
case("sparse-coo-duplicates", "import scipy.sparse as sp\n"
     "a = sp.coo_matrix((np.ones(3), (np.array([0, 0, 1]), np.array([1, 1, 0]))), shape=(2, 2))\n"
     "sc.Graph.from_adjacency(a)")
# An empty COO matrix of a huge shape costs nothing to build (a CSR one
# would allocate its indptr in the caller's own code).
case("sparse-shape-huge", "import scipy.sparse as sp\n"
     "sc.Graph.from_adjacency(sp.coo_matrix((10**12, 10**12)))", expect="error")

# 9. Plot helpers take every result a run can return.
_PLOT = "import matplotlib\nmatplotlib.use('Agg')\nfrom satcons import plot\n"
case("plot-empty-t-eval", _PLOT + RING + "res = sc.simulate(m, x0, (0, 5), t_eval=[])\nplot.trajectories(res, m)")
case("plot-single-time-point", _PLOT + RING + "res = sc.simulate(m, x0, (0, 5), t_eval=[2.5])\nplot.trajectories(res, m)")
case("plot-zero-length-span", _PLOT + RING + "res = sc.simulate(m, x0, (0, 0))\nplot.trajectories(res, m)")
case("plot-non-finite-run", _PLOT +
     "m = sc.SingleIntegrator(sc.Graph.from_edges(2, [(0, 1, 1e308)]), sc.Identity())\n"
     "res = sc.simulate(m, [1e308, -1e308], (0, 10), max_steps=10000)\nprint(res.status)\nplot.trajectories(res, m)")
case("plot-max-steps-run", _PLOT + RING + "res = sc.simulate(m, x0, (0, 50), max_steps=1)\nplot.trajectories(res, m)")
case("plot-double-integrator-empty", _PLOT +
     "m = sc.DoubleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))\n"
     "res = sc.simulate(m, np.zeros(8), (0, 5), t_eval=[])\nplot.trajectories(res, m)")
case("plot-schedule-zero-span", _PLOT + SCHED + "plot.schedule(sched, t_span=(0, 0))")
case("plot-schedule-span-1e17", _PLOT + SCHED + "plot.schedule(sched, t_span=(1e17, 1e17 + 100))", seconds=10)
case("plot-graph-empty-edges", _PLOT + "plot.graph(sc.Graph.from_edges(3, []))")
case("plot-graph-labels-too-few", _PLOT + "plot.graph(sc.Graph.ring(4), labels=['a'])")
case("plot-domain-empty-sweep", _PLOT + RING +
     "d = sc.domain_of_attraction(m, 1, progress=False, t_span=(0, 0.1))\nplot.domain_of_attraction(d)")

# CLI: exit 0, 1 or 2, never a traceback.
_GOOD = {"s.toml": scen()}
cli("cli-no-args", expect="ok")  # a bare satcons prints its help
cli("cli-unknown-command", "frobnicate", expect="error")
cli("cli-run-missing-file", "run", "nope.toml", expect="error")
cli("cli-run-out-is-file", "run", "s.toml", "--out", "s.toml", "--no-plot", expect="error", files=_GOOD)
cli("cli-run-out-under-file", "run", "s.toml", "--out", "s.toml/sub", "--no-plot", expect="error", files=_GOOD)
cli("cli-run-ok", "run", "s.toml", "--no-plot", "--format", "json", files=_GOOD)
cli("cli-run-plot", "run", "s.toml", "--plot", files=_GOOD)
cli("cli-run-directory", "run", ".", expect="error")
cli("cli-run-binary", "run", "s.toml", expect="error", files={"s.toml": bytes(range(256))})
cli("cli-run-bad-values", "run", "s.toml", expect="error",
    files={"s.toml": scen(saturation='kind = "symmetric"\nlevels = -1.0')})
cli("cli-run-span-1e17", "run", "s.toml", "--no-plot", seconds=12,
    files={"s.toml": scen(schedule=SCHED_TOML, t_span="[1e17, 100000000000000100.0]",
                          initial='kind = "explicit"\nvalues = [1.0, -1.0, 0.5, 0.2]')})
cli("cli-run-n-points-huge", "run", "s.toml", "--no-plot", files={"s.toml": scen(output="n_points = 1000000000000")})
cli("cli-predict-json-overflow", "predict", "s.toml", "--json", json_stdout=True,
    files={"s.toml": scen('kind = "generator"\ngenerator = "complete"\nn = 3',
                          initial='kind = "explicit"\nvalues = [1.7e308, 1.7e308, 1.7e308]')})
cli("cli-predict-json-order", "predict", "s.toml", "--json", json_stdout=True,
    files={"s.toml": scen('kind = "generator"\ngenerator = "complete"\nn = 4',
                          initial='kind = "explicit"\nvalues = [1.7e308, 1.7e308, -1.7e308, -1.7e308]')})
cli("cli-predict-bad-file", "predict", "/etc/passwd", expect="error", forbid=PASSWD)
cli("cli-validate-many", "validate", "s.toml", "nope.toml", ".", expect="error", files=_GOOD)
cli("cli-sweep-samples-1e12", "domain", "s.toml", "--samples", str(10**12), expect="error", files=_GOOD)
cli("cli-sweep-samples-zero", "domain", "s.toml", "--samples", "0", expect="error", files=_GOOD)
cli("cli-sweep-samples-negative", "domain", "s.toml", "--samples", "-5", expect="error", files=_GOOD)
cli("cli-sweep-samples-str", "domain", "s.toml", "--samples", "many", expect="error", files=_GOOD)
cli("cli-sweep-box-reversed", "domain", "s.toml", "--samples", "4", "--box", "5", "-5", expect="error", files=_GOOD)
cli("cli-sweep-box-nan", "domain", "s.toml", "--samples", "4", "--box", "nan", "1", expect="error", files=_GOOD)
cli("cli-sweep-box-inf", "domain", "s.toml", "--samples", "4", "--box", "-inf", "inf", expect="error", files=_GOOD)
cli("cli-sweep-seed-negative", "domain", "s.toml", "--samples", "4", "--seed", "-1", expect="error", files=_GOOD)
cli("cli-sweep-seed-2**64", "domain", "s.toml", "--samples", "4", "--seed", str(2**64), files=_GOOD)
cli("cli-sweep-threads-1e6", "domain", "s.toml", "--samples", "4", "--threads", str(10**6), expect="error",
    files=_GOOD, seconds=8)
cli("cli-sweep-threads-zero", "domain", "s.toml", "--samples", "4", "--threads", "0", expect="error", files=_GOOD)
cli("cli-sweep-out-is-file", "domain", "s.toml", "--samples", "4", "--out", "s.toml", expect="error", files=_GOOD)
cli("cli-sweep-ok", "domain", "s.toml", "--samples", "8", "--threads", "1", files=_GOOD)
cli("cli-paper-out-is-file", "paper", "--out", "s.toml", expect="error", files=_GOOD)
cli("cli-paper-list", "paper", "--list")

# 10. Ctrl-C: a real SIGINT, sent while a long call runs, reaches Python as
# KeyboardInterrupt within PROMPT seconds: never printed and dropped by a
# conversion, never a panic, never waited out.
case("sigint-from-edges-numpy-3e6",
     "n = 3 * 10**6\ne = np.stack([np.arange(n), (np.arange(n) + 1) % n], axis=1)\n"
     "started()\nsc.Graph.from_edges(n, e)", sigint=0.05, expect="interrupt")
case("sigint-from-edges-list-2e6",
     "n = 2 * 10**6\ne = [(i, i + 1) for i in range(n - 1)]\nstarted()\nsc.Graph.from_edges(n, e)",
     sigint=0.2, expect="interrupt", timeout=40)
case("sigint-from-networkx-3e5",
     "import networkx as nx\nG = nx.path_graph(300000)\nstarted()\nsc.Graph.from_networkx(G)",
     sigint=0.2, expect="interrupt", timeout=40)
case("sigint-dense-spectrum-first-array",
     "g = sc.Graph.ring(2000)\nstarted()\ng.laplacian_spectrum()", sigint=0.5, expect="interrupt")
case("sigint-factorisation-lambda-2-grid-100^3",
     "g = sc.Graph.grid([100, 100, 100])\nstarted()\ng.algebraic_connectivity()", sigint=0.3,
     expect="interrupt", timeout=40)
case("sigint-rodas-first-lu-grid-600^2",
     # The first LU (ordering, analysis and factor: seconds at this size)
     # runs on a worker thread that the caller watches.
     "g = sc.Graph.grid([600, 600])\nm = sc.SingleIntegrator(g, sc.Saturation(1.0))\n"
     "x0 = np.linspace(-3.0, 3.0, g.n)\nstarted()\nsc.simulate(m, x0, (0.0, 1.0), method='rodas')",
     sigint=0.5, expect="interrupt", timeout=40)
case("sigint-dask-sweep",
     # The child ends at the verdict (os._exit), without waiting for the
     # chunk a worker thread is running.
     "from distributed import Client\n"
     "c = Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None)\n"
     "m = sc.SingleIntegrator(sc.Graph.ring(200), sc.Saturation(1.0))\n"
     "x0s = np.random.default_rng(0).uniform(-3, 3, (40, 200))\n"
     "started()\n"
     "sc.sweep(m, x0s, (0, 1e4), client=c, chunk_size=1, method='dopri5', max_step=1e-2, max_steps=10**7)",
     sigint=1.0, expect="interrupt", timeout=40)

# 11. Result files: bounded before they are read, consistent, regular files only.
_RES = "res = sc.simulate(sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0)), [1.0, -1.0, 0.5, 0.0], (0, 1))\n"
case("io-load-fifo", "sc.load_result('p.npz')", expect="error", match="FIFO",
     setup=lambda d: os.mkfifo(d / "p.npz"))
case("io-save-fifo", _RES + "res.save('p.npz')", expect="error", match="FIFO",
     setup=lambda d: os.mkfifo(d / "p.npz"))
case("io-load-bytes-path", "sc.load_result(b'missing')", expect="error", match="no such file")
case("io-load-int-path", "sc.load_result(3)", expect="error", match="path")
case("io-header-bomb",
     _RES + "import zipfile, io, json\nres.save('r.npz')\n"
     "with zipfile.ZipFile('r.npz') as z:\n    m = {k: z.read(k) for k in z.namelist()}\n"
     "h = json.loads(np.load(io.BytesIO(m['satcons.json.npy'])).tobytes())\n"
     "h['value']['fields']['warnings'] = [[]] * 20_000_000\n"
     "b = io.BytesIO(); np.save(b, np.frombuffer(json.dumps(h).encode(), np.uint8)); m['satcons.json.npy'] = b.getvalue()\n"
     "with zipfile.ZipFile('bomb.npz', 'w', zipfile.ZIP_DEFLATED) as z:\n"
     "    [z.writestr(k, v) for k, v in m.items()]\n"
     "del h, m, b\nsc.set_memory_budget(300 * 2**20)\nsc.load_result('bomb.npz')",
     expect="error", match="'satcons.json' holds more than", timeout=40)
case("io-kind-names-another-class",
     _RES + "import zipfile, io, json\nres.save('r.npz')\n"
     "with zipfile.ZipFile('r.npz') as z:\n    m = {k: z.read(k) for k in z.namelist()}\n"
     "h = json.loads(np.load(io.BytesIO(m['satcons.json.npy'])).tobytes())\nh['kind'] = 'DomainResult'\n"
     "h['value']['fields']['options']['dict'].pop('rtol')\n"
     "b = io.BytesIO(); np.save(b, np.frombuffer(json.dumps(h).encode(), np.uint8)); m['satcons.json.npy'] = b.getvalue()\n"
     "with zipfile.ZipFile('x.npz', 'w') as z:\n    [z.writestr(k, v) for k, v in m.items()]\n"
     "sc.load_result('x.npz')", expect="error", match="kind")
case("io-options-without-rtol",
     _RES + "import zipfile, io, json\nres.save('r.npz')\n"
     "with zipfile.ZipFile('r.npz') as z:\n    m = {k: z.read(k) for k in z.namelist()}\n"
     "h = json.loads(np.load(io.BytesIO(m['satcons.json.npy'])).tobytes())\n"
     "h['value']['fields']['options']['dict'].pop('rtol')\n"
     "b = io.BytesIO(); np.save(b, np.frombuffer(json.dumps(h).encode(), np.uint8)); m['satcons.json.npy'] = b.getvalue()\n"
     "with zipfile.ZipFile('x.npz', 'w') as z:\n    [z.writestr(k, v) for k, v in m.items()]\n"
     "sc.load_result('x.npz')", expect="error", match="rtol")


def _header_bomb(tmp: Path) -> None:
    """``bomb.npz``: a result whose header member is 150 MB of ``[[],[],...]``
    (deflated to a few hundred KB), written in pieces."""
    import io as _io
    import zipfile

    import numpy as np

    k = 50 * 10**6 - 2
    head = _io.BytesIO()
    np.lib.format.write_array_header_2_0(head, {"descr": "|u1", "fortran_order": False, "shape": (3 * k + 4,)})
    with zipfile.ZipFile(tmp / "bomb.npz", "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("satcons.json.npy", "w", force_zip64=True) as f:
            f.write(head.getvalue() + b"[")
            piece = b"[]," * 2**20
            for _ in range(k // 2**20):
                f.write(piece)
            f.write(b"[]," * (k % 2**20) + b"[]]")


case("io-header-bomb-small-file-refused-fast", "sc.load_result('bomb.npz')", expect="error",
     match="'satcons.json' holds more than", seconds=1, setup=_header_bomb)

# A DomainResult whose header has one field replaced: each is refused, naming it.
_DOMAIN_EDIT = ("import zipfile, io, json\n"
                "m = sc.SingleIntegrator(sc.Graph.ring(4), sc.Saturation(1.0))\n"
                "sc.domain_of_attraction(m, 4, box=(-2, 2), t_span=(0, 1), seed=1, progress=False).save('d.npz')\n"
                "with zipfile.ZipFile('d.npz') as z:\n    m = {{k: z.read(k) for k in z.namelist()}}\n"
                "h = json.loads(np.load(io.BytesIO(m['satcons.json.npy'])).tobytes())\n"
                "h['value']['fields'][{field!r}] = {value}\n"
                "b = io.BytesIO(); np.save(b, np.frombuffer(json.dumps(h).encode(), np.uint8))\n"
                "m['satcons.json.npy'] = b.getvalue()\n"
                "with zipfile.ZipFile('x.npz', 'w') as z:\n    [z.writestr(k, v) for k, v in m.items()]\n"
                "sc.load_result('x.npz')")
for _id, _field, _value in [
        ("bounds-nan", "bounds", "{'tuple': [{'float': 'nan'}, 1.0]}"),
        ("bounds-inf", "bounds", "{'tuple': [-1.0, {'float': 'inf'}]}"),
        ("bounds-not-the-models", "bounds", "{'tuple': [-0.5, 0.5]}"),
        ("seed-str", "seed", "'abc'"),
        ("seed-float", "seed", "1.5"),
        ("seed-negative", "seed", "-1"),
        ("seed-bool", "seed", "True"),
        ("theorem-99.9", "theorem", "'99.9'"),
        ("theorem-int", "theorem", "31"),
        ("decision-name-unknown", "decision_name", "'anything'"),
        ("decision-value-not-the-sweeps", "decision_value", "{'array': 'sweep.t_final'}")]:
    case(f"io-domain-{_id}", _DOMAIN_EDIT.format(field=_field, value=_value), expect="error", match=_field)
case("io-domain-empty-region-round-trips",
     "m = sc.SingleIntegrator(sc.Graph.ring(4), sc.AsymmetricSaturation([0.5, 2.0, 0.5, 0.5], [1.0, 3.0, 1.0, 1.0]))\n"
     "d = sc.domain_of_attraction(m, 4, box=(-2, 2), t_span=(0, 1), seed=1, progress=False)\n"
     "assert d.bounds == (2.0, 1.0), d.bounds\nd.save('d.npz')\nassert sc.load_result('d.npz').bounds == d.bounds",
     expect="ok")

# 12. Progress bars never break the run they decorate.
_SWEEP = ("m = sc.SingleIntegrator(sc.Graph.ring(6), sc.Saturation(1.0))\n"
          "x0s = np.random.default_rng(0).uniform(-2, 2, (16, 6))\n")
case("progress-stderr-none", "import sys\nsys.stderr = None\n" + _SWEEP +
     "assert sc.sweep(m, x0s, (0, 5)).n_finished == 16\n"
     "sc.domain_of_attraction(m, 8, box=(-2, 2), t_span=(0, 5))\n"
     "sc.convergence_study('ring', [8], [0.0], samples=16)\n"
     "assert sc.simulate(m, x0s[0], (0, 5), progress=True).success", expect="ok")
case("progress-stderr-closed", "import sys\nsys.stderr.close()\n" + _SWEEP +
     "assert sc.simulate(m, x0s[0], (0, 5), progress=True).success\n"
     "assert sc.sweep(m, x0s, (0, 5)).n_finished == 16", expect="ok")
case("progress-fd-2-closed", "import os\nos.close(2)\n" + _SWEEP +
     "assert sc.simulate(m, x0s[0], (0, 5), progress=True).success", expect="ok")
case("progress-broken-pipe", "import os\nr, w = os.pipe()\nos.close(r)\nos.dup2(w, 2)\n" + _SWEEP +
     "assert sc.simulate(m, x0s[0], (0, 5), progress=True).success", expect="ok")

# 13. Files are written only where asked.
case("files-examples-copy-dangling-symlink",
     "import os\nfrom satcons import cli\nname = next(iter(cli._shipped()))\nos.mkdir('d')\n"
     "os.symlink(os.path.abspath('outside.toml'), os.path.join('d', name + '.toml'))\n"
     "rc = cli.main(['examples', '--copy', 'd'])\n"
     "assert rc == 2 and not os.path.exists('outside.toml'), rc\n"
     "rc = cli.main(['examples', '--copy', 'd', '--force'])\n"
     "assert rc == 0 and not os.path.exists('outside.toml'), rc\n"
     "assert not os.path.islink(os.path.join('d', name + '.toml'))", expect="ok")
case("files-run-dotted-names-do-not-collide",
     "import os\nfrom satcons import cli\n"
     "for s in ('a.b.toml', 'a.c.toml'):\n"
     "    assert cli.main(['run', s, '--no-plot', '--format', 'csv', '--out', 'o']) == 0\n"
     "assert sorted(os.listdir('o')) == ['a.b.csv', 'a.c.csv'], os.listdir('o')", expect="ok",
     files={"a.b.toml": scen(), "a.c.toml": scen()})
cli("files-run-output-is-a-fifo", "run", "s.toml", "--no-plot", "--format", "csv", "--out", "o", expect="error",
    files=_GOOD, setup=lambda d: ((d / "o").mkdir(), os.mkfifo(d / "o" / "s.csv")))

_OUTSIDE = "assert not os.path.lexists('outside'), 'written through the link'\n"
_LINK = "import os\nfrom satcons import cli\nos.mkdir('o')\nos.symlink(os.path.abspath('outside'), 'o/{name}')\n"
for _id, _name, _argv in [
        ("run-csv", "s.csv", "['run', 's.toml', '--no-plot', '--format', 'csv', '--out', 'o']"),
        ("run-json", "s.json", "['run', 's.toml', '--no-plot', '--format', 'json', '--out', 'o']"),
        ("run-npz", "s.npz", "['run', 's.toml', '--no-plot', '--format', 'npz', '--out', 'o']"),
        ("run-png", "s.png", "['run', 's.toml', '--plot', '--format', 'csv', '--out', 'o']"),
        ("domain-csv", "s_domain.csv", "['domain', 's.toml', '--samples', '4', '--out', 'o']"),
        ("domain-png", "s_domain.png", "['domain', 's.toml', '--samples', '4', '--out', 'o']"),
        ("paper-summary-md", "summary.md", "['paper', '--quiet', '--out', 'o']"),
        ("paper-summary-csv", "summary.csv", "['paper', '--quiet', '--out', 'o']"),
        ("paper-fig2a-png", "fig2a.png", "['paper', '--quiet', '--out', 'o']")]:
    case(f"files-{_id}-dangling-symlink-refused",
         _LINK.format(name=_name) + f"rc = cli.main({_argv})\nassert rc == 2, rc\n" + _OUTSIDE,
         expect="ok", files=_GOOD, timeout=60)
case("files-rates-png-dangling-symlink-refused",
     _LINK.format(name="rates_time_vs_lambda2.png") + "rc = cli.main(['rates', '--family', 'ring', '--sizes', '8', "
     "'--means', '0', '--samples', '16', '--out', 'o'])\nassert rc == 2, rc\n" + _OUTSIDE, expect="ok", timeout=60)
for _name in ("summary.md", "summary.csv", "fig2a.png"):
    cli(f"files-paper-{_name}-fifo-refused", "paper", "--quiet", "--out", "o", expect="error", match=f"o/{_name}",
        seconds=10, setup=lambda d, _name=_name: ((d / "o").mkdir(), os.mkfifo(d / "o" / _name)))
cli("files-run-png-fifo-refused", "run", "s.toml", "--plot", "--format", "csv", "--out", "o", expect="error",
    match="o/s.png", files=_GOOD, setup=lambda d: ((d / "o").mkdir(), os.mkfifo(d / "o" / "s.png")))
case("files-save-through-dangling-symlink-refused",
     _RES + "import os\nos.symlink(os.path.abspath('outside.npz'), 'r.npz')\nres.save('r.npz')",
     expect="error", match="symlink")
case("files-save-through-symlink-to-a-file-refused",
     _RES + "import os\nopen('target.npz', 'wb').write(b'keep')\nos.symlink('target.npz', 'r.npz')\n"
     "try:\n    res.save('r.npz')\nexcept sc.SatconsError:\n    assert open('target.npz', 'rb').read() == b'keep'\n    raise",
     expect="error", match="r.npz")
case("files-study-to-csv-through-dangling-symlink-refused",
     "import os\nst = sc.convergence_study('ring', [8], [0.0], samples=16, progress=False)\n"
     "os.symlink(os.path.abspath('outside.csv'), 'st.csv')\nst.to_csv('st.csv')", expect="error", match="st.csv")
case("files-examples-copy-force-replaces-the-link-not-its-target",
     "import os\nfrom satcons import cli\nname = next(iter(cli._shipped()))\nos.mkdir('d')\n"
     "open('target.toml', 'w').write('keep')\nos.symlink(os.path.abspath('target.toml'), os.path.join('d', name + '.toml'))\n"
     "assert cli.main(['examples', '--copy', 'd', '--force']) == 0\n"
     "assert open('target.toml').read() == 'keep'\nassert not os.path.islink(os.path.join('d', name + '.toml'))",
     expect="ok")

# 14. One error type, naming the argument.
case("err-radial-agent-negative", "sc.RadialSaturation(1.0)(np.array([1.0, 2.0]), -1)", expect="error",
     match="agent")
case("err-radial-nan", "sc.RadialSaturation(1.0)(np.array([np.nan, 2.0]))", expect="error", match="x[0]")
case("err-sweep-empty-3d",
     "m = sc.SingleIntegrator(sc.Graph.ring(4), sc.RadialSaturation(1.0), dim=2)\n"
     "r = sc.sweep(m, np.zeros((0, 4, 2)), (0, 1))\nassert len(r) == 0")
case("err-domain-box-1e308", RING + "sc.domain_of_attraction(m, 4, box=(-1e308, 1e308), progress=False)",
     expect="error", match="box")
case("err-study-to-csv-folder", "st = sc.convergence_study('ring', [8], [0.0], samples=16, progress=False)\n"
     "st.to_csv('.')", expect="error", match="folder")
case("err-dask-closed-client",
     "from distributed import Client\nc = Client(processes=False, n_workers=1, dashboard_address=None)\nc.close()\n"
     + RING + "sc.sweep(m, np.zeros((3, 6)), (0, 1), client=c)", expect="error", match="client", timeout=40)
case("err-dask-no-workers",
     "from distributed import Client\nc = Client(processes=False, n_workers=0, dashboard_address=None)\n"
     + RING + "sc.sweep(m, np.zeros((3, 6)), (0, 1), client=c)", expect="error", match="client", seconds=10,
     timeout=60)
cli("cli-domain-box-1e308-is-a-value", "domain", "s.toml", "--samples", "4", "--box", "-1e308", "1e308",
    expect="error", match="HI - LO finite", files=_GOOD)
cli("cli-rates-negative-means", "rates", "--family", "ring", "--sizes", "8", "--means", "-0.5,0.5",
    "--samples", "16", "--out", "o", timeout=40)

# 15. Edge arrays as np.loadtxt and df.to_numpy() give them: floats with
# integral endpoints are taken, anything else named.
case("from-edges-float-array",
     "import io\na = np.loadtxt(io.StringIO('0 1 2.5\\n1 2 1\\n2 0 0.5'))\nassert a.dtype == np.float64\n"
     "g = sc.Graph.from_edges(3, a)\nassert g == sc.Graph.from_edges(3, [(0, 1, 2.5), (1, 2, 1.0), (2, 0, 0.5)])\n"
     "assert sc.Graph.from_edges(3, a[:, :2]) == sc.Graph.from_edges(3, [(0, 1), (1, 2), (2, 0)])", expect="ok")
case("from-edges-float-array-not-integral", "sc.Graph.from_edges(3, np.array([[0.0, 1.5]]))", expect="error",
     match="edges[0][1] = 1.5")
case("from-edges-float-array-nan", "sc.Graph.from_edges(3, np.array([[0.0, np.nan]]))", expect="error",
     match="edges[0][1]")
case("from-edges-float-array-huge", "sc.Graph.from_edges(3, np.array([[0.0, 1e300]]))", expect="error",
     match="edges[0][1] = 1e300")
case("from-edges-float-array-nan-weight", "sc.Graph.from_edges(3, np.array([[0.0, 1.0, np.nan]]))",
     expect="GraphError")

assert len({c.id for c in CASES}) == len(CASES), "case ids must be unique"


def main(argv: Optional[List[str]] = None) -> int:
    """``python adversarial_cases.py [SUBSTRING...]``: runs the (matching)
    cases two at a time and prints one line per case, failures last."""
    from concurrent.futures import ThreadPoolExecutor

    pats = list(sys.argv[1:] if argv is None else argv)
    chosen = [c for c in CASES if not pats or any(p in c.id for p in pats)]
    with ThreadPoolExecutor(2) as pool:
        results = list(zip(chosen, pool.map(run_case, chosen)))
    for c, o in sorted(results, key=lambda r: (not r[1].passed, r[0].id)):
        print(f"{'PASS' if o.passed else 'FAIL'} {o.seconds:6.2f}s {c.id}: {o.why}")
    print(f"{sum(o.passed for _, o in results)} of {len(results)} passed, "
          f"{sum(o.seconds for _, o in results):.0f} s of child time")
    return 0 if all(o.passed for _, o in results) else 1


if __name__ == "__main__":
    sys.exit(main())
