import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import satcons as sc
from satcons import cli, paper

SCEN = paper.scenario_dir()


def run(*args):
    return subprocess.run([sys.executable, "-m", "satcons.cli", *args], capture_output=True, text=True)


def test_paper_reproduces_section_6(tmp_path):
    r = run("paper", "--out", str(tmp_path))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "12/12 observations agree" in r.stdout
    for name in [k for k, _, _ in paper.CASES] + ["fig4_graphs", "fig9_graph"]:
        data = (tmp_path / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000, name
    rows = list(csv.DictReader(open(tmp_path / "summary.csv")))
    assert len(rows) == 12 and all(r["agrees"] == "yes" for r in rows)
    assert {r["theorem"] for r in rows} == {"3.1", "4.1", "4.2", "5.1", "5.2"}
    assert "lambda_2 = 0.5331" in (tmp_path / "summary.md").read_text()


@pytest.mark.parametrize("fmt", ["csv", "npz", "json"])
def test_run(tmp_path, fmt):
    r = run("run", str(SCEN / "fig6b.toml"), "--out", str(tmp_path), "--format", fmt, "--plot")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / f"fig6b.{fmt}").exists() and (tmp_path / "fig6b.png").exists()
    assert "theorem:        4.2" in r.stdout
    if fmt == "json":
        d = json.loads((tmp_path / "fig6b.json").read_text())
        assert d["columns"] == ["x0", "x1", "x2", "x3"] and len(d["y"]) == 4


def test_predict():
    r = run("predict", str(SCEN / "fig6b.toml"), "--json")
    d = json.loads(r.stdout)
    # The closed form N mean - (N - 1) s_min of the exact mean of x0 (whose
    # entries are shifted to mean 1.25 in floating point).
    assert d["theorem"] == "4.2" and d["consensus"] is False
    assert d["limit"] == pytest.approx([2.0, 1.0, 1.0, 1.0], abs=1e-12)


BROKEN = """model = "single"
t_span = [0.0, 10.0]
colour = "blue"
[graph]
kind = "generator"
generator = "ring"
n = "six"
[saturation]
kind = "symmetric"
levels = -1.0
[initial]
kind = "uniform"
lo = 1.0
"""


def test_validate_good_and_broken(tmp_path):
    r = run("validate", *[str(p) for p in sorted(SCEN.glob("*.toml"))])
    assert r.returncode == 0 and r.stdout.count(": ok") == 12
    bad = tmp_path / "bad.toml"
    bad.write_text(BROKEN)
    r = run("validate", str(bad))
    assert r.returncode == 1
    for where in ["line 3, key 'colour'", "line 7, key 'graph.n'", "key 'initial'", "s[0] = -1"]:
        assert where in r.stdout, r.stdout
    r = run("run", str(bad))
    assert r.returncode == 2 and "error:" in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "syntax.toml").write_text("model = \n")
    r = run("validate", str(tmp_path / "syntax.toml"))
    assert r.returncode == 1 and "line 1" in r.stdout


def test_domain_cli(tmp_path):
    r = run("domain", str(SCEN / "fig10a.toml"), "--samples", "200", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert "disagree 0" in r.stdout
    assert (tmp_path / "fig10a_domain.png").exists()


def test_help_has_examples():
    for cmd in ["paper", "run", "predict", "validate", "domain"]:
        r = run(cmd, "--help")
        assert r.returncode == 0 and "example" in r.stdout and "satcons " + cmd in r.stdout


def test_help_documents_exit_statuses():
    r = run("--help")
    assert r.returncode == 0
    for code in ["0 ", "1 ", "2 ", "130"]:
        assert f"  {code}" in r.stdout, r.stdout
    for cmd in ["run", "predict", "validate", "domain"]:
        assert "--allow-outside-files" in run(cmd, "--help").stdout


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    (d / "afile").write_text("x")
    (d / "adir").mkdir()
    if hasattr(os, "mkfifo"):
        os.mkfifo(d / "fifo.toml")
    (d / "secret.csv").write_text("0,1\nTOP-SECRET,2\n")
    (d / "inner").mkdir()
    (d / "inner" / "escape.toml").write_text(EDGE_FILE.format(path="../secret.csv"))
    return d


EDGE_FILE = """model = "single"
t_span = [0.0, 1.0]
[graph]
kind = "file"
path = "{path}"
[saturation]
kind = "symmetric"
levels = 1.0
[initial]
kind = "uniform"
lo = -1
hi = 1
[output]
n_points = 5
plot = false
"""

BAD_INPUTS = [
    ("domain", "{fig10a}", "--samples", "1000000000000"),
    ("domain", "{fig10a}", "--samples", "0"),
    ("domain", "{fig10a}", "--samples", "-3"),
    ("domain", "{fig10a}", "--samples", "5", "--box", "5", "-5"),
    ("domain", "{fig10a}", "--samples", "5", "--box", "nan", "1"),
    ("domain", "{fig10a}", "--samples", "5", "--box", "0", "inf"),
    ("domain", "{fig10a}", "--samples", "5", "--seed", "-1"),
    ("domain", "{fig10a}", "--samples", "5", "--seed", str(2**64)),
    ("domain", "{fig10a}", "--samples", "5", "--threads", "0"),
    ("domain", "{fig10a}", "--samples", "5", "--threads", "1000000"),
    ("domain", "{fig10a}", "--samples", "5", "--out", "{d}/afile"),
    ("domain", "{fig10a}", "--samples", "many"),
    ("run", "{fig6b}", "--out", "{d}/afile"),
    ("run", "{fig6b}", "--out", "{d}/afile/sub"),
    ("run", "{fig6b}", "--format", "xml"),
    ("run", "{d}/missing.toml"),
    ("run", "{d}/adir"),
    ("run", "{d}/fifo.toml"),
    ("run", "/dev/zero"),
    ("run", "{d}/inner/escape.toml"),
    ("predict", "{d}/missing.toml", "--json"),
    ("predict", "{d}/fifo.toml"),
    ("domain", "{d}/adir", "--samples", "5"),
    ("paper", "--out", "{d}/afile"),
    ("run",),
    ("frobnicate",),
]


@pytest.mark.parametrize("args", BAD_INPUTS, ids=lambda a: " ".join(a))
def test_bad_input_exits_2_without_a_traceback(workdir, args):
    if "{d}/fifo.toml" in args and not hasattr(os, "mkfifo"):
        pytest.skip("needs FIFOs")
    args = [a.format(d=workdir, fig10a=SCEN / "fig10a.toml", fig6b=SCEN / "fig6b.toml") for a in args]
    t = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "satcons.cli", *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "error:" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert "TOP-SECRET" not in r.stdout + r.stderr
    assert time.monotonic() - t < 30


def test_messages_name_the_option(workdir):
    r = run("domain", str(SCEN / "fig10a.toml"), "--samples", "1000000000000")
    assert "--samples" in r.stderr and "memory budget" in r.stderr
    r = run("domain", str(SCEN / "fig10a.toml"), "--samples", "5", "--box", "5", "-5")
    assert "--box" in r.stderr
    r = run("run", str(workdir / "inner" / "escape.toml"))
    assert "graph.path" in r.stderr and "--allow-outside-files" in r.stderr


def test_allow_outside_files(workdir, tmp_path):
    (workdir / "ok.csv").write_text("0,1\n1,2\n")
    (workdir / "inner" / "ok.toml").write_text(EDGE_FILE.format(path="../ok.csv"))
    scen = str(workdir / "inner" / "ok.toml")
    assert run("predict", scen).returncode == 2
    r = run("predict", scen, "--allow-outside-files")
    assert r.returncode == 0 and "theorem:" in r.stdout, r.stderr
    r = run("run", scen, "--allow-outside-files", "--out", str(tmp_path))
    assert r.returncode == 0 and (tmp_path / "ok.csv").exists(), r.stderr
    r = run("validate", scen)
    assert r.returncode == 1 and "leaves the scenario's folder" in r.stdout
    assert run("validate", scen, "--allow-outside-files").returncode == 0


def test_predict_json_is_strict_when_values_are_not_finite(monkeypatch, capsys):
    fake = sc.Prediction(theorem="3.1", consensus=None, decision_value=float("inf"),
                         limit=np.array([np.nan, 1.0]), reason="made up")
    monkeypatch.setattr(cli, "predict", lambda model, x0: fake)
    assert cli.main(["predict", str(SCEN / "fig6b.toml"), "--json"]) == 0
    out = capsys.readouterr().out

    def refuse(c):
        raise AssertionError(f"not JSON: {c}")

    d = json.loads(out, parse_constant=refuse)
    assert d["decision_value"] is None and "not finite" in d["decision_value_note"]
    assert d["limit"] == [None, 1.0]


def interrupt(args, after, timeout=30):
    """Runs the CLI, sends SIGINT after ``after`` seconds, and returns the result and how long it took to stop."""
    p = subprocess.Popen([sys.executable, "-m", "satcons.cli", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(after)
        assert p.poll() is None, "finished before the signal"
        p.send_signal(signal.SIGINT)
        sent = time.monotonic()
        out, err = p.communicate(timeout=timeout)
        return p.returncode, out, err, time.monotonic() - sent
    finally:
        p.kill()


@pytest.mark.skipif(sys.platform == "win32", reason="needs SIGINT")
def test_ctrl_c_during_a_sweep_counts_only_finished_runs(tmp_path):
    samples = 1_000_000
    code, out, err, took = interrupt(["domain", str(SCEN / "fig10a.toml"), "--samples", str(samples),
                                      "--out", str(tmp_path)], after=6)
    assert code == 130, out + err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    if " runs in " not in out:  # the signal came before the sweep began (a slow start)
        assert err.strip() == "interrupted", err
        return
    finished = int(out.split(" runs in ")[0])
    assert 0 <= finished < samples
    assert f"interrupted: {finished} of {samples} runs finished" in err
    rows = (tmp_path / "fig10a_domain.csv").read_text().splitlines() if (tmp_path / "fig10a_domain.csv").exists() \
        else None
    if rows is not None:
        assert len(rows) == finished + 1
    assert took < 30  # the run alone would take minutes


RING = """model = "single"
t_span = [0.0, 100000.0]
[graph]
kind = "generator"
generator = "ring"
n = 200000
[saturation]
kind = "symmetric"
levels = 1.0
[initial]
kind = "uniform"
lo = -5
hi = 5
[output]
n_points = 2
plot = false
"""


@pytest.mark.skipif(sys.platform == "win32", reason="needs SIGINT")
def test_ctrl_c_during_a_run_exits_130(tmp_path):
    (tmp_path / "ring.toml").write_text(RING)
    code, out, err, took = interrupt(["run", str(tmp_path / "ring.toml"), "--out", str(tmp_path)], after=4)
    assert code == 130, out + err
    assert "Traceback" not in err and err.startswith("interrupted"), err
    assert took < 30  # the run alone would take minutes


def test_domain_has_no_earlier_name():
    r = run("domain", "--help")
    assert r.returncode == 0 and "satcons domain" in r.stdout
    r = run("sweep", "--help")
    assert r.returncode == 2 and "invalid choice: 'sweep'" in r.stderr
